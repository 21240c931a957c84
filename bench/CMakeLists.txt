# Benchmarks are executables, never tests: their timings go to tables, not assertions.
# Every bench/*_bench.cpp becomes one executable.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE forceline::interop forceline::ensemble forceline::core forceline::closure nlohmann_json::nlohmann_json)
  target_compile_definitions(${name} PRIVATE FORCELINE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()

# CI runs every benchmark once for a handful of steps so that they cannot rot; the quick
# runs assert nothing about timings. (The top level enables testing after this folder.)
if(FORCELINE_BUILD_TESTS)
  enable_testing()
endif()
if(FORCELINE_BUILD_TESTS AND TARGET dem_bench)
  add_test(NAME bench_quick COMMAND dem_bench --quick --out ${CMAKE_CURRENT_BINARY_DIR}/quick.json)
  set_tests_properties(bench_quick PROPERTIES TIMEOUT 120)
  add_test(NAME bench_guard_quick
           COMMAND dem_bench --quick --guard --out ${CMAKE_CURRENT_BINARY_DIR}/guard_quick.json)
  set_tests_properties(bench_guard_quick PROPERTIES TIMEOUT 120)
endif()
if(FORCELINE_BUILD_TESTS AND TARGET kernels_bench)
  add_test(NAME kernels_bench_quick COMMAND kernels_bench --quick)
  set_tests_properties(kernels_bench_quick PROPERTIES TIMEOUT 120)
endif()

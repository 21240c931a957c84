# Benchmarks are executables, never tests: their timings go to tables, not assertions.
# Every bench/*_bench.cpp becomes one executable.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE forceline::ensemble forceline::core forceline::closure nlohmann_json::nlohmann_json)
endforeach()

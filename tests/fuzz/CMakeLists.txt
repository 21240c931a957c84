# libFuzzer targets (configure with -DFORCELINE_FUZZ=ON and clang: the `fuzz` preset).
# Every tests/fuzz/fuzz_*.cpp is one target; scripts/fuzz.sh builds them, makes the seed
# corpora and runs each for a while. The libraries are instrumented by the top level.
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${fuzz_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE forceline::ensemble forceline::closure hdf5::hdf5)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()

include(doctest)
# One doctest executable per library; every .cpp in the folder (and one level below it, e.g.
# ensemble/reducers/ for the reducers) is part of it, so a new test file needs no edit here. Tests that need an external program (lmp, h5py, slurmd) skip with
# a visible message unless FORCELINE_REQUIRE_<PROGRAM>=1, which .ci/run sets.
function(forceline_test_suite name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/doctest_main.cpp ${sources})
  target_link_libraries(${name} PRIVATE doctest::doctest ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    FORCELINE_BINARY_DIR="${CMAKE_BINARY_DIR}" FORCELINE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  doctest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

forceline_test_suite(test_core core forceline::core)
forceline_test_suite(test_io io forceline::io)
forceline_test_suite(test_closure closure forceline::closure)
# the fuzz regression replay (test_fuzz_regressions.cpp) drives the closure reader too
# and counts the HDF5 objects left open after each damaged input (libhdf5 directly)
# test_measure reads a packing back from a LAMMPS dump (interop's reader)
forceline_test_suite(test_ensemble ensemble forceline::ensemble forceline::interop forceline::closure
                     hdf5::hdf5)
# the pipeline's stages in-process, on synthetic analyses (and test_pipeline_command.cpp
# runs the binary)
forceline_test_suite(test_pipeline pipeline forceline::pipeline hdf5::hdf5)
# LAMMPS in and out: dumps, input scripts, the import, and the runs against `lmp` itself
forceline_test_suite(test_interop interop forceline::interop)
# a ctest entry whose name matches no test case fails (tests/doctest_main.cpp) rather than
# passing with nothing run; the message is printed only on that failure
if(TARGET test_core)
  add_test(NAME doctest_unmatched_name_fails
           COMMAND test_core "--test-case=no test case has this name")
  set_tests_properties(doctest_unmatched_name_fails PROPERTIES
                       PASS_REGULAR_EXPRESSION "no test case matches the --test-case filter")
endif()
# the AVX-512 pair loop shares no linker symbol with the generic code
if(FORCELINE_HAS_AVX512_KERNEL)
  add_test(NAME kernel_isa_isolation
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM}
                   "-DOBJECTS=$<JOIN:$<TARGET_OBJECTS:forceline_core>,:>"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_kernel_isolation.cmake)
endif()
# the parts include only the parts below them (docs/ARCHITECTURE.md)
add_test(NAME layering_includes_point_down
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
# no library function over 150 lines, no source file over 700 (docs/ARCHITECTURE.md)
find_program(FORCELINE_PYTHON3 python3)
if(FORCELINE_PYTHON3)
  add_test(NAME sizes_within_limits
           COMMAND ${FORCELINE_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_sizes.py)
else()
  add_test(NAME sizes_within_limits
           COMMAND ${CMAKE_COMMAND} -E echo "SKIP: python3 not found (scripts/check_sizes.py)")
  set_tests_properties(sizes_within_limits PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP: ")
endif()
# the revision in every output file is the tree's at build time
add_test(NAME forceline_version_names_head
         COMMAND ${CMAKE_COMMAND} -DFORCELINE=$<TARGET_FILE:forceline>
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_version.cmake)
set_tests_properties(forceline_version_names_head PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP: ")
# the ensemble tests run the forceline binary (kill/resume, corrupt files)
if(TARGET test_ensemble)
  add_dependencies(test_ensemble forceline)
endif()
# and so do the import's (forceline import-lammps, analyse) and the pipeline's command test
if(TARGET test_interop)
  add_dependencies(test_interop forceline)
endif()
if(TARGET test_pipeline)
  add_dependencies(test_pipeline forceline)
endif()

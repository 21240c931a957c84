cmake_minimum_required(VERSION 3.25)
project(forceline VERSION 0.1.0 LANGUAGES C CXX)

# forceline: DEM of static granular media and the advection-diffusion closure
# (Krishnaraj & Nott, J. Fluid Mech. 2024). Dependencies come from Debian packages
# only; nothing is downloaded at configure time.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(FORCELINE_NATIVE "Compile with -march=native (opt-in: binaries then run only on this CPU)" OFF)
option(FORCELINE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FORCELINE_BUILD_TESTS "Build the doctest suite" ON)
option(FORCELINE_BUILD_BENCH "Build the benchmarks" ON)
option(FORCELINE_AVX512_KERNEL "Also build the pair force and integrator loops for AVX-512, chosen at run time where the CPU has it (x86-64, not with FORCELINE_NATIVE)" ON)
option(FORCELINE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; the fuzz preset)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
# sqrt without the errno check (nothing reads errno after math calls), and no trapping
# floating-point exceptions assumed (none is ever enabled): the contact law's loop over a
# block of pairs then vectorises (core/pair_block.hpp). Neither changes a value.
add_compile_options(-fno-math-errno -fno-trapping-math)
if(FORCELINE_NATIVE)
  add_compile_options(-march=native)
endif()
if(FORCELINE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FORCELINE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FORCELINE_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)

# The git revision stored in every output file and printed by `forceline --version`: found
# at build time (cmake/git_revision.cmake), so that a build after a commit or an edit names
# the tree it was built from, not the one CMake was configured on.
set(FORCELINE_GIT_REVISION_SOURCE ${CMAKE_BINARY_DIR}/generated/git_revision.cpp)
add_custom_target(forceline_git_revision
                  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                          -DOUT=${FORCELINE_GIT_REVISION_SOURCE}
                          -P ${CMAKE_SOURCE_DIR}/cmake/git_revision.cmake
                  BYPRODUCTS ${FORCELINE_GIT_REVISION_SOURCE}
                  COMMENT "git revision of the source tree" VERBATIM)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(ensemble)
add_subdirectory(interop)
add_subdirectory(closure)
add_subdirectory(pipeline)
add_subdirectory(apps)
if(FORCELINE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FORCELINE_BUILD_TESTS)
  enable_testing()
  find_package(doctest REQUIRED)
  add_subdirectory(tests)
endif()
if(FORCELINE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

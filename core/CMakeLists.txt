# forceline::core: the DEM engine. Knows nothing of HDF5, JSON or the command line.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(forceline_core ${core_sources})
add_library(forceline::core ALIAS forceline_core)
target_include_directories(forceline_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(forceline_core PUBLIC OpenMP::OpenMP_CXX)

# The pair force loop a second time for AVX-512 (core/kernel_isa.hpp), on x86-64 only and
# not in the native build (which already is). No FMA and no contraction: the same bits as
# the generic loop. The runtime check in kernel_isa.cpp tests exactly these features.
set(forceline_avx512_flags -mavx512f -mavx512cd -mavx512bw -mavx512dq -mavx512vl -mavx2 -mbmi
    -mbmi2 -mpopcnt -mno-fma -ffp-contract=off)
if(FORCELINE_AVX512_KERNEL AND NOT FORCELINE_NATIVE
   AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set_source_files_properties(kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS
                              "${forceline_avx512_flags}")
  target_compile_definitions(forceline_core PRIVATE FORCELINE_AVX512_KERNEL)
  set(FORCELINE_HAS_AVX512_KERNEL ON PARENT_SCOPE)
else()
  set(FORCELINE_HAS_AVX512_KERNEL OFF PARENT_SCOPE)
endif()

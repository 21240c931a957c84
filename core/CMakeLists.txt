# forceline::core: the DEM engine. Knows nothing of HDF5, JSON or the command line.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(forceline_core ${core_sources})
add_library(forceline::core ALIAS forceline_core)
target_include_directories(forceline_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(forceline_core PUBLIC OpenMP::OpenMP_CXX)

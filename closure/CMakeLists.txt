file(GLOB closure_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(forceline_closure ${closure_sources})
add_library(forceline::closure ALIAS forceline_closure)
target_include_directories(forceline_closure PUBLIC ${PROJECT_SOURCE_DIR})
# JSON and HDF5 through forceline::io; hdf5 directly only for the comparison's reads
target_link_libraries(forceline_closure PUBLIC Eigen3::Eigen forceline::io nlohmann_json::nlohmann_json
                      PRIVATE hdf5::hdf5)

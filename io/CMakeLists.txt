# forceline::io: the file formats every library above core shares: strict JSON reading with
# key paths, the HDF5 file wrapper and its lock, and crash-safe (fsync'ed, renamed) writes.
# core never links it.
file(GLOB io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(forceline_io ${io_sources})
add_library(forceline::io ALIAS forceline_io)
target_include_directories(forceline_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(forceline_io PUBLIC nlohmann_json::nlohmann_json PRIVATE hdf5::hdf5)

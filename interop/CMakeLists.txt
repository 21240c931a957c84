# forceline::interop: LAMMPS in and out. Dumps (`dump custom`, `dump local`), the input
# script's granular commands, the import of a LAMMPS packing as a static state and its
# export; above ensemble (it writes ensemble's states), below apps.
file(GLOB interop_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(forceline_interop ${interop_sources})
add_library(forceline::interop ALIAS forceline_interop)
target_include_directories(forceline_interop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(forceline_interop PUBLIC forceline::ensemble forceline::core)

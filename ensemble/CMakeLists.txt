# forceline::ensemble: experiments from JSON, realisations, HDF5 states and checkpoints,
# and (in reducers/) the analysis of the static states. Files through forceline::io.
file(GLOB ensemble_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/reducers/*.cpp)
add_library(forceline_ensemble ${ensemble_sources} ${FORCELINE_GIT_REVISION_SOURCE})
add_dependencies(forceline_ensemble forceline_git_revision)
add_library(forceline::ensemble ALIAS forceline_ensemble)
target_include_directories(forceline_ensemble PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(forceline_ensemble PUBLIC forceline::core forceline::io nlohmann_json::nlohmann_json)
# the code version stored in every state and checkpoint
target_compile_definitions(forceline_ensemble PRIVATE FORCELINE_VERSION="${PROJECT_VERSION}")

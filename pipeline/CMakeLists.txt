# forceline::pipeline: the pipeline's science as typed stages (run, analyse, surface, fit,
# closure, figures, summary), each a function of its inputs to its result; the forceline
# command line only parses the options and calls run_pipeline.
file(GLOB pipeline_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(forceline_pipeline ${pipeline_sources})
add_library(forceline::pipeline ALIAS forceline_pipeline)
target_include_directories(forceline_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(forceline_pipeline PUBLIC forceline::ensemble forceline::closure forceline::io
                      nlohmann_json::nlohmann_json)

# The forceline command line: one file per verb (verb_<name>.cpp), each defining
# `int verb_<name>(const std::vector<std::string>& args)`, registered in main.cpp.
file(GLOB verb_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/verb_*.cpp)
add_executable(forceline main.cpp cli.cpp ${verb_sources})
target_link_libraries(forceline PRIVATE forceline::pipeline forceline::interop forceline::ensemble forceline::core forceline::closure nlohmann_json::nlohmann_json)
target_compile_definitions(forceline PRIVATE FORCELINE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

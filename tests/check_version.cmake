# ctest forceline_version_names_head: `forceline --version` must name the commit the
# source tree is at (the revision is found at build time, cmake/git_revision.cmake), so a
# state file's code_version says which code wrote it. Skipped, visibly, without git or
# outside a git checkout (a source tarball: the binary then says "unknown"); a failure
# with FORCELINE_REQUIRE_GIT=1 (.ci/run).
execute_process(COMMAND git rev-parse --short=7 HEAD WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE head OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT head)
  if("$ENV{FORCELINE_REQUIRE_GIT}" STREQUAL "1")
    message(FATAL_ERROR "FORCELINE_REQUIRE_GIT=1 but no git checkout at ${SOURCE_DIR}")
  endif()
  message("SKIP: no git checkout at ${SOURCE_DIR}; the revision cannot be checked")
  return()
endif()
execute_process(COMMAND ${FORCELINE} --version OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "forceline --version exited ${rc}")
endif()
string(REGEX MATCH "^forceline [0-9]+\\.[0-9]+\\.[0-9]+ \\(([0-9a-f]+)(-dirty)?\\)" line "${out}")
if(NOT line)
  message(FATAL_ERROR "forceline --version printed no 'forceline X.Y.Z (rev)' line: ${out}")
endif()
if(NOT CMAKE_MATCH_1 STREQUAL head)
  message(FATAL_ERROR "forceline --version names ${CMAKE_MATCH_1}, the tree is at ${head}: "
                      "the binary was not rebuilt after the last commit")
endif()
message("forceline --version: ${line} (HEAD ${head})")

# Writes generated/uampc/version.hpp with the current git revision. Run at every build
# (target uampc_version), not only at configure time, so that --version and each
# manifest name the commit that was built; configure_file leaves the header untouched,
# and nothing recompiles, while the revision stays the same.
# Inputs: SOURCE_DIR, OUTPUT, PROJECT_VERSION.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE UAMPC_GIT_REV
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rev_status)
if(NOT rev_status EQUAL 0 OR NOT UAMPC_GIT_REV)
  set(UAMPC_GIT_REV "unknown")
else()
  # Uncommitted changes to tracked files make the revision "<rev>-dirty".
  execute_process(COMMAND git diff-index --quiet HEAD --
    WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE dirty ERROR_QUIET)
  if(NOT dirty EQUAL 0)
    string(APPEND UAMPC_GIT_REV "-dirty")
  endif()
endif()
configure_file(${SOURCE_DIR}/src/version.hpp.in ${OUTPUT} @ONLY)

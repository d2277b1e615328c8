# The shipped case files are embedded in the program (case_library.hpp); regenerate the table
# whenever a case file changes.
set(QUSI_CASES_EMBED ${PROJECT_BINARY_DIR}/generated/embedded_cases.cpp)
file(GLOB_RECURSE QUSI_CASE_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.toml)
add_custom_command(
  OUTPUT ${QUSI_CASES_EMBED}
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=${QUSI_CASES_EMBED}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_cases.cmake
  DEPENDS ${QUSI_CASE_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_cases.cmake
  COMMENT "Embedding case files")

# Builders of element sets and named cases, and the case-file reader.
qusi_library(qusi_cases
  SOURCES lattice.cpp builders.cpp case_config.cpp arch_diagnostics.cpp case_library.cpp ${QUSI_CASES_EMBED}
  DEPS qusi_core
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
target_compile_definitions(qusi_cases PRIVATE QUSI_CASES_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

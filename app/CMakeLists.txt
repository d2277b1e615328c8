# The runner (case -> world -> stepper -> HDF5) is a library so that the suite and the tests use
# exactly what `qusi run` uses.
qusi_library(qusi_runner
  SOURCES runner.cpp dense_pack_run.cpp
  DEPS qusi_verification qusi_cases qusi_integrators qusi_core)

# Ensembles (docs/ensembles.md): the spec reader, member enumeration, meshing per seed, one
# member's run and the summary. No MPI here: only the command (cmd_ensemble.cpp) talks to ranks.
qusi_library(qusi_ensemble
  SOURCES ensemble.cpp
  DEPS qusi_runner qusi_meshgen
  PRIVATE_DEPS tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)

add_executable(qusi main.cpp commands.cpp cmd_check_elements.cpp cmd_run.cpp cmd_list.cpp cmd_audit.cpp cmd_mesh.cpp
               cmd_suite.cpp cmd_compare.cpp cmd_plot.cpp cmd_diagnose.cpp cmd_ensemble.cpp)
target_include_directories(qusi PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(qusi PRIVATE qusi_ensemble qusi_runner qusi_verification qusi_meshgen qusi_reports
                                   nlohmann_json::nlohmann_json CLI11::CLI11)
# MPI for `qusi ensemble` only (QUSI_MPI, top-level CMakeLists.txt): the C bindings, in one file.
if(QUSI_MPI)
  target_link_libraries(qusi PRIVATE MPI::MPI_C)
  set_property(SOURCE cmd_ensemble.cpp APPEND PROPERTY COMPILE_DEFINITIONS QUSI_HAVE_MPI=1)
endif()
set_property(SOURCE cmd_ensemble.cpp APPEND PROPERTY
  COMPILE_DEFINITIONS QUSI_PYTHON_DIR="${PROJECT_SOURCE_DIR}/python")
# The suite runs the report generator from the source tree.
set_source_files_properties(cmd_suite.cpp PROPERTIES
  COMPILE_DEFINITIONS QUSI_REPORTS_DIR="${PROJECT_SOURCE_DIR}/reports")
# qusi plot runs the Python package (python/qusi) from the source tree.
set_source_files_properties(cmd_plot.cpp PROPERTIES
  COMPILE_DEFINITIONS QUSI_PYTHON_DIR="${PROJECT_SOURCE_DIR}/python")
qusi_target_warnings(qusi)

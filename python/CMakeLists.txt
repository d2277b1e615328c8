# qusi._core, the pybind11 module of the C++ model (docs/python-bindings.md). It is built into
# <build>/python/qusi/, and the source package python/qusi/ finds it there: its __init__ extends
# the package path with every qusi/ folder on sys.path (pkgutil.extend_path) and with
# $QUSI_CORE_DIR, so PYTHONPATH=<repo>/python:<build>/python is all a user sets.
pybind11_add_module(qusi_python MODULE src/qusi_core.cpp)
set_target_properties(qusi_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/qusi)
target_include_directories(qusi_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(qusi_python PRIVATE qusi_runner qusi_meshgen qusi_cases qusi_integrators qusi_core)
qusi_target_warnings(qusi_python)

# The module must load into the interpreter the tests run with.
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_config_var('EXT_SUFFIX'))"
  OUTPUT_VARIABLE qusi_ext_suffix OUTPUT_STRIP_TRAILING_WHITESPACE)
get_target_property(qusi_module_suffix qusi_python SUFFIX)
if(NOT qusi_module_suffix STREQUAL qusi_ext_suffix)
  message(FATAL_ERROR "qusi._core would be built as _core${qusi_module_suffix}, but "
                      "${Python3_EXECUTABLE} loads _core${qusi_ext_suffix}")
endif()

if(QUSI_BUILD_TESTS)
  # Every test in python/tests (the bindings' and the package's), run by pytest under ctest with
  # the built module and program. The pytest_no_skip plugin makes a skip a failure here, so that
  # a missing dependency fails the run instead of shrinking it; python-deps names the missing one.
  add_test(NAME python-deps
    COMMAND ${Python3_EXECUTABLE} -c
            "import pytest, numpy, h5py, xarray, h5netcdf, matplotlib; print('python deps ok')")
  set_tests_properties(python-deps PROPERTIES LABELS python FIXTURES_SETUP qusi_python_deps)
  add_test(NAME python
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider -p pytest_no_skip
            ${PROJECT_SOURCE_DIR}/python/tests
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(python PROPERTIES
    LABELS python
    FIXTURES_REQUIRED qusi_python_deps
    ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${CMAKE_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}/cmake;QUSI_CORE_DIR=${CMAKE_BINARY_DIR}/python/qusi;QUSI_BINARY=$<TARGET_FILE:qusi>;QUSI_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
  # The suite report's figure helpers (reports/tests: dpi, text sizes, SI prefixes, channels).
  add_test(NAME report-figures
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider -p pytest_no_skip
            ${PROJECT_SOURCE_DIR}/reports/tests
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(report-figures PROPERTIES
    LABELS python
    FIXTURES_REQUIRED qusi_python_deps
    ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}/cmake;MPLBACKEND=Agg")
  add_dependencies(qusi_python qusi)
endif()

cmake_minimum_required(VERSION 3.25)

# C is enabled because SUNDIALS' CMake config probes for OpenMP in C (shared/PACKAGES.md).
project(qusi_dem VERSION 0.1.0 DESCRIPTION "QuSI-DEM sea-ice discrete element testbed"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(QUSI_WERROR "Treat compiler warnings as errors" OFF)
option(QUSI_BUILD_TESTS "Build the test suite" ON)
option(QUSI_BUILD_BENCH "Build the benchmarks" ON)
# The fuzz preset (docs/fuzzing.md): clang with libFuzzer; builds only the input readers (core,
# cases) and the harnesses of tests/fuzz, so the other dependencies are not needed.
option(QUSI_BUILD_FUZZ "Build only the input readers and their libFuzzer harnesses" OFF)

# The Python bindings qusi._core (python/, docs/python-bindings.md): on by default with GCC, and
# built where pybind11 and Python 3's development files are found. Off in the sanitizer and fuzz
# presets (an ASan-built module cannot be loaded into an uninstrumented interpreter). The
# libraries the module links are then compiled as position-independent code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT QUSI_BUILD_FUZZ)
  set(qusi_python_default ON)
else()
  set(qusi_python_default OFF)
endif()
option(QUSI_PYTHON "Build the Python bindings (pybind11) and register the Python tests"
       ${qusi_python_default})
if(QUSI_PYTHON AND NOT QUSI_BUILD_FUZZ)
  # Debian's interpreter, which has Debian's numpy, h5py, pytest (shared/PACKAGES.md: the
  # python3 first on PATH may be another one); -DPython3_EXECUTABLE=... picks another.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 for the bindings and tests")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 2.10 CONFIG)
  endif()
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(STATUS "QuSI Python bindings: off (pybind11 or Python 3 development files not found)")
    set(QUSI_PYTHON OFF)
  endif()
endif()

include(cmake/QusiWarnings.cmake)
include(cmake/QusiVersion.cmake)

# Dependencies: Debian 12 packages only (scripts/install-deps.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C CXX HL)
find_package(tomlplusplus 3 REQUIRED)
# Threads of one run (core/model/parallel.hpp): OpenMP, which g++ brings (libgomp). The fuzz
# harnesses run on one thread, so there it is optional (clang needs libomp-dev for it).
if(QUSI_BUILD_FUZZ)
  find_package(OpenMP COMPONENTS CXX)
else()
  find_package(OpenMP REQUIRED COMPONENTS CXX)
endif()
if(NOT QUSI_BUILD_FUZZ)
  find_package(Boost 1.74 REQUIRED)
  find_package(SUNDIALS 6.4 REQUIRED COMPONENTS arkode nvecserial sunmatrixdense sunlinsoldense
               sunlinsolspgmr)
  find_package(box2d 2.4 REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  # Ensembles over MPI ranks (qusi ensemble, docs/ensembles.md): on by default where OpenMPI's
  # C bindings are found (Debian: libopenmpi-dev, and openmpi-bin for mpirun). Off: the
  # members run one after another and the mpirun tests fail, saying why.
  find_package(MPI COMPONENTS C)
  set(qusi_mpi_default OFF)
  if(MPI_C_FOUND)
    set(qusi_mpi_default ON)
  endif()
  option(QUSI_MPI "Run qusi ensemble's members over MPI ranks" ${qusi_mpi_default})
  if(QUSI_MPI AND NOT MPI_C_FOUND)
    message(FATAL_ERROR "QUSI_MPI=ON but MPI (C) was not found: install libopenmpi-dev "
                        "openmpi-bin (scripts/install-deps.sh), or configure with -DQUSI_MPI=OFF")
  endif()
  message(STATUS "QuSI ensembles over MPI (QUSI_MPI): ${QUSI_MPI}")
endif()

# Every target includes from the repository root: #include "core/geom/polygon.hpp".
# Layers point downwards only (DESIGN.md): geom <- contact <- core <- integrators <- verification,
# cases, reports <- app.
add_subdirectory(core)
add_subdirectory(contact)
add_subdirectory(core/model)
if(QUSI_BUILD_FUZZ)
  add_subdirectory(cases)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(integrators)
add_subdirectory(cases)
add_subdirectory(meshgen)
add_subdirectory(verification)
add_subdirectory(reports)
add_subdirectory(app)

if(QUSI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(rapidcheck REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

# After enable_testing(): python/ registers the Python tests.
if(QUSI_PYTHON)
  add_subdirectory(python)
endif()

if(QUSI_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

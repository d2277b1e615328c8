# Tests are labelled for ctest: unit, property (RapidCheck), crosscheck (Box2D, Boost.Geometry),
# verification (physics against analytic references). RapidCheck runs with a pinned seed and 200
# cases per property unless QUSI_RC_SEED / QUSI_RC_CASES override them; a failure prints its
# reproduce string.
set(QUSI_RC_SEED "20261214" CACHE STRING "RapidCheck seed for the property tests")
set(QUSI_RC_CASES "200" CACHE STRING "RapidCheck cases per property")

function(qusi_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest_main)
  if(ARG_LABEL STREQUAL "property" OR ARG_LABEL STREQUAL "crosscheck")
    target_link_libraries(${name} PRIVATE rapidcheck_gtest rapidcheck)
  endif()
  qusi_target_warnings(${name})
  gtest_discover_tests(${name}
    PROPERTIES LABELS ${ARG_LABEL}
               ENVIRONMENT "RC_PARAMS=seed=${QUSI_RC_SEED} max_success=${QUSI_RC_CASES} verbose_progress=0"
    DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB unit_sources CONFIGURE_DEPENDS unit/*.cpp)
file(GLOB property_sources CONFIGURE_DEPENDS property/*.cpp)
file(GLOB crosscheck_sources CONFIGURE_DEPENDS crosscheck/*.cpp)
file(GLOB verification_sources CONFIGURE_DEPENDS verification/*.cpp)

set(QUSI_TEST_DEPS qusi_ensemble qusi_meshgen qusi_reports qusi_runner qusi_verification qusi_cases qusi_integrators qusi_core qusi_contact qusi_geom)
# The CLI unit tests run the qusi program built here, unless QUSI_CLI_BINARY names another build's
# (the sanitizer tier in ./qusi test points it at the ci build's, docs/testing.md, so that it need
# not compile the program's CLI11-heavy sources a second time).
set(QUSI_CLI_BINARY "" CACHE FILEPATH "qusi program the CLI unit tests run (empty: this build's)")
if(unit_sources)
  qusi_test(qusi_unit_tests LABEL unit SOURCES ${unit_sources} DEPS ${QUSI_TEST_DEPS})
  # The CLI tests run the built program; data tests read cases/ from the source tree.
  if(QUSI_CLI_BINARY)
    set(cli_binary "${QUSI_CLI_BINARY}")
  else()
    set(cli_binary "$<TARGET_FILE:qusi>")
    add_dependencies(qusi_unit_tests qusi)
  endif()
  # test_threads.cpp reads every dataset of a run with the HDF5 C API.
  # test_netcdf_forcing.cpp writes netCDF-4-style files with dimension scales (H5DS, hdf5_hl).
  target_link_libraries(qusi_unit_tests PRIVATE hdf5::hdf5 hdf5::hdf5_hl)
  target_compile_definitions(qusi_unit_tests PRIVATE QUSI_BINARY="${cli_binary}"
                                                     QUSI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # test_ensemble.cpp runs the program under mpirun (empty when MPI was not found: that test
  # then fails, saying what to install) and reads ensemble.json.
  if(QUSI_MPI)
    set(qusi_test_mpi_build 1)
  else()
    set(qusi_test_mpi_build 0)
  endif()
  target_compile_definitions(qusi_unit_tests PRIVATE QUSI_MPIEXEC="${MPIEXEC_EXECUTABLE}"
                                                     QUSI_TEST_MPI_BUILD=${qusi_test_mpi_build})
  target_link_libraries(qusi_unit_tests PRIVATE nlohmann_json::nlohmann_json)
endif()
if(property_sources)
  qusi_test(qusi_property_tests LABEL property SOURCES ${property_sources} DEPS ${QUSI_TEST_DEPS})
endif()
if(crosscheck_sources)
  qusi_test(qusi_crosscheck_tests LABEL crosscheck SOURCES ${crosscheck_sources}
            DEPS ${QUSI_TEST_DEPS} qusi_box2d_crosscheck Boost::headers)
endif()
if(verification_sources)
  qusi_test(qusi_verification_tests LABEL verification SOURCES ${verification_sources}
            DEPS ${QUSI_TEST_DEPS})
  # test_contact_check_cases.cpp reads the arch case and its mesh spec from the source tree.
  target_compile_definitions(qusi_verification_tests PRIVATE
                             QUSI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The storm forcing script (scripts/make-storm-forcing.py) end to end: it writes an ERA5-style
# wind file and a CMEMS-style ocean file into the build folder; tests/storm/check_storm_file.py
# checks them with `ncdump -h` and netCDF4-python and writes the samples that independent reader
# gives; the C++ reader (through a case file) must reproduce them.
find_program(QUSI_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(QUSI_NCDUMP ncdump)
if(QUSI_SYSTEM_PYTHON AND QUSI_NCDUMP)
  set(storm_dir ${CMAKE_BINARY_DIR}/storm)
  add_test(NAME storm-forcing-script
    COMMAND ${QUSI_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/make-storm-forcing.py
            --out ${storm_dir}/era5-storm.nc)
  add_test(NAME storm-forcing-script-ocean
    COMMAND ${QUSI_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/make-storm-forcing.py --ocean
            --out ${storm_dir}/cmems-storm.nc)
  add_test(NAME storm-forcing-ncdump
    COMMAND ${QUSI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/storm/check_storm_file.py
            ${QUSI_NCDUMP} ${storm_dir}/era5-storm.nc ${storm_dir}/cmems-storm.nc
            ${storm_dir}/expected.txt)
  add_executable(qusi_storm_forcing_check storm/storm_forcing_check.cpp)
  target_include_directories(qusi_storm_forcing_check PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(qusi_storm_forcing_check PRIVATE qusi_cases qusi_core GTest::gtest_main)
  qusi_target_warnings(qusi_storm_forcing_check)
  add_test(NAME storm-forcing-reader COMMAND qusi_storm_forcing_check)
  set_tests_properties(storm-forcing-script PROPERTIES LABELS python FIXTURES_SETUP qusi_storm_file)
  set_tests_properties(storm-forcing-script-ocean PROPERTIES LABELS python
    FIXTURES_SETUP qusi_storm_file DEPENDS storm-forcing-script)
  set_tests_properties(storm-forcing-ncdump PROPERTIES LABELS python
    FIXTURES_REQUIRED qusi_storm_file FIXTURES_SETUP qusi_storm_expected)
  set_tests_properties(storm-forcing-reader PROPERTIES LABELS python
    FIXTURES_REQUIRED "qusi_storm_file;qusi_storm_expected"
    ENVIRONMENT "QUSI_STORM_WIND=${storm_dir}/era5-storm.nc;QUSI_STORM_OCEAN=${storm_dir}/cmems-storm.nc;QUSI_STORM_EXPECTED=${storm_dir}/expected.txt")
  # The same files rewritten by xarray's h5netcdf engine (variable-length text attributes, no
  # libnetcdf): the same samples.
  add_test(NAME storm-forcing-h5netcdf
    COMMAND ${QUSI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/storm/rewrite_h5netcdf.py
            ${storm_dir}/era5-storm.nc ${storm_dir}/era5-storm-h5netcdf.nc
            ${storm_dir}/cmems-storm.nc ${storm_dir}/cmems-storm-h5netcdf.nc)
  add_test(NAME storm-forcing-reader-h5netcdf COMMAND qusi_storm_forcing_check)
  set_tests_properties(storm-forcing-h5netcdf PROPERTIES LABELS python
    FIXTURES_REQUIRED qusi_storm_file FIXTURES_SETUP qusi_storm_h5netcdf)
  set_tests_properties(storm-forcing-reader-h5netcdf PROPERTIES LABELS python
    FIXTURES_REQUIRED "qusi_storm_h5netcdf;qusi_storm_expected"
    ENVIRONMENT "QUSI_STORM_WIND=${storm_dir}/era5-storm-h5netcdf.nc;QUSI_STORM_OCEAN=${storm_dir}/cmems-storm-h5netcdf.nc;QUSI_STORM_EXPECTED=${storm_dir}/expected.txt")
endif()

# The quick tier of the Bering Strait arch (issue 16): two mesh seeds, 2 h each, under
# `mpirun -n 2` (flags for root in a container on 2 cores, docs/ensembles.md "MPI"), checked by
# tests/ensemble/check_quick_arch.py. Without MPI the test fails rather than skips.
if(TARGET qusi)
  set(arch_quick_dir ${CMAKE_BINARY_DIR}/arch-quick)
  if(QUSI_MPI AND MPIEXEC_EXECUTABLE)
    add_test(NAME arch-ensemble-quick
      COMMAND ${CMAKE_COMMAND} -E env OMPI_MCA_btl_vader_single_copy_mechanism=none
              ${MPIEXEC_EXECUTABLE} --allow-run-as-root --oversubscribe --bind-to none
              --mca btl self,vader -n 2 $<TARGET_FILE:qusi> ensemble
              ${PROJECT_SOURCE_DIR}/cases/ensembles/bering-arch-quick.toml --out ${arch_quick_dir}
              --overwrite --threads 1 --no-plots --quiet)
  else()
    add_test(NAME arch-ensemble-quick
      COMMAND sh -c "echo 'arch-ensemble-quick needs MPI: install libopenmpi-dev and openmpi-bin (scripts/install-deps.sh) and configure with QUSI_MPI=ON' >&2; exit 1")
  endif()
  add_test(NAME arch-ensemble-quick-check
    COMMAND ${QUSI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/ensemble/check_quick_arch.py
            ${arch_quick_dir})
  set_tests_properties(arch-ensemble-quick PROPERTIES LABELS verification
    FIXTURES_SETUP qusi_arch_quick TIMEOUT 900)
  set_tests_properties(arch-ensemble-quick-check PROPERTIES LABELS verification
    FIXTURES_REQUIRED qusi_arch_quick)
endif()


qusi_library(qusi_core
  SOURCES element.cpp element_file.cpp bond_detection.cpp contact_check.cpp h5.cpp h5_fixed_string.cpp
          forcing_field.cpp netcdf_forcing.cpp
          broad_phase.cpp parallel.cpp world.cpp world_dynamics.cpp run_output.cpp toml_util.cpp
          ${QUSI_VERSION_FILE}
  DEPS qusi_geom qusi_contact
  PRIVATE_DEPS tomlplusplus::tomlplusplus hdf5::hdf5 hdf5::hdf5_hl)
add_dependencies(qusi_core qusi_version_gen)
set_source_files_properties(${QUSI_VERSION_FILE} PROPERTIES GENERATED TRUE)
if(TARGET OpenMP::OpenMP_CXX)
  target_link_libraries(qusi_core PUBLIC OpenMP::OpenMP_CXX)
endif()

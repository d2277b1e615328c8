# Builders of element sets and named cases, and the case-file reader.
qusi_library(qusi_cases
  SOURCES lattice.cpp builders.cpp case_config.cpp
  DEPS qusi_core
  PRIVATE_DEPS tomlplusplus::tomlplusplus)

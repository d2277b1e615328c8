# Builders of element sets and named cases.
qusi_library(qusi_cases
  SOURCES lattice.cpp builders.cpp
  DEPS qusi_core)

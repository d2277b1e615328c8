qusi_library(qusi_contact
  SOURCES registry.cpp
  DEPS qusi_geom)

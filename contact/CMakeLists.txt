qusi_library(qusi_contact
  SOURCES bond.cpp collision.cpp failure.cpp transition.cpp registry.cpp
  DEPS qusi_geom)

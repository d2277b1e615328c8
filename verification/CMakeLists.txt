# Box2D cross-check adapter: kept in its own library so that only what cross-checks links Box2D.
qusi_library(qusi_box2d_crosscheck
  SOURCES box2d_crosscheck.cpp
  DEPS qusi_geom
  PRIVATE_DEPS box2d::box2d)

# Analytic verification cases and the audits.
qusi_library(qusi_verification
  SOURCES point_mass.cpp analytic_cases.cpp idealised_cases.cpp dense_packs.cpp audits.cpp
  DEPS qusi_cases qusi_integrators qusi_core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

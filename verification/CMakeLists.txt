# Box2D cross-check adapter: kept in its own library so that only what cross-checks links Box2D.
qusi_library(qusi_box2d_crosscheck
  SOURCES box2d_crosscheck.cpp
  DEPS qusi_geom
  PRIVATE_DEPS box2d::box2d)

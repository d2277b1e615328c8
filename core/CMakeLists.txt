# core/ holds two targets: qusi_geom (the geometric core: sphere, quaternions, gnomonic projection,
# polygons; Eigen only) at the bottom of the stack, and qusi_core (core/model: elements, world,
# forcing, dynamics, I/O), which sits above contact/. contact/ needs the planar geometry but not
# the model, so the split keeps every dependency pointing down.
qusi_library(qusi_geom
  SOURCES geom/sphere.cpp geom/quaternion.cpp geom/polygon.cpp geom/intersection.cpp geom/sfc.cpp
  DEPS Eigen3::Eigen)

# Steppers behind one interface (stepper.hpp), the registry that names them, and the time loop.
# The SUNDIALS adapter is its own library, linked privately, so that only integrators/arkode*
# sees SUNDIALS headers (STYLE.md).
qusi_library(qusi_arkode
  SOURCES arkode_tables.cpp arkode_steppers.cpp
  DEPS qusi_core
  PRIVATE_DEPS SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunlinsolspgmr)
qusi_library(qusi_integrators
  SOURCES text_euler.cpp explicit.cpp drift.cpp odeint_steppers.cpp driver.cpp registry.cpp
  DEPS qusi_core
  PRIVATE_DEPS Boost::headers qusi_arkode)

# Steppers behind one interface (stepper.hpp), the registry that names them, and the time loop.
qusi_library(qusi_integrators
  SOURCES text_euler.cpp explicit.cpp odeint_steppers.cpp driver.cpp registry.cpp
  DEPS qusi_core
  PRIVATE_DEPS Boost::headers)

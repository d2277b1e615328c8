# The code version written into every output (DESIGN.md "Output"): git describe at build time,
# regenerated on every build so that a rebuilt binary never reports a stale version.
set(QUSI_VERSION_FILE ${PROJECT_BINARY_DIR}/generated/qusi_version.cpp)
string(TOUPPER "${CMAKE_BUILD_TYPE}" QUSI_BUILD_TYPE_UPPER)
add_custom_target(qusi_version_gen
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${QUSI_VERSION_FILE}
          -DPROJECT_VERSION=${PROJECT_VERSION}
          -DCXX_ID=${CMAKE_CXX_COMPILER_ID} -DCXX_VER=${CMAKE_CXX_COMPILER_VERSION}
          -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          "-DCXX_FLAGS=${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${QUSI_BUILD_TYPE_UPPER}}"
          -P ${PROJECT_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${QUSI_VERSION_FILE}
  COMMENT "Stamping code version")

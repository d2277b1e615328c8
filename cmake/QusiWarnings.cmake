# Warnings are set per target (STYLE.md): call qusi_target_warnings(<target>) on every target.
function(qusi_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Woverloaded-virtual
                                           -Wdouble-promotion)
  if(QUSI_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Third-party headers (Eigen, Boost, SUNDIALS, toml++, ...) are included as system headers so that
# their warnings never fail a -Werror build.
function(qusi_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  qusi_target_warnings(${name})
  # Linked into the Python module (a shared object) too; no semantic interposition keeps the
  # code the compiler makes as it is for the program (inlining within a library unchanged).
  if(QUSI_PYTHON)
    set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(${name} PRIVATE -fno-semantic-interposition)
  endif()
endfunction()

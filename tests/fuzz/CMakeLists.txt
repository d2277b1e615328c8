# libFuzzer harnesses (docs/fuzzing.md), built by the fuzz preset only (QUSI_BUILD_FUZZ): the code
# under test is compiled with -fsanitize=fuzzer-no-link,address,undefined (the preset's flags),
# and each harness is linked with libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "QUSI_BUILD_FUZZ needs clang (libFuzzer); use the fuzz preset")
endif()

function(qusi_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  qusi_target_warnings(${name})
endfunction()

qusi_fuzzer(fuzz_element_file qusi_core)
qusi_fuzzer(fuzz_case_file qusi_cases qusi_core)
qusi_fuzzer(fuzz_forcing_file qusi_core)
qusi_fuzzer(fuzz_restart_file qusi_core)

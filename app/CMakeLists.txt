add_executable(qusi main.cpp commands.cpp cmd_check_elements.cpp)
target_include_directories(qusi PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(qusi PRIVATE qusi_core CLI11::CLI11)
qusi_target_warnings(qusi)

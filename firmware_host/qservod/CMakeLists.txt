# qservod: the daemon; its control-socket pieces are a library so tests and the fuzz target use them.
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(qservo_control control_request.cpp control_commands.cpp control_server.cpp)
add_library(qservo::control ALIAS qservo_control)
target_include_directories(qservo_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qservo_control PUBLIC qservo::runtime qservo::teach qservo::config nlohmann_json::nlohmann_json spdlog::spdlog)
qservo_strict(qservo_control)

add_executable(qservod qservod_main.cpp)
target_link_libraries(qservod PRIVATE qservo::control qservo::cli PkgConfig::SYSTEMD CLI11::CLI11)
qservo_strict(qservod)
set_target_properties(qservod PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${QSERVO_BIN_DIR})
install(TARGETS qservod RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The ROS names and the DDS bridge are defined later (firmware_host/dds); linking by name
# resolves at generate time.
target_link_libraries(qservod PRIVATE qservo_ros)
if(QSERVO_DDS)
  target_link_libraries(qservod PRIVATE qservo_dds)
  target_compile_definitions(qservod PRIVATE QSERVO_HAS_DDS=1)
endif()

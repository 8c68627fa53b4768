# firmware_host: the only layer that knows files, drivers and the simulator together.
# Libraries by job (config loading, reports and plots, CLI conventions), then one folder per
# executable.

# qservo::cli — what every executable shares: exit codes, the number rule for options, reading
# the command line, the log on stderr.
add_library(qservo_cli cli/src/process.cpp)
add_library(qservo::cli ALIAS qservo_cli)
# The version, from project() in the top-level CMakeLists.txt, as a generated header.
configure_file(cli/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/qservo/cli/version.hpp @ONLY)
target_include_directories(qservo_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli/include
                                             ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(qservo_cli PUBLIC qservo::core qservo::config CLI11::CLI11 spdlog::spdlog)
qservo_strict(qservo_cli)

# qservo::config — the only place that parses files: device files, programs, orientation text.
add_library(qservo_config
  config/src/yaml_fields.cpp
  config/src/device_file.cpp
  config/src/pelco_d_section.cpp
  config/src/mavlink_section.cpp
  config/src/program_file.cpp
  config/src/orientation_text.cpp
  config/src/program_writer.cpp
  config/src/simplebgc_section.cpp
)
add_library(qservo::config ALIAS qservo_config)
target_include_directories(qservo_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/config/include)
target_link_libraries(qservo_config PUBLIC qservo::core qservo::sim yaml-cpp)
qservo_strict(qservo_config)

# qservo::reports — what people read: CSV, check reports, SVG charts and previews.
add_library(qservo_reports
  reports/src/sample_csv.cpp
  reports/src/svg_chart.cpp
  reports/src/joint_report.cpp
  reports/src/joint_preview.cpp
)
add_library(qservo::reports ALIAS qservo_reports)
target_include_directories(qservo_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/reports/include)
target_link_libraries(qservo_reports PUBLIC qservo::core)
qservo_strict(qservo_reports)

# qservo::devices — the device factory: the one place that knows every Device adapter and
# picks one from the device file's transport kind (sim, modbus_tcp, modbus_rtu).
add_library(qservo_devices devices/src/make_device.cpp)
add_library(qservo::devices ALIAS qservo_devices)
target_include_directories(qservo_devices PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/devices/include)
target_link_libraries(qservo_devices PUBLIC qservo::config qservo::device PRIVATE qservo::drivers qservo::sim)
qservo_strict(qservo_devices)

# qservo::runtime — the control loop, its real-time runner, telemetry, the Session.
add_subdirectory(runtime)

# qservo::teach — teach-in: keyframes from the measured pose, live recordings reduced to
# keyframes, saved as programs people can read (qservod's record and save, qservo teach).
add_library(qservo_teach teach/src/recorder.cpp)
add_library(qservo::teach ALIAS qservo_teach)
target_include_directories(qservo_teach PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/teach/include)
target_link_libraries(qservo_teach PUBLIC qservo::core qservo::config qservo::runtime)
qservo_strict(qservo_teach)

# Everything the executables share.
add_library(qservo_host INTERFACE)
add_library(qservo::host ALIAS qservo_host)
target_link_libraries(qservo_host INTERFACE qservo::cli qservo::config qservo::reports qservo::devices qservo::drivers spdlog::spdlog)

# qservo::terminal — a full-screen terminal program's raw mode, key decoder and screen writer
# (`qservo teach`); a library of its own so that tests reach the key decoder.
add_library(qservo_terminal qservo/terminal.cpp)
add_library(qservo::terminal ALIAS qservo_terminal)
target_include_directories(qservo_terminal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/qservo)
target_link_libraries(qservo_terminal PUBLIC qservo::core)
qservo_strict(qservo_terminal)

add_executable(qservo
  qservo/qservo_main.cpp
  qservo/convert_command.cpp
  qservo/program_args.cpp
  qservo/sample_command.cpp
  qservo/compare_command.cpp
  qservo/joint_plan_args.cpp
  qservo/joints_command.cpp
  qservo/check_command.cpp
  qservo/preview_command.cpp
  qservo/output_file.cpp
  qservo/probe_command.cpp
  qservo/run_command.cpp
  qservo/ctl_command.cpp
  qservo/plot_command.cpp
  qservo/inputs_command.cpp
  qservo/teach_command.cpp
)
target_link_libraries(qservo PRIVATE qservo::host qservo::runtime qservo::teach qservo::terminal qservo::drivers nlohmann_json::nlohmann_json
                                     CLI11::CLI11)
qservo_strict(qservo)

add_executable(qservo-sim qservo-sim/sim_main.cpp qservo-sim/byte_devices.cpp)
target_link_libraries(qservo-sim PRIVATE qservo::host qservo::sim spdlog::spdlog CLI11::CLI11)
qservo_strict(qservo-sim)
set_target_properties(qservo qservo-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${QSERVO_BIN_DIR})
install(TARGETS qservo qservo-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# qservod: the daemon and its control socket.
add_subdirectory(qservod)

# ROS 2 topics over DDS (qservod --dds, qservo ctl --dds).
add_subdirectory(dds)
# qservo ctl --dds (without DDS, `--dds` says the build lacks it).
if(TARGET qservo_dds_ctl)
  target_link_libraries(qservo PRIVATE qservo_dds_ctl)
  target_compile_definitions(qservo PRIVATE QSERVO_HAS_DDS=1)
endif()

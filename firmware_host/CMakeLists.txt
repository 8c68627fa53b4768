# qservo::host — config loading, CLI support; the executables live in app/.
add_library(qservo_host
  src/orientation_text.cpp
  src/yaml_fields.cpp
  src/device_file.cpp
  src/program_file.cpp
  src/sample_csv.cpp
  src/svg_chart.cpp
  src/joint_report.cpp
  src/joint_preview.cpp
)
add_library(qservo::host ALIAS qservo_host)
target_include_directories(qservo_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qservo_host PUBLIC qservo::core qservo::drivers qservo::sim spdlog::spdlog yaml-cpp)
qservo_strict(qservo_host)

add_executable(qservo
  app/qservo_main.cpp
  app/convert_command.cpp
  app/program_args.cpp
  app/sample_command.cpp
  app/compare_command.cpp
  app/joint_plan_args.cpp
  app/joints_command.cpp
  app/check_command.cpp
  app/preview_command.cpp
)
target_link_libraries(qservo PRIVATE qservo::host CLI11::CLI11)
qservo_strict(qservo)

add_executable(qservo-sim app/sim_main.cpp)
target_link_libraries(qservo-sim PRIVATE qservo::host qservo::sim spdlog::spdlog CLI11::CLI11)
qservo_strict(qservo-sim)

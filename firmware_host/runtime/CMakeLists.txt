# qservo::runtime: the control loop (a stepper on any clock), its real-time runner, telemetry
# and the Session that qservo run and qservod share.
find_package(Threads REQUIRED)
add_library(qservo_runtime
  src/play_plan.cpp
  src/control_loop.cpp
  src/realtime_runner.cpp
  src/telemetry.cpp
  src/session.cpp
)
add_library(qservo::runtime ALIAS qservo_runtime)
target_include_directories(qservo_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qservo_runtime PUBLIC qservo::core qservo::config qservo::reports qservo::devices
  nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
qservo_strict(qservo_runtime)

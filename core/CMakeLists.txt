# qservo::core — pure math and models: Eigen only, no I/O, no threads, no clock.
add_library(qservo_core
  src/quaternion.cpp
  src/conversions.cpp
  src/device_model.cpp
  src/joint_space.cpp
  src/kinematics.cpp
  src/ik_follower.cpp
  src/setpoint_limiter.cpp
  src/joint_move.cpp
  src/joint_planner.cpp
  src/retime.cpp
  src/time_warp.cpp
  src/program.cpp
  src/quat_jet.cpp
  src/trajectory.cpp
  src/slerp_family.cpp
  src/squad.cpp
  src/c2_spline.cpp
  src/spring.cpp
  src/trajectory_metrics.cpp
)
add_library(qservo::core ALIAS qservo_core)
target_include_directories(qservo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qservo_core PUBLIC Eigen3::Eigen)
qservo_strict(qservo_core)

# core: pure math and models (Eigen only; no I/O, no threads, no clock), in rooms. Each room is
# its own target with its own include root, so a header can only be included along a link edge.
# qservo_core_room refuses a dependency on a room that is not defined yet: rooms are added in
# dependency order, which makes the graph acyclic by construction, checked at configure time.
function(qservo_core_room room)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  foreach(dep IN LISTS ARG_DEPS)
    if(NOT TARGET qservo::${dep})
      message(FATAL_ERROR "core/${room} may not depend on '${dep}': only rooms added before it (core/CMakeLists.txt)")
    endif()
  endforeach()
  list(TRANSFORM ARG_DEPS PREPEND "qservo::")
  if(ARG_SOURCES)
    add_library(qservo_${room} ${ARG_SOURCES})
    target_include_directories(qservo_${room} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${room}/include)
    target_link_libraries(qservo_${room} PUBLIC ${ARG_DEPS} Eigen3::Eigen)
    qservo_strict(qservo_${room})
  else()
    add_library(qservo_${room} INTERFACE)
    target_include_directories(qservo_${room} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/${room}/include)
    target_link_libraries(qservo_${room} INTERFACE ${ARG_DEPS})
  endif()
  add_library(qservo::${room} ALIAS qservo_${room})
endfunction()

# Expected/Error, units.
qservo_core_room(base)
# Quaternion algebra, conversions, jets and their series, angle wrapping.
qservo_core_room(rotation DEPS base SOURCES
  rotation/src/quaternion.cpp rotation/src/conversions.cpp rotation/src/quat_jet.cpp rotation/src/angles.cpp)
# Programs, trajectories and their methods, time warp, metrics.
qservo_core_room(interpolation DEPS base rotation SOURCES
  interpolation/src/program.cpp interpolation/src/trajectory.cpp interpolation/src/slerp_family.cpp
  interpolation/src/squad.cpp interpolation/src/c2_spline.cpp interpolation/src/spring.cpp
  interpolation/src/time_warp.cpp interpolation/src/trajectory_metrics.cpp interpolation/src/program_rounding.cpp
  interpolation/src/refit.cpp)
# The Device port and its value types; what a device is (chain type, axes, rate).
qservo_core_room(device DEPS base rotation SOURCES device/src/device_model.cpp)
# Transport and register map, the register codec and RTU wire arithmetic.
qservo_core_room(protocol DEPS base device SOURCES protocol/src/transport.cpp protocol/src/cia402.cpp
                                                 protocol/src/pelco_d.cpp protocol/src/simplebgc.cpp
                                                 protocol/src/mavlink.cpp)
# Joint-space types and limits, kinematics (FK, IK, Jacobian).
qservo_core_room(joints DEPS base rotation device SOURCES joints/src/joint_space.cpp joints/src/kinematics.cpp)
# Setpoint limiter, IK follower, move generator, planner, retime.
qservo_core_room(planning DEPS base rotation interpolation joints SOURCES
  planning/src/setpoint_limiter.cpp planning/src/ik_follower.cpp planning/src/joint_move.cpp
  planning/src/joint_planner.cpp planning/src/retime.cpp)
# Jog input: HID report decoding, shaping, the dead-man, and the port of a report source.
qservo_core_room(jog DEPS base SOURCES jog/src/jog_decode.cpp jog/src/jog_shaper.cpp jog/src/jog_input.cpp
  jog/src/jog_settings.cpp)

# Everything in core, for executables and tests that use all of it.
add_library(qservo_core INTERFACE)
target_link_libraries(qservo_core INTERFACE qservo::base qservo::rotation qservo::interpolation qservo::device
                                            qservo::protocol qservo::joints qservo::planning qservo::jog)
add_library(qservo::core ALIAS qservo_core)

# firmware_host/dds: qservod on DDS (docs/guide/ros2.md).
#  - qservo::ros: ROS 2 conventions and the checks at the DDS boundary (names, the Command
#    envelope, JointTrajectory goals); plain C++, no DDS, so it builds without Cyclone and is
#    fuzzed like the control socket's parser.
#  - qservo::dds (QSERVO_DDS=ON): the Cyclone DDS participant, its thread and the generated
#    types; only the host executables link it.
add_library(qservo_ros src/ros_names.cpp src/command_bridge.cpp src/trajectory_check.cpp)
add_library(qservo::ros ALIAS qservo_ros)
target_include_directories(qservo_ros PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# qservo::control for the control socket's request parser (a Command carries one request).
target_link_libraries(qservo_ros PUBLIC qservo::core qservo::control nlohmann_json::nlohmann_json)
qservo_strict(qservo_ros)

# The IDL both generators read (the tests' Fast DDS types come from the same file).
set(QSERVO_ROS2_IDL ${CMAKE_CURRENT_SOURCE_DIR}/idl/qservo_ros2.idl CACHE INTERNAL "qservo's ROS 2 wire types")

if(QSERVO_DDS)
  # idlc writes C (qservo_ros2.c/.h). No type information in the descriptors (-t): peers match
  # by type name, as rmw_cyclonedds and rmw_fastrtps do, so a peer whose generator names
  # members differently is not refused by an XTypes assignability check.
  idlc_generate(TARGET qservo_ros2_idl FILES ${QSERVO_ROS2_IDL} NO_TYPE_INFO
                WARNINGS no-implicit-extensibility)
  # The generated sources are the interface library's INTERFACE_SOURCES: linked PRIVATE here
  # they are compiled once, into this library, as C without project warnings; consumers get
  # the generated header as a system header (its macros would trip -Wold-style-cast).
  add_library(qservo_ros2_types STATIC)
  target_link_libraries(qservo_ros2_types PRIVATE qservo_ros2_idl PUBLIC CycloneDDS::ddsc)
  target_include_directories(qservo_ros2_types SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})

  # Joining a domain as a ROS 2 node does (ROS_LOCALHOST_ONLY, CYCLONEDDS_URI): one place for
  # the daemon's bridge and `qservo ctl --dds`, so the two always meet.
  add_library(qservo_ros_participant STATIC src/ros_participant.cpp)
  target_link_libraries(qservo_ros_participant PUBLIC qservo::base CycloneDDS::ddsc)
  qservo_strict(qservo_ros_participant)

  add_library(qservo_dds src/dds_bridge.cpp)
  add_library(qservo::dds ALIAS qservo_dds)
  target_include_directories(qservo_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(qservo_dds PUBLIC qservo::ros qservo::control qservo::runtime
                                   PRIVATE qservo_ros_participant qservo_ros2_types spdlog::spdlog)
  qservo_strict(qservo_dds)

  # qservo_dds_ctl: `qservo ctl --dds`, one request to every qservod in the domain (discovery by
  # the command readers' USER_DATA, replies from each /NS/reply). Its header is plain C++.
  add_library(qservo_dds_ctl src/ctl_client.cpp)
  target_include_directories(qservo_dds_ctl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(qservo_dds_ctl PUBLIC qservo::ros PRIVATE qservo_ros_participant qservo_ros2_types)
  qservo_strict(qservo_dds_ctl)

endif()

find_package(GTest REQUIRED)
include(GoogleTest)

add_library(qservo_test_support INTERFACE)
target_include_directories(qservo_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qservo_test_support INTERFACE GTest::gtest GTest::gtest_main)
target_compile_definitions(qservo_test_support INTERFACE
  QSERVO_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  QSERVO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# One executable per module; gtest_discover_tests makes every TEST a ctest entry.
function(qservo_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE qservo_test_support ${ARG_LIBS})
  qservo_strict(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

qservo_test(core_tests
  SOURCES core/quaternion_conventions_test.cpp core/seed_chapter3_test.cpp core/conversions_test.cpp
          core/trajectory_properties_test.cpp core/reference_figures_test.cpp core/rotation_spline_golden_test.cpp
          core/solver_test.cpp core/spring_window_test.cpp core/refit_test.cpp core/jog_test.cpp
          core/cia402_test.cpp
  LIBS qservo::core)
# Reference figures and golden comparisons reach core's internal builders (plain ends).
target_include_directories(core_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/interpolation/src)

qservo_test(host_tests
  SOURCES host/orientation_text_test.cpp host/convert_cli_test.cpp host/yaml_fields_test.cpp host/device_file_test.cpp
          host/sample_cli_test.cpp host/program_file_test.cpp host/compare_cli_test.cpp host/joints_cli_test.cpp
          host/svg_chart_test.cpp host/program_writer_test.cpp host/terminal_test.cpp host/inputs_cli_test.cpp
  LIBS qservo::host qservo::terminal)
target_compile_definitions(host_tests PRIVATE QSERVO_CLI="$<TARGET_FILE:qservo>"
                                              QSERVO_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(host_tests qservo)

# MAVLink 2 (core/protocol/include/qservo/protocol/mavlink.hpp): CRC_EXTRA from the XML's field lists, frames, the
# parser, FLU <-> FRD through the gimbal3 chain.
qservo_test(mavlink_codec_tests SOURCES core/mavlink_test.cpp LIBS qservo::core)

# The MAVLink gimbal driver against the simulated gimbal in one process (a loopback link, a
# simulated clock).
qservo_test(mavlink_gimbal_tests SOURCES drivers/mavlink_gimbal_test.cpp LIBS qservo::drivers qservo::sim)
target_include_directories(mavlink_gimbal_tests PRIVATE ${PROJECT_SOURCE_DIR}/drivers/src)

# The register codec (core), the simulated device (sim), and qservo-sim over real wires.
qservo_test(codec_tests SOURCES core/register_codec_test.cpp LIBS qservo::core)
qservo_test(sim_tests
  SOURCES sim/drive_test.cpp sim/sim_device_test.cpp sim/modbus_request_test.cpp sim/wire_timing_test.cpp
          sim/modbus_server_test.cpp sim/cia402_line_test.cpp sim/cia402_server_test.cpp
  LIBS qservo::sim PkgConfig::MODBUS spdlog::spdlog)
target_sources(host_tests PRIVATE host/device_file_sim_test.cpp)
# Real processes, ports and ptys: serialised among themselves (RESOURCE_LOCK) so the rate
# check does not share the two cores with another real-time test.
add_executable(sim_wire_tests sim/sim_wire_test.cpp)
target_link_libraries(sim_wire_tests PRIVATE qservo_test_support qservo::core PkgConfig::MODBUS)
target_compile_definitions(sim_wire_tests PRIVATE
  QSERVO_SIM="$<TARGET_FILE:qservo-sim>" QSERVO_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(sim_wire_tests qservo-sim)
qservo_strict(sim_wire_tests)
gtest_discover_tests(sim_wire_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 120)

# The byte wire of the self-framing protocols: ByteServer (a real pty, a real UDP socket) with a
# test device, reached by the host's ByteLink (internal to drivers/); serialised with the other
# wire tests.
add_executable(byte_wire_tests sim/byte_server_test.cpp)
target_link_libraries(byte_wire_tests PRIVATE qservo_test_support qservo::drivers qservo::sim)
target_include_directories(byte_wire_tests PRIVATE ${PROJECT_SOURCE_DIR}/drivers/src)
qservo_strict(byte_wire_tests)
gtest_discover_tests(byte_wire_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 120)

# Pelco-D: the codec (core), the simulated head (sim) and the driver over qservo-sim on a pty.
add_executable(pelco_d_tests core/pelco_d_test.cpp sim/pelco_d_head_test.cpp drivers/pelco_d_conformance_test.cpp)
target_link_libraries(pelco_d_tests PRIVATE qservo_test_support qservo::drivers qservo::sim qservo::config spdlog::spdlog)
target_compile_definitions(pelco_d_tests PRIVATE
  QSERVO_SIM="$<TARGET_FILE:qservo-sim>" QSERVO_CLI="$<TARGET_FILE:qservo>" QSERVO_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(pelco_d_tests qservo-sim qservo)
qservo_strict(pelco_d_tests)
gtest_discover_tests(pelco_d_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 180)

# The Modbus driver and the device conformance suite over four backends (in-process SimDevice,
# qservo-sim over TCP, qservo-sim over RTU on a pty, the independent pymodbus drive), the
# driver's fault cases and `qservo probe`: real processes, ports and ptys, serialised with the
# other wire tests.
add_executable(driver_tests drivers/modbus_device_test.cpp drivers/device_conformance_test.cpp drivers/modbus_faults_test.cpp
                            drivers/probe_cli_test.cpp drivers/cia402_conformance_test.cpp)
target_link_libraries(driver_tests PRIVATE qservo_test_support qservo::drivers qservo::sim qservo::config)
target_compile_definitions(driver_tests PRIVATE
  QSERVO_SIM="$<TARGET_FILE:qservo-sim>" QSERVO_CLI="$<TARGET_FILE:qservo>" QSERVO_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(driver_tests qservo-sim qservo)
qservo_strict(driver_tests)
gtest_discover_tests(driver_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 180)
# The independent CiA 402 drive checked on its own by hand-written pymodbus requests, so the
# conformance suite's reference is itself known to follow the profile.
add_test(NAME Pymodbus.Cia402DriveSelfCheck COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/drivers/pymodbus_cia402_selfcheck.py)
set_tests_properties(Pymodbus.Cia402DriveSelfCheck PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 120)
# The 60 s corrupted-CRC stream of issue 10 ("Done when"); opt in with -DQSERVO_LONG_TESTS=ON.
option(QSERVO_LONG_TESTS "Register the long real-time runs (ctest -L long)" OFF)
if(QSERVO_LONG_TESTS)
  add_test(NAME driver_crc_60s COMMAND driver_tests --gtest_filter=ModbusCorruptCrc.*)
  set_tests_properties(driver_crc_60s PROPERTIES ENVIRONMENT QSERVO_CRC_SECONDS=60 RESOURCE_LOCK qservo_wire TIMEOUT 300
                                                 LABELS long)
endif()

# The benchmark (docs/reference/targets.md rows) needs Google Benchmark and glm, a benchmark-only dependency.
if(QSERVO_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  find_package(glm REQUIRED)
  add_executable(qservo_bench bench/qservo_bench.cpp support/heap_bytes.cpp)
  target_include_directories(qservo_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(qservo_bench PRIVATE qservo::core benchmark::benchmark glm::glm)
  qservo_strict(qservo_bench)
  # The Modbus rows need qservo-sim and a pty, not Google Benchmark: their own executable.
  add_executable(qservo_modbus_bench bench/modbus_bench.cpp)
  target_include_directories(qservo_modbus_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(qservo_modbus_bench PRIVATE qservo::drivers qservo::config PkgConfig::MODBUS)
  target_compile_definitions(qservo_modbus_bench PRIVATE
    QSERVO_SIM="$<TARGET_FILE:qservo-sim>" QSERVO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  add_dependencies(qservo_modbus_bench qservo-sim)
  qservo_strict(qservo_modbus_bench)
endif()

# Spring's build memory at 10 000 keys: its own executable, which counts heap bytes through a
# replaced global operator new.
qservo_test(spring_memory_tests SOURCES core/spring_memory_test.cpp support/heap_bytes.cpp LIBS qservo::core)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(spring_memory_tests PRIVATE -Wno-mismatched-new-delete)
endif()

qservo_test(kinematics_tests
  SOURCES core/kinematics_test.cpp core/setpoint_limiter_test.cpp core/joint_move_test.cpp core/ik_follower_test.cpp
          core/joint_planner_test.cpp
  LIBS qservo::core)

# Allocation tests: their own executables, because they replace the global operator new. The
# libraries whose cyclic paths they watch are compiled into them from source under Eigen's
# runtime malloc check (support/eigen_no_malloc.hpp, force-included into every translation
# unit, so all of them see one definition of Eigen), and counting_allocator.cpp counts both
# operator new and Eigen's own allocations.
function(qservo_allocation_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;COMPILE_IN;LIBS;PROPERTIES" ${ARGN})
  set(compiled_in)
  foreach(lib IN LISTS ARG_COMPILE_IN)
    get_target_property(sources ${lib} SOURCES)
    get_target_property(dir ${lib} SOURCE_DIR)
    foreach(src IN LISTS sources)
      list(APPEND compiled_in ${dir}/${src})
    endforeach()
  endforeach()
  add_executable(${name} ${ARG_SOURCES} support/counting_allocator.cpp ${compiled_in})
  target_compile_options(${name} PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/support/eigen_no_malloc.hpp)
  # The libraries' headers and dependencies; their objects come from the sources above.
  target_link_libraries(${name} PRIVATE qservo_test_support ${ARG_LIBS})
  qservo_strict(${name})
  # GCC cannot see that the replaced operator new pairs with the replaced delete (both use malloc).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${name} PRIVATE -Wno-mismatched-new-delete)
  endif()
  if(ARG_PROPERTIES)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${ARG_PROPERTIES})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

qservo_allocation_test(cyclic_allocation_tests
  SOURCES core/cyclic_allocation_test.cpp
  COMPILE_IN qservo_rotation qservo_interpolation qservo_device qservo_protocol qservo_joints qservo_planning qservo_sim qservo_jog
  LIBS qservo::core qservo::sim PkgConfig::MODBUS spdlog::spdlog)

# ModbusDevice::exchange under the counting allocator, against real qservo-sim peers.
qservo_allocation_test(driver_allocation_tests
  SOURCES drivers/exchange_allocation_test.cpp
  COMPILE_IN qservo_device qservo_protocol qservo_drivers
  LIBS qservo::drivers qservo::sim qservo::config PkgConfig::MODBUS PkgConfig::HIDAPI spdlog::spdlog
  PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 180)
target_compile_definitions(driver_allocation_tests PRIVATE
  QSERVO_SIM="$<TARGET_FILE:qservo-sim>" QSERVO_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(driver_allocation_tests qservo-sim)

# One translation unit that includes every public header of the project: a name defined twice
# (two meanings of one qualified name, the ODR violation the linker cannot see) fails to
# compile here. Headers are collected at configure time.
file(GLOB_RECURSE qservo_public_headers CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/core/*/include/*.hpp ${PROJECT_SOURCE_DIR}/sim/include/*.hpp
  ${PROJECT_SOURCE_DIR}/drivers/include/*.hpp ${PROJECT_SOURCE_DIR}/firmware_host/*/include/*.hpp)
set(qservo_all_headers_source "// Generated by tests/CMakeLists.txt: every public header in one translation unit.\n")
foreach(header IN LISTS qservo_public_headers)
  string(APPEND qservo_all_headers_source "#include \"${header}\"\n")
endforeach()
string(APPEND qservo_all_headers_source "int main() { return 0; }\n")
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp CONTENT "${qservo_all_headers_source}")
add_executable(all_headers_compile_together ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp)
target_link_libraries(all_headers_compile_together PRIVATE qservo::host qservo::sim qservo::runtime qservo::ros)
qservo_strict(all_headers_compile_together)
add_test(NAME AllHeaders.CompileTogetherInOneTranslationUnit COMMAND all_headers_compile_together)

# The bad-input table (issue 9): every row through the real executables. The memory bound is
# checked in the plain build only (sanitizers multiply memory).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(QSERVO_BAD_INPUT_RSS_MB 200)
if(QSERVO_SANITIZE)
  set(QSERVO_BAD_INPUT_RSS_MB 0)
endif()
add_test(NAME bad_inputs
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/run_bad_inputs.py ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_inputs.tsv
          --qservo $<TARGET_FILE:qservo> --sim $<TARGET_FILE:qservo-sim> --config ${PROJECT_SOURCE_DIR}/config
          --data ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_inputs --max-rss-mb ${QSERVO_BAD_INPUT_RSS_MB})
set_tests_properties(bad_inputs PROPERTIES TIMEOUT 600)

# The control loop on a simulated clock (runtime), its heap allocations after start (its own
# executable: it replaces operator new, and guards Eigen's allocator), and the daemon and
# `qservo run` as real processes on real sockets and files.
qservo_test(runtime_tests SOURCES runtime/control_loop_test.cpp runtime/loop_jog_test.cpp LIBS qservo::runtime)
qservo_allocation_test(loop_allocation_tests
  SOURCES runtime/loop_allocation_test.cpp
  COMPILE_IN qservo_rotation qservo_interpolation qservo_device qservo_protocol qservo_joints qservo_planning qservo_sim
             qservo_runtime
  LIBS qservo::runtime PkgConfig::MODBUS spdlog::spdlog)
# The control socket's line parser alone (no process, no socket).
qservo_test(control_request_tests SOURCES daemon/control_request_test.cpp LIBS qservo::control)
# qservod's DDS boundary without DDS (qservo::ros): ROS names, the Command envelope,
# JointTrajectory goals.
qservo_test(ros_tests SOURCES dds/ros_names_test.cpp dds/command_bridge_test.cpp dds/trajectory_check_test.cpp LIBS qservo::ros qservo::config)
add_executable(daemon_tests daemon/daemon_test.cpp daemon/daemon_wire_test.cpp daemon/daemon_teach_test.cpp
                            daemon/cia402_run_test.cpp daemon/gimbal_run_test.cpp daemon/version_test.cpp)
target_link_libraries(daemon_tests PRIVATE qservo_test_support qservo::runtime nlohmann_json::nlohmann_json)
target_compile_definitions(daemon_tests PRIVATE QSERVOD="$<TARGET_FILE:qservod>" QSERVO_CLI="$<TARGET_FILE:qservo>"
  QSERVO_SIM="$<TARGET_FILE:qservo-sim>" QSERVO_PROJECT_VERSION="${PROJECT_VERSION}")
add_dependencies(daemon_tests qservod qservo qservo-sim)
qservo_strict(daemon_tests)
gtest_discover_tests(daemon_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 120)

# `qservo teach` on a pseudo-terminal with the in-process simulated device (a real-time loop:
# serialised with the wire tests).
add_executable(teach_tests daemon/teach_cli_test.cpp)
target_link_libraries(teach_tests PRIVATE qservo_test_support qservo::runtime nlohmann_json::nlohmann_json util)
# The daemon fixture's helpers (a device file with another transport) name qservod too.
target_compile_definitions(teach_tests PRIVATE QSERVO_CLI="$<TARGET_FILE:qservo>" QSERVOD="$<TARGET_FILE:qservod>")
add_dependencies(teach_tests qservo)
qservo_strict(teach_tests)
gtest_discover_tests(teach_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 180)

# ROS 2 topics over DDS (issue 13): `qservo ctl --dds` against fake daemons in the test
# process, then two real qservod started together; real processes on loopback DDS, each test in
# a domain of its own (dds/dds_env.hpp), serialised with the other real-time tests.
if(QSERVO_DDS)
  add_executable(dds_ctl_tests dds/ctl_dds_test.cpp dds/two_daemons_start_test.cpp dds/localhost_only_test.cpp)
  target_link_libraries(dds_ctl_tests PRIVATE qservo_test_support qservo::ros qservo::runtime qservo_ros2_types
                                              nlohmann_json::nlohmann_json)
  target_compile_definitions(dds_ctl_tests PRIVATE QSERVO_CLI="$<TARGET_FILE:qservo>" QSERVOD="$<TARGET_FILE:qservod>")
  add_dependencies(dds_ctl_tests qservo qservod)
  qservo_strict(dds_ctl_tests)
  gtest_discover_tests(dds_ctl_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 180)
endif()

# The control-loop rows of docs/reference/targets.md (no Google Benchmark: they time the loop itself).
if(QSERVO_BUILD_BENCHMARKS)
  add_executable(qservo_loop_bench bench/loop_bench.cpp)
  target_link_libraries(qservo_loop_bench PRIVATE qservo::runtime)
  target_compile_definitions(qservo_loop_bench PRIVATE QSERVO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  qservo_strict(qservo_loop_bench)
  if(QSERVO_DDS)  # --dds: the lateness row with the DDS bridge beside the loop
    target_link_libraries(qservo_loop_bench PRIVATE qservo::dds qservo_ros2_types)
    target_include_directories(qservo_loop_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(qservo_loop_bench PRIVATE QSERVO_HAS_DDS=1)
  endif()
endif()

# Interop with an independent DDS implementation (issue 13): eProsima Fast DDS subscribes to a
# real `qservod --dds` and publishes trajectories to it. Its types come from the same IDL as
# the daemon's, through fastddsgen (-typeros2 not passed: the IDL names are already ROS 2's
# mangled ones). Nothing here links Cyclone, so what crosses between the two is the wire only.
# The Fast DDS participant loads the loopback profile dds/fastdds_loopback.xml itself.
if(QSERVO_DDS)
  find_package(fastrtps 2.9 REQUIRED)
  find_package(fastcdr REQUIRED)
  find_program(FASTDDSGEN fastddsgen REQUIRED)
  set(fastdds_types_dir ${CMAKE_CURRENT_BINARY_DIR}/fastdds_types)
  set(fastdds_types_sources ${fastdds_types_dir}/qservo_ros2.cxx ${fastdds_types_dir}/qservo_ros2PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${fastdds_types_sources} ${fastdds_types_dir}/qservo_ros2.h ${fastdds_types_dir}/qservo_ros2PubSubTypes.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${fastdds_types_dir}
    COMMAND ${FASTDDSGEN} -replace -d ${fastdds_types_dir} ${QSERVO_ROS2_IDL}
    DEPENDS ${QSERVO_ROS2_IDL}
    COMMENT "fastddsgen: the Fast DDS types of qservo_ros2.idl"
    VERBATIM)
  # Generated code: no project warnings, and its headers are system headers to our code.
  add_library(qservo_fastdds_types STATIC ${fastdds_types_sources})
  target_include_directories(qservo_fastdds_types SYSTEM PUBLIC ${fastdds_types_dir})
  target_link_libraries(qservo_fastdds_types PUBLIC fastrtps fastcdr)

  # The tests' Fast DDS client (dds/fastdds_peer.hpp); its header has no Fast DDS types.
  add_library(qservo_fastdds_peer STATIC dds/fastdds_peer.cpp)
  target_include_directories(qservo_fastdds_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(qservo_fastdds_peer PRIVATE qservo_fastdds_types)
  target_compile_definitions(qservo_fastdds_peer INTERFACE
    QSERVO_FASTDDS_PROFILE="${CMAKE_CURRENT_SOURCE_DIR}/dds/fastdds_loopback.xml")
  qservo_strict(qservo_fastdds_peer)

  # qservod --dds against a Cyclone DDS peer in the test (dds/cyclone_peer.hpp): telemetry,
  # Commands and Replies, JointTrajectory goals, the command line's refusals. Real daemon
  # processes on real sockets: serialised with the other wire tests.
  add_executable(dds_tests dds/dds_bridge_test.cpp)
  target_link_libraries(dds_tests PRIVATE qservo_test_support qservo::config qservo_ros2_types nlohmann_json::nlohmann_json)
  target_compile_definitions(dds_tests PRIVATE QSERVOD="$<TARGET_FILE:qservod>")
  add_dependencies(dds_tests qservod)
  qservo_strict(dds_tests)
  gtest_discover_tests(dds_tests DISCOVERY_TIMEOUT 60 PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 120)

  # A real `qservod --dds` on the simulated gimbal, driven by Fast DDS (dds/dds_interop_test.cpp).
  add_executable(dds_interop_tests dds/dds_interop_test.cpp)
  target_link_libraries(dds_interop_tests PRIVATE qservo_test_support qservo_fastdds_peer qservo::config
                                                  nlohmann_json::nlohmann_json)
  target_compile_definitions(dds_interop_tests PRIVATE QSERVOD="$<TARGET_FILE:qservod>")
  add_dependencies(dds_interop_tests qservod)
  qservo_strict(dds_interop_tests)
  set(interop_environment "")
  if(QSERVO_SANITIZE)
    # Fast DDS 2.9 itself (Debian's build, not instrumented) deletes an RTPSReader member through
    # a base of another size; ASan's sized-delete check reports it inside the library at every
    # participant's teardown. Only that check is off, only here.
    set(interop_environment ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:new_delete_type_mismatch=0")
  endif()
  gtest_discover_tests(dds_interop_tests DISCOVERY_TIMEOUT 60
                       PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 120 ${interop_environment})
endif()

# SimpleBGC (issue 22): the codec and mapping (pure), the simulated controller and the driver in
# process; the conformance suite over qservo-sim on a pty is simplebgc_wire_tests.
qservo_test(simplebgc_tests
  SOURCES simplebgc/simplebgc_codec_test.cpp simplebgc/simplebgc_device_test.cpp
  LIBS qservo::core qservo::drivers qservo::sim)
# The in-process wire subclasses the driver's private ByteLink.
target_include_directories(simplebgc_tests PRIVATE ${PROJECT_SOURCE_DIR}/drivers/src)

# MAVLink gimbal (issue 22) over real wires: the conformance suite over qservo-sim's MAVLink
# front end on UDP and on a pty (Wires/MavlinkConformance.*), and the driver against the independent
# node-mavlink gimbal (tests/mavlink/gimbal_peer.js; MavlinkPeer.*, label mavlink_peer; skipped
# until `cd tests/mavlink && npm ci`). Serialised with the other wire tests.
add_executable(mavlink_wire_tests drivers/mavlink_conformance_test.cpp drivers/mavlink_peer_test.cpp)
target_link_libraries(mavlink_wire_tests PRIVATE qservo_test_support qservo::drivers qservo::config
                                                 nlohmann_json::nlohmann_json)
target_compile_definitions(mavlink_wire_tests PRIVATE
  QSERVO_SIM="$<TARGET_FILE:qservo-sim>" QSERVO_CLI="$<TARGET_FILE:qservo>" QSERVO_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(mavlink_wire_tests qservo-sim qservo)
qservo_strict(mavlink_wire_tests)
gtest_discover_tests(mavlink_wire_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "Wires/MavlinkConformance.*"
                     PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 180 LABELS "mavlink;wire")
gtest_discover_tests(mavlink_wire_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "MavlinkPeer.*"
                     PROPERTIES RESOURCE_LOCK qservo_wire TIMEOUT 180 LABELS "mavlink;mavlink_peer")

# Every repository path a comment, a doc or a script names resolves (docs/contributing/testing.md).
add_test(NAME Repository.EveryNamedPathExists COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_repo_paths.py
                                                      ${PROJECT_SOURCE_DIR})
add_test(NAME Repository.PathCheckerFindsWhatIsBroken COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_repo_paths_test.py)

# Fuzz targets and their corpus replay (README: Fuzzing).
#  - QSERVO_FUZZ=ON (the `fuzz` preset, clang++-14): NAME_fuzz, a libFuzzer executable; the whole
#    build carries ASan + UBSan and coverage instrumentation (top-level CMakeLists.txt).
#  - Every build with tests: NAME_replay, the same LLVMFuzzerTestOneInput driven by
#    replay_main.cpp over the committed corpus/NAME, as the ctest test fuzz_corpus.NAME; so CI
#    replays every input the fuzzer kept or found without fuzzing time (and under ASan in the
#    asan preset).
function(qservo_fuzz name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(QSERVO_FUZZ)
    add_executable(${name}_fuzz ${ARG_SOURCES})
    target_link_libraries(${name}_fuzz PRIVATE ${ARG_LIBS})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    qservo_strict(${name}_fuzz)
  endif()
  if(QSERVO_BUILD_TESTS)
    add_executable(${name}_replay ${ARG_SOURCES} replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE ${ARG_LIBS})
    qservo_strict(${name}_replay)
    add_test(NAME fuzz_corpus.${name} COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
endfunction()

qservo_fuzz(modbus_request SOURCES modbus_request_fuzz.cpp LIBS qservo::sim)
qservo_fuzz(program_file SOURCES program_file_fuzz.cpp LIBS qservo::config)
qservo_fuzz(device_file SOURCES device_file_fuzz.cpp LIBS qservo::config)
qservo_fuzz(orientation_text SOURCES orientation_text_fuzz.cpp LIBS qservo::config)
# The daemon's request line parser alone (it needs nothing of the daemon but nlohmann-json and
# core's limits: joint count, program duration).
set(QSERVO_CONTROL_REQUEST ${PROJECT_SOURCE_DIR}/firmware_host/qservod/control_request.cpp)
qservo_fuzz(control_request SOURCES control_request_fuzz.cpp ${QSERVO_CONTROL_REQUEST}
  LIBS nlohmann_json::nlohmann_json qservo::core)
foreach(t control_request_fuzz control_request_replay)
  if(TARGET ${t})
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/firmware_host/qservod)
  endif()
endforeach()

# qservod's DDS Command envelope (firmware_host/dds command_bridge): pure sources like the
# request parser, so neither DDS nor the daemon is needed.
qservo_fuzz(dds_command SOURCES dds_command_fuzz.cpp ${PROJECT_SOURCE_DIR}/firmware_host/dds/src/command_bridge.cpp
  ${QSERVO_CONTROL_REQUEST} LIBS nlohmann_json::nlohmann_json qservo::core)
foreach(t dds_command_fuzz dds_command_replay)
  if(TARGET ${t})
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/firmware_host/qservod
                                            ${PROJECT_SOURCE_DIR}/firmware_host/dds/include)
  endif()
endforeach()
# qservod's JointTrajectory goals (firmware_host/dds trajectory_check), pure like the above.
qservo_fuzz(dds_trajectory SOURCES dds_trajectory_fuzz.cpp ${PROJECT_SOURCE_DIR}/firmware_host/dds/src/trajectory_check.cpp
  LIBS qservo::core)
foreach(t dds_trajectory_fuzz dds_trajectory_replay)
  if(TARGET ${t})
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/firmware_host/dds/include)
  endif()
endforeach()
# SimpleBGC (issue 22): the host's reply parser and decoders (pure core), and the simulated
# controller's request handling (sim).
qservo_fuzz(simplebgc_reply SOURCES simplebgc_reply_fuzz.cpp LIBS qservo::core)
qservo_fuzz(simplebgc_request SOURCES simplebgc_request_fuzz.cpp LIBS qservo::sim)
# Pelco-D (issue 22): the host's reply parser (pure core, as the driver reads a head's answers)
# and the simulated head's request handling (sim).
qservo_fuzz(pelco_d_reply SOURCES pelco_d_reply_fuzz.cpp LIBS qservo::core)
qservo_fuzz(pelco_d_request SOURCES pelco_d_request_fuzz.cpp LIBS qservo::sim)
# MAVLink gimbal (issue 22): the host's frame parser and the decoders the driver reads a gimbal
# with, through to joints (pure core), and the simulated gimbal's handling of a manager's
# frames (sim).
qservo_fuzz(mavlink_status SOURCES mavlink_status_fuzz.cpp LIBS qservo::core)
qservo_fuzz(mavlink_command SOURCES mavlink_command_fuzz.cpp LIBS qservo::sim)

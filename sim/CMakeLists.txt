# qservo::sim — the simulated servo device. It holds no code yet; the target fixes its link edges.
add_library(qservo_sim INTERFACE)
add_library(qservo::sim ALIAS qservo_sim)
target_link_libraries(qservo_sim INTERFACE qservo::core PkgConfig::MODBUS spdlog::spdlog)

# qservo::drivers — adapters from core's Device port to real transports (libmodbus, hidapi).
# It holds no code yet; the target exists so the link edges of ARCHITECTURE.md are fixed now.
add_library(qservo_drivers INTERFACE)
add_library(qservo::drivers ALIAS qservo_drivers)
target_link_libraries(qservo_drivers INTERFACE qservo::core PkgConfig::MODBUS PkgConfig::HIDAPI spdlog::spdlog)

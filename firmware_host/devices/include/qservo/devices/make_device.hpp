#pragma once
// The device factory: the one place that knows every Device adapter (docs/contributing/architecture.md: only
// firmware_host sees both drivers/ and sim/). It picks the adapter from the device file's
// transport kind:
//   sim         sim::SimDevice, in process, on the caller's clock (starting at `start`);
//   modbus_tcp  drivers::ModbusDevice over Modbus TCP (drivers::Cia402Device with the cia402 profile);
//   modbus_rtu  drivers::ModbusDevice over Modbus RTU (drivers::Cia402Device with the cia402 profile);
//   simplebgc   drivers::SimpleBgcDevice on a serial port, with the file's simplebgc: mapping.
// Nothing here makes contact: configure() does. Errors (kInvalid) name the field, relative to
// the device file's root ("rate_hz", "transport.baud").
#include <memory>

#include "qservo/base/expected.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/device/device.hpp"

namespace qservo::devices {

[[nodiscard]] Expected<std::unique_ptr<Device>> make_device(const host::DeviceConfig& config,
                                                            DeviceTime start = DeviceTime{0});

}  // namespace qservo::devices

#pragma once
// qservo-sim's byte protocols: which simulated ByteDevice answers a device file of each
// transport kind (SimpleBGC, MAVLink gimbal v2, Pelco-D), served by ByteServer. One row per
// kind, as make_device.cpp's table is for the host's drivers.
//
// Conventions:
//  - A device gets the file's model, `sim:` parameters and protocol settings, and the fault
//    plan's timed faults (drive fault, frozen feedback), which it fires on its own clock; the
//    reply faults are the server's.
#include <memory>

#include "qservo/base/expected.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/sim/byte_device.hpp"
#include "qservo/sim/fault_plan.hpp"

namespace qservo::simapp {

using ByteMaker = Expected<std::unique_ptr<sim::ByteDevice>> (*)(const host::DeviceConfig& config,
                                                                 const sim::FaultPlan& faults);

/// The maker for a transport kind spoken over ByteServer; nullptr for the Modbus kinds.
[[nodiscard]] ByteMaker byte_maker(TransportKind kind) noexcept;

/// Whether the kind is a byte protocol qservo-sim serves with ByteServer, whether or not this
/// build has its device yet (for the message).
[[nodiscard]] bool is_byte_protocol(TransportKind kind) noexcept;

}  // namespace qservo::simapp

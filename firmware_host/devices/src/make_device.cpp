#include "qservo/devices/make_device.hpp"

#include "qservo/drivers/cia402_device.hpp"
#include "qservo/drivers/mavlink_gimbal_device.hpp"
#include "qservo/drivers/modbus_device.hpp"
#include "qservo/drivers/pelco_d_device.hpp"
#include "qservo/drivers/simplebgc_device.hpp"
#include "qservo/sim/sim_device.hpp"

namespace qservo::devices {
namespace {

using Maker = Expected<std::unique_ptr<Device>> (*)(const host::DeviceConfig&, DeviceTime);

template <typename T>
Expected<std::unique_ptr<Device>> up(Expected<std::unique_ptr<T>> made) {
  if (!made) return made.error();
  return std::unique_ptr<Device>(std::move(*made));
}

Expected<std::unique_ptr<Device>> make_sim(const host::DeviceConfig& c, DeviceTime start) {
  return up(sim::SimDevice::create(c.model, c.sim, sim::FaultPlan{}, start));
}
Expected<std::unique_ptr<Device>> make_modbus(const host::DeviceConfig& c, DeviceTime) {
  // One drive per axis with the CiA 402 state machine, or the `generic` map (one unit).
  if (c.cia402) return up(drivers::Cia402Device::create(c.model, c.transport, *c.cia402));
  return up(drivers::ModbusDevice::create(c.model, c.transport, c.registers));
}
Expected<std::unique_ptr<Device>> make_pelco_d(const host::DeviceConfig& c, DeviceTime) {
  // The loader requires the pelco_d section for this kind; defaults stand in for a config
  // made in code without it.
  return up(drivers::PelcoDDevice::create(c.model, c.transport, c.pelco_d.value_or(pelco_d::HeadSettings{})));
}

Expected<std::unique_ptr<Device>> make_simplebgc(const host::DeviceConfig& c, DeviceTime) {
  if (!c.simplebgc) return fail_at("simplebgc", "transport kind simplebgc needs a simplebgc section");
  return up(drivers::SimpleBgcDevice::create(c.model, c.transport, *c.simplebgc));
}

Expected<std::unique_ptr<Device>> make_mavlink_gimbal(const host::DeviceConfig& c, DeviceTime) {
  return up(drivers::MavlinkGimbalDevice::create(c.model, c.transport, c.mavlink.value_or(mavlink::GimbalSettings{})));
}

struct Row {
  TransportKind kind;
  Maker make;
};
constexpr Row kMakers[] = {
    {TransportKind::kSim, make_sim},
    {TransportKind::kModbusTcp, make_modbus},
    {TransportKind::kModbusRtu, make_modbus},
    {TransportKind::kPelcoD, make_pelco_d},
    {TransportKind::kSimpleBgc, make_simplebgc},
    {TransportKind::kMavlinkGimbal, make_mavlink_gimbal},
};

}  // namespace

Expected<std::unique_ptr<Device>> make_device(const host::DeviceConfig& config, DeviceTime start) {
  for (const Row& r : kMakers)
    if (r.kind == config.transport.kind) return r.make(config, start);
  return fail_at("transport.kind", std::string("no device adapter for '") + to_string(config.transport.kind) + "'");
}

}  // namespace qservo::devices

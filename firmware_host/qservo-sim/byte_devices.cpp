#include "byte_devices.hpp"

#include "qservo/sim/mavlink_gimbal.hpp"
#include "qservo/sim/pelco_d_head.hpp"
#include "qservo/sim/simplebgc_controller.hpp"

namespace qservo::simapp {
namespace {

template <typename T>
Expected<std::unique_ptr<sim::ByteDevice>> up(Expected<std::unique_ptr<T>> made) {
  if (!made) return made.error();
  return std::unique_ptr<sim::ByteDevice>(std::move(*made));
}

Expected<std::unique_ptr<sim::ByteDevice>> make_simplebgc(const host::DeviceConfig& c, const sim::FaultPlan& faults) {
  // The loader requires the simplebgc section for this kind.
  if (!c.simplebgc) return fail_at("simplebgc", "transport kind simplebgc needs a simplebgc section");
  return up(sim::SimpleBgcController::create(c.model, c.sim, *c.simplebgc, faults));
}

Expected<std::unique_ptr<sim::ByteDevice>> make_mavlink(const host::DeviceConfig& c, const sim::FaultPlan& faults) {
  return up(sim::MavlinkGimbal::create(c.model, c.sim, c.mavlink.value_or(mavlink::GimbalSettings{}), faults));
}

Expected<std::unique_ptr<sim::ByteDevice>> make_pelco_d(const host::DeviceConfig& c, const sim::FaultPlan& faults) {
  return up(sim::PelcoDHead::create(c.model, c.sim, c.transport.address, c.pelco_d.value_or(pelco_d::HeadSettings{}),
                                    faults));
}

struct Row {
  TransportKind kind;
  ByteMaker make;
};
// One row per byte protocol: the simulated front end qservo-sim serves for that transport kind.
constexpr Row kByteMakers[] = {
    {TransportKind::kSimpleBgc, make_simplebgc},
    {TransportKind::kMavlinkGimbal, make_mavlink},
    {TransportKind::kPelcoD, make_pelco_d},
};

}  // namespace

ByteMaker byte_maker(TransportKind kind) noexcept {
  for (const Row& r : kByteMakers)
    if (r.kind == kind) return r.make;
  return nullptr;
}

bool is_byte_protocol(TransportKind kind) noexcept { return byte_maker(kind) != nullptr; }

}  // namespace qservo::simapp

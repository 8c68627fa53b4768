#include "byte_devices.hpp"

#include "qservo/sim/mavlink_gimbal.hpp"

namespace qservo::simapp {
namespace {

Expected<std::unique_ptr<sim::ByteDevice>> make_mavlink(const host::DeviceConfig& c, const sim::FaultPlan& faults) {
  auto made = sim::MavlinkGimbal::create(c.model, c.sim, c.mavlink.value_or(mavlink::GimbalSettings{}), faults);
  if (!made) return made.error();
  return std::unique_ptr<sim::ByteDevice>(std::move(*made));
}

struct Row {
  TransportKind kind;
  ByteMaker make;
};
// One row per byte protocol (the helpers of issue 22 add theirs).
constexpr Row kByteMakers[] = {
    {TransportKind::kPelcoD, nullptr},
    {TransportKind::kMavlinkGimbal, make_mavlink},
};

}  // namespace

ByteMaker byte_maker(TransportKind kind) noexcept {
  for (const Row& r : kByteMakers)
    if (r.kind == kind) return r.make;
  return nullptr;
}

bool is_byte_protocol(TransportKind kind) noexcept {
  return kind == TransportKind::kSimpleBgc || kind == TransportKind::kMavlinkGimbal || kind == TransportKind::kPelcoD;
}

}  // namespace qservo::simapp

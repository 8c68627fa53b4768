#include "byte_devices.hpp"

#include "qservo/sim/pelco_d_head.hpp"

namespace qservo::simapp {
namespace {

template <typename T>
Expected<std::unique_ptr<sim::ByteDevice>> up(Expected<std::unique_ptr<T>> made) {
  if (!made) return made.error();
  return std::unique_ptr<sim::ByteDevice>(std::move(*made));
}

Expected<std::unique_ptr<sim::ByteDevice>> make_pelco_d(const host::DeviceConfig& c, const sim::FaultPlan& faults) {
  return up(sim::PelcoDHead::create(c.model, c.sim, c.transport.address, c.pelco_d.value_or(pelco_d::HeadSettings{}),
                                    faults));
}

struct Row {
  TransportKind kind;
  ByteMaker make;
};
// One row per byte protocol (the helpers of issue 22 add theirs).
constexpr Row kByteMakers[] = {
    {TransportKind::kPelcoD, make_pelco_d},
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

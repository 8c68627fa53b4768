#include "byte_devices.hpp"

namespace qservo::simapp {
namespace {

struct Row {
  TransportKind kind;
  ByteMaker make;
};
// One row per byte protocol (the helpers of issue 22 add theirs).
constexpr Row kByteMakers[] = {
    {TransportKind::kPelcoD, nullptr},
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

// MavlinkGimbalDevice::create over a transport: the one place the MAVLink driver opens a wire
// (a ByteLink, byte_link.hpp). Kept in its own file so the in-process tests, which hand the
// driver a link of their own, link without the wire's implementation.
#include <cmath>
#include <cstdio>

#include "byte_link.hpp"
#include "qservo/drivers/mavlink_gimbal_device.hpp"

namespace qservo::drivers {

using mavlink::GimbalSettings;

Expected<std::unique_ptr<MavlinkGimbalDevice>> MavlinkGimbalDevice::create(const DeviceModel& model,
                                                                           const TransportSpec& transport,
                                                                           const GimbalSettings& settings) {
  if (transport.kind != TransportKind::kMavlinkGimbal)
    return fail_at("transport.kind", "the MAVLink gimbal driver needs transport kind mavlink_gimbal");
  auto t = validate(transport);
  if (!t) return t.error().within("transport");
  if (!t->udp && model.rate_hz > mavlink::wire_limit_hz(t->baud)) {
    char text[160];
    std::snprintf(text, sizeof text, "%g Hz is above the wire limit of %.1f Hz at %u baud", model.rate_hz,
                  std::floor(mavlink::wire_limit_hz(t->baud) * 10.0) / 10.0, t->baud);
    return fail_at("rate_hz", text);
  }
  auto link = detail::ByteLink::open(*t);
  if (!link) return link.error().within("transport");
  return create(model, settings, std::move(*link));
}

}  // namespace qservo::drivers

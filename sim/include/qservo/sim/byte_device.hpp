#pragma once
// What answers a host on a byte wire: a simulated gimbal controller or head speaking its own
// framed protocol (SimpleBGC, MAVLink gimbal v2, Pelco-D) over simulated dynamics (a Drive).
// The wire (ByteServer: a pty or a UDP socket, wire timing, reply faults) is shared; each
// protocol is one implementation of this interface, as RegisterDevice is for Modbus.
//
// Conventions:
//  - Times are DeviceTime on the server's clock (time since serve() started), or the caller's
//    simulated clock in tests: a device is steppable and never reads a clock itself.
//  - Not thread-safe: the server calls every method under its one lock.
//  - receive() takes bytes as the wire delivered them, in any chunks (a frame may be split
//    across calls, several may arrive at once, garbage may come between them): the device
//    frames them itself and resynchronises on its protocol's start byte.
//  - Output is whole frames appended to `out`; each frame is one "reply" for the server's
//    reply faults (dropped, delayed or corrupted whole), so a device appends one frame per
//    call to emit() (ByteReplies below), never raw bytes.
//  - The plan's timed faults (drive fault, frozen feedback) are the device's own, fired on its
//    clock through FaultInjector::advance; its reply faults belong to the wire.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "qservo/device/device.hpp"

namespace qservo::sim {

/// The frames a device sends in one call: each is kept apart so the wire can drop, delay or
/// corrupt it alone. Capacity is reserved once; emitting does not allocate in steady state.
class ByteReplies {
 public:
  ByteReplies() {
    bytes_.reserve(4096);
    ends_.reserve(64);
  }
  /// Appends one whole frame.
  void emit(std::span<const std::uint8_t> frame) {
    bytes_.insert(bytes_.end(), frame.begin(), frame.end());
    ends_.push_back(bytes_.size());
  }
  [[nodiscard]] std::size_t count() const noexcept { return ends_.size(); }
  /// Frame i's bytes.
  [[nodiscard]] std::span<const std::uint8_t> frame(std::size_t i) const noexcept {
    const std::size_t begin = i == 0 ? 0 : ends_[i - 1];
    return {bytes_.data() + begin, ends_[i] - begin};
  }
  void clear() noexcept {
    bytes_.clear();
    ends_.clear();
  }

 private:
  std::vector<std::uint8_t> bytes_;
  std::vector<std::size_t> ends_;
};

class ByteDevice {
 public:
  virtual ~ByteDevice() = default;
  ByteDevice() = default;
  ByteDevice(const ByteDevice&) = delete;
  ByteDevice& operator=(const ByteDevice&) = delete;

  /// Advances to t, then takes bytes from the host and answers what they complete.
  virtual void receive(DeviceTime t, std::span<const std::uint8_t> in, ByteReplies& out) = 0;
  /// Advances the dynamics and the plan's timed faults to t, and emits what the device sends
  /// unasked at t (a MAVLink heartbeat and attitude status, a SimpleBGC realtime stream).
  /// The server calls it every millisecond.
  virtual void advance(DeviceTime t, ByteReplies& out) = 0;
  /// Logs what changed since the last call (state changes, faults, refused frames); the
  /// server calls it every millisecond, outside the wire's timing.
  virtual void report() = 0;
  /// The axes' feedback in joint angles, for tests and logs.
  [[nodiscard]] virtual DeviceFeedback feedback() const noexcept = 0;
  /// "SimpleBGC 2.73b0 controller", for the server's banner.
  [[nodiscard]] virtual const char* describe() const noexcept = 0;
};

}  // namespace qservo::sim

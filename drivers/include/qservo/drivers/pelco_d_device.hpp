#pragma once
// drivers::PelcoDDevice: the Device port over a Pelco-D pan-tilt head on RS-485
// (docs/devices/pelco_d.md; the frames, the angle mapping and the wire budget
// are pure, core/protocol/include/qservo/protocol/pelco_d.hpp; the line is ByteLink, byte_link.hpp).
//
// Conventions:
//  - configure(): opens the line and queries both positions: a head that does not answer
//    either within a few tries is kUnreachable (the message suggests the address, baud and
//    the A/B wires). The watchdog setting has no meaning: a head holds its last position.
//  - The head has no enable: the command's enable bit means "follow" (and is reported back as
//    StatusBit::kEnabled), clearing it (or quick stop) means no more targets are sent, so the
//    head stops at the last one it was given, which the loop put on the path next to where it
//    stands. There are no faults to report: a head stops on its own end stops or obstacles
//    without saying so.
//  - Each cycle, one write: set pan and set tilt (while following) and one query, alternately
//    pan and tilt; then the query's answer is awaited within kPeriodBudget of the period. The
//    queried axis's feedback is fresh; the other's last reading (a cycle or two old) is carried
//    to now by its velocity, no further than its target. Velocity is estimated from an axis's
//    last two readings (its own query times on the caller's clock), 0 until there are two.
//  - A target that is not finite or lies outside a limited axis's travel is not sent (the
//    cycle still queries): the driver never moves the head where the model forbids.
//  - No answer (dropped, corrupted, for another address, a stale answer for the other axis) is
//    kMissed for this cycle, counted; the loop acts on a silence of link_timeout_ms.
//    A line that breaks (a pulled adapter) is kLost; configure() reopens it.
//  - exchange() is noexcept and allocation-free; one PelcoDDevice per thread.
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/protocol/pelco_d.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::drivers {

namespace detail {
class ByteLink;
}  // namespace detail

/// What the head says about itself (qservo probe; it is not moved).
struct PelcoDReport {
  std::uint8_t address = 1;
  std::uint16_t pan_hundredths = 0;   ///< the head's pan value on the wire
  std::uint16_t tilt_hundredths = 0;  ///< the head's tilt value on the wire
  double pan_joint_deg = 0.0;         ///< the same as joint (device) angles
  double tilt_joint_deg = 0.0;
};

class PelcoDDevice final : public DeviceAdapter {
 public:
  /// Checks what needs no contact: a pan_tilt model, the settings, the rate against the line.
  [[nodiscard]] static Expected<std::unique_ptr<PelcoDDevice>> create(const DeviceModel& model,
                                                                      const TransportSpec& transport,
                                                                      const pelco_d::HeadSettings& settings);
  ~PelcoDDevice() override;

  [[nodiscard]] Expected<DeviceInfo> configure(DeviceTime t, const DeviceSettings& settings) override;
  [[nodiscard]] IoResult activate(DeviceTime t) override;
  /// Stops sending targets (the head stays at its last one).
  [[nodiscard]] IoResult deactivate(DeviceTime t) override;
  [[nodiscard]] IoResult exchange(DeviceTime t, const DeviceCommand& command,
                                  DeviceFeedback& feedback) noexcept override;
  [[nodiscard]] std::size_t axis_count() const noexcept override { return 2; }

  /// Queries both positions without moving the head (opens the line if needed).
  [[nodiscard]] Expected<PelcoDReport> probe();
  /// "/dev/ttyUSB0 9600 8N1", for messages.
  [[nodiscard]] std::string endpoint() const;

 private:
  using Clock = std::chrono::steady_clock;
  PelcoDDevice(const DeviceModel& model, const TransportSpec& transport, const pelco_d::HeadSettings& settings);
  enum class Got : std::uint8_t { kAnswer, kNone, kBroken };
  /// Waits for the answer to a query of `axis` until the deadline.
  Got await(pelco_d::Axis axis, Clock::time_point deadline, std::uint16_t& value) noexcept;
  /// One query outside the cycle (configure, probe), with retries.
  Expected<std::uint16_t> query(pelco_d::Axis axis);
  Expected<bool> open();
  IoResult broken() noexcept;

  DeviceModel model_;
  TransportSpec transport_;
  pelco_d::HeadSettings settings_;
  std::unique_ptr<detail::ByteLink> link_;
  pelco_d::Parser parser_{true};
  std::chrono::nanoseconds budget_{0};
  bool following_ = false;
  pelco_d::Axis next_query_ = pelco_d::Axis::kPan;
  std::array<double, 2> joint_deg_{};     ///< last reading per axis, joint angles
  std::array<DeviceTime, 2> read_at_{};   ///< when it was read (the caller's clock)
  std::array<bool, 2> have_reading_{};    ///< a reading in this activation (for the velocity)
  std::array<double, 2> velocity_dps_{};  ///< estimated per axis
  std::array<double, 2> target_deg_{};    ///< last target sent
};

}  // namespace qservo::drivers

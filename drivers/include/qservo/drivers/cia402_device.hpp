#pragma once
// drivers::Cia402Device: the Device port over a line of CiA 402 servo drives, one drive (one
// Modbus unit id) per axis, on one Modbus RTU line or behind one Modbus TCP endpoint (a drive
// or a gateway). docs/devices/cia402.md; the state machine, object map and
// wire budget are pure (core/protocol/include/qservo/protocol/cia402.hpp), the wire part is one transaction helper
// (ModbusLink, modbus_link.hpp) shared with the `generic` driver.
//
// Conventions:
//  - configure(): contact with every unit (the statusword read), mode of operation 8 (CSP)
//    written and read back through the display object, the interpolation period written when
//    mapped. The watchdog setting has no meaning here (no heartbeat object): a drive that loses
//    the host reacts by its own setting (0x6007), the drive's concern.
//  - Enable (the command's enable bit): each drive is stepped by its own Sequencer, shutdown
//    -> switch on -> enable operation, each step confirmed by the statusword within the
//    profile's state_timeout; before enable operation the target is set to the actual
//    position. A step not confirmed in time is a fault (FaultCode::kStateTimeout) naming the
//    axis, its unit, the command and the state the drive reported; it holds until reset.
//    Enable low: shutdown (0x0006), the power stage off.
//  - Timeouts: an exchange has kPeriodBudget of the period; each request may wait for what is
//    left of it less a floor (its time on the wire on RTU, 1 ms on TCP) for each request still
//    to come, so one slow reply on a busy host does not cost the cycle while the others wait.
//  - Each cycle, per drive, at most two requests: the write block (target position and, when
//    mapped next to it, the velocity offset) and the read span (statusword, position actual and
//    velocity actual), as one FC23 when the layout allows, else FC16 then FC03. In a cycle where
//    the drive's controlword must change (a sequence step) the write is that controlword
//    (FC06) instead; a faulted drive's write slot reads its error code (0x603F) once.
//  - A reply counts only if it answers this request: libmodbus checks the unit id, the function
//    code and the byte count (and on TCP the transaction id); after any error the line is
//    flushed and, on RTU, left silent for the 3.5-character gap before the next request; on
//    after a reply to an earlier request the driver listens on, within the cycle's budget, for
//    the one that answers this request (its unit, function and size; on TCP its transaction id,
//    which ModbusLink counts as libmodbus numbers them), so one late reply costs one request,
//    not the rest of the cycle. Every
//    drive's replies this cycle make the feedback; heartbeat_echo is this command's heartbeat,
//    which is the guarantee that replaces the generic map's heartbeat echo.
//  - A fault on any drive (statusword bit 3) is reported as kHold with FaultCode::kDriveFault
//    and FaultDetail {axis, unit, error code}; the other drives stay enabled and follow the
//    setpoints the loop sends, which decelerate to rest and hold.
//  - Fault reset (the command's fault-reset bit): every faulted drive gets controlword bit 7 low
//    then high within that one exchange, and is read back; the next enable starts the sequence
//    again from switch on disabled.
//  - exchange() is noexcept and allocation-free; one Cia402Device per thread.
#include <array>
#include <memory>
#include <span>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/protocol/cia402.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::drivers {

namespace detail {
class ModbusLink;
}  // namespace detail

/// What one drive of the line says about itself (qservo probe; never enables).
struct Cia402DriveReport {
  std::uint8_t unit = 0;
  std::uint16_t statusword = 0;
  cia402::State state = cia402::State::kUnknown;
  std::int16_t mode_display = 0;
  std::int32_t position_counts = 0;
  double position_deg = 0.0;  ///< device angle
  std::uint16_t error_code = 0;
};

class Cia402Device final : public DeviceAdapter {
 public:
  /// Checks everything that needs no contact (the layout, the rate against the wire).
  [[nodiscard]] static Expected<std::unique_ptr<Cia402Device>> create(const DeviceModel& model,
                                                                      const TransportSpec& transport,
                                                                      const cia402::Profile& profile);
  ~Cia402Device() override;

  [[nodiscard]] Expected<DeviceInfo> configure(DeviceTime t, const DeviceSettings& settings) override;
  [[nodiscard]] IoResult activate(DeviceTime t) override;
  /// Shutdown (0x0006) to every drive, then no cyclic exchange.
  [[nodiscard]] IoResult deactivate(DeviceTime t) override;
  [[nodiscard]] IoResult exchange(DeviceTime t, const DeviceCommand& command,
                                  DeviceFeedback& feedback) noexcept override;
  [[nodiscard]] std::size_t axis_count() const noexcept override { return n_; }

  /// Reads each drive's state without writing anything (connects if needed).
  [[nodiscard]] Expected<std::vector<Cia402DriveReport>> probe();
  [[nodiscard]] const std::string& endpoint() const noexcept;
  [[nodiscard]] const cia402::CycleLayout& layout() const noexcept { return layout_; }

 private:
  Cia402Device(const DeviceModel& model, const TransportSpec& transport, const cia402::Profile& profile,
               const cia402::CycleLayout& layout);

  struct Drive {
    cia402::DriveAxis axis{};
    cia402::Sequencer sequencer{};
    std::uint16_t statusword = 0;
    std::uint16_t controlword = 0;   ///< last written
    bool controlword_known = false;  ///< false: write it even if unchanged
    bool primed = false;             ///< target := actual written since the drive left operation enabled
    bool error_read = false;         ///< the fault's error code was read
    std::uint16_t error_code = 0;
    std::int32_t position = 0;  ///< counts
    std::int32_t velocity = 0;  ///< counts/s
  };
  enum class Io : std::uint8_t { kOk, kMissed, kLost };

  /// What answers a request: its function code; for a read (FC03, FC23) the registers and
  /// where they go; for a write (FC06, FC16) the count libmodbus returns on success.
  struct Reply {
    std::uint8_t function = 0;
    std::uint16_t registers = 0;
    std::uint16_t* into = nullptr;
    int written = 0;
  };
  /// One request of the cycle to `unit` through the shared link: `call` makes it and returns
  /// libmodbus's count. A reply to an earlier request in its place (late after a stall) does
  /// not end it: its own reply is awaited within the cycle's budget.
  template <typename Call>
  [[nodiscard]] Io request(std::uint8_t unit, const Reply& want, Call&& call) noexcept;
  /// Reads replies until one answers this request (unit, function, size; on TCP the
  /// transaction id) or the cycle's budget is spent; its registers land in `want.into`.
  [[nodiscard]] bool await_reply(std::uint8_t unit, const Reply& want) noexcept;
  /// The statusword, position and velocity out of the receive buffer.
  void take_span(Drive& d) noexcept;
  [[nodiscard]] Io write_controlword(Drive& d, std::uint16_t cw) noexcept;
  [[nodiscard]] Io write_targets(Drive& d, std::int32_t position, std::int32_t velocity, bool and_read) noexcept;
  [[nodiscard]] Io read_span(Drive& d) noexcept;
  [[nodiscard]] Io read_error(Drive& d) noexcept;
  [[nodiscard]] Io reset_fault(Drive& d) noexcept;
  [[nodiscard]] Io cycle(std::size_t i, DeviceTime t, const DeviceCommand& c, bool enable) noexcept;
  /// Reads `into.size()` consecutive registers from `address` in one request (configure and
  /// probe: retried, errors worded for the user).
  [[nodiscard]] Expected<bool> read_registers(std::uint8_t unit, std::uint16_t address, std::span<std::uint16_t> into,
                                              const char* name, const char* axis);
  [[nodiscard]] Expected<std::uint16_t> read_one(std::uint8_t unit, std::uint16_t address, const char* name,
                                                 const char* axis);
  [[nodiscard]] Expected<bool> write_one(std::uint8_t unit, std::uint16_t address, std::uint16_t value,
                                         const char* name, const char* axis);
  void timeouts_for_cycle() noexcept;
  /// Before each request of an exchange: the time left to the cycle's deadline, less the floor
  /// of each request still to come, so a slow reply may use what the others do not need.
  void arm() noexcept;
  void timeouts_for_contact() noexcept;
  [[nodiscard]] IoResult lost(DeviceTime t) noexcept;

  std::size_t n_ = 0;
  DeviceModel model_;
  TransportSpec transport_;
  cia402::Profile profile_;
  cia402::CycleLayout layout_;
  std::unique_ptr<detail::ModbusLink> link_;
  std::array<Drive, kMaxDeviceAxes> drives_{};
  std::chrono::microseconds request_timeout_{0};  ///< a request's floor: its time on the wire (RTU) or 1 ms
  std::chrono::microseconds byte_timeout_{0};
  std::chrono::nanoseconds budget_{0};                ///< kPeriodBudget of the period: one exchange's time
  std::chrono::steady_clock::time_point deadline_{};  ///< this exchange's end of budget
  int requests_left_ = 0;                             ///< this exchange's requests still to make (estimate)
  bool timed_out_ = false;                            ///< a sequence step timed out: latched until a reset
  FaultDetail timeout_detail_{};
  bool reset_seen_ = false;  ///< the fault-reset bit of the last command (edge detection)
  DeviceTime last_t_{0};
  std::array<std::uint16_t, codec::kMaxReadRegisters> rx_{};
  /// A raw reply while awaiting one: the largest Modbus ADU (TCP's, 260 bytes; RTU's is 256).
  std::array<std::uint8_t, 260> adu_{};
};

}  // namespace qservo::drivers

#pragma once
// A line of simulated CiA 402 servo drives (IEC 61800-7-201), one single-axis drive per axis,
// each its own Modbus unit, with its objects at the profile's holding-register addresses
// (docs/devices/cia402.md). A RegisterDevice for the shared Modbus wire,
// steppable on a simulated clock like Drive.
//
// Why AxisDynamics and not a one-axis sim::Drive per unit: Drive carries the generic map's own
// state machine, heartbeat watchdog, 50 ms target extrapolation and millidegree quantisation,
// none of which a CiA 402 drive has (CSP interpolates over one cycle, then holds the last
// target; feedback is in counts). Each unit here
// is cia402::DriveMachine (the state machine, not re-implemented) over the same AxisDynamics
// the generic device moves, with the same SimParams, so both maps have the same physics.
//
// Conventions:
//  - Objects: controlword, modes_of_operation, target_position, velocity_offset and
//    interpolation_period are read-write; statusword, error_code, modes_of_operation_display,
//    position_actual and velocity_actual read-only (a write: illegal data address). Addresses
//    inside the cycle's read span (cia402::layout) that map no object read as 0; any other
//    address is an illegal data address. 32-bit objects in the profile's word order.
//  - Served: FC03, FC04 (the same registers as FC03), FC06, FC16, FC23 (write, then read); a
//    request is checked whole before anything is written.
//  - Motion: the axis follows target_position (counts / counts_per_deg = device angle), with
//    velocity_offset (counts/s / velocity_counts_per_dps) as velocity feedforward, only in
//    operation enabled with modes_of_operation_display == 8 (CSP); writing modes_of_operation
//    sets the display. In switched on, in operation enabled in another mode, in quick stop
//    active and in fault reaction active the axis decelerates at the drive's limit and holds.
//    Shutdown and disable voltage switch the power stage off (the axis coasts). CSP
//    interpolates between the host's cyclic targets: the last target is carried along its
//    velocity offset for one interpolation period (0x60C2 when written, else the interval
//    measured between the last two target writes, at most kMaxCspInterpolation) and then
//    held, so a missed cycle holds rather than runs on; clamped to the travel range.
//  - Faults (error_code, object 0x603F, Cia402Error): the first cause is latched; the state
//    goes to fault reaction active (decelerate and hold), then to fault once the axis is at
//    rest (power stage off). A fault reset (controlword bit 7 rising) -> switch on disabled,
//    error_code 0; a cause that persists trips again.
//  - Statusword = cia402::state_bits(state), | bit 10 (target reached) in operation enabled
//    when position_actual is within one count (at least 1 mdeg) of target_position and the
//    axis is at rest, | bit 13 with a following-error fault.
//  - position_actual [counts] and velocity_actual [counts/s] are rounded and saturated to
//    int32; frozen feedback keeps them while the statusword stays live.
//  - No heartbeat watchdog: CiA 402 has none in this contract. A real drive's reaction to a
//    lost master is its object 0x6007 (abort connection option code), out of scope here.
//  - Unit 0 (RTU broadcast) executes on every drive without reply.
//  - Every per-request method is noexcept and allocation-free after create().
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/protocol/cia402.hpp"
#include "qservo/sim/axis_dynamics.hpp"
#include "qservo/sim/fault_plan.hpp"
#include "qservo/sim/register_device.hpp"
#include "qservo/sim/sim_params.hpp"

namespace qservo::sim {

/// The longest a simulated CSP drive carries a target along its velocity offset.
inline constexpr std::chrono::milliseconds kMaxCspInterpolation{50};

/// Error codes (object 0x603F) of the simulated drives, from the CiA 402 / CiA 301 tables.
enum class Cia402Error : std::uint16_t {
  kNone = 0x0000,
  kDriveFault = 0x2310,      ///< the injected drive fault: continuous over-current (device output side)
  kFollowingError = 0x8611,  ///< |demand - actual| beyond SimParams::following_error_deg
  kTravelLimit = 0xFF01,     ///< device specific: a target or position beyond the travel limit (software limit)
};
[[nodiscard]] const char* to_string(Cia402Error e) noexcept;

/// One state change of one drive, in the order they happened.
struct Cia402Transition {
  std::uint8_t unit = 0;
  std::uint8_t axis = 0;
  cia402::State from = cia402::State::kSwitchOnDisabled;
  cia402::State to = cia402::State::kSwitchOnDisabled;
  std::uint16_t error_code = 0;  ///< the drive's error code after the change
};

class Cia402Line final : public RegisterDevice {
 public:
  /// Checks the profile for the model's axes (cia402::layout) and the parameters (validate);
  /// the plan's fault_unit must be 0 or one of the profile's units.
  [[nodiscard]] static Expected<std::unique_ptr<Cia402Line>> create(const DeviceModel& model, const SimParams& params,
                                                                    const cia402::Profile& profile,
                                                                    const FaultPlan& faults = {},
                                                                    DeviceTime start = DeviceTime{0});

  // RegisterDevice
  [[nodiscard]] bool serves(std::uint8_t unit) const noexcept override { return index_of(unit).has_value(); }
  [[nodiscard]] std::optional<std::uint8_t> sole_unit() const noexcept override;
  [[nodiscard]] Answer execute(std::uint8_t unit, std::span<const std::uint8_t> pdu, DeviceTime t,
                               std::span<std::uint8_t> reply) noexcept override;
  /// Advances the dynamics and fires the plan's timed faults on the way.
  void advance(DeviceTime t) noexcept override;
  void report() override;
  [[nodiscard]] DeviceFeedback feedback() const noexcept override;

  /// Integrates whole steps up to t (no timed faults; FaultInjector's target interface).
  void advance_to(DeviceTime t) noexcept;
  /// Latches Cia402Error::kDriveFault on the drive of `unit` (0: every drive) now.
  void raise_drive_fault(std::uint8_t unit) noexcept;
  void freeze_feedback(bool frozen) noexcept { frozen_ = frozen; }

  // Inspection, by axis index (device-file order).
  [[nodiscard]] std::size_t size() const noexcept { return units_.size(); }
  [[nodiscard]] std::optional<std::size_t> index_of(std::uint8_t unit) const noexcept;
  [[nodiscard]] std::uint8_t unit_id(std::size_t axis) const noexcept { return units_[axis].cfg.unit_id; }
  [[nodiscard]] cia402::State state(std::size_t axis) const noexcept { return units_[axis].machine.state(); }
  [[nodiscard]] std::uint16_t statusword(std::size_t axis) const noexcept;
  [[nodiscard]] std::uint16_t error_code(std::size_t axis) const noexcept { return units_[axis].error_code; }
  [[nodiscard]] std::int32_t position_counts(std::size_t axis) const noexcept { return units_[axis].position_fb; }
  [[nodiscard]] const AxisDynamics& axis(std::size_t i) const noexcept { return units_[i].dyn; }
  [[nodiscard]] DeviceTime now() const noexcept { return now_; }
  /// Moves the state changes recorded since the last call into `out` (oldest first); returns
  /// how many. Changes beyond the ring's capacity (256) are counted in dropped_transitions().
  std::size_t take_transitions(std::span<Cia402Transition> out) noexcept;
  [[nodiscard]] std::size_t dropped_transitions() const noexcept { return dropped_; }

 private:
  // What a register of the profile's address range holds.
  enum class Slot : std::uint8_t {
    kNone = 0,  ///< no object, outside the read span: illegal data address
    kGap,       ///< no object, inside the read span: reads 0, not writable
    kControlword,
    kModes,
    kTargetPosition,
    kVelocityOffset,
    kInterpolationPeriod,
    kStatusword,
    kErrorCode,
    kModesDisplay,
    kPositionActual,
    kVelocityActual,
  };
  struct Cell {
    Slot slot = Slot::kNone;
    std::uint8_t word = 0;  ///< 0 or 1: the register's place in its object's word order
  };
  struct Travel {
    double min_rad = 0.0;
    double max_rad = 0.0;
    bool continuous = true;
  };
  struct Unit {
    cia402::DriveAxis cfg;
    std::string name;
    cia402::DriveMachine machine;
    AxisDynamics dyn;
    Travel travel;
    bool reaction_powered = false;  ///< the fault reaction brakes only a powered axis
    std::uint16_t error_code = 0;
    std::uint16_t modes = 0;
    std::uint16_t display = 0;
    std::int32_t target = 0;                 ///< [counts]
    std::int32_t vel_offset = 0;             ///< [counts/s]
    std::uint16_t interpolation_period = 0;  ///< [ms] as written (0x60C2:1); 0: not written
    DeviceTime target_at{-1};                ///< when the target was last written (-1: never)
    DeviceTime sync_period{0};               ///< the time between the last two target writes
    std::int32_t position_fb = 0;            ///< [counts]
    std::int32_t velocity_fb = 0;            ///< [counts/s]
  };

  Cia402Line() = default;
  [[nodiscard]] const Cell* cell(std::uint32_t address) const noexcept;
  [[nodiscard]] ModbusException check(const ModbusRequest& r) const noexcept;
  void write(Unit& u, const ModbusRequest& r) noexcept;
  [[nodiscard]] std::uint16_t read(const Unit& u, std::uint32_t address) const noexcept;
  void step(Unit& u, double dt) noexcept;
  void trip(Unit& u, Cia402Error e) noexcept;
  void change(Unit& u, cia402::State from) noexcept;
  void update_feedback(Unit& u) noexcept;
  [[nodiscard]] bool at_target(const Unit& u) const noexcept;
  [[nodiscard]] static bool powered(const Unit& u) noexcept;

  cia402::Profile profile_;
  std::vector<Unit> units_;
  std::vector<Cell> cells_;  // from first_ on
  std::uint32_t first_ = 0;
  double following_window_rad_ = 0.0;
  DeviceTime step_{};
  DeviceTime now_{};
  bool frozen_ = false;
  FaultInjector injector_;

  std::array<Cia402Transition, 256> ring_{};
  std::size_t ring_head_ = 0;
  std::size_t ring_count_ = 0;
  std::size_t dropped_ = 0;
  bool logged_frozen_ = false;
  std::size_t logged_dropped_ = 0;
};

}  // namespace qservo::sim

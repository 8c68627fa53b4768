#pragma once
// Rigs for the device conformance suite: one Device behind the port, the clock it runs on, and
// the peer on the other end of the wire (none, qservo-sim over TCP, qservo-sim on a pty with
// wire timing, or the independent pymodbus drive), with the means to kill and restart it.
#include <gtest/gtest.h>
#include <signal.h>
#include <time.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "qservo/config/device_file.hpp"
#include "qservo/device/device.hpp"
#include "qservo/drivers/modbus_device.hpp"
#include "qservo/sim/sim_device.hpp"
#include "support/child_process.hpp"
#include "support/sim_peer.hpp"
#include "support/temp_file.hpp"

namespace qservo::test {

using namespace std::chrono_literals;

enum class RigKind { kInProcess, kSimTcp, kSimRtu, kPymodbus };
inline const char* rig_name(RigKind k) {
  switch (k) {
    case RigKind::kInProcess: return "SimDevice";
    case RigKind::kSimTcp: return "QservoSimTcp";
    case RigKind::kSimRtu: return "QservoSimRtu";
    case RigKind::kPymodbus: return "Pymodbus";
  }
  return "unknown";
}

inline const std::string kPanTilt = std::string(QSERVO_CONFIG_DIR) + "/devices/pan_tilt.yaml";
inline const std::string kGimbal3 = std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3.yaml";

/// One device under test and its peer.
class Rig {
 public:
  /// `extra` goes to the peer's command line (fault flags of qservo-sim, lies of the pymodbus
  /// drive); `faults` to the in-process simulator.
  Rig(RigKind kind, std::vector<std::string> extra = {}, sim::FaultPlan faults = {}, std::string peer_device = kPanTilt)
      : kind_(kind), extra_(std::move(extra)), faults_(faults), peer_device_(std::move(peer_device)) {
    auto cfg = host::load_device_file(kPanTilt);
    if (!cfg) {
      ADD_FAILURE() << cfg.error().what();
      return;
    }
    cfg_ = *cfg;
    // A pty passes bytes through the kernel's work queue, which on these shared machines adds
    // a millisecond or two each way: at 50 Hz the RTU rig's replies keep a wide margin.
    if (kind_ == RigKind::kSimRtu) cfg_.model.rate_hz = 50.0;
    start_ = std::chrono::steady_clock::now();
    if (!start_peer()) return;
    make_device();
  }
  ~Rig() { kill_peer(SIGTERM); }

  [[nodiscard]] Device* device() { return device_.get(); }
  [[nodiscard]] const host::DeviceConfig& config() const { return cfg_; }
  [[nodiscard]] RigKind kind() const { return kind_; }
  [[nodiscard]] bool real_time() const { return kind_ != RigKind::kInProcess; }
  [[nodiscard]] std::chrono::nanoseconds period() const {
    return std::chrono::nanoseconds(static_cast<long long>(1e9 / cfg_.model.rate_hz));
  }

  /// The caller's clock: simulated for the in-process device, CLOCK_MONOTONIC otherwise.
  [[nodiscard]] DeviceTime now() const {
    if (!real_time()) return sim_now_;
    return std::chrono::duration_cast<DeviceTime>(std::chrono::steady_clock::now() - start_);
  }
  /// Waits until t (absolute deadline; a simulated clock jumps there).
  void wait_until(DeviceTime t) {
    if (!real_time()) {
      if (t > sim_now_) sim_now_ = t;
      return;
    }
    const auto target = std::chrono::duration_cast<std::chrono::nanoseconds>((start_ + t).time_since_epoch()).count();
    const timespec ts{static_cast<time_t>(target / 1000000000), static_cast<long>(target % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }

  /// Kills the peer (SIGKILL: no goodbye on the wire).
  void kill_peer(int sig = SIGKILL) {
    if (sim_) sim_->kill(sig);
    if (peer_) (void)peer_->stop(sig, 5s);
    peer_.reset();
  }
  /// Starts a new peer on the same port or link.
  bool restart_peer() { return sim_ ? sim_->start() : start_peer(); }

  [[nodiscard]] drivers::ModbusDevice* modbus() { return dynamic_cast<drivers::ModbusDevice*>(device_.get()); }
  [[nodiscard]] const std::string& peer_log() const { return sim_ ? sim_->log_path() : log_->path(); }
  [[nodiscard]] std::uint16_t port() const { return sim_ ? sim_->port() : port_; }
  [[nodiscard]] const std::string& link() const { return sim_ ? sim_->link() : no_link_; }

 private:
  bool start_peer() {
    if (kind_ == RigKind::kInProcess) return true;
    if (kind_ == RigKind::kSimTcp || kind_ == RigKind::kSimRtu) {
      sim_ = std::make_unique<SimPeer>(kind_ == RigKind::kSimTcp ? SimWire::kTcp : SimWire::kPty, peer_device_, extra_);
      return sim_->port() != 0 || kind_ == RigKind::kSimRtu;
    }
    std::vector<std::string> argv = {"/usr/bin/python3",
                                     std::string(QSERVO_TEST_SOURCE_DIR) + "/drivers/pymodbus_drive.py",
                                     "--port",
                                     std::to_string(port_),
                                     "--axes",
                                     "2",
                                     "--min-deg=-170,-90",
                                     "--max-deg=170,30",
                                     "--max-vel-dps",
                                     "60"};
    argv.insert(argv.end(), extra_.begin(), extra_.end());
    if (!log_) log_ = std::make_unique<TempFile>("", "peer.log");
    peer_ = std::make_unique<ChildProcess>(argv, log_->path());
    const auto port = wait_listening(*peer_, 20s);
    if (!port) {
      ADD_FAILURE() << "the peer did not start: " << argv[0];
      return false;
    }
    port_ = *port;
    return true;
  }

  void make_device() {
    if (kind_ == RigKind::kInProcess) {
      auto d = sim::SimDevice::create(cfg_.model, cfg_.sim, faults_);
      if (!d) {
        ADD_FAILURE() << d.error().what();
        return;
      }
      device_ = std::move(*d);
      return;
    }
    TransportSpec t = cfg_.transport;
    if (kind_ == RigKind::kSimRtu) {
      t.kind = TransportKind::kModbusRtu;
      t.device = sim_->link();
      t.baud = 115200;
    } else {
      t.kind = TransportKind::kModbusTcp;
      t.host = "127.0.0.1";
      t.port = port();
    }
    t.unit_id = 1;
    auto d = drivers::ModbusDevice::create(cfg_.model, t, cfg_.registers);
    if (!d) {
      ADD_FAILURE() << d.error().what();
      return;
    }
    device_ = std::move(*d);
  }

  RigKind kind_;
  std::vector<std::string> extra_;
  sim::FaultPlan faults_;
  std::string peer_device_;
  host::DeviceConfig cfg_;
  std::chrono::steady_clock::time_point start_;
  DeviceTime sim_now_{0};
  std::unique_ptr<SimPeer> sim_;        // qservo-sim, over TCP or a pty
  std::unique_ptr<ChildProcess> peer_;  // the pymodbus drive
  std::unique_ptr<TempFile> log_;
  std::string no_link_;  // what link() says for the pymodbus drive (TCP only)
  std::uint16_t port_ = 0;
  std::unique_ptr<Device> device_;
};

}  // namespace qservo::test

#pragma once
// qservo-sim as a real child process: Modbus TCP (or MAVLink over UDP) on loopback, or Modbus
// RTU (or a serial byte protocol) on a new pseudo-terminal, killed and restarted on the same
// port or link like a drive that is power-cycled. Its log (stderr) goes to a file the test can
// read.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "support/child_process.hpp"
#include "support/temp_file.hpp"

namespace qservo::test {

/// Waits for a server's "listening on" line; the loopback TCP port it names, or 0 (a pty
/// line names none). Nothing when the server did not start within `timeout`.
inline std::optional<std::uint16_t> wait_listening(ChildProcess& server, std::chrono::milliseconds timeout) {
  const auto line = server.wait_for("listening on", timeout);
  if (!line) return std::nullopt;
  std::smatch m;
  if (std::regex_search(*line, m, std::regex("127\\.0\\.0\\.1:([0-9]+)")))
    return static_cast<std::uint16_t>(std::stoi(m[1]));
  return std::uint16_t{0};
}

/// kUdp: the device file's transport is MAVLink over UDP (`--listen udp:...`).
enum class SimWire { kTcp, kPty, kUdp };

class SimPeer {
 public:
  /// Starts qservo-sim for `device_file` (a path); `extra` goes to its command line (fault
  /// flags; `--baud N` there replaces the pty's default 115200). On TCP or UDP it picks a free
  /// port the first time and keeps it across restarts.
  SimPeer(SimWire wire, std::string device_file, std::vector<std::string> extra = {})
      : wire_(wire), device_file_(std::move(device_file)), extra_(std::move(extra)), log_("", "sim.log") {
    if (wire_ == SimWire::kPty) link_ = log_.dir() + "/ttyQSERVO";
    start();
  }
  ~SimPeer() { kill(SIGTERM); }
  SimPeer(const SimPeer&) = delete;
  SimPeer& operator=(const SimPeer&) = delete;

  /// Starts a new simulator on the same port or link (after kill()).
  bool start() {
    std::vector<std::string> argv = {QSERVO_SIM, "--device", device_file_};
    const bool baud_given = std::find(extra_.begin(), extra_.end(), "--baud") != extra_.end();
    if (wire_ == SimWire::kTcp)
      argv.insert(argv.end(), {"--listen", "tcp:127.0.0.1:" + std::to_string(port_)});
    else if (wire_ == SimWire::kUdp)
      argv.insert(argv.end(), {"--listen", "udp:127.0.0.1:" + std::to_string(port_)});
    else if (baud_given)
      argv.insert(argv.end(), {"--pty", link_});
    else
      argv.insert(argv.end(), {"--pty", link_, "--baud", "115200"});
    argv.insert(argv.end(), extra_.begin(), extra_.end());
    process_ = std::make_unique<ChildProcess>(argv, log_.path());
    const auto port = wait_listening(*process_, std::chrono::seconds(20));
    if (!port) {
      ADD_FAILURE() << "qservo-sim did not start; its log: " << log_.path();
      return false;
    }
    if (wire_ != SimWire::kPty) port_ = *port;
    return true;
  }
  /// Stops the simulator (SIGKILL: no goodbye on the wire).
  void kill(int sig = SIGKILL) {
    if (process_) (void)process_->stop(sig, std::chrono::seconds(5));
    process_.reset();
  }

  [[nodiscard]] std::uint16_t port() const { return port_; }
  [[nodiscard]] const std::string& link() const { return link_; }
  [[nodiscard]] const std::string& log_path() const { return log_.path(); }

 private:
  SimWire wire_;
  std::string device_file_;
  std::vector<std::string> extra_;
  TempFile log_;
  std::string link_;
  std::uint16_t port_ = 0;
  std::unique_ptr<ChildProcess> process_;
};

}  // namespace qservo::test

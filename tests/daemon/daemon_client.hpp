#pragma once
// A control-socket client for tests: raw lines in, JSON lines out, over a real Unix socket.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "support/line_reader.hpp"

namespace qservo::test {

class SocketClient {
 public:
  /// Connects, retrying up to `timeout` (the daemon may still be starting).
  explicit SocketClient(const std::string& path, std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, path.data(), std::min(path.size(), sizeof a.sun_path - 1));
    while (std::chrono::steady_clock::now() < deadline) {
      fd_ = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
      if (connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) {
        lines_.reset(fd_);
        return;
      }
      close(fd_);
      fd_ = -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  ~SocketClient() {
    if (fd_ >= 0) close(fd_);
  }
  SocketClient(const SocketClient&) = delete;
  SocketClient& operator=(const SocketClient&) = delete;

  [[nodiscard]] bool connected() const { return fd_ >= 0; }
  [[nodiscard]] int fd() const { return fd_; }

  bool send_raw(const std::string& bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }

  std::optional<std::string> read_line(std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
    return lines_.read_line(timeout);
  }

  /// Sends one request line and parses the reply (a discarded json when there is none).
  nlohmann::json request(const nlohmann::json& r) { return request_raw(r.dump()); }
  nlohmann::json request_raw(const std::string& line) {
    if (!send_raw(line + "\n")) return nlohmann::json::value_t::discarded;
    for (;;) {
      auto reply = read_line();
      if (!reply) return nlohmann::json::value_t::discarded;
      auto j = nlohmann::json::parse(*reply, nullptr, false);
      // Telemetry of an earlier subscribe may interleave; replies are the lines without "event".
      if (j.is_object() && j.contains("event")) continue;
      return j;
    }
  }

 private:
  int fd_ = -1;
  LineReader lines_;
};

}  // namespace qservo::test

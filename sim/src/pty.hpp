#pragma once
// The pseudo-terminal both simulated servers put their devices on (ModbusServer for RTU,
// ByteServer for the byte protocols): created raw, reached through a symlink, hung up on
// request like a pulled cable. Internal to sim/.
//
// Conventions:
//  - The server holds the slave side open as well, so the master never sees a hang-up between
//    clients (a host that closes and reopens LINK finds the same line).
//  - LINK is a symlink to the slave (/dev/pts/N): a stale symlink is replaced atomically,
//    anything else at that path is refused; the link is removed on destruction if it still
//    points to this pty.
#include <cstddef>
#include <cstdint>
#include <string>

#include "qservo/base/expected.hpp"

namespace qservo::sim::detail {

/// strerror(errno), for messages.
[[nodiscard]] std::string errno_text();
/// Closes fd if open and marks it closed.
void close_fd(int& fd);
/// Writes all n bytes (a socket with MSG_NOSIGNAL, anything else with write); false on error.
[[nodiscard]] bool write_all(int fd, const std::uint8_t* data, std::size_t n);

struct Pty {
  int master = -1;
  int slave = -1;  // held open so the master never sees a hang-up between clients
  std::string name;
};

/// A raw pseudo-terminal (no echo, no line editing), both ends close-on-exec.
[[nodiscard]] Expected<Pty> open_pty();
/// Points `link` at `target` atomically (a client never sees it missing), replacing an older
/// symlink but nothing else.
[[nodiscard]] Expected<bool> point_link(const std::string& link, const std::string& target);
/// Where the symlink `link` points; empty if it is none.
[[nodiscard]] std::string link_target(const std::string& link);

/// A pty reached through LINK.
class PtyLink {
 public:
  PtyLink() = default;
  ~PtyLink();
  PtyLink(const PtyLink&) = delete;
  PtyLink& operator=(const PtyLink&) = delete;

  /// Creates the pty and points `link` at it.
  [[nodiscard]] Expected<bool> open(const std::string& link);
  /// Hangs up like a pulled cable: a client's open descriptor is dead and must reopen LINK.
  /// The fresh pty is linked before the old one closes, so a client that notices the hang-up
  /// always finds LINK pointing to the new one. Failures are logged; the old pty then stays.
  /// Returns whether a new pty replaced the old one.
  bool hang_up();

  [[nodiscard]] int master() const noexcept { return pty_.master; }
  [[nodiscard]] int slave() const noexcept { return pty_.slave; }
  /// The slave's device (/dev/pts/N).
  [[nodiscard]] const std::string& name() const noexcept { return pty_.name; }
  [[nodiscard]] const std::string& link() const noexcept { return link_; }

 private:
  Pty pty_;
  std::string link_;
};

}  // namespace qservo::sim::detail

#include "byte_link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/serial.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace qservo::drivers::detail {
namespace {

std::string why(int e) { return std::strerror(e); }

// The termios constant of a standard rate (transport.cpp's list); B0 for one termios lacks.
speed_t speed_of(std::uint32_t baud) noexcept {
  switch (baud) {
    case 300: return B300;
    case 600: return B600;
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 576000: return B576000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 1152000: return B1152000;
    case 1500000: return B1500000;
    case 2000000: return B2000000;
    case 2500000: return B2500000;
    case 3000000: return B3000000;
    case 3500000: return B3500000;
    case 4000000: return B4000000;
    default: return B0;
  }
}

// The time left until `deadline` as a timespec for ppoll (0 when it has passed), so a sub-
// millisecond wait is not rounded to poll()'s milliseconds.
timespec left_until(ByteLink::Clock::time_point deadline) noexcept {
  auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - ByteLink::Clock::now());
  if (left.count() < 0) left = std::chrono::nanoseconds(0);
  return timespec{static_cast<time_t>(left.count() / 1000000000), static_cast<long>(left.count() % 1000000000)};
}

// Waits for `events` on fd until the deadline: 1 ready, 0 deadline passed, -1 hang-up/error.
int wait_for(int fd, short events, ByteLink::Clock::time_point deadline) noexcept {
  for (;;) {
    pollfd p{fd, events, 0};
    const timespec ts = left_until(deadline);
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return -1;
    if (r == 0) return 0;
    // A hung-up tty polls readable as well as POLLHUP: the hang-up decides.
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) return -1;
    return 1;
  }
}

// How long send() waits for the kernel to take bytes before it calls the link broken: far
// above a 120 ms stall, far below anything a working port needs.
constexpr std::chrono::seconds kSendTimeout{1};

class SerialLink final : public ByteLink {
 public:
  SerialLink(int fd, std::string name, std::uint32_t baud) : fd_(fd), name_(std::move(name)), baud_(baud) {}
  ~SerialLink() override { ::close(fd_); }

  bool send(std::span<const std::uint8_t> bytes) noexcept override {
    const auto deadline = Clock::now() + kSendTimeout;
    const std::uint8_t* p = bytes.data();
    std::size_t n = bytes.size();
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w > 0) {
        p += w;
        n -= static_cast<std::size_t>(w);
        continue;
      }
      if (w < 0 && errno == EINTR) continue;
      if (w < 0 && errno == EAGAIN) {
        if (wait_for(fd_, POLLOUT, deadline) != 1) return false;
        continue;
      }
      return false;
    }
    return true;
  }

  std::ptrdiff_t receive(std::span<std::uint8_t> into, Clock::time_point deadline) noexcept override {
    for (;;) {
      const ssize_t got = ::read(fd_, into.data(), into.size());
      if (got > 0) {
        arrived_ = Clock::now();
        return got;
      }
      // In raw mode with VMIN = VTIME = 0 a tty reads 0 both when nothing is there and when it
      // hung up: poll tells them apart (POLLHUP).
      if (got < 0 && errno == EINTR) continue;
      if (got < 0 && errno != EAGAIN) return -1;  // EIO: a hung-up pty, an unplugged adapter
      const int r = wait_for(fd_, POLLIN, deadline);
      if (r == 0) return 0;
      if (r < 0) return -1;
    }
  }

  void discard_input() noexcept override { (void)tcflush(fd_, TCIFLUSH); }
  [[nodiscard]] const std::string& name() const noexcept override { return name_; }
  [[nodiscard]] double byte_time_s() const noexcept override { return 10.0 / static_cast<double>(baud_); }
  [[nodiscard]] Clock::time_point arrived() const noexcept override { return arrived_; }

 private:
  int fd_;
  std::string name_;
  std::uint32_t baud_;
  Clock::time_point arrived_{};
};

class UdpLink final : public ByteLink {
 public:
  UdpLink(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  ~UdpLink() override { ::close(fd_); }

  // A connected UDP socket reports an earlier datagram's ICMP "port unreachable" as
  // ECONNREFUSED on a later call: the device is not there (yet), which on a connectionless
  // wire is silence, not a broken link, so it is neither an error here nor in receive().
  bool send(std::span<const std::uint8_t> bytes) noexcept override {
    for (int attempt = 0; attempt < 2; ++attempt) {
      const ssize_t w = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (w == static_cast<ssize_t>(bytes.size())) return true;
      if (w < 0 && (errno == ECONNREFUSED || errno == EINTR)) continue;
      if (w < 0 && (errno == EAGAIN || errno == ENOBUFS)) return true;  // lost, as a datagram may be
      return false;
    }
    return true;
  }

  std::ptrdiff_t receive(std::span<std::uint8_t> into, Clock::time_point deadline) noexcept override {
    for (;;) {
      const ssize_t got = receive_stamped(into);
      if (got >= 0) return got;
      if (errno == EINTR || errno == ECONNREFUSED) continue;
      if (errno != EAGAIN) return -1;
      const int r = wait_for(fd_, POLLIN, deadline);
      if (r == 0) return 0;
      if (r < 0) {
        // POLLERR: the pending ICMP error; the next recv() takes it (ECONNREFUSED) and waits on.
        int err = 0;
        socklen_t len = sizeof err;
        if (::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err == ECONNREFUSED) continue;
        return -1;
      }
    }
  }

  void discard_input() noexcept override {
    std::uint8_t sink[64];
    for (int i = 0; i < 1024; ++i) {  // bounded: a flood cannot hold the cycle here
      const ssize_t got = ::recv(fd_, sink, sizeof sink, MSG_DONTWAIT);
      if (got < 0 && errno != ECONNREFUSED && errno != EINTR) break;
    }
  }
  [[nodiscard]] const std::string& name() const noexcept override { return name_; }
  [[nodiscard]] double byte_time_s() const noexcept override { return 0.0; }
  [[nodiscard]] Clock::time_point arrived() const noexcept override { return arrived_; }

 private:
  // One datagram without waiting, and when the kernel received it: SO_TIMESTAMPNS stamps it on
  // CLOCK_REALTIME, taken to the steady clock through the two clocks' present difference (a
  // step of the wall clock between the two readings would show as one odd stamp). Without a
  // stamp, the time of the read.
  ssize_t receive_stamped(std::span<std::uint8_t> into) noexcept {
    iovec iov{into.data(), into.size()};
    alignas(cmsghdr) std::uint8_t control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t got = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (got < 0) return got;
    const Clock::time_point read_at = Clock::now();
    arrived_ = read_at;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
      timespec stamp{}, wall{};
      std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
      if (::clock_gettime(CLOCK_REALTIME, &wall) != 0) break;
      const auto waited =
          std::chrono::seconds(wall.tv_sec - stamp.tv_sec) + std::chrono::nanoseconds(wall.tv_nsec - stamp.tv_nsec);
      if (waited >= std::chrono::nanoseconds(0) && waited < std::chrono::seconds(1))
        arrived_ = read_at - std::chrono::duration_cast<Clock::duration>(waited);
      break;
    }
    return got;
  }

  int fd_;
  std::string name_;
  Clock::time_point arrived_{};
};

Error unreachable(std::string message, std::string field = "") {
  return Error{std::move(message), std::move(field), ErrorKind::kUnreachable};
}

Expected<std::unique_ptr<ByteLink>> open_serial(const TransportSpec& t) {
  const speed_t speed = speed_of(t.baud);
  if (speed == B0) return fail_at("baud", std::to_string(t.baud) + " is not a standard serial rate");
  const std::string name = t.device + " " + std::to_string(t.baud) + " 8N1";
  const int fd = ::open(t.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == EBUSY) return unreachable("cannot open " + t.device + ": in use by another process (" + why(e) + ")");
    return unreachable("cannot open " + t.device + ": " + why(e));
  }
  const auto refuse = [fd](Error e) {
    ::close(fd);
    return e;
  };
  // TIOCEXCL keeps out other openers except root; the advisory lock also keeps out a second
  // qservo (and lock-aware tools such as picocom) whoever runs them (as modbus_link.cpp does).
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    return refuse(unreachable("cannot open " + t.device + ": in use by another process (" + why(e) + ")"));
  }
  if (ioctl(fd, TIOCEXCL) != 0) {
    const int e = errno;
    return refuse(unreachable("cannot open " + t.device + " exclusively: " + why(e)));
  }
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    const int e = errno;
    return refuse(unreachable("cannot configure " + t.device + " (not a serial port?): " + why(e)));
  }
  cfmakeraw(&tio);  // no echo, no line editing, 8 data bits, no parity: bytes pass untouched
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS | CSIZE);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (cfsetispeed(&tio, speed) != 0 || cfsetospeed(&tio, speed) != 0 || tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int e = errno;
    return refuse(unreachable("cannot set " + name + " on " + t.device + ": " + why(e)));
  }
  if (t.rs485) {
    serial_rs485 rs{};
    rs.flags = SER_RS485_ENABLED | SER_RS485_RTS_ON_SEND;
    if (ioctl(fd, TIOCSRS485, &rs) != 0) {
      const int e = errno;
      return refuse(Error{"cannot put " + t.device + " in RS-485 mode (" + why(e) +
                              "); use an adapter whose driver supports TIOCSRS485, or rs485: false for one that "
                              "switches itself",
                          "transport.rs485", ErrorKind::kInvalid});
    }
  }
  // Whatever arrived before we opened (a stream from the device, a previous host's replies)
  // answers nobody.
  (void)tcflush(fd, TCIOFLUSH);
  return std::unique_ptr<ByteLink>(new SerialLink(fd, name, t.baud));
}

Expected<std::unique_ptr<ByteLink>> open_udp(const TransportSpec& t) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(t.port);
  // "localhost" is the loopback address by definition (RFC 6761): taken as such here, so that a
  // machine without an /etc/hosts (a minimal container) still reaches a simulator on it.
  const std::string host = t.host == "localhost" ? std::string("127.0.0.1") : t.host;
  if (inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    addrinfo hints{};
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo* res = nullptr;
    const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
    if (rc != 0 || res == nullptr)
      return fail_at("host", "cannot resolve '" + t.host + "': " + gai_strerror(rc), ErrorKind::kUnreachable);
    addr.sin_addr = reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr;
    freeaddrinfo(res);
  }
  char text[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &addr.sin_addr, text, sizeof text);
  const std::string name = std::string("udp ") + text + ":" + std::to_string(t.port);
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return unreachable("cannot create a UDP socket: " + why(errno));
  // The kernel's receive time of each datagram (arrived()); a kernel without it leaves the read
  // time, so failure here is not an error.
  const int on = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd);
    return unreachable("cannot connect to " + name + ": " + why(e));
  }
  return std::unique_ptr<ByteLink>(new UdpLink(fd, name));
}

}  // namespace

Expected<std::unique_ptr<ByteLink>> ByteLink::open(const TransportSpec& transport) {
  if (transport.udp) return open_udp(transport);
  if (transport.device.empty()) return fail_at("device", "a serial device path is required");
  return open_serial(transport);
}

}  // namespace qservo::drivers::detail

#include "qservo/sim/byte_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "pty.hpp"
#include "qservo/sim/wire_timing.hpp"

namespace qservo::sim {
namespace {

using Clock = std::chrono::steady_clock;  // CLOCK_MONOTONIC in libstdc++
using detail::close_fd;
using detail::errno_text;
constexpr std::chrono::milliseconds kDynamicsPeriod{1};
constexpr std::chrono::milliseconds kPollSlice{20};
// What "close" does on UDP, which has no connection to drop: the traffic of this long is lost.
constexpr std::chrono::seconds kUdpCloseSilence{1};
// Bytes the host has not read from the pty beyond this are dropped before the next frame: a
// host that is not reading (or not there) loses them, as from a real UART's buffer, instead of
// the kernel's queue filling up and a stale stream greeting the next host.
constexpr int kPtyUnreadLimit = 3072;
// The corruption fault flips these bits of a frame's last byte (its checksum in every
// protocol served here), so the frame is whole but fails its check.
constexpr std::uint8_t kCorruptMask = 0xA5;

timespec to_timespec(std::chrono::nanoseconds d) {
  if (d.count() < 0) d = std::chrono::nanoseconds(0);
  return timespec{static_cast<time_t>(d.count() / 1000000000), static_cast<long>(d.count() % 1000000000)};
}

// One wire: where bytes come from and go to. The backend table of the server, so the exchange
// below has no branch per wire.
class Backend {
 public:
  virtual ~Backend() = default;
  virtual Expected<bool> open(const ByteServerOptions& opt) = 0;
  [[nodiscard]] virtual std::string name() const = 0;
  /// The descriptor to poll for input.
  [[nodiscard]] virtual int fd() const noexcept = 0;
  /// Reads what arrived: >0 bytes, 0 nothing (or not for us), <0 nothing now (hang-up, error).
  virtual std::ptrdiff_t read(std::span<std::uint8_t> into, DeviceTime now) = 0;
  /// Sends one frame; false when it could not be delivered.
  virtual bool send(std::span<const std::uint8_t> frame, DeviceTime now) = 0;
  /// The "close" fault.
  virtual void close_fault(DeviceTime now) = 0;
};

class PtyBackend final : public Backend {
 public:
  Expected<bool> open(const ByteServerOptions& opt) override {
    if (auto ok = pty_.open(opt.link); !ok) return ok.error();
    return nonblocking();
  }
  [[nodiscard]] std::string name() const override { return "pty:" + pty_.link(); }
  [[nodiscard]] const std::string& pty_name() const noexcept { return pty_.name(); }
  [[nodiscard]] int fd() const noexcept override { return pty_.master(); }
  std::ptrdiff_t read(std::span<std::uint8_t> into, DeviceTime) override {
    const ssize_t got = ::read(pty_.master(), into.data(), into.size());
    if (got < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    return got;
  }
  bool send(std::span<const std::uint8_t> frame, DeviceTime) override {
    int unread = 0;
    if (ioctl(pty_.slave(), FIONREAD, &unread) == 0 && unread > kPtyUnreadLimit) {
      spdlog::debug("the host left {} bytes unread: dropped", unread);
      tcflush(pty_.slave(), TCIFLUSH);
    }
    // Non-blocking: a full queue loses the frame (nobody reads) rather than stalling the wire.
    const std::uint8_t* p = frame.data();
    std::size_t n = frame.size();
    while (n > 0) {
      const ssize_t w = ::write(pty_.master(), p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) return false;
      p += w;
      n -= static_cast<std::size_t>(w);
    }
    return true;
  }
  void close_fault(DeviceTime) override {
    spdlog::warn("fault injection: hanging up the pty; {} now points to a new one", pty_.link());
    if (pty_.hang_up()) (void)nonblocking();
  }

 private:
  Expected<bool> nonblocking() {
    const int flags = fcntl(pty_.master(), F_GETFL);
    if (flags < 0 || fcntl(pty_.master(), F_SETFL, flags | O_NONBLOCK) != 0)
      return fail("cannot make the pty non-blocking: " + errno_text());
    return true;
  }
  detail::PtyLink pty_;
};

class UdpBackend final : public Backend {
 public:
  ~UdpBackend() override { close_fd(fd_); }
  Expected<bool> open(const ByteServerOptions& opt) override {
    host_ = opt.host;
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(opt.port);
    if (inet_pton(AF_INET, opt.host.c_str(), &addr.sin_addr) != 1)
      return fail("cannot listen on " + opt.host + ": not an IPv4 address");
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd_ < 0) return fail("cannot create a socket: " + errno_text());
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0)
      return fail("cannot listen on udp:" + opt.host + ":" + std::to_string(opt.port) + ": " + errno_text());
    sockaddr_in bound{};
    socklen_t len = sizeof bound;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
    port_ = ntohs(bound.sin_port);
    return true;
  }
  [[nodiscard]] std::string name() const override { return "udp:" + host_ + ":" + std::to_string(port_); }
  [[nodiscard]] std::uint16_t port() const noexcept { return port_; }
  [[nodiscard]] int fd() const noexcept override { return fd_; }
  std::ptrdiff_t read(std::span<std::uint8_t> into, DeviceTime now) override {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t got = ::recvfrom(fd_, into.data(), into.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (got < 0) return 0;  // nothing, or an ICMP error from a peer that went away: no connection to lose
    if (now < muted_until_) return 0;
    if (!has_peer_ || from.sin_addr.s_addr != peer_.sin_addr.s_addr || from.sin_port != peer_.sin_port) {
      char text[INET_ADDRSTRLEN] = {};
      inet_ntop(AF_INET, &from.sin_addr, text, sizeof text);
      spdlog::info("peer {}:{}", text, ntohs(from.sin_port));
    }
    peer_ = from;
    has_peer_ = true;
    return got;
  }
  bool send(std::span<const std::uint8_t> frame, DeviceTime now) override {
    if (!has_peer_ || now < muted_until_) return true;  // nobody to send to yet: not an error
    const ssize_t w = ::sendto(fd_, frame.data(), frame.size(), MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&peer_),
                               sizeof peer_);
    return w == static_cast<ssize_t>(frame.size());
  }
  void close_fault(DeviceTime now) override {
    spdlog::warn("fault injection: discarding {} s of UDP traffic", kUdpCloseSilence.count());
    muted_until_ = now + kUdpCloseSilence;
  }

 private:
  std::string host_;
  int fd_ = -1;
  std::uint16_t port_ = 0;
  sockaddr_in peer_{};
  bool has_peer_ = false;
  DeviceTime muted_until_{0};
};

// A frame waiting for its time on the wire.
struct Outgoing {
  DeviceTime due{};
  std::vector<std::uint8_t> bytes;
  bool corrupted = false;
};
// Bytes from the host waiting until the line has carried them.
struct Incoming {
  DeviceTime due{};
  std::vector<std::uint8_t> bytes;
};

}  // namespace

struct ByteServer::Impl {
  ByteServerOptions opt;
  std::unique_ptr<ByteDevice> device;
  std::unique_ptr<Backend> backend;
  PtyBackend* pty = nullptr;
  UdpBackend* udp = nullptr;
  // Guards everything below it: the device, the wire's dice, the line and both queues.
  mutable std::mutex mutex;
  FaultInjector reply_faults;  // the wire's dice and timed wire faults; the device has its own
  WireLine line;
  Clock::time_point start = Clock::now();
  bool told_silent = false;
  std::deque<Outgoing> outgoing;
  std::deque<Incoming> incoming;
  ByteReplies replies;
  int wake_fd = -1;  // an eventfd: the dynamics thread wakes the I/O thread for a new frame

  ~Impl() { close_fd(wake_fd); }

  [[nodiscard]] DeviceTime now() const { return std::chrono::duration_cast<DeviceTime>(Clock::now() - start); }

  // Under the lock. False once the device no longer answers (the stop-answering fault).
  bool answering(DeviceTime t) {
    if (reply_faults.answering(t)) return true;
    if (!told_silent) spdlog::warn("fault injection: no longer answering");
    told_silent = true;
    return false;
  }

  // Under the lock: puts what the device emitted on the line, with the reply faults, and
  // clears `replies`. Returns whether anything was queued.
  bool schedule(DeviceTime t) {
    bool queued = false;
    const bool speaking = answering(t);
    for (std::size_t i = 0; i < replies.count() && speaking; ++i) {
      const auto frame = replies.frame(i);
      const bool drop = reply_faults.drop_reply();  // both dice every frame: a seed replays exactly
      const bool corrupt = reply_faults.corrupt_reply();
      if (frame.empty()) continue;
      if (drop) {
        spdlog::info("fault injection: dropped a {}-byte frame", frame.size());
        continue;
      }
      Outgoing o;
      o.bytes.assign(frame.begin(), frame.end());
      if (corrupt) {
        o.bytes.back() ^= kCorruptMask;
        o.corrupted = true;
      }
      const DeviceTime departs = t + std::chrono::duration_cast<DeviceTime>(reply_faults.reply_delay());
      o.due = line.reply_arrives_at(std::max(departs, line.free_at()), o.bytes.size());
      line.frame_ended(o.due);
      outgoing.push_back(std::move(o));
      queued = true;
    }
    replies.clear();
    return queued;
  }

  void wake() const {
    const std::uint64_t one = 1;
    (void)!::write(wake_fd, &one, sizeof one);
  }

  void dynamics(const std::atomic<bool>& stop) {
    DeviceTime next = now();
    while (!stop.load()) {
      next += kDynamicsPeriod;
      const auto target = std::chrono::duration_cast<std::chrono::nanoseconds>((start + next).time_since_epoch());
      const timespec ts = to_timespec(target);
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      bool queued = false;
      {
        // Logged under the lock: a stderr line costs microseconds, and the device's record of
        // what changed must not move while it is read.
        std::lock_guard lock(mutex);
        const DeviceTime t = now();
        device->advance(t, replies);
        device->report();
        queued = schedule(t);
      }
      if (queued) wake();
      if (next < now() - std::chrono::seconds(1)) next = now();  // after a long stall, do not race to catch up
    }
  }

  // Hands the device the bytes the line has carried by now and sends the frames due by now.
  void deliver() {
    for (;;) {
      std::lock_guard lock(mutex);
      const DeviceTime t = now();
      if (incoming.empty() || incoming.front().due > t) break;
      const Incoming in = std::move(incoming.front());
      incoming.pop_front();
      if (!answering(t)) continue;  // nothing is executed
      device->receive(t, in.bytes, replies);
      (void)schedule(t);
    }
    for (;;) {
      Outgoing o;
      {
        std::lock_guard lock(mutex);
        if (outgoing.empty() || outgoing.front().due > now()) break;
        o = std::move(outgoing.front());
        outgoing.pop_front();
      }
      if (!backend->send(o.bytes, now())) {
        spdlog::debug("frame not delivered: {}", errno_text());
      } else if (o.corrupted) {
        // The record a test checks the host against: which frame went out broken.
        spdlog::info("fault injection: corrupted the checksum of a {}-byte frame", o.bytes.size());
      }
    }
  }

  // How long the I/O thread may wait for input before something is due.
  [[nodiscard]] std::chrono::nanoseconds wait_budget() const {
    std::lock_guard lock(mutex);
    DeviceTime next = now() + kPollSlice;
    if (!incoming.empty()) next = std::min(next, incoming.front().due);
    if (!outgoing.empty()) next = std::min(next, outgoing.front().due);
    return std::max(std::chrono::nanoseconds(0), std::chrono::duration_cast<std::chrono::nanoseconds>(next - now()));
  }

  void io(const std::atomic<bool>& stop) {
    std::array<std::uint8_t, 4096> buf{};
    while (!stop.load()) {
      {
        std::lock_guard lock(mutex);
        if (reply_faults.take_close(now())) {
          backend->close_fault(now());
          outgoing.clear();  // what was on its way is lost with the line
          incoming.clear();
        }
      }
      std::array<pollfd, 2> fds{pollfd{backend->fd(), POLLIN, 0}, pollfd{wake_fd, POLLIN, 0}};
      const timespec ts = to_timespec(wait_budget());
      const int ready = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
      if (ready > 0 && (fds[1].revents & POLLIN)) {
        std::uint64_t n = 0;
        (void)!::read(wake_fd, &n, sizeof n);
      }
      if (ready > 0 && (fds[0].revents & (POLLHUP | POLLERR)) && !(fds[0].revents & POLLIN)) {
        std::this_thread::sleep_for(kPollSlice);  // POLLHUP without data: nobody there
      } else if (ready > 0 && (fds[0].revents & POLLIN)) {
        const DeviceTime arrived = now();
        const std::ptrdiff_t got = backend->read(buf, arrived);
        if (got > 0) {
          std::lock_guard lock(mutex);
          if (answering(arrived)) {
            Incoming in;
            in.bytes.assign(buf.begin(), buf.begin() + got);
            // The bytes have arrived when the line has carried them; a pty moves them at once.
            in.due = line.request_executes_at(arrived, in.bytes.size());
            line.frame_ended(in.due);
            incoming.push_back(std::move(in));
          }
        }
      }
      deliver();
    }
  }
};

ByteServer::ByteServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ByteServer::~ByteServer() = default;

Expected<std::unique_ptr<ByteServer>> ByteServer::create(std::unique_ptr<ByteDevice> device,
                                                         const ByteServerOptions& options) {
  if (!device) return fail("no device to serve");
  auto f = validate(options.faults);
  if (!f) return f.error();
  if (options.wire == ByteWire::kPty && options.link.empty()) return fail("a pty needs a LINK path");
  if (options.wire == ByteWire::kPty && options.baud == 0) return fail("baud must be positive");
  auto impl = std::make_unique<Impl>();
  impl->opt = options;
  impl->device = std::move(device);
  impl->reply_faults = FaultInjector(*f);
  impl->wake_fd = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (impl->wake_fd < 0) return fail("cannot create an eventfd: " + errno_text());
  if (options.wire == ByteWire::kUdp) {
    auto b = std::make_unique<UdpBackend>();
    impl->udp = b.get();
    impl->backend = std::move(b);
  } else {
    auto b = std::make_unique<PtyBackend>();
    impl->pty = b.get();
    impl->backend = std::move(b);
    // 8N1, no silences: the byte protocols frame themselves.
    impl->line = WireLine(codec::CharFormat{options.baud, 'N', 8, 1}, options.wire_timing, false);
  }
  if (auto ok = impl->backend->open(options); !ok) return ok.error();
  return std::unique_ptr<ByteServer>(new ByteServer(std::move(impl)));
}

std::string ByteServer::endpoint() const { return impl_->backend->name(); }
std::string ByteServer::pty_name() const { return impl_->pty ? impl_->pty->pty_name() : std::string(); }
std::uint16_t ByteServer::port() const { return impl_->udp ? impl_->udp->port() : 0; }

DeviceFeedback ByteServer::feedback() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->device->feedback();
}

void ByteServer::serve(const std::atomic<bool>& stop) {
  Impl& c = *impl_;
  {
    std::lock_guard lock(c.mutex);
    c.start = Clock::now();
  }
  spdlog::info("serving a {} on {}", c.device->describe(), c.backend->name());
  if (c.pty) spdlog::info("wire timing {} at {} 8N1", c.line.enabled() ? "on" : "off", c.opt.baud);
  std::thread dynamics([&] { c.dynamics(stop); });
  c.io(stop);
  dynamics.join();
}

}  // namespace qservo::sim

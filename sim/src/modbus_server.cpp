#include "qservo/sim/modbus_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pty.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "pty.hpp"
#include "qservo/sim/cia402_line.hpp"
#include "qservo/sim/generic_device.hpp"
#include "qservo/sim/modbus_request.hpp"
#include "qservo/sim/wire_timing.hpp"

namespace qservo::sim {
namespace {

using Clock = std::chrono::steady_clock;  // CLOCK_MONOTONIC in libstdc++
constexpr std::uint8_t kTcpNoUnit = 0xFF;
constexpr std::chrono::milliseconds kDynamicsPeriod{1};
constexpr std::chrono::milliseconds kPollSlice{20};
// A TCP request still incomplete this long after its first byte is dropped with its connection
// (as libmodbus's byte timeout did before): well above the machine's 120 ms stalls.
constexpr std::chrono::milliseconds kFrameTimeout{500};

using detail::close_fd;
using detail::errno_text;
using detail::write_all;

DeviceTime seconds(double s) { return DeviceTime(static_cast<DeviceTime::rep>(s * 1e9 + 0.5)); }

// A plain IPv4 listening socket (SO_REUSEADDR, so a restarted simulator gets its port back).
Expected<int> listen_tcp(const std::string& host, std::uint16_t port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  if (inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1)
    return fail("cannot listen on " + host + ": not an IPv4 address");
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return fail("cannot create a socket: " + errno_text());
  const int one = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 1) != 0) {
    const std::string why = errno_text();
    ::close(fd);
    return fail("cannot listen on " + host + ":" + std::to_string(port) + ": " + why);
  }
  return fd;
}

std::string format_text(const codec::CharFormat& f) {
  return std::to_string(f.baud) + " " + std::to_string(f.data_bits) + std::string(1, f.parity) +
         std::to_string(f.stop_bits);
}

}  // namespace

// A request as the wire delivered it, with what the wire itself decided.
struct Incoming {
  std::uint8_t unit = 0;              // the unit the device executes it for (0: broadcast)
  std::span<const std::uint8_t> pdu;  // function code onwards
  std::size_t wire_bytes = 0;         // the whole ADU, for the wire timing
  std::uint16_t transaction = 0;      // TCP: echoed in the reply's MBAP header
  DeviceTime arrived{};
  ModbusException refuse = ModbusException::kNone;  // the wire's own answer (TCP: unknown unit)
};

struct Core;

// One wire: how requests are framed and replies wrapped. The backend table of the server, so
// the exchange below has no branch per wire.
class Endpoint {
 public:
  virtual ~Endpoint() = default;
  virtual Expected<bool> open(const ServerOptions& opt) = 0;
  virtual void serve(Core& core, const std::atomic<bool>& stop) = 0;
  [[nodiscard]] virtual std::string name() const = 0;
  /// The reply ADU around `pdu`; returns its size.
  virtual std::size_t wrap(const Incoming& in, std::span<const std::uint8_t> pdu, std::span<std::uint8_t> out) = 0;
  /// Whether replies carry a CRC (the corruption fault needs one).
  [[nodiscard]] virtual bool has_crc() const noexcept = 0;
  /// Sends a reply; false when it could not be delivered.
  virtual bool send(const std::uint8_t* data, std::size_t n) = 0;
};

// What every wire shares: the device under its lock, the clock, the wire timing and the reply
// faults.
struct Core {
  ServerOptions opt;
  std::unique_ptr<RegisterDevice> device;
  mutable std::mutex mutex;    // guards device
  FaultInjector reply_faults;  // the wire's dice and timed wire faults; the device has its own
  WireLine line;
  Clock::time_point start = Clock::now();
  bool told_silent = false;
  std::array<std::uint8_t, kMaxPduBytes> pdu_out{};
  std::array<std::uint8_t, kMaxTcpAduBytes + 16> adu_out{};

  [[nodiscard]] DeviceTime now() const { return std::chrono::duration_cast<DeviceTime>(Clock::now() - start); }

  // Sleeps until t on CLOCK_MONOTONIC in slices, so a stop request is seen within a slice.
  bool sleep_until(DeviceTime t, const std::atomic<bool>& stop) const {
    for (;;) {
      if (stop.load()) return false;
      const DeviceTime left = t - now();
      if (left.count() <= 0) return true;
      const auto target = std::chrono::duration_cast<std::chrono::nanoseconds>(
          (start + std::min<DeviceTime>(t, now() + std::chrono::milliseconds(50))).time_since_epoch());
      timespec ts{static_cast<time_t>(target.count() / 1000000000), static_cast<long>(target.count() % 1000000000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    }
  }

  void exchange(const Incoming& in, Endpoint& ep, const std::atomic<bool>& stop) {
    if (!reply_faults.answering(in.arrived)) {
      if (!told_silent) spdlog::warn("fault injection: no longer answering requests");
      told_silent = true;
      return;
    }
    const DeviceTime exec = line.request_executes_at(in.arrived, in.wire_bytes);
    if (!sleep_until(exec, stop)) return;
    Answer a;
    bool drop = false;
    bool corrupt = false;
    std::optional<std::uint16_t> heartbeat;
    {
      std::lock_guard lock(mutex);
      const DeviceTime t = now();
      if (in.refuse != ModbusException::kNone) {
        device->advance(t);
        const std::uint8_t fc = in.pdu.empty() ? 0 : in.pdu[0];
        a = Answer{AnswerKind::kReply, render_exception(fc, in.refuse, pdu_out), in.refuse};
      } else {
        a = device->execute(in.unit, in.pdu, t, pdu_out);
      }
      drop = reply_faults.drop_reply();
      corrupt = ep.has_crc() && reply_faults.corrupt_reply();
      heartbeat = device->heartbeat();
    }
    if (a.exception != ModbusException::kNone)
      spdlog::debug("exception {} for function 0x{:02x} to unit {}", static_cast<int>(a.exception),
                    in.pdu.empty() ? 0 : in.pdu[0], in.unit);
    const std::size_t n =
        a.kind == AnswerKind::kReply ? ep.wrap(in, std::span<const std::uint8_t>(pdu_out.data(), a.size), adu_out) : 0;
    if (n == 0 || drop) {
      line.frame_ended(exec);
      return;
    }
    if (corrupt) adu_out[n - 1] ^= 0xA5;  // the CRC's high byte: the frame is intact but fails its check
    const DeviceTime departs = now() + std::chrono::duration_cast<DeviceTime>(reply_faults.reply_delay());
    const DeviceTime arrives = line.reply_arrives_at(departs, n);
    if (!sleep_until(arrives, stop)) return;
    if (!ep.send(adu_out.data(), n)) {
      spdlog::debug("reply not delivered: {}", errno_text());
    } else if (corrupt) {
      // The record a test checks the master against: which reply went out broken.
      if (heartbeat)
        spdlog::info("fault injection: corrupted the CRC of the reply to heartbeat {}", *heartbeat);
      else
        spdlog::info("fault injection: corrupted the CRC of the reply to unit {}", in.unit);
    }
    line.frame_ended(arrives);
  }

  void dynamics(const std::atomic<bool>& stop) {
    DeviceTime next = now();
    while (!stop.load()) {
      next += kDynamicsPeriod;
      const auto target = std::chrono::duration_cast<std::chrono::nanoseconds>((start + next).time_since_epoch());
      timespec ts{static_cast<time_t>(target.count() / 1000000000), static_cast<long>(target.count() % 1000000000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      {
        // Logged under the lock: a stderr line costs microseconds, and the device's record of
        // what changed must not move while it is read.
        std::lock_guard lock(mutex);
        device->advance(now());
        device->report();
      }
      if (next < now() - std::chrono::seconds(1)) next = now();  // after a long stall, do not race to catch up
    }
  }
};

// Modbus TCP, framed here (frame_tcp), not by libmodbus: libmodbus 3.1.6 sizes a request by its
// function code alone and reads neither the protocol id nor the length field, so a frame of an
// unserved function or with a wrong length left its tail in the stream to be read as the next
// request. Requests may arrive pipelined; they are answered in order.
class TcpEndpoint final : public Endpoint {
 public:
  ~TcpEndpoint() override {
    close_fd(client_fd_);
    close_fd(listen_fd_);
  }
  Expected<bool> open(const ServerOptions& opt) override {
    host_ = opt.host;
    auto fd = listen_tcp(opt.host, opt.port);
    if (!fd) return fd.error();
    listen_fd_ = *fd;
    sockaddr_in addr{};
    socklen_t len = sizeof addr;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    return true;
  }
  [[nodiscard]] std::string name() const override { return "tcp:" + host_ + ":" + std::to_string(port_); }
  [[nodiscard]] std::uint16_t port() const noexcept { return port_; }
  std::size_t wrap(const Incoming& in, std::span<const std::uint8_t> pdu, std::span<std::uint8_t> out) override {
    return wrap_tcp(in.transaction, reply_unit_, pdu, out);
  }
  [[nodiscard]] bool has_crc() const noexcept override { return false; }
  bool send(const std::uint8_t* data, std::size_t n) override { return write_all(client_fd_, data, n); }

  void serve(Core& core, const std::atomic<bool>& stop) override {
    // Room for a partial frame and a whole next read: complete frames are consumed at once.
    std::array<std::uint8_t, 2 * kMaxTcpAduBytes> in{};
    std::size_t used = 0;
    DeviceTime partial_since{};
    const auto drop_client = [&] {
      close_fd(client_fd_);
      used = 0;
    };
    while (!stop.load()) {
      if (client_fd_ >= 0 && core.reply_faults.take_close(core.now())) {
        spdlog::warn("fault injection: closing the client connection");
        drop_client();
      }
      if (client_fd_ >= 0 && used > 0 && core.now() - partial_since > kFrameTimeout) {
        spdlog::warn("a request still incomplete after {} ms: closing the connection", kFrameTimeout.count());
        drop_client();
      }
      std::array<pollfd, 2> fds{pollfd{listen_fd_, POLLIN, 0}, pollfd{client_fd_, POLLIN, 0}};
      const int ready = ::poll(fds.data(), client_fd_ >= 0 ? 2 : 1, static_cast<int>(kPollSlice.count()));
      if (ready <= 0) continue;
      if (fds[0].revents & POLLIN) {
        const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (fd >= 0) {
          // Replies go out at once, as a drive's do: with Nagle's algorithm a reply written
          // while the previous one is unacknowledged waits for the master's delayed ACK,
          // which comes only with its next request, and the stream stays one reply behind.
          const int one = 1;
          (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
          if (client_fd_ >= 0) spdlog::info("new client replaces the previous connection");
          drop_client();
          client_fd_ = fd;
          spdlog::info("client connected");
        }
        continue;
      }
      if (client_fd_ < 0 || !(fds[1].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const DeviceTime arrived = core.now();
      const ssize_t got = ::recv(client_fd_, in.data() + used, in.size() - used, 0);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        spdlog::info("client disconnected ({})", got == 0 ? "closed by the peer" : errno_text());
        drop_client();
        continue;
      }
      if (used == 0) partial_since = arrived;
      used += static_cast<std::size_t>(got);
      while (client_fd_ >= 0 && used > 0) {
        const TcpFrame f = frame_tcp(std::span<const std::uint8_t>(in.data(), used));
        if (f.status == FrameStatus::kIncomplete) break;
        if (f.status == FrameStatus::kMalformed) {
          // No boundary to resynchronise on: answering would answer a request nobody sent.
          spdlog::warn("malformed Modbus TCP frame ({}): closing the connection", f.why);
          drop_client();
          break;
        }
        Incoming req;
        req.pdu = std::span<const std::uint8_t>(in.data() + kMbapBytes, f.size - kMbapBytes);
        req.wire_bytes = f.size;
        req.transaction = f.transaction;
        req.arrived = arrived;
        req.unit = route(core, f.unit, req.refuse);
        reply_unit_ = f.unit;  // a reply carries the unit id the request named, 0xFF included
        core.exchange(req, *this, stop);
        std::memmove(in.data(), in.data() + f.size, used - f.size);
        used -= f.size;
        partial_since = core.now();  // the rest waits from here (a reply may have been delayed)
      }
    }
  }

 private:
  // TCP has no broadcast: a unit the device does not serve is a gateway's missing target.
  static std::uint8_t route(const Core& core, std::uint8_t unit, ModbusException& refuse) {
    if (unit == kTcpNoUnit) {
      if (const auto sole = core.device->sole_unit()) return *sole;
    } else if (unit != 0 && core.device->serves(unit)) {
      return unit;
    }
    refuse = ModbusException::kGatewayTargetFailed;
    return unit;
  }

  std::string host_;
  int listen_fd_ = -1;
  int client_fd_ = -1;
  std::uint16_t port_ = 0;
  std::uint8_t reply_unit_ = 0;
};

// Modbus RTU on a pseudo-terminal, framed by frame_rtu so one line carries several units.
class PtyEndpoint final : public Endpoint {
 public:
  Expected<bool> open(const ServerOptions& opt) override {
    if (auto ok = pty_.open(opt.link); !ok) return ok.error();
    // The t3.5 silence that ends a torn frame; a pty delivers a frame's bytes together, so a
    // few milliseconds at least keep a master's split write() from tearing its own frame.
    silence_ = std::max<DeviceTime>(seconds(codec::inter_frame_gap_s(opt.format)), std::chrono::milliseconds(5));
    return true;
  }
  [[nodiscard]] std::string name() const override { return "pty:" + pty_.link(); }
  [[nodiscard]] const std::string& pty_name() const noexcept { return pty_.name(); }
  std::size_t wrap(const Incoming& in, std::span<const std::uint8_t> pdu, std::span<std::uint8_t> out) override {
    return wrap_rtu(in.unit, pdu, out);
  }
  [[nodiscard]] bool has_crc() const noexcept override { return true; }
  bool send(const std::uint8_t* data, std::size_t n) override {
    // Bytes a client never read belong to an exchange that is over: a real line forgets them.
    tcflush(pty_.slave(), TCIFLUSH);
    return write_all(pty_.master(), data, n);
  }

  void serve(Core& core, const std::atomic<bool>& stop) override {
    std::array<std::uint8_t, 2 * kRtuMaxFrameBytes> in{};
    std::size_t used = 0;
    bool discarding = false;  // after a bad frame: drop everything until the line is silent
    DeviceTime first_at{};    // the first byte of what is in `in`
    DeviceTime last_at{};     // the last byte received
    while (!stop.load()) {
      if (core.reply_faults.take_close(core.now())) {
        spdlog::warn("fault injection: hanging up the pty; {} now points to a new one", pty_.link());
        pty_.hang_up();
        used = 0;
        discarding = false;
      }
      const bool waiting = used > 0 || discarding;
      const DeviceTime left = waiting ? silence_ - (core.now() - last_at) : DeviceTime{kPollSlice};
      const int timeout_ms = static_cast<int>(
          std::clamp<long long>(std::chrono::ceil<std::chrono::milliseconds>(left).count(), 0, kPollSlice.count()));
      pollfd fd{pty_.master(), POLLIN, 0};
      const int ready = ::poll(&fd, 1, timeout_ms);
      if (ready > 0 && !(fd.revents & POLLIN)) {
        std::this_thread::sleep_for(kPollSlice);  // POLLHUP without data: nobody there
        continue;
      }
      if (ready > 0) {
        const ssize_t got = ::read(pty_.master(), in.data() + used, in.size() - used);
        if (got > 0) {
          const DeviceTime t = core.now();
          if (used == 0) first_at = t;
          last_at = t;
          used += static_cast<std::size_t>(got);
          if (discarding || used == in.size()) {
            discarding = true;
            used = 0;
          }
        }
      }
      const bool silent = core.now() - last_at >= silence_;
      if (discarding) {
        if (silent) discarding = false;
        continue;
      }
      while (used > 0) {
        const std::span<const std::uint8_t> bytes(in.data(), used);
        const RtuFrame f = frame_rtu(bytes, silent);
        if (f.status == RtuStatus::kIncomplete) break;
        if (f.status == RtuStatus::kDiscard) {
          spdlog::debug("discarded {} bytes: {}", used, f.why);
          used = 0;
          discarding = !silent;
          break;
        }
        if (f.unit == 0 || core.device->serves(f.unit)) {
          Incoming req;
          req.unit = f.unit;
          req.pdu = f.pdu(bytes);
          req.wire_bytes = f.size;
          req.arrived = first_at;
          core.exchange(req, *this, stop);
        }  // another unit's frame: not ours to answer
        std::memmove(in.data(), in.data() + f.size, used - f.size);
        used -= f.size;
        first_at = core.now();
      }
    }
  }

 private:
  detail::PtyLink pty_;
  DeviceTime silence_{std::chrono::milliseconds(5)};
};

struct ModbusServer::Impl {
  Core core;
  std::unique_ptr<Endpoint> endpoint;
  TcpEndpoint* tcp = nullptr;
  PtyEndpoint* pty = nullptr;
};

ModbusServer::ModbusServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ModbusServer::~ModbusServer() = default;

Expected<std::unique_ptr<ModbusServer>> ModbusServer::create(const DeviceModel& model, const SimParams& params,
                                                             const ServerOptions& options) {
  if (model.axes.empty() || model.axes.size() > kMaxDeviceAxes)
    return fail_at("axes", "the simulated device supports 1.." + std::to_string(kMaxDeviceAxes) + " axes");
  auto p = validate(params, model);
  if (!p) return p.error();
  auto f = validate(options.faults);
  if (!f) return f.error();
  if (options.cia402) {
    auto line = Cia402Line::create(model, *p, *options.cia402, *f);
    if (!line) return line.error();
    return create(std::unique_ptr<RegisterDevice>(std::move(*line)), options);
  }
  if (options.unit_id < 1 || options.unit_id > 247) return fail("unit id must be 1..247");
  if (f->fault_unit != 0 && f->fault_unit != options.unit_id)
    return fail_at("fault_unit", "the device has unit " + std::to_string(options.unit_id) + " only");
  auto regs = validate(options.registers, model.axes.size());
  if (!regs) return regs.error().within("registers");
  const codec::Block fb = codec::feedback_block(options.registers, model.axes.size());
  const codec::Block cb = codec::command_block(options.registers, model.axes.size());
  if (fb.count > codec::kMaxReadRegisters || cb.count > codec::kMaxFc23WriteRegisters)
    return fail_at("registers", "the cycle blocks exceed what one FC23 carries");
  return create(std::make_unique<GenericMapDevice>(model, *p, options.registers, options.unit_id, *f), options);
}

Expected<std::unique_ptr<ModbusServer>> ModbusServer::create(std::unique_ptr<RegisterDevice> device,
                                                             const ServerOptions& options) {
  if (!device) return fail("no device to serve");
  auto f = validate(options.faults);
  if (!f) return f.error();
  if (options.wire == Wire::kPty && options.link.empty()) return fail("a pty needs a LINK path");
  if (options.wire == Wire::kTcp && options.faults.corrupt_crc_percent > 0.0)
    return fail("CRC corruption needs a CRC: it applies to Modbus RTU (--pty) only");
  if (options.wire == Wire::kPty && options.format.baud == 0) return fail("baud must be positive");
  auto impl = std::make_unique<Impl>();
  impl->core.opt = options;
  impl->core.device = std::move(device);
  impl->core.reply_faults = FaultInjector(*f);
  if (options.wire == Wire::kTcp) {
    auto ep = std::make_unique<TcpEndpoint>();
    impl->tcp = ep.get();
    impl->endpoint = std::move(ep);
  } else {
    auto ep = std::make_unique<PtyEndpoint>();
    impl->pty = ep.get();
    impl->endpoint = std::move(ep);
    impl->core.line = WireLine(options.format, options.wire_timing);
  }
  if (auto ok = impl->endpoint->open(options); !ok) return ok.error();
  return std::unique_ptr<ModbusServer>(new ModbusServer(std::move(impl)));
}

std::string ModbusServer::endpoint() const { return impl_->endpoint->name(); }
std::string ModbusServer::pty_name() const { return impl_->pty ? impl_->pty->pty_name() : std::string(); }
std::uint16_t ModbusServer::port() const { return impl_->tcp ? impl_->tcp->port() : 0; }

DeviceFeedback ModbusServer::feedback() const {
  std::lock_guard lock(impl_->core.mutex);
  return impl_->core.device->feedback();
}

void ModbusServer::serve(const std::atomic<bool>& stop) {
  Core& c = impl_->core;
  {
    std::lock_guard lock(c.mutex);
    c.start = Clock::now();
  }
  if (impl_->pty) spdlog::info("wire timing {} at {}", c.line.enabled() ? "on" : "off", format_text(c.opt.format));
  std::thread dynamics([&] { c.dynamics(stop); });
  impl_->endpoint->serve(c, stop);
  dynamics.join();
}

}  // namespace qservo::sim

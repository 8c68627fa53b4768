#include "qservo/sim/modbus_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <modbus.h>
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

#include "qservo/sim/drive.hpp"
#include "qservo/sim/modbus_request.hpp"
#include "qservo/sim/wire_timing.hpp"

namespace qservo::sim {
namespace {

using Clock = std::chrono::steady_clock;  // CLOCK_MONOTONIC in libstdc++
constexpr std::uint16_t kMapVersion = 1;
constexpr std::uint8_t kTcpNoUnit = 0xFF;
constexpr std::chrono::milliseconds kDynamicsPeriod{1};
constexpr std::chrono::milliseconds kPollSlice{20};
// A TCP request still incomplete this long after its first byte is dropped with its connection
// (as libmodbus's byte timeout did before): well above the machine's 120 ms stalls.
constexpr std::chrono::milliseconds kFrameTimeout{500};

std::string errno_text() { return std::strerror(errno); }

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

bool write_all(int fd, const std::uint8_t* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::send(fd, data, n, MSG_NOSIGNAL);
    if (w < 0 && errno == ENOTSOCK) {
      const ssize_t v = ::write(fd, data, n);
      if (v < 0 && errno == EINTR) continue;
      if (v <= 0) return false;
      data += v;
      n -= static_cast<std::size_t>(v);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

struct Pty {
  int master = -1;
  int slave = -1;  // held open so the master never sees a hang-up between clients
  std::string name;
};

Expected<Pty> open_pty() {
  Pty p;
  std::array<char, 128> name{};
  if (openpty(&p.master, &p.slave, name.data(), nullptr, nullptr) != 0)
    return fail("cannot create a pseudo-terminal: " + errno_text());
  p.name = name.data();
  termios tio{};
  tcgetattr(p.slave, &tio);
  cfmakeraw(&tio);  // no echo, no line editing: bytes pass untouched both ways
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  tcsetattr(p.slave, TCSANOW, &tio);
  fcntl(p.master, F_SETFD, FD_CLOEXEC);
  fcntl(p.slave, F_SETFD, FD_CLOEXEC);
  return p;
}

// Points `link` at `target` atomically (a client never sees it missing), replacing an older
// symlink but nothing else.
Expected<bool> point_link(const std::string& link, const std::string& target) {
  struct stat st {};
  if (lstat(link.c_str(), &st) == 0 && !S_ISLNK(st.st_mode))
    return fail(link + " exists and is not a symlink; refusing to replace it");
  const std::string tmp = link + ".tmp" + std::to_string(getpid());
  ::unlink(tmp.c_str());
  if (symlink(target.c_str(), tmp.c_str()) != 0) return fail("cannot create the symlink " + link + ": " + errno_text());
  if (rename(tmp.c_str(), link.c_str()) != 0) {
    ::unlink(tmp.c_str());
    return fail("cannot create the symlink " + link + ": " + errno_text());
  }
  return true;
}

std::string link_target(const std::string& link) {
  std::array<char, 512> buf{};
  const ssize_t n = readlink(link.c_str(), buf.data(), buf.size() - 1);
  return n > 0 ? std::string(buf.data(), static_cast<std::size_t>(n)) : std::string();
}

std::string format_text(const codec::CharFormat& f) {
  return std::to_string(f.baud) + " " + std::to_string(f.data_bits) + std::string(1, f.parity) +
         std::to_string(f.stop_bits);
}

}  // namespace

struct ModbusServer::Impl {
  DeviceModel model;
  ServerOptions opt;
  std::size_t axes = 0;
  RegisterAccess access;
  std::vector<bool> is_target;  // per address: a target_pos/target_vel register

  mutable std::mutex mutex;  // guards drive, injector's drive-side state, mapping
  Drive drive;
  FaultInjector injector;
  modbus_mapping_t* mapping = nullptr;

  modbus_t* main = nullptr;    // receives requests (framing, CRC, unit filter)
  modbus_t* shadow = nullptr;  // renders replies into `pair` so we can time, drop or corrupt them
  std::array<int, 2> pair{-1, -1};
  int listen_fd = -1;
  int client_fd = -1;
  std::uint16_t bound_port = 0;
  Pty pty;
  WireLine line;
  Clock::time_point start = Clock::now();
  std::vector<std::uint8_t> reply = std::vector<std::uint8_t>(MODBUS_MAX_ADU_LENGTH + 16);
  bool told_silent = false;

  Impl(const DeviceModel& m, const SimParams& p, const ServerOptions& o)
      : model(m), opt(o), axes(m.axes.size()), access(o.registers, m.axes.size()), drive(m, p), injector(o.faults) {}

  ~Impl() {
    if (opt.wire == Wire::kPty && !opt.link.empty() && !pty.name.empty() && link_target(opt.link) == pty.name)
      ::unlink(opt.link.c_str());
    close_fd(client_fd);
    close_fd(listen_fd);
    close_fd(pty.master);
    close_fd(pty.slave);
    if (main) {
      modbus_set_socket(main, -1);
      modbus_free(main);
    }
    if (shadow) {
      modbus_set_socket(shadow, -1);
      modbus_free(shadow);
    }
    close_fd(pair[0]);
    close_fd(pair[1]);
    if (mapping) modbus_mapping_free(mapping);
  }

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

  codec::RegisterImage holding() const {
    return {std::span<std::uint16_t>(mapping->tab_registers, static_cast<std::size_t>(mapping->nb_registers)), 0};
  }
  codec::RegisterImage input() const {
    return {
        std::span<std::uint16_t>(mapping->tab_input_registers, static_cast<std::size_t>(mapping->nb_input_registers)),
        0};
  }

  // Caller holds the mutex.
  void mirror() {
    (void)codec::encode_state(opt.registers, axes, drive.feedback(), holding());
    (void)codec::encode_state(opt.registers, axes, drive.feedback(), input());
    input().at(opt.registers.map_version) = kMapVersion;
  }

  Expected<bool> init() {
    const RegisterMap& m = opt.registers;
    is_target.assign(access.size(), false);
    for (std::size_t i = 0; i < axes; ++i)
      for (const std::uint32_t base : {m.target_pos, m.target_vel})
        for (std::uint32_t k = 0; k < 2; ++k) is_target[base + m.axis_stride * i + k] = true;
    mapping = modbus_mapping_new(0, 0, static_cast<int>(access.size()), static_cast<int>(access.size()));
    if (!mapping) return fail("cannot allocate the register mapping");
    holding().at(m.map_version) = kMapVersion;
    holding().at(m.watchdog_ms) = drive.watchdog_ms();
    DeviceCommand initial;
    for (std::size_t i = 0; i < axes; ++i) initial.position_rad[i] = drive.feedback().position_rad[i];
    (void)codec::encode_command(m, axes, initial, holding());
    mirror();

    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair.data()) != 0)
      return fail_at("socketpair", "" + errno_text());
    const codec::CharFormat& f = opt.format;
    if (opt.wire == Wire::kTcp) {
      main = modbus_new_tcp(opt.host.c_str(), opt.port);
      shadow = modbus_new_tcp("127.0.0.1", 0);
      if (!main || !shadow) return fail("cannot create a Modbus TCP context: " + std::string(modbus_strerror(errno)));
      listen_fd = modbus_tcp_listen(main, 1);
      if (listen_fd < 0)
        return fail("cannot listen on " + opt.host + ":" + std::to_string(opt.port) + ": " + modbus_strerror(errno));
      fcntl(listen_fd, F_SETFD, FD_CLOEXEC);
      sockaddr_in addr{};
      socklen_t len = sizeof addr;
      getsockname(listen_fd, reinterpret_cast<sockaddr*>(&addr), &len);
      bound_port = ntohs(addr.sin_port);
    } else {
      auto p = open_pty();
      if (!p) return p.error();
      pty = *p;
      auto l = point_link(opt.link, pty.name);
      if (!l) return l.error();
      main = modbus_new_rtu(pty.name.c_str(), static_cast<int>(f.baud), f.parity, f.data_bits, f.stop_bits);
      shadow = modbus_new_rtu("/dev/null", static_cast<int>(f.baud), f.parity, f.data_bits, f.stop_bits);
      if (!main || !shadow) return fail("cannot create a Modbus RTU context: " + std::string(modbus_strerror(errno)));
      modbus_set_socket(main, pty.master);
      line = WireLine(f, opt.wire_timing);
    }
    modbus_set_slave(main, opt.unit_id);
    modbus_set_slave(shadow, opt.unit_id);
    modbus_set_socket(shadow, pair[1]);
    modbus_set_indication_timeout(main, 0, 500000);
    modbus_set_error_recovery(main, MODBUS_ERROR_RECOVERY_NONE);
    return true;
  }

  // Hangs up the pty like a pulled cable: a client's open descriptor is dead and must reopen
  // LINK. The fresh pty is linked before the old one closes, so a client that notices the
  // hang-up always finds LINK pointing to the new one.
  void hang_up_pty() {
    auto p = open_pty();
    if (!p) {
      spdlog::error("cannot create a new pty: {}", p.error().what());
      return;
    }
    if (auto l = point_link(opt.link, p->name); !l) spdlog::error("{}", l.error().what());
    Pty old = pty;
    pty = *p;
    modbus_set_socket(main, pty.master);
    close_fd(old.master);
    close_fd(old.slave);
  }

  // Reads what the shadow context rendered.
  std::size_t collect_reply(int rendered) {
    std::size_t got = 0;
    while (rendered > 0 && got < static_cast<std::size_t>(rendered) && got < reply.size()) {
      const ssize_t n = ::recv(pair[0], reply.data() + got, reply.size() - got, MSG_DONTWAIT);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    return got;
  }

  // Caller holds the mutex.
  void apply_writes(const ModbusRequest& r, DeviceTime t) {
    const RegisterMap& m = opt.registers;
    const codec::RegisterImage img = holding();
    bool command = false;
    bool targets = false;
    const codec::Block cmd = codec::command_block(m, axes);
    for (std::uint32_t i = 0; i < r.write.count; ++i) {
      const std::uint32_t a = r.write.start + i;
      img.at(a) = r.value(i);
      command = command || cmd.contains(a);
      targets = targets || is_target[a];
    }
    if (command) {
      DeviceCommand c;
      (void)codec::decode_command(m, axes, codec::ConstRegisterImage{img.regs, img.first}, c);
      drive.command(t, c, targets);
    }
    if (r.write.contains(m.watchdog_ms)) drive.set_watchdog_ms(t, img.at(m.watchdog_ms));
  }

  // An exception reply's function code is the request's with the high bit set (application
  // protocol §7). libmodbus adds 0x80 in an int and stores it in a byte, so a request code of
  // 0x80..0xFF (reserved for exception replies) would come back as code - 0x80: hand it the
  // code with the high bit clear, and its + 0x80 is then exactly code | 0x80.
  int exception(const std::uint8_t* adu, int length, ModbusException ex) {
    std::array<std::uint8_t, MODBUS_MAX_ADU_LENGTH> copy{};
    const auto n = static_cast<std::size_t>(std::min<int>(length, static_cast<int>(copy.size())));
    std::copy_n(adu, n, copy.begin());
    copy[static_cast<std::size_t>(modbus_get_header_length(shadow))] &= 0x7F;
    return modbus_reply_exception(shadow, copy.data(), static_cast<unsigned int>(ex));
  }

  void handle(const std::uint8_t* adu, int length, DeviceTime arrived, int out_fd, const std::atomic<bool>& stop) {
    const int header = modbus_get_header_length(main);
    const int crc = opt.wire == Wire::kPty ? 2 : 0;
    if (length < header + crc + 1) return;
    const std::uint8_t unit = adu[header - 1];
    if (!injector.answering(arrived)) {
      if (!told_silent) spdlog::warn("fault injection: no longer answering requests");
      told_silent = true;
      return;
    }
    const std::span<const std::uint8_t> pdu(adu + header, static_cast<std::size_t>(length - header - crc));
    ParsedRequest p = parse_request(pdu);
    ModbusException ex = p.error;
    if (opt.wire == Wire::kTcp && unit != opt.unit_id && unit != kTcpNoUnit) ex = ModbusException::kGatewayTargetFailed;
    if (ex == ModbusException::kNone) ex = access.check(p.request);
    const bool broadcast = opt.wire == Wire::kPty && unit == 0;

    const DeviceTime exec = line.request_executes_at(arrived, static_cast<std::size_t>(length));
    if (!sleep_until(exec, stop)) return;
    int rendered = 0;
    bool drop = false;
    bool corrupt = false;
    std::uint16_t heartbeat = 0;
    {
      std::lock_guard lock(mutex);
      const DeviceTime t = now();
      injector.advance(drive, t);
      if (ex == ModbusException::kNone) apply_writes(p.request, t);
      mirror();
      if (!broadcast)
        rendered =
            ex == ModbusException::kNone ? modbus_reply(shadow, adu, length, mapping) : exception(adu, length, ex);
      drop = injector.drop_reply();
      corrupt = opt.wire == Wire::kPty && injector.corrupt_reply();
      heartbeat = holding().at(opt.registers.heartbeat);
    }
    const std::size_t n = collect_reply(rendered);
    if (ex != ModbusException::kNone)
      spdlog::debug("exception {} for function 0x{:02x}", static_cast<int>(ex), p.request.function);
    if (n == 0 || drop) {
      line.frame_ended(exec);
      return;
    }
    if (corrupt) reply[n - 1] ^= 0xA5;  // the CRC's high byte: the frame is intact but fails its check
    const DeviceTime departs = now() + std::chrono::duration_cast<DeviceTime>(injector.reply_delay());
    const DeviceTime arrives = line.reply_arrives_at(departs, n);
    if (!sleep_until(arrives, stop)) return;
    // Bytes a client never read belong to an exchange that is over: a real line forgets them.
    if (opt.wire == Wire::kPty) tcflush(pty.slave, TCIFLUSH);
    if (!write_all(out_fd, reply.data(), n)) spdlog::debug("reply not delivered: {}", errno_text());
    // The record a test checks the master against: which reply went out broken.
    else if (corrupt)
      spdlog::info("fault injection: corrupted the CRC of the reply to heartbeat {}", heartbeat);
    line.frame_ended(arrives);
  }

  // Modbus TCP is framed here (frame_tcp), not by libmodbus: libmodbus 3.1.6 sizes a request
  // by its function code alone and reads neither the protocol id nor the length field, so a
  // frame of an unserved function or with a wrong length left its tail in the stream to be
  // read as the next request. Requests may arrive pipelined; they are answered in order.
  void serve_tcp(const std::atomic<bool>& stop) {
    // Room for a partial frame and a whole next read: complete frames are consumed at once.
    std::array<std::uint8_t, 2 * kMaxTcpAduBytes> in{};
    std::size_t used = 0;
    DeviceTime partial_since{};
    const auto drop_client = [&] {
      close_fd(client_fd);
      modbus_set_socket(main, -1);
      used = 0;
    };
    while (!stop.load()) {
      if (client_fd >= 0 && injector.take_close(now())) {
        spdlog::warn("fault injection: closing the client connection");
        drop_client();
      }
      if (client_fd >= 0 && used > 0 && now() - partial_since > kFrameTimeout) {
        spdlog::warn("a request still incomplete after {} ms: closing the connection", kFrameTimeout.count());
        drop_client();
      }
      std::array<pollfd, 2> fds{pollfd{listen_fd, POLLIN, 0}, pollfd{client_fd, POLLIN, 0}};
      const int ready = ::poll(fds.data(), client_fd >= 0 ? 2 : 1, static_cast<int>(kPollSlice.count()));
      if (ready <= 0) continue;
      if (fds[0].revents & POLLIN) {
        const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
        if (fd >= 0) {
          // Replies go out at once, as a drive's do: with Nagle's algorithm a reply written
          // while the previous one is unacknowledged waits for the master's delayed ACK,
          // which comes only with its next request, and the stream stays one reply behind.
          const int one = 1;
          (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
          if (client_fd >= 0) spdlog::info("new client replaces the previous connection");
          drop_client();
          client_fd = fd;
          modbus_set_socket(main, client_fd);
          spdlog::info("client connected");
        }
        continue;
      }
      if (client_fd < 0 || !(fds[1].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const DeviceTime arrived = now();
      const ssize_t got = ::recv(client_fd, in.data() + used, in.size() - used, 0);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        spdlog::info("client disconnected ({})", got == 0 ? "closed by the peer" : errno_text());
        drop_client();
        continue;
      }
      if (used == 0) partial_since = arrived;
      used += static_cast<std::size_t>(got);
      while (client_fd >= 0 && used > 0) {
        const TcpFrame f = frame_tcp(std::span<const std::uint8_t>(in.data(), used));
        if (f.status == FrameStatus::kIncomplete) break;
        if (f.status == FrameStatus::kMalformed) {
          // No boundary to resynchronise on: answering would answer a request nobody sent.
          spdlog::warn("malformed Modbus TCP frame ({}): closing the connection", f.why);
          drop_client();
          break;
        }
        handle(in.data(), static_cast<int>(f.size), arrived, client_fd, stop);
        std::memmove(in.data(), in.data() + f.size, used - f.size);
        used -= f.size;
        partial_since = now();  // the rest waits from here (a reply may have been delayed)
      }
    }
  }

  void serve_pty(const std::atomic<bool>& stop) {
    std::array<std::uint8_t, MODBUS_RTU_MAX_ADU_LENGTH> req{};
    while (!stop.load()) {
      if (injector.take_close(now())) {
        spdlog::warn("fault injection: hanging up the pty; {} now points to a new one", opt.link);
        hang_up_pty();
      }
      pollfd fd{pty.master, POLLIN, 0};
      const int ready = ::poll(&fd, 1, static_cast<int>(kPollSlice.count()));
      if (ready <= 0 || !(fd.revents & POLLIN)) {
        if (ready > 0) std::this_thread::sleep_for(kPollSlice);  // POLLHUP without data: nobody there
        continue;
      }
      const DeviceTime arrived = now();
      const int rc = modbus_receive(main, req.data());
      if (rc > 0) {
        handle(req.data(), rc, arrived, pty.master, stop);
      } else {
        // Another unit's frame, a bad CRC or a torn frame: resynchronise on the next silence.
        if (rc < 0) spdlog::debug("discarded a frame: {}", modbus_strerror(errno));
        modbus_flush(main);
      }
    }
  }

  void dynamics(const std::atomic<bool>& stop) {
    DriveState last_state = DriveState::kDisabled;
    FaultCode last_fault = FaultCode::kNone;
    bool last_frozen = false;
    DeviceTime next = now();
    while (!stop.load()) {
      next += kDynamicsPeriod;
      const auto target = std::chrono::duration_cast<std::chrono::nanoseconds>((start + next).time_since_epoch());
      timespec ts{static_cast<time_t>(target.count() / 1000000000), static_cast<long>(target.count() % 1000000000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      DriveState state;
      FaultCode fault;
      bool frozen;
      {
        std::lock_guard lock(mutex);
        const DeviceTime t = now();
        injector.advance(drive, t);
        mirror();
        state = drive.state();
        fault = drive.fault();
        frozen = injector.plan().freeze_feedback_at && t >= *injector.plan().freeze_feedback_at;
      }
      if (next < now() - std::chrono::seconds(1)) next = now();  // after a long stall, do not race to catch up
      if (state != last_state || fault != last_fault) {
        if (fault != FaultCode::kNone && fault != last_fault)
          spdlog::warn("drive {} -> {}: fault {} ({})", to_string(last_state), to_string(state),
                       static_cast<int>(fault), to_string(fault));
        else
          spdlog::info("drive {} -> {}", to_string(last_state), to_string(state));
        last_state = state;
        last_fault = fault;
      }
      if (frozen && !last_frozen) spdlog::warn("fault injection: feedback frozen");
      last_frozen = frozen;
    }
  }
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
  if (options.unit_id < 1 || options.unit_id > 247) return fail("unit id must be 1..247");
  if (options.wire == Wire::kPty && options.link.empty()) return fail("a pty needs a LINK path");
  if (options.wire == Wire::kTcp && options.faults.corrupt_crc_percent > 0.0)
    return fail("CRC corruption needs a CRC: it applies to Modbus RTU (--pty) only");
  if (options.wire == Wire::kPty && options.format.baud == 0) return fail("baud must be positive");
  auto regs = validate(options.registers, model.axes.size());
  if (!regs) return regs.error().within("registers");
  const codec::Block fb = codec::feedback_block(options.registers, model.axes.size());
  const codec::Block cb = codec::command_block(options.registers, model.axes.size());
  if (fb.count > codec::kMaxReadRegisters || cb.count > codec::kMaxFc23WriteRegisters)
    return fail_at("registers", "the cycle blocks exceed what one FC23 carries");
  auto impl = std::make_unique<Impl>(model, *p, options);
  if (auto ok = impl->init(); !ok) return ok.error();
  return std::unique_ptr<ModbusServer>(new ModbusServer(std::move(impl)));
}

std::string ModbusServer::endpoint() const {
  if (impl_->opt.wire == Wire::kTcp) return "tcp:" + impl_->opt.host + ":" + std::to_string(impl_->bound_port);
  return "pty:" + impl_->opt.link;
}
std::string ModbusServer::pty_name() const { return impl_->pty.name; }
std::uint16_t ModbusServer::port() const { return impl_->bound_port; }

DeviceFeedback ModbusServer::feedback() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->drive.feedback();
}

void ModbusServer::serve(const std::atomic<bool>& stop) {
  Impl& s = *impl_;
  {
    std::lock_guard lock(s.mutex);
    s.start = Clock::now();
  }
  if (s.opt.wire == Wire::kPty)
    spdlog::info("wire timing {} at {}", s.line.enabled() ? "on" : "off", format_text(s.opt.format));
  std::thread dynamics([&] { s.dynamics(stop); });
  if (s.opt.wire == Wire::kTcp)
    s.serve_tcp(stop);
  else
    s.serve_pty(stop);
  dynamics.join();
}

}  // namespace qservo::sim

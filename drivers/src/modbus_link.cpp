#include "modbus_link.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <time.h>

#include <cerrno>

namespace qservo::drivers::detail {
namespace {

LinkAttempt serial_after_connect(modbus_t* ctx, const TransportSpec& t) noexcept;
LinkAttempt tcp_after_connect(modbus_t*, const TransportSpec&) noexcept { return {}; }

}  // namespace

std::string errno_text(int e) { return modbus_strerror(e); }

void set_timeout(modbus_t* ctx, std::chrono::microseconds response, std::chrono::microseconds byte) noexcept {
  const auto r = static_cast<std::uint64_t>(response.count());
  const auto b = static_cast<std::uint64_t>(byte.count());
  modbus_set_response_timeout(ctx, static_cast<std::uint32_t>(r / 1000000), static_cast<std::uint32_t>(r % 1000000));
  // (0, 0) turns the byte timeout off: the whole reply is then bounded by the response timeout.
  modbus_set_byte_timeout(ctx, static_cast<std::uint32_t>(b / 1000000), static_cast<std::uint32_t>(b % 1000000));
}

// libmodbus binds names with inet_addr, which turns a host name into INADDR_NONE: resolve once,
// before contact, to a numeric IPv4 address.
Expected<std::string> numeric_ipv4(const std::string& host) {
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) == 1) return host;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || res == nullptr) return fail_at("host", "cannot resolve '" + host + "': " + gai_strerror(rc));
  char buf[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr, buf, sizeof buf);
  freeaddrinfo(res);
  return std::string(buf);
}

namespace {
// After connecting a serial port: exclusive access (O_EXCL does nothing for a tty,
// docs/reference/modbus-and-serial.md), then RS-485 mode when asked (the kernel's TIOCSRS485; a pty has none and says
// ENOTTY). Allocation-free (exchange() reconnects through it): link_error() words a failure.
LinkAttempt serial_after_connect(modbus_t* ctx, const TransportSpec& t) noexcept {
  const int fd = modbus_get_socket(ctx);
  // TIOCEXCL keeps out other openers except root; the advisory lock also keeps out a second
  // qservo (and lock-aware tools such as picocom) whoever runs them.
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) return {LinkStep::kLock, errno};
  if (ioctl(fd, TIOCEXCL) != 0) return {LinkStep::kExclusive, errno};
  if (t.rs485 && modbus_rtu_set_serial_mode(ctx, MODBUS_RTU_RS485) != 0) return {LinkStep::kRs485, errno};
  return {};
}
}  // namespace

// What a failed connection attempt says to the operator.
Error link_error(const LinkAttempt& a, const std::string& endpoint, const TransportSpec& t) {
  const std::string why = errno_text(a.error);
  switch (a.step) {
    case LinkStep::kOk: break;
    case LinkStep::kConnect:
      if (a.error == EBUSY)
        return Error{"cannot open " + endpoint + ": in use by another process (" + why + ")", "",
                     ErrorKind::kUnreachable};
      return Error{"cannot connect to " + endpoint + ": " + why, "", ErrorKind::kUnreachable};
    case LinkStep::kLock:
      return Error{"cannot open " + t.device + ": in use by another process (" + why + ")", "",
                   ErrorKind::kUnreachable};
    case LinkStep::kExclusive:
      return Error{"cannot open " + t.device + " exclusively: " + why, "", ErrorKind::kUnreachable};
    case LinkStep::kRs485:
      return Error{
          "cannot put " + t.device + " in RS-485 mode (" + why +
              "); use an adapter whose driver supports TIOCSRS485, or rs485: false for one that switches itself",
          "transport.rs485", ErrorKind::kInvalid};
  }
  return Error{"connection failed", "", ErrorKind::kUnreachable};
}

namespace {
const ModbusBackend kBackends[] = {
    {TransportKind::kModbusTcp, "tcp", false,
     [](const TransportSpec& t, const std::string& address) { return modbus_new_tcp(address.c_str(), t.port); },
     tcp_after_connect, [](const TransportSpec& t) { return "tcp:" + t.host + ":" + std::to_string(t.port); }},
    {TransportKind::kModbusRtu, "rtu", true,
     [](const TransportSpec& t, const std::string&) {
       return modbus_new_rtu(t.device.c_str(), static_cast<int>(t.baud), t.parity, t.data_bits, t.stop_bits);
     },
     serial_after_connect, [](const TransportSpec& t) { return "rtu:" + t.device; }},
};

}  // namespace

const ModbusBackend* backend_for(TransportKind k) noexcept {
  for (const auto& b : kBackends)
    if (b.kind == k) return &b;
  return nullptr;
}

ModbusLink::~ModbusLink() {
  if (ctx_ != nullptr) {
    if (connected_) modbus_close(ctx_);
    modbus_free(ctx_);
  }
}

Expected<bool> ModbusLink::create(const TransportSpec& t, LinkStats& stats) {
  backend_ = backend_for(t.kind);
  if (backend_ == nullptr)
    return fail_at("kind", std::string("the Modbus driver does not speak '") + to_string(t.kind) + "'");
  std::string address;
  if (t.kind == TransportKind::kModbusTcp) {
    auto a = numeric_ipv4(t.host);
    if (!a) return a.error();
    address = *a;
  }
  transport_ = t;
  stats_ = &stats;
  ctx_ = backend_->make(t, address);
  if (ctx_ == nullptr) return qservo::fail("cannot create a Modbus context: " + errno_text(errno));
  modbus_set_error_recovery(ctx_, MODBUS_ERROR_RECOVERY_NONE);
  endpoint_ = backend_->describe(t);
  return true;
}

LinkAttempt ModbusLink::open() noexcept {
  if (connected_) return {};
  if (modbus_connect(ctx_) != 0) {
    stats_->connect_failed();
    return {LinkStep::kConnect, errno};
  }
  if (const LinkAttempt a = backend_->after_connect(ctx_, transport_); a.step != LinkStep::kOk) {
    modbus_close(ctx_);
    stats_->connect_failed();
    return a;
  }
  connected_ = true;
  dirty_ = true;  // whatever a previous connection left in the buffers is not ours
  stats_->connected();
  backoff_ = kInitialBackoff;
  line_free_at_ = std::chrono::steady_clock::now();
  return {};
}

Expected<bool> ModbusLink::connect() {
  const LinkAttempt a = open();
  if (a.step != LinkStep::kOk) return link_error(a, endpoint_, transport_);
  return true;
}

void ModbusLink::close() noexcept {
  if (connected_) modbus_close(ctx_);
  connected_ = false;
}

void ModbusLink::set_timeouts(std::chrono::microseconds response, std::chrono::microseconds byte) noexcept {
  set_timeout(ctx_, response, byte);
}

void ModbusLink::flush() noexcept {
  modbus_flush(ctx_);
  stats_->flushed();
  dirty_ = false;
}

void ModbusLink::keep_silence() const noexcept {
  if (!backend_->serial || std::chrono::steady_clock::now() >= line_free_at_) return;
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(line_free_at_.time_since_epoch()).count();
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void ModbusLink::begin(std::uint8_t unit) noexcept {
  // As libmodbus's TCP backend increments its own before building each request (one begin per request).
  transaction_ = transaction_ < 0xFFFF ? static_cast<std::uint16_t>(transaction_ + 1) : 0;
  if (dirty_) flush();
  keep_silence();
  modbus_set_slave(ctx_, unit);
}

void ModbusLink::end() noexcept {
  if (backend_->serial) line_free_at_ = std::chrono::steady_clock::now() + gap_;
}

LinkOutcome ModbusLink::fail() noexcept {
  const int e = errno;
  last_errno_ = e;
  dirty_ = true;
  LinkOutcome o = LinkOutcome::kFraming;
  if (e == ETIMEDOUT) {
    o = LinkOutcome::kTimeout;
  } else if (e == EMBBADCRC) {
    o = LinkOutcome::kCrc;
  } else if (e > MODBUS_ENOBASE && e < MODBUS_ENOBASE + MODBUS_EXCEPTION_MAX) {
    stats_->record_exception(e - MODBUS_ENOBASE);
    return LinkOutcome::kException;
  } else if (e == ECONNRESET || e == EPIPE || e == EBADF || e == ENOTCONN || e == ECONNREFUSED || e == EIO ||
             e == ECONNABORTED || e == ENXIO) {
    o = LinkOutcome::kDisconnect;
    close();
  }
  stats_->record(o);
  return o;
}

void ModbusLink::lost(DeviceTime t) noexcept {
  next_attempt_ = t + backoff_;
  backoff_ = std::min<std::chrono::nanoseconds>(backoff_ * 2, kMaxBackoff);
}

}  // namespace qservo::drivers::detail

// qservo-sim as a real process on real transports: Modbus TCP on 127.0.0.1 and Modbus RTU on
// a pseudo-terminal, driven by independent peers (Debian's mbpoll and python3-pymodbus) and
// by libmodbus clients written here.
//
// These run in real time on a shared machine that stalls up to ~120 ms every few seconds, so
// they bound what matters (the right values arrive, a fault is detected, a limit is not
// exceeded) with generous timeouts and retries, and never assert a latency. The one rate
// check takes the best of several windows and asserts the physics of the emulated line.
#include <arpa/inet.h>
#include <errno.h>
#include <gtest/gtest.h>
#include <modbus.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <regex>
#include <thread>

#include "qservo/protocol/register_codec.hpp"
#include "support/child_process.hpp"
#include "support/process.hpp"
#include "support/temp_file.hpp"

namespace qservo::test {
namespace {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

const std::string kSim = QSERVO_SIM;
const std::string kGimbal = std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3.yaml";
const std::string kPeer = std::string(QSERVO_TEST_SOURCE_DIR) + "/sim/pymodbus_peer.py";
const std::string kWatchdogPeer = std::string(QSERVO_TEST_SOURCE_DIR) + "/sim/pymodbus_watchdog.py";
constexpr int kAxes = 3;  // gimbal3
constexpr std::uint16_t kStatus = 32, kFaultCode = 33, kEcho = 34, kWatchdogReg = 64;

/// A running qservo-sim.
class Sim {
 public:
  static std::unique_ptr<Sim> tcp(const std::vector<std::string>& extra = {}) {
    return start({"--listen", "tcp:127.0.0.1:0"}, extra);
  }
  static std::unique_ptr<Sim> pty(const std::vector<std::string>& extra = {}) {
    auto dir = std::make_unique<TempFile>("", "unused");
    const std::string link = dir->dir() + "/ttySIM";
    auto s = start({"--pty", link}, extra);
    if (s) {
      s->link = link;
      s->dir_ = std::move(dir);
    }
    return s;
  }
  /// SIGTERM; the exit status (0 expected).
  int stop(int sig = SIGTERM) {
    const auto rc = proc_->stop(sig, 5s);
    return rc ? *rc : -2;
  }

  std::uint16_t port = 0;
  std::string link;
  std::string banner;  ///< the "listening on ..." line

 private:
  static std::unique_ptr<Sim> start(std::vector<std::string> where, const std::vector<std::string>& extra) {
    auto s = std::make_unique<Sim>();
    std::vector<std::string> argv{kSim, "--device", kGimbal};
    argv.insert(argv.end(), where.begin(), where.end());
    argv.insert(argv.end(), extra.begin(), extra.end());
    s->proc_ = std::make_unique<ChildProcess>(argv);
    const auto line = s->proc_->wait_for("listening on", 10s);
    if (!line) {
      ADD_FAILURE() << "qservo-sim did not start";
      return nullptr;
    }
    s->banner = *line;
    std::smatch m;
    if (std::regex_search(*line, m, std::regex("tcp:127\\.0\\.0\\.1:([0-9]+)")))
      s->port = static_cast<std::uint16_t>(std::stoi(m[1]));
    return s;
  }

  std::unique_ptr<ChildProcess> proc_;
  std::unique_ptr<TempFile> dir_;
};

/// A libmodbus master.
class Client {
 public:
  static Client tcp(std::uint16_t port, std::chrono::milliseconds timeout = 2s) {
    return Client(modbus_new_tcp("127.0.0.1", port), timeout);
  }
  static Client rtu(const std::string& link, std::chrono::milliseconds timeout = 2s) {
    return Client(modbus_new_rtu(link.c_str(), 115200, 'N', 8, 1), timeout);
  }
  ~Client() {
    if (ctx_) {
      modbus_close(ctx_);
      modbus_free(ctx_);
    }
  }
  Client(Client&& o) noexcept : ctx_(o.ctx_) { o.ctx_ = nullptr; }

  bool connect() { return modbus_connect(ctx_) == 0; }
  /// After an error a late reply could poison the next transaction (docs/reference/modbus-and-serial.md): start afresh.
  bool reconnect() {
    modbus_close(ctx_);
    return connect();
  }
  void set_timeout(std::chrono::milliseconds t) {
    modbus_set_response_timeout(ctx_, static_cast<std::uint32_t>(t.count() / 1000),
                                static_cast<std::uint32_t>((t.count() % 1000) * 1000));
  }
  int read(std::uint16_t addr, int n, std::uint16_t* out) { return modbus_read_registers(ctx_, addr, n, out); }
  int write(std::uint16_t addr, std::uint16_t v) { return modbus_write_register(ctx_, addr, v); }
  int write_many(std::uint16_t addr, const std::vector<std::uint16_t>& v) {
    return modbus_write_registers(ctx_, addr, static_cast<int>(v.size()), v.data());
  }
  int cycle(const std::vector<std::uint16_t>& command, int n_read, std::uint16_t* out) {
    return modbus_write_and_read_registers(ctx_, 0, static_cast<int>(command.size()), command.data(), kStatus, n_read,
                                           out);
  }
  modbus_t* raw() { return ctx_; }

 private:
  Client(modbus_t* ctx, std::chrono::milliseconds timeout) : ctx_(ctx) {
    modbus_set_slave(ctx_, 1);
    set_timeout(timeout);
  }
  modbus_t* ctx_;
};

std::uint16_t read_one(Client& c, std::uint16_t addr) {
  std::uint16_t v = 0xFFFF;
  EXPECT_EQ(c.read(addr, 1, &v), 1) << modbus_strerror(errno);
  return v;
}

/// The generic map's command block: control, heartbeat, targets in mdeg, no feedforward.
std::vector<std::uint16_t> command_block(std::uint16_t control, std::uint16_t heartbeat,
                                         const std::vector<std::int32_t>& mdeg) {
  std::vector<std::uint16_t> b{control, heartbeat};
  for (const std::int32_t t : mdeg) {
    const auto w = codec::split_i32(t, WordOrder::kHighFirst);
    b.insert(b.end(), {w.first, w.second, 0, 0});
  }
  b.resize(2 + 4 * kAxes, 0);
  return b;
}

std::int32_t position_mdeg(const std::uint16_t* feedback, int axis) {
  return codec::join_i32({feedback[4 + 4 * axis], feedback[5 + 4 * axis]}, WordOrder::kHighFirst);
}

// ---- mbpoll ----

/// Runs mbpoll (retrying: a real-time stall can eat one attempt's timeout); its output.
std::string mbpoll(const std::string& args) {
  ProcessResult r{};
  for (int attempt = 0; attempt < 3; ++attempt) {
    r = run_process("mbpoll -0 -1 -o 2 -a 1 " + args);
    if (r.exit_code == 0) return r.output;
    if (r.exit_code == 127) {  // the shell found no mbpoll: say which package brings it
      ADD_FAILURE() << "mbpoll is not installed: install the Debian package mbpoll (bash .ci/deps does)";
      return r.output;
    }
  }
  ADD_FAILURE() << "mbpoll " << args << " failed: " << r.output;
  return r.output;
}

/// "[36]: \t30000" lines of an mbpoll read, by address.
std::map<int, int> mbpoll_values(const std::string& out) {
  std::map<int, int> v;
  const std::regex line("\\[([0-9]+)\\]:\\s+(-?[0-9]+)");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), line); it != std::sregex_iterator(); ++it)
    v[std::stoi((*it)[1])] = std::stoi((*it)[2]);
  return v;
}

void mbpoll_enable_and_reach_targets(const std::string& wire) {
  // Commissioning as a person would: watchdog off (no heartbeats from a shell), targets
  // (32-bit, high word first: -B), enable, then read status and actual positions.
  mbpoll(wire + " -t 4 -r 64 -- 0");
  mbpoll(wire + " -t 4:int -B -r 2 -- 30000 0 -10000 0 20000 0");
  mbpoll(wire + " -t 4 -r 0 -- 1");
  std::map<int, int> status, pos;
  const auto deadline = Clock::now() + 10s;
  while (Clock::now() < deadline) {
    status = mbpoll_values(mbpoll(wire + " -t 4 -r 32 -c 4"));
    if (status.count(32) && (status[32] & 0x01) && !(status[32] & 0x10)) break;
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(status.count(32));
  EXPECT_EQ(status[32] & 0x03, 0x01) << "enabled, no fault";
  EXPECT_EQ(status[33], 0);
  EXPECT_EQ(status[35], kAxes);
  pos = mbpoll_values(mbpoll(wire + " -t 4:int -B -r 36 -c 6"));
  EXPECT_NEAR(pos[36], 30000, 10) << "within 0.01° (10 mdeg)";
  EXPECT_NEAR(pos[40], -10000, 10);
  EXPECT_NEAR(pos[44], 20000, 10);
  const auto input = mbpoll_values(mbpoll(wire + " -t 3 -r 35 -c 1"));
  EXPECT_EQ(input.at(35), kAxes) << "the read block is also served as input registers";
}

TEST(SimOverTcp, MbpollEnablesAndReachesTargets) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  EXPECT_NE(sim->banner.find("unit id 1"), std::string::npos) << sim->banner;
  mbpoll_enable_and_reach_targets("-m tcp -p " + std::to_string(sim->port) + " 127.0.0.1");
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimOverPty, MbpollEnablesAndReachesTargetsAndTheLinkGoesAway) {
  auto sim = Sim::pty();
  ASSERT_TRUE(sim);
  ASSERT_TRUE(std::filesystem::is_symlink(sim->link));
  mbpoll_enable_and_reach_targets("-m rtu -b 115200 -P none " + sim->link);
  EXPECT_EQ(sim->stop(), 0);
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(sim->link)));
}

// ---- pymodbus ----

TEST(SimOverTcp, PymodbusPeer) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  const auto r = run_process("/usr/bin/python3 " + kPeer + " tcp 127.0.0.1 " + std::to_string(sim->port) + " 3");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("PASS"), std::string::npos) << r.output;
  EXPECT_EQ(sim->stop(SIGINT), 0);
}

TEST(SimOverPty, PymodbusPeer) {
  auto sim = Sim::pty();
  ASSERT_TRUE(sim);
  const auto r = run_process("/usr/bin/python3 " + kPeer + " rtu " + sim->link + " 115200 3");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("PASS"), std::string::npos) << r.output;
  EXPECT_EQ(sim->stop(), 0);
}

// ---- libmodbus clients ----

TEST(SimOverTcp, WatchdogTripsAndClearsAfterResetAndFreshHeartbeats) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  auto c = Client::tcp(sim->port);
  ASSERT_TRUE(c.connect());
  // 500 ms leaves room for a stall of the test process between heartbeats.
  ASSERT_EQ(c.write(kWatchdogReg, 500), 1);
  std::uint16_t hb = 0;
  std::array<std::uint16_t, 4 + 4 * kAxes> fb{};
  auto beat = [&](std::uint16_t control, std::chrono::milliseconds d) {
    const auto end = Clock::now() + d;
    while (Clock::now() < end) {
      ASSERT_EQ(c.cycle(command_block(control, ++hb, {0, 0, 0}), 4 + 4 * kAxes, fb.data()), 4 + 4 * kAxes);
      EXPECT_EQ(fb[2], hb) << "FC23 echoes the heartbeat it carried";
      std::this_thread::sleep_for(10ms);
    }
  };
  beat(1, 300ms);
  EXPECT_EQ(fb[0] & 0x07, 0x01) << "enabled while heartbeats flow";
  // Heartbeat left unchanged: poll (reads do not feed the watchdog) until it trips.
  std::uint16_t status = 0;
  const auto deadline = Clock::now() + 5s;
  while (Clock::now() < deadline && !(status & 0x04)) {
    status = read_one(c, kStatus);
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_EQ(status & 0x06, 0x06) << "fault and watchdog bits";
  EXPECT_EQ(read_one(c, kFaultCode), 1);
  // Fault reset (rising edge) with fresh heartbeats clears it; a new enable edge re-enables.
  beat(0, 50ms);
  beat(2, 50ms);
  EXPECT_EQ(fb[0] & 0x06, 0) << "cleared";
  EXPECT_EQ(fb[1], 0);
  beat(0, 30ms);
  beat(1, 300ms);
  EXPECT_EQ(fb[0] & 0x07, 0x01);
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimOverTcp, ExceptionRepliesAndUnitIds) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  auto c = Client::tcp(sim->port);
  ASSERT_TRUE(c.connect());
  std::uint16_t v[4];
  EXPECT_EQ(c.read(20, 2, v), -1);
  EXPECT_EQ(errno, EMBXILADD) << "between the blocks";
  EXPECT_EQ(c.write(kStatus, 1), -1);
  EXPECT_EQ(errno, EMBXILADD) << "status is read-only";
  EXPECT_EQ(c.write(0, 0x0100), -1);
  EXPECT_EQ(errno, EMBXILVAL) << "undefined control bit";
  std::uint8_t coils[2];
  EXPECT_EQ(modbus_read_bits(c.raw(), 0, 1, coils), -1);
  EXPECT_EQ(errno, EMBXILFUN);
  EXPECT_EQ(c.read(65, 1, v), 1);
  EXPECT_EQ(v[0], 1) << "map version";
  modbus_set_slave(c.raw(), 0xFF);  // TCP's "no unit": reaches the device
  EXPECT_EQ(c.read(35, 1, v), 1);
  EXPECT_EQ(v[0], kAxes);
  modbus_set_slave(c.raw(), 7);
  EXPECT_EQ(c.read(35, 1, v), -1);
  EXPECT_EQ(errno, EMBXGTAR) << "no unit 7 behind this address";
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimOverTcp, ANewConnectionReplacesAStaleOne) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  auto a = Client::tcp(sim->port);
  ASSERT_TRUE(a.connect());
  EXPECT_EQ(read_one(a, 35), kAxes);
  auto b = Client::tcp(sim->port);  // a, half-open from the host's point of view, is left behind
  ASSERT_TRUE(b.connect());
  EXPECT_EQ(read_one(b, 35), kAxes);
  ASSERT_TRUE(a.reconnect());
  EXPECT_EQ(read_one(a, 35), kAxes);
  EXPECT_EQ(sim->stop(), 0);
}

// ---- Modbus TCP framing (MBAP) on a raw socket: what a careless or hostile client sends ----

/// A plain TCP client that sends bytes exactly as given and reads what comes back.
class RawTcp {
 public:
  explicit RawTcp(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawTcp() { ::close(fd_); }
  RawTcp(const RawTcp&) = delete;
  RawTcp& operator=(const RawTcp&) = delete;

  [[nodiscard]] bool connected() const { return connected_; }
  bool send(const std::vector<std::uint8_t>& bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size());
  }
  /// Reads until `n` bytes came, the peer closed, or `timeout` passed.
  std::vector<std::uint8_t> receive(std::size_t n, std::chrono::milliseconds timeout = 3s) {
    std::vector<std::uint8_t> got;
    const auto deadline = Clock::now() + timeout;
    while (got.size() < n && !closed_) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      std::array<std::uint8_t, 512> buf{};
      const ssize_t r = ::recv(fd_, buf.data(), std::min(buf.size(), n - got.size()), 0);
      if (r <= 0) {
        closed_ = true;
        break;
      }
      got.insert(got.end(), buf.begin(), buf.begin() + r);
    }
    return got;
  }
  /// True once the server has closed the connection (waits up to `timeout` for it).
  bool closed_by_peer(std::chrono::milliseconds timeout = 3s) {
    if (!closed_) (void)receive(1, timeout);
    return closed_;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
};

using Bytes = std::vector<std::uint8_t>;

/// An MBAP frame: transaction id, protocol id, the length field as given, unit 1, the PDU.
Bytes mbap(std::uint16_t tid, std::uint16_t protocol, std::uint16_t length, const Bytes& pdu) {
  Bytes b{static_cast<std::uint8_t>(tid >> 8),
          static_cast<std::uint8_t>(tid & 0xFF),
          static_cast<std::uint8_t>(protocol >> 8),
          static_cast<std::uint8_t>(protocol & 0xFF),
          static_cast<std::uint8_t>(length >> 8),
          static_cast<std::uint8_t>(length & 0xFF),
          1};
  b.insert(b.end(), pdu.begin(), pdu.end());
  return b;
}
/// A well-formed frame: the length field counts the unit id and the PDU.
Bytes mbap(std::uint16_t tid, const Bytes& pdu) {
  return mbap(tid, 0, static_cast<std::uint16_t>(pdu.size() + 1), pdu);
}

const Bytes kReadAxisCount{0x03, 0x00, 35, 0x00, 0x01};
/// The reply to kReadAxisCount: 2 data bytes holding the axis count.
Bytes axis_count_reply(std::uint16_t tid) { return mbap(tid, Bytes{0x03, 0x02, 0x00, kAxes}); }

TEST(SimOverTcpFraming, AWellFormedRequestIsAnsweredAndPipelinedOnesInOrder) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  RawTcp c(sim->port);
  ASSERT_TRUE(c.connected());
  ASSERT_TRUE(c.send(mbap(0x1234, kReadAxisCount)));
  EXPECT_EQ(c.receive(11), axis_count_reply(0x1234));
  Bytes two = mbap(7, kReadAxisCount);
  const Bytes second = mbap(8, kReadAxisCount);
  two.insert(two.end(), second.begin(), second.end());
  ASSERT_TRUE(c.send(two));  // one segment, two requests
  Bytes want = axis_count_reply(7);
  const Bytes want8 = axis_count_reply(8);
  want.insert(want.end(), want8.begin(), want8.end());
  EXPECT_EQ(c.receive(22), want);
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimOverTcpFraming, MalformedFramingClosesTheConnectionWithoutAnAnswer) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  struct Case {
    const char* what;
    Bytes frame;
  };
  const std::vector<Case> cases = {
      {"protocol id 1 (not Modbus)", mbap(1, 1, 6, kReadAxisCount)},
      {"protocol id 0xFFFF", mbap(1, 0xFFFF, 6, kReadAxisCount)},
      {"length 8 for a 5-byte FC03 PDU (and the 2 bytes it claims)",
       [] {
         Bytes b = mbap(1, 0, 8, kReadAxisCount);
         b.insert(b.end(), {0x00, 0x00});
         return b;
       }()},
      {"length 5 for a 5-byte FC03 PDU (the unit id not counted)", mbap(1, 0, 5, kReadAxisCount)},
      {"length 0", mbap(1, 0, 0, {})},
      {"length 1 (a unit id and no function code)", mbap(1, 0, 1, {})},
      {"length 255 (a PDU longer than 253 bytes)", mbap(1, 0, 255, Bytes(254, 0x03))},
      {"FC16 whose byte count disagrees with the length field",
       mbap(1, 0, 10, Bytes{0x10, 0x00, 0x40, 0x00, 0x01, 0x04, 0x00, 0x00, 0x00})},
      {"FC23 whose byte count disagrees with the length field",
       mbap(1, 0, 14, Bytes{0x17, 0x00, 0x20, 0x00, 0x01, 0x00, 0x40, 0x00, 0x01, 0x02, 0x00, 0x00, 0x00})},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.what);
    RawTcp c(sim->port);
    ASSERT_TRUE(c.connected());
    ASSERT_TRUE(c.send(k.frame));
    // A following well-formed request on the same stream must not be answered as if the stream
    // were in step: the server hangs up instead.
    (void)c.send(mbap(2, kReadAxisCount));  // may already meet the hang-up
    const Bytes got = c.receive(64, 3s);
    EXPECT_TRUE(got.empty()) << "answered " << got.size() << " bytes";
    EXPECT_TRUE(c.closed_by_peer());
  }
  RawTcp after(sim->port);  // and the server still serves the next client
  ASSERT_TRUE(after.send(mbap(9, kReadAxisCount)));
  EXPECT_EQ(after.receive(11), axis_count_reply(9));
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimOverTcpFraming, AnUnservedFunctionCodeIsSkippedByItsLengthAndNeverCorruptsTheNextRequest) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  RawTcp c(sim->port);
  ASSERT_TRUE(c.connected());
  // FC 0x41 (user-defined, not served) with four data bytes, then a normal read, in one send.
  Bytes b = mbap(0x0101, Bytes{0x41, 0x00, 0x00, 0x00, 0x01});
  const Bytes next = mbap(0x0102, kReadAxisCount);
  b.insert(b.end(), next.begin(), next.end());
  ASSERT_TRUE(c.send(b));
  Bytes want = mbap(0x0101, Bytes{0xC1, 0x01});  // illegal function
  const Bytes want_next = axis_count_reply(0x0102);
  want.insert(want.end(), want_next.begin(), want_next.end());
  EXPECT_EQ(c.receive(want.size()), want);
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimOverTcpFraming, ExceptionRepliesHaveTheFormFunctionOr0x80ThenTheCode) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  RawTcp c(sim->port);
  ASSERT_TRUE(c.connected());
  for (const int fc : {0x01, 0x2B, 0x7F, 0x80, 0x81, 0x83, 0x90, 0xAB, 0xFF}) {
    SCOPED_TRACE("function code " + std::to_string(fc));
    const auto f = static_cast<std::uint8_t>(fc);
    ASSERT_TRUE(c.send(mbap(static_cast<std::uint16_t>(fc), Bytes{f, 0x00, 0x00, 0x00, 0x01})));
    EXPECT_EQ(c.receive(9), mbap(static_cast<std::uint16_t>(fc), Bytes{static_cast<std::uint8_t>(f | 0x80), 0x01}));
  }
  ASSERT_TRUE(c.send(mbap(3, Bytes{0x03, 0x00, 0x00, 0x00, 0x00})));  // a zero quantity
  EXPECT_EQ(c.receive(9), mbap(3, Bytes{0x83, 0x03}));
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimOverTcpFraming, AFrameThatStopsHalfWayIsDroppedWithTheConnection) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  RawTcp c(sim->port);
  ASSERT_TRUE(c.connected());
  const Bytes full = mbap(1, kReadAxisCount);
  ASSERT_TRUE(c.send(Bytes(full.begin(), full.begin() + 9)));  // two bytes short, then silence
  EXPECT_TRUE(c.receive(1, 3s).empty());
  EXPECT_TRUE(c.closed_by_peer(3s));
  EXPECT_EQ(sim->stop(), 0);
}

// ---- the watchdog seen from pymodbus ----

TEST(SimOverTcp, ArmingTheWatchdogStartsAFreshWindowPymodbus) {
  auto sim = Sim::tcp();
  ASSERT_TRUE(sim);
  const auto r = run_process("/usr/bin/python3 " + kWatchdogPeer + " 127.0.0.1 " + std::to_string(sim->port));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("PASS"), std::string::npos) << r.output;
  EXPECT_EQ(sim->stop(), 0);
}

struct Rate {
  double best_hz = 0.0;
  double median_hz = 0.0;
};

/// Cycles per second of a tight FC23 loop, best and median of several windows.
Rate fc23_rate(Client& c, int windows, int cycles_per_window) {
  std::array<std::uint16_t, 4 + 4 * kAxes> fb{};
  const auto cmd = command_block(0, 0, {0, 0, 0});
  std::vector<double> rates;
  EXPECT_EQ(c.cycle(cmd, 4 + 4 * kAxes, fb.data()), 4 + 4 * kAxes);  // the window starts at a reply
  for (int w = 0; w < windows; ++w) {
    const auto t0 = Clock::now();
    int ok = 0;
    for (int k = 0; k < cycles_per_window; ++k) ok += c.cycle(cmd, 4 + 4 * kAxes, fb.data()) > 0 ? 1 : 0;
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_EQ(ok, cycles_per_window);
    rates.push_back(cycles_per_window / s);
  }
  std::sort(rates.begin(), rates.end());
  return {rates.back(), rates[rates.size() / 2]};
}

TEST(SimOverPty, Fc23RateIsWithinTenPercentOfTheWireLimitAndNotAbove) {
  auto sim = Sim::pty();
  ASSERT_TRUE(sim);
  auto c = Client::rtu(sim->link);
  ASSERT_TRUE(c.connect());
  const double limit = codec::wire_limit_hz(RegisterMap{}, kAxes, {115200, 'N', 8, 1});
  ASSERT_NEAR(limit, 97.36, 0.01);
  Rate r;
  // Best of 8 windows of ~0.2 s: a stall spoils a window, not the figure. Retried as a whole
  // only for the lower bound (a loaded machine is slow, never fast).
  for (int attempt = 0; attempt < 3 && r.best_hz < 0.9 * limit; ++attempt) r = fc23_rate(c, 8, 20);
  std::cout << "[ rate     ] FC23 at 115200 8N1, 3 axes: best " << r.best_hz << " /s, median " << r.median_hz
            << " /s, wire limit " << limit << " /s (" << 100.0 * r.best_hz / limit << " %)\n";
  EXPECT_GE(r.best_hz, 0.9 * limit);
  EXPECT_LE(r.best_hz, limit * 1.002) << "faster than the line allows";
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimOverPty, NoWireTimingAnswersAtPtySpeed) {
  auto sim = Sim::pty({"--no-wire-timing"});
  ASSERT_TRUE(sim);
  auto c = Client::rtu(sim->link);
  ASSERT_TRUE(c.connect());
  const double limit = codec::wire_limit_hz(RegisterMap{}, kAxes, {115200, 'N', 8, 1});
  const Rate r = fc23_rate(c, 5, 40);
  std::cout << "[ rate     ] FC23 without wire timing: best " << r.best_hz << " /s\n";
  EXPECT_GT(r.best_hz, 2.0 * limit);
  EXPECT_EQ(sim->stop(), 0);
}

// ---- fault injection from the command line ----

TEST(SimFaults, DropRepliesLosesSomeAnswersButExecutesTheRequests) {
  auto sim = Sim::tcp({"--drop-replies", "50", "--seed", "7"});
  ASSERT_TRUE(sim);
  auto c = Client::tcp(sim->port, 150ms);
  ASSERT_TRUE(c.connect());
  int failed = 0;
  for (int k = 1; k <= 30; ++k) {
    if (c.write(1, static_cast<std::uint16_t>(k)) != 1) {
      ++failed;
      ASSERT_TRUE(c.reconnect());
    }
  }
  // 30 draws at 50 %: 15 ± 2.7; the bounds are 3.7 sigma out (a stall could add a timeout).
  EXPECT_GE(failed, 5);
  EXPECT_LE(failed, 25);
  // The last write reached the device whether or not its answer did.
  c.set_timeout(2s);
  std::uint16_t echo = 0;
  for (int attempt = 0; attempt < 20 && echo != 30; ++attempt) {
    std::uint16_t v = 0;
    if (c.read(kEcho, 1, &v) == 1)
      echo = v;
    else
      ASSERT_TRUE(c.reconnect());
  }
  EXPECT_EQ(echo, 30);
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimFaults, DelayRepliesOutlastsAShortTimeout) {
  auto sim = Sim::tcp({"--delay-replies", "300"});
  ASSERT_TRUE(sim);
  auto c = Client::tcp(sim->port, 100ms);
  ASSERT_TRUE(c.connect());
  std::uint16_t v = 0;
  EXPECT_EQ(c.read(35, 1, &v), -1) << "a reply delayed 300 ms cannot beat a 100 ms timeout";
  EXPECT_EQ(errno, ETIMEDOUT);
  ASSERT_TRUE(c.reconnect());
  c.set_timeout(5s);
  EXPECT_EQ(c.read(35, 1, &v), 1);
  EXPECT_EQ(v, kAxes);
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimFaults, CorruptCrcOnRtu) {
  auto sim = Sim::pty({"--corrupt-crc", "100"});
  ASSERT_TRUE(sim);
  auto c = Client::rtu(sim->link, 500ms);
  ASSERT_TRUE(c.connect());
  for (int k = 0; k < 3; ++k) {
    std::uint16_t v = 0;
    EXPECT_EQ(c.read(35, 1, &v), -1);
    EXPECT_EQ(errno, EMBBADCRC) << modbus_strerror(errno);
    modbus_flush(c.raw());
  }
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimFaults, CorruptCrcIsRefusedOnTcp) {
  const auto r = run_process(kSim + " --device " + kGimbal + " --listen tcp:127.0.0.1:0 --corrupt-crc 5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--corrupt-crc: Modbus TCP frames carry no CRC"), std::string::npos) << r.output;
}

/// Reads until one fails (at most `within`); true if one did.
bool reads_until_failure(Client& c, std::chrono::milliseconds within) {
  const auto deadline = Clock::now() + within;
  while (Clock::now() < deadline) {
    std::uint16_t v = 0;
    if (c.read(35, 1, &v) != 1) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

TEST(SimFaults, CloseAtDropsTheTcpConnectionAndAllowsAReconnect) {
  auto sim = Sim::tcp({"--close-at", "0.4"});
  ASSERT_TRUE(sim);
  auto c = Client::tcp(sim->port, 500ms);
  ASSERT_TRUE(c.connect());
  EXPECT_EQ(read_one(c, 35), kAxes);
  EXPECT_TRUE(reads_until_failure(c, 5s));
  ASSERT_TRUE(c.reconnect());
  EXPECT_EQ(read_one(c, 35), kAxes);
  EXPECT_FALSE(reads_until_failure(c, 300ms)) << "it closes once";
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimFaults, CloseAtHangsUpThePtyAndTheLinkPointsToAFreshOne) {
  auto sim = Sim::pty({"--close-at", "0.4", "--no-wire-timing"});
  ASSERT_TRUE(sim);
  const auto first = std::filesystem::read_symlink(sim->link);
  auto c = Client::rtu(sim->link, 300ms);
  ASSERT_TRUE(c.connect());
  EXPECT_EQ(read_one(c, 35), kAxes);
  EXPECT_TRUE(reads_until_failure(c, 5s));
  EXPECT_NE(std::filesystem::read_symlink(sim->link), first);
  ASSERT_TRUE(c.reconnect());
  std::uint16_t v = 0;
  int ok = 0;
  for (int attempt = 0; attempt < 5 && ok == 0; ++attempt) ok = c.read(35, 1, &v) == 1 ? 1 : 0;
  EXPECT_EQ(ok, 1);
  EXPECT_EQ(v, kAxes);
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimFaults, StopAnsweringSilencesTheDeviceForGood) {
  auto sim = Sim::tcp({"--stop-answering-at", "0.3"});
  ASSERT_TRUE(sim);
  auto c = Client::tcp(sim->port, 200ms);
  ASSERT_TRUE(c.connect());
  EXPECT_TRUE(reads_until_failure(c, 5s));
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(c.reconnect()) << "the port stays open";
    std::uint16_t v = 0;
    EXPECT_EQ(c.read(35, 1, &v), -1);
    EXPECT_EQ(errno, ETIMEDOUT);
  }
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimFaults, DriveFaultAtLatchesFault4UntilReset) {
  auto sim = Sim::tcp({"--drive-fault-at", "0.2"});
  ASSERT_TRUE(sim);
  auto c = Client::tcp(sim->port);
  ASSERT_TRUE(c.connect());
  std::uint16_t st[2] = {0, 0};
  const auto deadline = Clock::now() + 5s;
  while (Clock::now() < deadline && !(st[0] & 0x02)) {
    ASSERT_EQ(c.read(kStatus, 2, st), 2);
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_EQ(st[0] & 0x02, 0x02);
  EXPECT_EQ(st[1], 4);
  ASSERT_EQ(c.write(0, 2), 1);  // fault reset
  ASSERT_EQ(c.read(kStatus, 2, st), 2);
  EXPECT_EQ(st[0] & 0x02, 0);
  EXPECT_EQ(st[1], 0);
  EXPECT_EQ(sim->stop(), 0);
}

TEST(SimFaults, FreezeFeedbackStopsPositionsWhileStatusStaysLive) {
  auto sim = Sim::tcp({"--freeze-feedback-at", "0.2"});
  ASSERT_TRUE(sim);
  auto c = Client::tcp(sim->port);
  ASSERT_TRUE(c.connect());
  std::this_thread::sleep_for(600ms);  // well past the freeze
  ASSERT_EQ(c.write(kWatchdogReg, 0), 1);
  ASSERT_EQ(c.write_many(0, command_block(0, 1, {5000, 0, 0})), 2 + 4 * kAxes);
  ASSERT_EQ(c.write(0, 1), 1);
  std::this_thread::sleep_for(800ms);  // a 5° move takes about 0.2 s
  std::array<std::uint16_t, 4 + 4 * kAxes> fb{};
  ASSERT_EQ(c.read(kStatus, 4 + 4 * kAxes, fb.data()), 4 + 4 * kAxes);
  EXPECT_EQ(fb[0] & 0x01, 0x01) << "the status is live: enabled";
  EXPECT_EQ(fb[2], 1) << "and so is the heartbeat echo";
  EXPECT_EQ(position_mdeg(fb.data(), 0), 0) << "the position is stuck where it froze";
  EXPECT_EQ(sim->stop(), 0);
}

// ---- the command line ----

TEST(SimCli, BadInputExitsTwoWithAMessage) {
  struct Case {
    std::string args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"--listen tcp:127.0.0.1:0", "--device is required"},
      {"--device " + kGimbal, "give exactly one of --listen tcp:HOST:PORT or --pty LINK"},
      {"--device " + kGimbal + " --listen udp:1:2", "--listen: expected tcp:HOST:PORT"},
      {"--device " + kGimbal + " --listen tcp:example.com:1502", "HOST must be a numeric IPv4 address"},
      {"--device " + kGimbal + " --listen tcp:127.0.0.1:99999", "PORT must be 0..65535"},
      {"--device " + kGimbal + " --listen tcp:127.0.0.1:0 --pty /tmp/x", "excludes"},
      {"--device " + kGimbal + " --listen tcp:127.0.0.1:0 --unit-id 300", "--unit-id: must be 1..247"},
      {"--device " + kGimbal + " --pty /tmp/x --baud 12345", "--baud: 12345 is not a standard serial rate"},
      {"--device " + kGimbal + " --listen tcp:127.0.0.1:0 --drop-replies 150", "--drop-replies: must be in [0, 100]"},
      {"--device " + kGimbal + " --listen tcp:127.0.0.1:0 --delay-replies -1", "--delay-replies: must be 0..10000 ms"},
      {"--device " + kGimbal + " --listen tcp:127.0.0.1:0 --close-at -2", "fault times must be"},
      {"--device " + kGimbal + " --listen tcp:127.0.0.1:0 --bogus", "--bogus"},
      {"--device /nonexistent.yaml --listen tcp:127.0.0.1:0", "/nonexistent.yaml:1:1: cannot open the file"},
      {"--device " + kGimbal + " --listen tcp:127.0.0.1:0 --drive-fault-at 1 --fault-unit 2",
       "--fault-unit: needs a CiA 402 device"},
  };
  for (const auto& c : cases) {
    const auto r = run_process(kSim + " " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
}

TEST(SimCli, BadSimSectionNamesFileLineColumnAndField) {
  TempFile f(R"(kinematics: pan_tilt
axes:
  - {name: pan,  axis: [0, 0, 1], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400}
  - {name: tilt, axis: [0, 1, 0], min_deg: -90,  max_deg: 30,  max_vel_dps: 90,  max_acc_dps2: 300}
sim:
  noise_mdeg: -3
)",
             "dev.yaml");
  const auto r = run_process(kSim + " --device " + f.path() + " --listen tcp:127.0.0.1:0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("dev.yaml:6:15: sim.noise_mdeg: must be in [0, 1000]"), std::string::npos) << r.output;
}

TEST(SimCli, PrintsEndpointAndUnitIdAndRefusesToReplaceAFile) {
  auto sim = Sim::pty({"--unit-id", "9", "--baud", "19200"});
  ASSERT_TRUE(sim);
  EXPECT_NE(sim->banner.find("listening on pty:" + sim->link + " (/dev/pts/"), std::string::npos) << sim->banner;
  EXPECT_NE(sim->banner.find("unit id 9, 19200 8N1, wire timing on"), std::string::npos) << sim->banner;
  auto c = Client::rtu(sim->link, 1s);
  modbus_set_slave(c.raw(), 9);
  ASSERT_TRUE(c.connect());
  EXPECT_EQ(read_one(c, 35), kAxes);
  EXPECT_EQ(sim->stop(), 0);

  TempFile blocker("not a link", "ttyBUSY");
  const auto r = run_process(kSim + " --device " + kGimbal + " --pty " + blocker.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("exists and is not a symlink"), std::string::npos) << r.output;
}

// ---- a line of CiA 402 drives (registers: {profile: cia402}) ----

const char* const kWristCia402 = R"(name: test-wrist-cia402
kinematics: wrist3
axes:
  - {name: a1, axis: [1, 0, 0], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400, unit_id: 1, counts_per_deg: 364.0888889}
  - {name: a2, axis: [0, 1, 0], min_deg: -90, max_deg: 30, max_vel_dps: 90, max_acc_dps2: 300, unit_id: 2, counts_per_deg: 364.0888889}
  - {name: a3, axis: [1, 0, 0], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400, unit_id: 3, counts_per_deg: -100}
rate_hz: 50
transport: {kind: modbus_tcp, host: 127.0.0.1, port: 1502}
registers:
  profile: cia402
  mode: csp
)";

// The device-file loader learns the profile in its own change: until it reads this file, the
// end-to-end tests below have nothing to serve.
bool loader_reads_cia402(const std::string& path) {
  const auto r = run_process(kSim + " --device " + path + " --listen tcp:999.0.0.1:0");
  return r.output.find("HOST must be a numeric IPv4 address") != std::string::npos;
}

TEST(SimCia402, ServesTheLineAndLogsEveryUnitsSteps) {
  TempFile f(kWristCia402, "wrist.yaml");
  if (!loader_reads_cia402(f.path())) GTEST_SKIP() << "the device-file loader does not read the cia402 profile yet";
  const std::string log = f.dir() + "/sim.log";
  ChildProcess sim(
      {kSim, "--device", f.path(), "--listen", "tcp:127.0.0.1:0", "--drive-fault-at", "1.5", "--fault-unit", "2"}, log);
  ASSERT_TRUE(sim.wait_for("serving 3 CiA 402 drives (units 1, 2, 3) on tcp:127.0.0.1:", 10s));
  const auto banner = sim.wait_for("listening on", 10s);
  ASSERT_TRUE(banner);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(*banner, m, std::regex("listening on tcp:127\\.0\\.0\\.1:([0-9]+)"))) << *banner;
  modbus_t* ctx = modbus_new_tcp("127.0.0.1", std::stoi(m[1]));
  modbus_set_response_timeout(ctx, 2, 0);
  ASSERT_EQ(modbus_connect(ctx), 0);
  constexpr int kCw = 0x6040, kSw = 0x6041, kErr = 0x603F, kMode = 0x6060;
  for (int u : {1, 2, 3}) {
    modbus_set_slave(ctx, u);
    ASSERT_EQ(modbus_write_register(ctx, kMode, 8), 1) << modbus_strerror(errno);
    for (const std::uint16_t cw : std::array<std::uint16_t, 3>{0x06, 0x07, 0x0F})
      ASSERT_EQ(modbus_write_register(ctx, kCw, cw), 1);
  }
  std::this_thread::sleep_for(1700ms);
  std::uint16_t sw = 0, err = 0;
  modbus_set_slave(ctx, 2);
  ASSERT_EQ(modbus_read_registers(ctx, kSw, 1, &sw), 1);
  EXPECT_EQ(sw & 0x4F, 0x08) << "unit 2 in fault";
  ASSERT_EQ(modbus_read_registers(ctx, kErr, 1, &err), 1);
  EXPECT_EQ(err, 0x2310);
  for (int u : {1, 3}) {
    modbus_set_slave(ctx, u);
    ASSERT_EQ(modbus_read_registers(ctx, kSw, 1, &sw), 1);
    EXPECT_EQ(sw & 0x6F, 0x27) << "unit " << u << " still in operation enabled";
  }
  modbus_set_slave(ctx, 7);
  EXPECT_EQ(modbus_read_registers(ctx, kSw, 1, &sw), -1);
  EXPECT_EQ(errno, EMBXGTAR);
  modbus_close(ctx);
  modbus_free(ctx);
  EXPECT_EQ(sim.stop(SIGTERM, 5s), 0);

  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t at = 0;
  for (int u : {1, 2, 3}) {
    const std::string who = "unit " + std::to_string(u) + " (a" + std::to_string(u) + "): ";
    for (const char* step : {"switch on disabled -> ready to switch on", "ready to switch on -> switched on",
                             "switched on -> operation enabled"}) {
      const std::size_t found = text.find(who + step, at);
      ASSERT_NE(found, std::string::npos) << who << step << "\n" << text;
      at = found;
    }
  }
  EXPECT_NE(text.find("unit 2 (a2): operation enabled -> fault reaction active: error 0x2310"), std::string::npos)
      << text;
}

TEST(SimCia402, RefusesTheSingleUnitOptions) {
  TempFile f(kWristCia402, "wrist.yaml");
  if (!loader_reads_cia402(f.path())) GTEST_SKIP() << "the device-file loader does not read the cia402 profile yet";
  const std::string base = kSim + " --device " + f.path() + " --listen tcp:127.0.0.1:0 ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--unit-id 4", "--unit-id: a CiA 402 line has one unit per axis"},
      {"--drive-fault-at 1 --fault-unit 9", "--fault-unit: 9 is not a unit id of the device file"},
      {"--fault-unit 2", "--fault-unit: needs --drive-fault-at"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = run_process(base + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
  }
}

}  // namespace

}  // namespace qservo::test

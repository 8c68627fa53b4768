// The line of CiA 402 drives on real wires, in process: the shared Modbus server over TCP (one
// endpoint, units by the MBAP unit id) and over RTU on a pty (several units on one line), with
// libmodbus as the master (modbus_set_slave per unit). Timing is the line's own business
// (cia402_line_test on the simulated clock); here only what needs a wire.
#include <errno.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <modbus.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <termios.h>
#include <unistd.h>

#include <thread>

#include "qservo/sim/cia402_line.hpp"
#include "qservo/sim/modbus_request.hpp"
#include "qservo/sim/modbus_server.hpp"
#include "sim/cia402_fixtures.hpp"
#include "support/temp_file.hpp"

namespace qservo::sim {
namespace {
using namespace qservo::test;
using cia402::State;
namespace obj = cia402;

constexpr std::uint16_t kCw = obj::kControlwordIndex, kSw = obj::kStatuswordIndex, kErr = obj::kErrorCodeIndex,
                        kMode = obj::kModesOfOperationIndex, kPos = obj::kPositionActualIndex,
                        kTarget = obj::kTargetPositionIndex;

class Serving {
 public:
  explicit Serving(ServerOptions opt) {
    opt.cia402 = wrist_profile();
    auto s = ModbusServer::create(wrist_model(), SimParams{}, opt);
    if (!s) {
      ADD_FAILURE() << s.error().what();
      return;
    }
    server = std::move(*s);
    thread = std::thread([this] { server->serve(stop); });
  }
  ~Serving() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  std::unique_ptr<ModbusServer> server;
  std::atomic<bool> stop{false};
  std::thread thread;
};

State state_of(modbus_t* ctx, int unit) {
  modbus_set_slave(ctx, unit);
  std::uint16_t sw = 0;
  if (modbus_read_registers(ctx, kSw, 1, &sw) != 1) return State::kUnknown;
  return obj::decode_state(sw);
}

bool command(modbus_t* ctx, int unit, obj::Command c) {
  modbus_set_slave(ctx, unit);
  return modbus_write_register(ctx, kCw, obj::word(c)) == 1;
}

// The whole contract a host relies on, over whichever wire `ctx` is connected to.
void walk_the_line(modbus_t* ctx, ModbusServer& server) {
  for (int u : {1, 2, 3}) {
    SCOPED_TRACE("unit " + std::to_string(u));
    modbus_set_slave(ctx, u);
    ASSERT_EQ(modbus_write_register(ctx, kMode, obj::kModeCsp), 1) << modbus_strerror(errno);
    EXPECT_EQ(state_of(ctx, u), State::kSwitchOnDisabled);
    ASSERT_TRUE(command(ctx, u, obj::Command::kShutdown));
    EXPECT_EQ(state_of(ctx, u), State::kReadyToSwitchOn);
    ASSERT_TRUE(command(ctx, u, obj::Command::kSwitchOn));
    EXPECT_EQ(state_of(ctx, u), State::kSwitchedOn);
    ASSERT_TRUE(command(ctx, u, obj::Command::kEnableOperation));
    EXPECT_EQ(state_of(ctx, u), State::kOperationEnabled);
  }
  // Unit 2 to -5°: position_actual follows in counts; the others hold.
  const std::int32_t target = obj::to_counts(-5 * kRadPerDeg, kCountsPerDeg);
  const std::vector<std::uint16_t> w = i32(target);
  modbus_set_slave(ctx, 2);
  std::uint16_t fb[kPos + 2 - kSw] = {};
  bool reached = false;
  for (int k = 0; k < 200 && !reached; ++k) {
    ASSERT_EQ(modbus_write_and_read_registers(ctx, kTarget, 2, w.data(), kSw, kPos + 2 - kSw, fb), kPos + 2 - kSw)
        << modbus_strerror(errno);
    reached = (fb[0] & obj::kSwTargetReached) != 0;
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(reached);
  const std::int32_t pos = static_cast<std::int32_t>((std::uint32_t{fb[kPos - kSw]} << 16) | fb[kPos - kSw + 1]);
  EXPECT_NEAR(pos, target, 1);
  EXPECT_NEAR(server.feedback().position_rad[1], -5 * kRadPerDeg, 1e-4);
  EXPECT_NEAR(server.feedback().position_rad[0], 0.0, 1e-6);
  // Address rules over the wire.
  std::uint16_t v = 0;
  EXPECT_EQ(modbus_write_register(ctx, kSw, 0), -1);
  EXPECT_EQ(errno, EMBXILADD) << "statusword is read-only";
  EXPECT_EQ(modbus_read_registers(ctx, 0, 1, &v), -1);
  EXPECT_EQ(errno, EMBXILADD);
}

TEST(Cia402Server, TcpRoutesByUnitId) {
  ServerOptions opt;
  opt.port = 0;
  opt.faults.drive_fault_at = 60s;  // far away: this test's fault is not timed
  Serving s(opt);
  ASSERT_TRUE(s.server);
  EXPECT_EQ(s.server->endpoint().rfind("tcp:127.0.0.1:", 0), 0u);
  modbus_t* ctx = modbus_new_tcp("127.0.0.1", s.server->port());
  modbus_set_response_timeout(ctx, 2, 0);
  ASSERT_EQ(modbus_connect(ctx), 0);
  walk_the_line(ctx, *s.server);
  // A unit that is not behind this endpoint: gateway target failed.
  modbus_set_slave(ctx, 4);
  std::uint16_t v = 0;
  EXPECT_EQ(modbus_read_registers(ctx, kSw, 1, &v), -1);
  EXPECT_EQ(errno, EMBXGTAR);
  modbus_set_slave(ctx, 0xFF);
  EXPECT_EQ(modbus_read_registers(ctx, kSw, 1, &v), -1) << "three drives: 0xFF names none of them";
  EXPECT_EQ(errno, EMBXGTAR);
  modbus_set_slave(ctx, 1);
  EXPECT_EQ(modbus_read_registers(ctx, kSw, 1, &v), 1) << "the connection survives exceptions";
  modbus_close(ctx);
  modbus_free(ctx);
}

TEST(Cia402Server, LogsEachUnitsStateChangesInOrder) {
  // qservo-sim's log is what a test of the executable reads: every step of every unit.
  const auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256);
  const auto previous = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("cia402-test", sink));
  struct Restore {
    std::shared_ptr<spdlog::logger> logger;
    ~Restore() { spdlog::set_default_logger(logger); }
  } restore{previous};
  {
    ServerOptions opt;
    opt.port = 0;
    Serving s(opt);
    ASSERT_TRUE(s.server);
    modbus_t* ctx = modbus_new_tcp("127.0.0.1", s.server->port());
    modbus_set_response_timeout(ctx, 2, 0);
    ASSERT_EQ(modbus_connect(ctx), 0);
    for (int u : {3, 1, 2}) {
      ASSERT_TRUE(command(ctx, u, obj::Command::kShutdown));
      ASSERT_TRUE(command(ctx, u, obj::Command::kSwitchOn));
      ASSERT_TRUE(command(ctx, u, obj::Command::kEnableOperation));
    }
    std::this_thread::sleep_for(20ms);  // the dynamics thread logs every millisecond
    modbus_close(ctx);
    modbus_free(ctx);
  }
  std::string log;
  for (const std::string& line : sink->last_formatted()) log += line;
  std::size_t at = 0;
  for (int u : {3, 1, 2}) {
    const std::string who = "unit " + std::to_string(u) + " (a" + std::to_string(u) + "): ";
    for (const char* step : {"switch on disabled -> ready to switch on", "ready to switch on -> switched on",
                             "switched on -> operation enabled"}) {
      const std::size_t found = log.find(who + step, at);
      ASSERT_NE(found, std::string::npos) << who << step << " after offset " << at << " in\n" << log;
      at = found;
    }
  }
}

TEST(Cia402Server, AFaultOnOneUnitOverTcp) {
  ServerOptions opt;
  opt.port = 0;
  opt.faults.drive_fault_at = 300ms;
  opt.faults.fault_unit = 2;
  Serving s(opt);
  ASSERT_TRUE(s.server);
  modbus_t* ctx = modbus_new_tcp("127.0.0.1", s.server->port());
  modbus_set_response_timeout(ctx, 2, 0);
  ASSERT_EQ(modbus_connect(ctx), 0);
  std::this_thread::sleep_for(400ms);
  EXPECT_EQ(state_of(ctx, 2), State::kFault);
  std::uint16_t err = 0;
  modbus_set_slave(ctx, 2);
  ASSERT_EQ(modbus_read_registers(ctx, kErr, 1, &err), 1);
  EXPECT_EQ(err, 0x2310);
  EXPECT_EQ(state_of(ctx, 1), State::kSwitchOnDisabled);
  EXPECT_EQ(state_of(ctx, 3), State::kSwitchOnDisabled);
  // Fault reset: bit 7 low, then high.
  ASSERT_TRUE(command(ctx, 2, obj::Command::kDisableVoltage));
  ASSERT_TRUE(command(ctx, 2, obj::Command::kFaultReset));
  EXPECT_EQ(state_of(ctx, 2), State::kSwitchOnDisabled);
  ASSERT_EQ(modbus_read_registers(ctx, kErr, 1, &err), 1);
  EXPECT_EQ(err, 0);
  modbus_close(ctx);
  modbus_free(ctx);
}

TEST(Cia402Server, RtuOnAPtyCarriesEveryUnit) {
  TempFile dir("", "unused");
  ServerOptions opt;
  opt.wire = Wire::kPty;
  opt.link = dir.dir() + "/ttyLINE";
  opt.wire_timing = false;
  Serving s(opt);
  ASSERT_TRUE(s.server);
  modbus_t* ctx = modbus_new_rtu(opt.link.c_str(), 115200, 'N', 8, 1);
  modbus_set_response_timeout(ctx, 1, 0);
  ASSERT_EQ(modbus_connect(ctx), 0);
  walk_the_line(ctx, *s.server);
  // A unit not on the line: nobody answers (a timeout, no exception), and the line stays usable.
  modbus_set_response_timeout(ctx, 0, 200000);
  modbus_set_slave(ctx, 9);
  std::uint16_t v = 0;
  EXPECT_EQ(modbus_read_registers(ctx, kSw, 1, &v), -1);
  EXPECT_EQ(errno, ETIMEDOUT);
  modbus_flush(ctx);
  modbus_set_response_timeout(ctx, 1, 0);
  EXPECT_EQ(state_of(ctx, 3), State::kOperationEnabled);
  // Broadcast: every drive executes, none answers.
  // libmodbus 3.1.6 waits for a reply to a broadcast too: its call times out by design here.
  modbus_set_slave(ctx, 0);
  modbus_set_response_timeout(ctx, 0, 100000);
  (void)modbus_write_register(ctx, kCw, obj::word(obj::Command::kShutdown));
  modbus_flush(ctx);
  modbus_set_response_timeout(ctx, 1, 0);
  std::this_thread::sleep_for(50ms);
  for (int u : {1, 2, 3}) EXPECT_EQ(state_of(ctx, u), State::kReadyToSwitchOn) << "unit " << u;
  modbus_close(ctx);
  modbus_free(ctx);
}

TEST(Cia402Server, RtuResynchronisesAfterABadFrame) {
  TempFile dir("", "unused");
  ServerOptions opt;
  opt.wire = Wire::kPty;
  opt.link = dir.dir() + "/ttyLINE";
  opt.wire_timing = false;
  Serving s(opt);
  ASSERT_TRUE(s.server);
  const int fd = ::open(opt.link.c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(fd, 0);
  termios tio{};
  tcgetattr(fd, &tio);
  cfmakeraw(&tio);
  tcsetattr(fd, TCSANOW, &tio);
  // A bad CRC, then after the silence a good request for unit 3: only the good one is answered.
  std::vector<std::uint8_t> bad{0x03, 0x03, 0x60, 0x41, 0x00, 0x01, 0x00, 0x00};
  ASSERT_EQ(::write(fd, bad.data(), bad.size()), static_cast<ssize_t>(bad.size()));
  std::this_thread::sleep_for(50ms);
  std::vector<std::uint8_t> good{0x03, 0x03, 0x60, 0x41, 0x00, 0x01};
  const std::uint16_t crc = crc16(good);
  good.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  good.push_back(static_cast<std::uint8_t>(crc >> 8));
  ASSERT_EQ(::write(fd, good.data(), good.size()), static_cast<ssize_t>(good.size()));
  std::array<std::uint8_t, 64> reply{};
  std::size_t got = 0;
  for (int k = 0; k < 100 && got < 7; ++k) {
    const ssize_t n = ::read(fd, reply.data() + got, reply.size() - got);
    if (n > 0) got += static_cast<std::size_t>(n);
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(got, 7u);
  EXPECT_EQ(reply[0], 3);
  EXPECT_EQ(reply[1], 0x03);
  EXPECT_EQ(reply[2], 2);
  EXPECT_EQ((reply[3] << 8) | reply[4], obj::state_bits(State::kSwitchOnDisabled));
  const std::uint16_t rc = crc16(std::span<const std::uint8_t>(reply.data(), 5));
  EXPECT_EQ(reply[5], rc & 0xFF);
  EXPECT_EQ(reply[6], rc >> 8);
  ::close(fd);
}

}  // namespace
}  // namespace qservo::sim

// The byte wire end to end: ByteServer (a real pty, a real UDP socket) in front of a tiny test
// ByteDevice, reached by the host's ByteLink. The device's protocol is made up for the test:
//
//   0xAA  len  payload[len]  sum      (sum: the 8-bit sum of the payload)
//
// It echoes every valid frame it receives (one reply each) and, when asked, sends an
// unsolicited frame {'T', n} every `period` ms, so the wire's framing, timing, faults and both
// backends are checked without any real protocol's rules.
#include "qservo/sim/byte_server.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <thread>
#include <vector>

#include "byte_link.hpp"

namespace qservo::sim {
namespace {

using namespace std::chrono_literals;
using drivers::detail::ByteLink;

constexpr std::uint8_t kStart = 0xAA;
constexpr std::uint8_t kEcho = 'E';
constexpr std::uint8_t kTick = 'T';

std::uint8_t sum_of(std::span<const std::uint8_t> p) {
  std::uint8_t s = 0;
  for (const auto b : p) s = static_cast<std::uint8_t>(s + b);
  return s;
}

std::vector<std::uint8_t> frame(std::vector<std::uint8_t> payload) {
  std::vector<std::uint8_t> f{kStart, static_cast<std::uint8_t>(payload.size())};
  f.insert(f.end(), payload.begin(), payload.end());
  f.push_back(sum_of(payload));
  return f;
}

// A frame as either end parses it.
struct Parsed {
  std::vector<std::uint8_t> payload;
  bool sum_ok = false;
};

// Incremental framer: resynchronises on kStart, keeps an incomplete tail for the next chunk.
class Framer {
 public:
  void feed(std::span<const std::uint8_t> in, std::vector<Parsed>& out) {
    buf_.insert(buf_.end(), in.begin(), in.end());
    for (;;) {
      while (!buf_.empty() && buf_.front() != kStart) buf_.erase(buf_.begin());
      if (buf_.size() < 2) return;
      const std::size_t n = buf_[1];
      if (buf_.size() < n + 3) return;
      Parsed p;
      p.payload.assign(buf_.begin() + 2, buf_.begin() + 2 + static_cast<std::ptrdiff_t>(n));
      p.sum_ok = sum_of(p.payload) == buf_[n + 2];
      out.push_back(std::move(p));
      buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(n + 3));
    }
  }

 private:
  std::vector<std::uint8_t> buf_;
};

struct DeviceRecord {
  std::atomic<int> received{0};  // valid frames the device executed
  std::atomic<int> chunks{0};    // receive() calls
};

class EchoDevice final : public ByteDevice {
 public:
  EchoDevice(std::shared_ptr<DeviceRecord> record, int period_ms) : record_(std::move(record)), period_ms_(period_ms) {}
  void receive(DeviceTime t, std::span<const std::uint8_t> in, ByteReplies& out) override {
    now_ = t;
    ++record_->chunks;
    parsed_.clear();
    framer_.feed(in, parsed_);
    for (auto& p : parsed_) {
      if (!p.sum_ok) continue;
      ++record_->received;
      std::vector<std::uint8_t> reply{kEcho};
      reply.insert(reply.end(), p.payload.begin(), p.payload.end());
      out.emit(frame(reply));
    }
  }
  void advance(DeviceTime t, ByteReplies& out) override {
    now_ = t;
    if (period_ms_ <= 0) return;
    const auto due = std::chrono::milliseconds(period_ms_) * (ticks_ + 1);
    if (t >= due) {
      ++ticks_;
      out.emit(frame({kTick, static_cast<std::uint8_t>(ticks_)}));
    }
  }
  void report() override {}
  [[nodiscard]] DeviceFeedback feedback() const noexcept override { return {}; }
  [[nodiscard]] const char* describe() const noexcept override { return "test echo device"; }

 private:
  std::shared_ptr<DeviceRecord> record_;
  int period_ms_;
  int ticks_ = 0;
  DeviceTime now_{};
  Framer framer_;
  std::vector<Parsed> parsed_;
};

std::string temp_link() {
  static int n = 0;
  return (std::filesystem::temp_directory_path() /
          ("qservo-byte-" + std::to_string(getpid()) + "-" + std::to_string(n++)))
      .string();
}

// A server serving on its own thread for the test's lifetime.
class Serving {
 public:
  Serving(ByteServerOptions opt, int period_ms) : record_(std::make_shared<DeviceRecord>()) {
    if (opt.wire == ByteWire::kPty && opt.link.empty()) opt.link = temp_link();
    auto s = ByteServer::create(std::make_unique<EchoDevice>(record_, period_ms), opt);
    if (!s) {
      error_ = s.error().what();
      return;
    }
    server_ = std::move(*s);
    thread_ = std::thread([this] { server_->serve(stop_); });
  }
  ~Serving() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  [[nodiscard]] bool ok() const { return server_ != nullptr; }
  [[nodiscard]] const std::string& error() const { return error_; }
  ByteServer& server() { return *server_; }
  DeviceRecord& record() { return *record_; }
  [[nodiscard]] std::string link() const { return server_->endpoint().substr(4); }  // "pty:" LINK

 private:
  std::shared_ptr<DeviceRecord> record_;
  std::unique_ptr<ByteServer> server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::string error_;
};

TransportSpec serial_spec(const std::string& device, std::uint32_t baud = 115200) {
  TransportSpec t;
  t.kind = TransportKind::kPelcoD;
  t.device = device;
  t.baud = baud;
  return t;
}

// Reads frames until `want` of the kind `kind` arrived or `limit` passed (a generous bound
// for a stalled machine, never a timing assertion).
std::vector<Parsed> collect(ByteLink& link, std::size_t want, std::uint8_t kind, std::chrono::milliseconds limit,
                            Framer& framer) {
  std::vector<Parsed> all;
  std::vector<Parsed> got;
  std::array<std::uint8_t, 512> buf{};
  const auto end = ByteLink::Clock::now() + limit;
  while (got.size() < want && ByteLink::Clock::now() < end) {
    const auto n = link.receive(buf, std::min(end, ByteLink::Clock::now() + 50ms));
    if (n < 0) break;
    all.clear();
    framer.feed(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), all);
    for (auto& p : all)
      if (!p.payload.empty() && p.payload[0] == kind) got.push_back(std::move(p));
  }
  return got;
}

bool send(ByteLink& link, const std::vector<std::uint8_t>& bytes) { return link.send(bytes); }

TEST(ByteServerPty, FramesSplitAcrossChunksAndSeveralInOneWrite) {
  Serving s(ByteServerOptions{}, 0);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s.server().endpoint().rfind("pty:", 0), 0u);
  EXPECT_EQ(s.server().pty_name().rfind("/dev/pts/", 0), 0u);
  EXPECT_EQ(s.server().port(), 0);
  auto link = ByteLink::open(serial_spec(s.link()));
  ASSERT_TRUE(link) << link.error().what();
  EXPECT_EQ((*link)->name(), s.link() + " 115200 8N1");
  EXPECT_DOUBLE_EQ((*link)->byte_time_s(), 10.0 / 115200);

  // One frame in three writes, with the device seeing the pieces apart.
  const auto f1 = frame({1, 2, 3, 4, 5});
  ASSERT_TRUE(send(**link, {f1.begin(), f1.begin() + 1}));
  std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(send(**link, {f1.begin() + 1, f1.begin() + 4}));
  std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(send(**link, {f1.begin() + 4, f1.end()}));
  // Garbage, then two frames in one write.
  std::vector<std::uint8_t> two{0x00, 0x13, 0x37};
  const auto f2 = frame({9});
  const auto f3 = frame({7, 7});
  two.insert(two.end(), f2.begin(), f2.end());
  two.insert(two.end(), f3.begin(), f3.end());
  ASSERT_TRUE(send(**link, two));

  Framer framer;
  const auto echoes = collect(**link, 3, kEcho, 5s, framer);
  ASSERT_EQ(echoes.size(), 3u);
  EXPECT_EQ(echoes[0].payload, (std::vector<std::uint8_t>{kEcho, 1, 2, 3, 4, 5}));
  EXPECT_EQ(echoes[1].payload, (std::vector<std::uint8_t>{kEcho, 9}));
  EXPECT_EQ(echoes[2].payload, (std::vector<std::uint8_t>{kEcho, 7, 7}));
  for (const auto& e : echoes) EXPECT_TRUE(e.sum_ok);
  EXPECT_EQ(s.record().received.load(), 3);
  EXPECT_GE(s.record().chunks.load(), 3) << "the split frame reached the device in pieces";
}

TEST(ByteServerPty, UnsolicitedFramesReachTheHost) {
  Serving s(ByteServerOptions{}, 10);
  ASSERT_TRUE(s.ok()) << s.error();
  auto link = ByteLink::open(serial_spec(s.link()));
  ASSERT_TRUE(link) << link.error().what();
  Framer framer;
  const auto ticks = collect(**link, 5, kTick, 5s, framer);
  ASSERT_EQ(ticks.size(), 5u);
  for (std::size_t i = 1; i < ticks.size(); ++i)
    EXPECT_GT(ticks[i].payload.at(1), ticks[i - 1].payload.at(1)) << "in order";
}

TEST(ByteServerPty, WireTimingMakesAnEchoTakeItsBytesTwice) {
  // 9600 baud: 50 payload bytes -> a 53-byte request and a 54-byte echo, 107 bytes * 10 bits.
  // Only the lower bound is asserted (a stall makes it longer, never shorter).
  ByteServerOptions opt;
  opt.baud = 9600;
  Serving s(opt, 0);
  ASSERT_TRUE(s.ok()) << s.error();
  auto link = ByteLink::open(serial_spec(s.link(), 9600));
  ASSERT_TRUE(link) << link.error().what();
  const auto f = frame(std::vector<std::uint8_t>(50, 0x11));
  const auto t0 = ByteLink::Clock::now();
  ASSERT_TRUE(send(**link, f));
  Framer framer;
  const auto echoes = collect(**link, 1, kEcho, 5s, framer);
  const double took = std::chrono::duration<double>(ByteLink::Clock::now() - t0).count();
  ASSERT_EQ(echoes.size(), 1u);
  EXPECT_GE(took, 107 * 10.0 / 9600 - 1e-3);
}

// What the server's dice decide for `frames` echoes in order: a replay of its FaultInjector
// (two draws a frame, drop first), the reference the wire is checked against.
struct Fate {
  std::set<int> dropped;
  std::set<int> corrupted;
};
Fate replay(const FaultPlan& plan, int frames) {
  FaultInjector dice(plan);
  Fate f;
  for (int i = 0; i < frames; ++i) {
    const bool drop = dice.drop_reply();
    const bool corrupt = dice.corrupt_reply();
    if (drop)
      f.dropped.insert(i);
    else if (corrupt)
      f.corrupted.insert(i);
  }
  return f;
}

// Sends `frames` numbered frames one at a time, waiting (boundedly) for each echo the dice let
// through, and returns which came back intact and which broken.
void exchange_numbered(ByteLink& link, int frames, const Fate& fate, std::set<int>& intact, std::set<int>& broken) {
  Framer framer;
  for (int i = 0; i < frames; ++i) {
    ASSERT_TRUE(link.send(frame({static_cast<std::uint8_t>(i)})));
    const bool expected = !fate.dropped.contains(i);
    // A dropped echo is waited for too, briefly: one that came anyway shows up as extra.
    const auto got = collect(link, 1, kEcho, expected ? 3000ms : 100ms, framer);
    for (const auto& e : got) (e.sum_ok ? intact : broken).insert(e.payload.at(1));
  }
}

TEST(ByteServerPty, DroppedRepliesFollowTheSeed) {
  ByteServerOptions opt;
  opt.faults.drop_reply_percent = 40;
  opt.faults.seed = 7;
  std::cout << "[ seed     ] fault seed " << opt.faults.seed << "\n";
  Serving s(opt, 0);
  ASSERT_TRUE(s.ok()) << s.error();
  auto link = ByteLink::open(serial_spec(s.link()));
  ASSERT_TRUE(link) << link.error().what();
  constexpr int kFrames = 30;
  const Fate fate = replay(opt.faults, kFrames);
  ASSERT_FALSE(fate.dropped.empty());
  std::set<int> intact;
  std::set<int> broken;
  exchange_numbered(**link, kFrames, fate, intact, broken);
  EXPECT_TRUE(broken.empty());
  for (int i = 0; i < kFrames; ++i) EXPECT_EQ(intact.contains(i), !fate.dropped.contains(i)) << "frame " << i;
  EXPECT_EQ(s.record().received.load(), kFrames) << "a dropped reply's request was still executed";
}

TEST(ByteServerPty, CorruptedChecksumsFollowTheSeed) {
  ByteServerOptions opt;
  opt.faults.corrupt_crc_percent = 30;
  opt.faults.seed = 11;
  std::cout << "[ seed     ] fault seed " << opt.faults.seed << "\n";
  Serving s(opt, 0);
  ASSERT_TRUE(s.ok()) << s.error();
  auto link = ByteLink::open(serial_spec(s.link()));
  ASSERT_TRUE(link) << link.error().what();
  constexpr int kFrames = 30;
  const Fate fate = replay(opt.faults, kFrames);
  ASSERT_FALSE(fate.corrupted.empty());
  std::set<int> intact;
  std::set<int> broken;
  exchange_numbered(**link, kFrames, fate, intact, broken);
  EXPECT_EQ(broken, fate.corrupted) << "the frame is whole, its last byte (the checksum) fails";
  EXPECT_EQ(intact.size() + broken.size(), static_cast<std::size_t>(kFrames));
}

TEST(ByteServerPty, StopsAnsweringAndStopsStreaming) {
  ByteServerOptions opt;
  opt.faults.stop_answering_at = DeviceTime(std::chrono::milliseconds(1500));
  Serving s(opt, 10);
  ASSERT_TRUE(s.ok()) << s.error();
  auto link = ByteLink::open(serial_spec(s.link()));
  ASSERT_TRUE(link) << link.error().what();
  Framer framer;
  ASSERT_TRUE(send(**link, frame({1})));
  EXPECT_EQ(collect(**link, 1, kEcho, 1000ms, framer).size(), 1u) << "answers before the fault";
  std::this_thread::sleep_for(1700ms);
  const int executed = s.record().received.load();
  (*link)->discard_input();
  Framer after;
  ASSERT_TRUE(send(**link, frame({2})));
  EXPECT_TRUE(collect(**link, 1, kEcho, 300ms, after).empty());
  EXPECT_TRUE(collect(**link, 1, kTick, 100ms, after).empty()) << "the stream is silent too";
  EXPECT_EQ(s.record().received.load(), executed) << "nothing is executed";
}

TEST(ByteServerPty, CloseHangsUpAndTheLinkPointsToAFreshPty) {
  ByteServerOptions opt;
  opt.faults.close_at = DeviceTime(std::chrono::milliseconds(300));
  Serving s(opt, 0);
  ASSERT_TRUE(s.ok()) << s.error();
  const std::string first = s.server().pty_name();
  auto link = ByteLink::open(serial_spec(s.link()));
  ASSERT_TRUE(link) << link.error().what();
  std::array<std::uint8_t, 64> buf{};
  std::ptrdiff_t n = 0;
  const auto end = ByteLink::Clock::now() + 5s;
  while ((n = (*link)->receive(buf, end)) > 0) {
  }
  EXPECT_EQ(n, -1) << "the host sees the link drop";
  EXPECT_NE(s.server().pty_name(), first);
  link->reset();
  auto again = ByteLink::open(serial_spec(s.link()));
  ASSERT_TRUE(again) << again.error().what();
  Framer framer;
  ASSERT_TRUE(send(**again, frame({5})));
  EXPECT_EQ(collect(**again, 1, kEcho, 3000ms, framer).size(), 1u);
}

TEST(ByteLinkSerial, ASecondOpenIsRefusedAsBusy) {
  Serving s(ByteServerOptions{}, 0);
  ASSERT_TRUE(s.ok()) << s.error();
  auto first = ByteLink::open(serial_spec(s.link()));
  ASSERT_TRUE(first) << first.error().what();
  auto second = ByteLink::open(serial_spec(s.link()));
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(second.error().what().find(s.link()), std::string::npos) << second.error().what();
  EXPECT_NE(second.error().what().find("in use by another process"), std::string::npos) << second.error().what();
  first->reset();
  EXPECT_TRUE(ByteLink::open(serial_spec(s.link()))) << "free again once the first closed";
}

TEST(ByteLinkSerial, AMissingDeviceIsUnreachable) {
  auto l = ByteLink::open(serial_spec("/nonexistent/ttyQ0"));
  ASSERT_FALSE(l);
  EXPECT_EQ(l.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(l.error().what().find("/nonexistent/ttyQ0"), std::string::npos);
}

TEST(ByteServerCreate, RefusesWhatItCannotServe) {
  ByteServerOptions opt;
  EXPECT_FALSE(ByteServer::create(std::make_unique<EchoDevice>(std::make_shared<DeviceRecord>(), 0), opt))
      << "a pty needs a link";
  EXPECT_FALSE(ByteServer::create(nullptr, opt));
  opt.link = temp_link();
  opt.faults.drop_reply_percent = 120;
  EXPECT_FALSE(ByteServer::create(std::make_unique<EchoDevice>(std::make_shared<DeviceRecord>(), 0), opt));
  ByteServerOptions udp;
  udp.wire = ByteWire::kUdp;
  udp.host = "not-an-address";
  EXPECT_FALSE(ByteServer::create(std::make_unique<EchoDevice>(std::make_shared<DeviceRecord>(), 0), udp));
}

TransportSpec udp_spec(const std::string& host, std::uint16_t port) {
  TransportSpec t;
  t.kind = TransportKind::kMavlinkGimbal;
  t.udp = true;
  t.host = host;
  t.port = port;
  return t;
}

TEST(ByteServerUdp, EchoesDatagramsAndStreamsToThePeer) {
  ByteServerOptions opt;
  opt.wire = ByteWire::kUdp;
  opt.port = 0;
  Serving s(opt, 10);
  ASSERT_TRUE(s.ok()) << s.error();
  ASSERT_NE(s.server().port(), 0);
  EXPECT_EQ(s.server().endpoint(), "udp:127.0.0.1:" + std::to_string(s.server().port()));
  EXPECT_TRUE(s.server().pty_name().empty());
  auto link = ByteLink::open(udp_spec("localhost", s.server().port()));
  ASSERT_TRUE(link) << link.error().what();
  EXPECT_EQ((*link)->name(), "udp 127.0.0.1:" + std::to_string(s.server().port()));
  EXPECT_EQ((*link)->byte_time_s(), 0.0);
  // Before the first datagram the server knows no peer: the stream starts after it.
  ASSERT_TRUE(send(**link, frame({4, 2})));
  Framer framer;
  const auto echoes = collect(**link, 1, kEcho, 3000ms, framer);
  ASSERT_EQ(echoes.size(), 1u);
  EXPECT_EQ(echoes[0].payload, (std::vector<std::uint8_t>{kEcho, 4, 2}));
  EXPECT_EQ(collect(**link, 3, kTick, 3000ms, framer).size(), 3u);
}

TEST(ByteLinkUdp, NobodyListeningIsSilenceNotABrokenLink) {
  // A port nobody serves: bind one, learn its number, close it.
  ByteServerOptions opt;
  opt.wire = ByteWire::kUdp;
  std::uint16_t port = 0;
  {
    auto s = ByteServer::create(std::make_unique<EchoDevice>(std::make_shared<DeviceRecord>(), 0), opt);
    ASSERT_TRUE(s) << s.error().what();
    port = (*s)->port();
  }
  auto link = ByteLink::open(udp_spec("127.0.0.1", port));
  ASSERT_TRUE(link) << link.error().what();
  std::array<std::uint8_t, 64> buf{};
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(send(**link, frame({1})));
    EXPECT_EQ((*link)->receive(buf, ByteLink::Clock::now() + 50ms), 0);
  }
  (*link)->discard_input();
}

// arrived() is when the kernel took the datagram, not when it was read: an echo left waiting
// 40 ms before the read shows it arrived well before the read. A stall of the server can delay
// the echo itself, so a few trials are made and one that shows it is enough; a link that gave
// the read time would never show it.
TEST(ByteLinkUdp, ArrivedIsTheKernelsReceiveTimeNotTheRead) {
  ByteServerOptions opt;
  opt.wire = ByteWire::kUdp;
  Serving s(opt, 10);
  ASSERT_TRUE(s.ok()) << s.error();
  auto link = ByteLink::open(udp_spec("127.0.0.1", s.server().port()));
  ASSERT_TRUE(link) << link.error().what();
  std::array<std::uint8_t, 256> buf{};
  bool shown = false;
  for (int trial = 0; trial < 5 && !shown; ++trial) {
    (*link)->discard_input();
    const auto sent = ByteLink::Clock::now();
    ASSERT_TRUE(send(**link, frame({7})));
    std::this_thread::sleep_for(40ms);
    ASSERT_GT((*link)->receive(buf, ByteLink::Clock::now() + 3000ms), 0);
    const auto read_at = ByteLink::Clock::now();
    const auto arrived = (*link)->arrived();
    EXPECT_GE(arrived, sent);
    EXPECT_LE(arrived, read_at);
    shown = read_at - arrived >= 20ms;
  }
  EXPECT_TRUE(shown) << "arrived() is the read time, not the kernel's receive time";
}

}  // namespace
}  // namespace qservo::sim

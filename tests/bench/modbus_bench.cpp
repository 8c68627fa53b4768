// The Modbus rows of docs/reference/targets.md, each against a baseline measured in the same run:
//   Modbus TCP cycle: drivers::ModbusDevice's exchange() median <= 1.15 x a bare libmodbus FC23
//     loop to the same qservo-sim (interleaved blocks, so both see the same machine);
//   Modbus RTU cycle rate: exchange() back to back on a pty with the line's timing emulated at
//     115200 8N1, >= 90 % of the computed wire limit;
//   three CiA 402 drives over Modbus TCP: drivers::Cia402Device's exchange() median, the drives
//     enabled and streaming, <= 1.15 x the same requests (one per drive and transaction) made by
//     a bare libmodbus loop to the same qservo-sim (interleaved blocks).
// Rows: <row>: <value> (<baseline>) target <target> PASS|FAIL, with p50, p99 and max.
// Usage: qservo_modbus_bench [--cycles N] (default 3000 per side on TCP, 600 on RTU).
#include <modbus.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "qservo/config/device_file.hpp"
#include "qservo/drivers/cia402_device.hpp"
#include "qservo/drivers/modbus_device.hpp"
#include "qservo/protocol/register_codec.hpp"
#include "support/child_process.hpp"
#include "support/temp_file.hpp"

namespace {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using qservo::test::ChildProcess;

struct Stats {
  double p50 = 0, p99 = 0, max = 0;
};
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  if (v.empty()) return {};
  auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
  };
  return {at(0.5), at(0.99), v.back()};
}

std::unique_ptr<ChildProcess> start_sim(const std::vector<std::string>& where, std::string& line,
                                        const std::string& device = "gimbal3.yaml") {
  std::vector<std::string> argv{QSERVO_SIM, "--device", std::string(QSERVO_CONFIG_DIR) + "/devices/" + device};
  argv.insert(argv.end(), where.begin(), where.end());
  auto p = std::make_unique<ChildProcess>(argv, "/dev/null");
  auto l = p->wait_for("listening on", 20s);
  if (!l) return nullptr;
  line = *l;
  return p;
}

double us_since(Clock::time_point a) { return std::chrono::duration<double, std::micro>(Clock::now() - a).count(); }

qservo::DeviceTime device_now() {
  return std::chrono::duration_cast<qservo::DeviceTime>(Clock::now().time_since_epoch());
}

// Three CiA 402 drives behind one qservo-sim over TCP: the driver's cycle against the bare
// requests it makes, in interleaved blocks (the simulator serves one connection at a time).
bool cia402_row(int cycles) {
  auto cfg = qservo::host::load_device_file(std::string(QSERVO_CONFIG_DIR) + "/devices/wrist3_cia402_tcp.yaml");
  if (!cfg || !cfg->cia402) {
    std::fprintf(stderr, "%s\n", cfg ? "no cia402 profile" : cfg.error().what().c_str());
    return false;
  }
  std::string banner;
  auto sim = start_sim({"--listen", "tcp:127.0.0.1:0"}, banner, "wrist3_cia402_tcp.yaml");
  std::smatch m;
  if (!sim || !std::regex_search(banner, m, std::regex("127\\.0\\.0\\.1:([0-9]+)"))) {
    std::fprintf(stderr, "qservo-sim did not start\n");
    return false;
  }
  const int port = std::stoi(m[1]);
  cfg->transport.port = static_cast<std::uint16_t>(port);
  qservo::DeviceModel model = cfg->model;
  model.rate_hz = 1000.0;  // sizes the timeouts only: the loop runs back to back
  auto dev = qservo::drivers::Cia402Device::create(model, cfg->transport, *cfg->cia402);
  if (!dev || !(*dev)->configure(device_now(), qservo::DeviceSettings{}) ||
      (*dev)->activate(device_now()) != qservo::IoResult::kOk) {
    std::fprintf(stderr, "Cia402Device could not connect\n");
    return false;
  }
  const qservo::cia402::CycleLayout& l = (*dev)->layout();
  const std::size_t drives = model.axes.size();
  modbus_t* bare = modbus_new_tcp("127.0.0.1", port);
  modbus_set_response_timeout(bare, 1, 0);
  std::vector<std::uint16_t> tx(l.write.count, 0), rx(l.read.count, 0);
  qservo::DeviceCommand cmd;
  qservo::DeviceFeedback feedback;
  cmd.control = qservo::bits(qservo::ControlBit::kEnable);
  std::vector<double> bare_us, dev_us;
  int failures = 0;
  // Enabled and streaming the measured pose: the cycle the driver makes while it plays.
  auto settle = [&] {
    for (int k = 0; k < 400; ++k) {
      const auto r = (*dev)->exchange(device_now(), cmd, feedback);
      if (r == qservo::IoResult::kOk && feedback.has(qservo::StatusBit::kEnabled)) return true;
      if (r == qservo::IoResult::kOk) cmd.position_rad = feedback.position_rad;
      std::this_thread::sleep_for(2ms);
    }
    return false;
  };
  if (!settle()) {
    std::fprintf(stderr, "the CiA 402 drives did not enable\n");
    return false;
  }
  // The bare requests write what the driver writes: each drive's target at its measured pose
  // (a drive that jumped to another target would move between the blocks).
  std::vector<std::vector<std::uint16_t>> txs(drives, tx);
  for (std::size_t d = 0; d < drives; ++d) {
    const std::int32_t counts =
        qservo::cia402::to_counts(feedback.position_rad[d], cfg->cia402->drives[d].counts_per_deg);
    const qservo::codec::WordPair w = qservo::codec::split_i32(counts, cfg->cia402->word_order);
    const auto at = static_cast<std::size_t>(cfg->cia402->objects.target_position - l.write.start);
    txs[d][at] = w.first;
    txs[d][at + 1] = w.second;
  }
  cmd.position_rad = feedback.position_rad;
  constexpr int kBlock = 250;
  for (int done = 0; done < cycles; done += kBlock) {
    if (modbus_connect(bare) != 0) {
      std::fprintf(stderr, "bare connect: %s\n", modbus_strerror(errno));
      return false;
    }
    for (int i = 0; i < kBlock; ++i) {
      const auto a = Clock::now();
      bool ok = true;
      for (std::size_t d = 0; d < drives; ++d) {
        modbus_set_slave(bare, cfg->cia402->drives[d].unit_id);
        if (l.fc23) {
          ok = ok && modbus_write_and_read_registers(bare, l.write.start, l.write.count, txs[d].data(), l.read.start,
                                                     l.read.count, rx.data()) == l.read.count;
        } else {
          ok = ok && modbus_write_registers(bare, l.write.start, l.write.count, txs[d].data()) == l.write.count;
          ok = ok && modbus_read_registers(bare, l.read.start, l.read.count, rx.data()) == l.read.count;
        }
      }
      const double us = us_since(a);
      if (ok)
        bare_us.push_back(us);
      else
        ++failures;
    }
    modbus_close(bare);
    // The simulator took the bare connection over: the driver reconnects (not timed).
    for (int k = 0; k < 200; ++k) {
      if ((*dev)->exchange(device_now(), cmd, feedback) == qservo::IoResult::kOk) break;
      std::this_thread::sleep_for(10ms);
    }
    for (int i = 0; i < kBlock; ++i) {
      const auto a = Clock::now();
      const auto r = (*dev)->exchange(device_now(), cmd, feedback);
      const double us = us_since(a);
      if (r == qservo::IoResult::kOk && feedback.has(qservo::StatusBit::kEnabled))
        dev_us.push_back(us);
      else
        ++failures;
    }
  }
  modbus_free(bare);
  const Stats b = stats(bare_us), d = stats(dev_us);
  const bool pass = !dev_us.empty() && !bare_us.empty() && d.p50 <= 1.15 * b.p50;
  std::printf(
      "three CiA 402 drives over Modbus TCP, one cycle (%d transaction%s per drive, %s): median %.1f us, p99 %.1f us, "
      "max %.1f us (bare libmodbus, the same %zu requests: median %.1f us, p99 %.1f us, max %.1f us; ratio %.2f; "
      "%zu + %zu cycles, %d failed) target <= 1.15 x bare %s\n",
      l.transactions(), l.transactions() == 1 ? "" : "s", l.fc23 ? "FC23" : "FC16 + FC03", d.p50, d.p99, d.max,
      drives * static_cast<std::size_t>(l.transactions()), b.p50, b.p99, b.max, b.p50 > 0 ? d.p50 / b.p50 : 0.0,
      dev_us.size(), bare_us.size(), failures, pass ? "PASS" : "FAIL");
  (void)sim->stop(SIGTERM, 5s);
  return pass;
}

}  // namespace

int main(int argc, char** argv) {
  int tcp_cycles = 3000;
  int rtu_cycles = 600;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--cycles") == 0) tcp_cycles = rtu_cycles = std::max(50, std::atoi(argv[i + 1]));
  auto cfg = qservo::host::load_device_file(std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3.yaml");
  if (!cfg) {
    std::fprintf(stderr, "%s\n", cfg.error().what().c_str());
    return 2;
  }
  const std::size_t axes = cfg->model.axes.size();
  bool all_pass = true;

  // ---- TCP: ModbusDevice against a bare FC23 loop, same server, interleaved blocks ----
  {
    std::string banner;
    auto sim = start_sim({"--listen", "tcp:127.0.0.1:0"}, banner);
    std::smatch m;
    if (!sim || !std::regex_search(banner, m, std::regex("127\\.0\\.0\\.1:([0-9]+)"))) {
      std::fprintf(stderr, "qservo-sim did not start\n");
      return 1;
    }
    const int port = std::stoi(m[1]);
    qservo::TransportSpec t;
    t.kind = qservo::TransportKind::kModbusTcp;
    t.port = static_cast<std::uint16_t>(port);
    qservo::DeviceModel model = cfg->model;
    model.rate_hz = 1000.0;
    auto dev = qservo::drivers::ModbusDevice::create(model, t, cfg->registers);
    if (!dev || !(*dev)->configure({}, qservo::DeviceSettings{0}) || (*dev)->activate({}) != qservo::IoResult::kOk) {
      std::fprintf(stderr, "ModbusDevice could not connect\n");
      return 1;
    }
    // The bare loop has its own connection (the simulator serves one at a time, so the two
    // alternate: each block reconnects, outside the timed part).
    modbus_t* bare = modbus_new_tcp("127.0.0.1", port);
    modbus_set_slave(bare, 1);
    modbus_set_response_timeout(bare, 1, 0);
    const qservo::codec::Block cb = qservo::codec::command_block(cfg->registers, axes);
    const qservo::codec::Block fb = qservo::codec::feedback_block(cfg->registers, axes);
    std::vector<std::uint16_t> tx(cb.count, 0), rx(fb.count, 0);
    std::vector<double> bare_us, dev_us;
    qservo::DeviceCommand cmd;
    qservo::DeviceFeedback feedback;
    std::uint16_t hb = 0;
    int failures = 0;
    constexpr int kBlock = 250;
    for (int done = 0; done < tcp_cycles; done += kBlock) {
      if (modbus_connect(bare) != 0) {
        std::fprintf(stderr, "bare connect: %s\n", modbus_strerror(errno));
        return 1;
      }
      for (int i = 0; i < kBlock; ++i) {
        tx[1] = ++hb;
        const auto a = Clock::now();
        const int rc =
            modbus_write_and_read_registers(bare, cb.start, cb.count, tx.data(), fb.start, fb.count, rx.data());
        const double us = us_since(a);
        if (rc == fb.count)
          bare_us.push_back(us);
        else
          ++failures;
      }
      modbus_close(bare);
      // The simulator took the bare connection over: the driver sees a reset and reconnects
      // (counted, not timed), then runs its block.
      for (int k = 0; k < 200; ++k) {
        cmd.heartbeat = ++hb;
        if ((*dev)->exchange(std::chrono::duration_cast<qservo::DeviceTime>(Clock::now().time_since_epoch()), cmd,
                             feedback) == qservo::IoResult::kOk)
          break;
        std::this_thread::sleep_for(10ms);
      }
      for (int i = 0; i < kBlock; ++i) {
        cmd.heartbeat = ++hb;
        const auto a = Clock::now();
        const auto r =
            (*dev)->exchange(std::chrono::duration_cast<qservo::DeviceTime>(a.time_since_epoch()), cmd, feedback);
        const double us = us_since(a);
        if (r == qservo::IoResult::kOk)
          dev_us.push_back(us);
        else
          ++failures;
      }
    }
    modbus_free(bare);
    const Stats b = stats(bare_us), d = stats(dev_us);
    const bool pass = d.p50 <= 1.15 * b.p50;
    all_pass = all_pass && pass;
    std::printf(
        "Modbus TCP cycle: median %.1f us, p99 %.1f us, max %.1f us (bare libmodbus FC23 median %.1f us, p99 %.1f us, "
        "max %.1f us; "
        "ratio %.2f; %zu + %zu exchanges, %d failed) target <= 1.15 x bare %s\n",
        d.p50, d.p99, d.max, b.p50, b.p99, b.max, d.p50 / b.p50, dev_us.size(), bare_us.size(), failures,
        pass ? "PASS" : "FAIL");
    (void)sim->stop(SIGTERM, 5s);
  }

  // ---- RTU on a pty with wire timing at 115200 8N1: rate against the wire limit ----
  {
    qservo::test::TempFile dir("", "unused");
    const std::string link = dir.dir() + "/ttyBENCH";
    std::string banner;
    auto sim = start_sim({"--pty", link, "--baud", "115200"}, banner);
    if (!sim) {
      std::fprintf(stderr, "qservo-sim did not start on a pty\n");
      return 1;
    }
    qservo::TransportSpec t;
    t.kind = qservo::TransportKind::kModbusRtu;
    t.device = link;
    t.baud = 115200;
    const double limit = qservo::codec::wire_limit_hz(cfg->registers, axes, qservo::codec::char_format(t));
    qservo::DeviceModel model = cfg->model;
    // Back to back: the line is the only limit. The rate only sizes the timeouts: half the wire
    // limit gives a timeout of about two wire cycles, so a slow host costs a late reply, not a
    // lost one.
    model.rate_hz = limit / 2.0;
    auto dev = qservo::drivers::ModbusDevice::create(model, t, cfg->registers);
    if (!dev) {
      std::fprintf(stderr, "%s\n", dev.error().what().c_str());
      return 1;
    }
    if (auto info = (*dev)->configure({}, qservo::DeviceSettings{0});
        !info || (*dev)->activate({}) != qservo::IoResult::kOk) {
      std::fprintf(stderr, "ModbusDevice could not reach the pty\n");
      return 1;
    }
    qservo::DeviceCommand cmd;
    qservo::DeviceFeedback feedback;
    std::vector<double> cycle_us;
    int failures = 0;
    std::uint16_t hb = 0;
    const auto start = Clock::now();
    auto prev = start;
    for (int i = 0; i < rtu_cycles; ++i) {
      cmd.heartbeat = ++hb;
      const auto r = (*dev)->exchange(std::chrono::duration_cast<qservo::DeviceTime>(Clock::now().time_since_epoch()),
                                      cmd, feedback);
      const auto now = Clock::now();
      cycle_us.push_back(std::chrono::duration<double, std::micro>(now - prev).count());
      prev = now;
      if (r != qservo::IoResult::kOk) ++failures;
    }
    const double rate = rtu_cycles / std::chrono::duration<double>(Clock::now() - start).count();
    // The rate at the median cycle: a host stall is the machine's, not the driver's (reported
    // in p99 and max and the overall rate).
    const Stats c = stats(cycle_us);
    const double median_rate = 1e6 / c.p50;
    const bool pass = median_rate >= 0.9 * limit;
    all_pass = all_pass && pass;
    std::printf(
        "Modbus RTU cycle rate: %.1f Hz at the median cycle (%.1f Hz overall; cycle p50 %.0f us, p99 %.0f us, max %.0f "
        "us; "
        "%d of %d failed) (wire limit %.1f Hz at 115200 8N1, ratio %.3f) target >= 0.90 x wire limit %s\n",
        median_rate, rate, c.p50, c.p99, c.max, failures, rtu_cycles, limit, median_rate / limit,
        pass ? "PASS" : "FAIL");
    (void)sim->stop(SIGTERM, 5s);
  }

  all_pass = cia402_row(tcp_cycles) && all_pass;
  return all_pass ? 0 : 1;
}

// `qservo joints`, `check` and `preview` as users and scripts run them: the real executable
// on the shipped devices and programs. These are issue 4's done-when checks: the demo at
// 250 Hz within every limit of every shipped device, the zenith pass without a joint step
// above max velocity × period, a too-fast program refused with its violations and accepted
// after --retime, a preview SVG with curves, limits and keys.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"
#include "support/csv.hpp"
#include "support/process.hpp"
#include "support/temp_file.hpp"

namespace {
using qservo::test::parse_csv_text;
using qservo::test::run_process;
using qservo::test::TempFile;

std::string cli() { return QSERVO_CLI; }
std::string config(const std::string& rel) { return std::string(QSERVO_CONFIG_DIR) + "/" + rel; }
std::string device(const std::string& name) { return config("devices/" + name + ".yaml"); }

// key=value fields of one `violation ...` line.
std::map<std::string, std::string> fields(const std::string& line) {
  std::map<std::string, std::string> f;
  std::stringstream ss(line);
  std::string word;
  while (ss >> word) {
    const auto eq = word.find('=');
    if (eq != std::string::npos) f[word.substr(0, eq)] = word.substr(eq + 1);
  }
  return f;
}

std::vector<std::string> lines_starting(const std::string& text, const std::string& prefix) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line))
    if (line.rfind(prefix, 0) == 0) out.push_back(line);
  return out;
}

struct Limits {
  std::string name;
  double min_deg, max_deg, vel_dps, acc_dps2;
  bool continuous;
};

std::vector<Limits> limits_of(const std::string& device_name) {
  const auto d = qservo::host::load_device_file(device(device_name));
  EXPECT_TRUE(d) << d.error().what();
  std::vector<Limits> out;
  for (const auto& a : d->model.axes)
    out.push_back({a.name, a.min_rad * qservo::kDegPerRad, a.max_rad * qservo::kDegPerRad,
                   a.max_vel_rad_s * qservo::kDegPerRad, a.max_acc_rad_s2 * qservo::kDegPerRad, a.continuous});
  return out;
}

// The stream a device would get: positions within travel; step velocities, feedforward
// velocities, finite-difference accelerations of both within the limits. The CSV prints 12
// significant digits, so the slack covers its rounding at 250 Hz.
void expect_stream_within_limits(const qservo::test::Csv& csv, const std::vector<Limits>& lim, double rate_hz) {
  const std::size_t n = lim.size();
  ASSERT_GT(csv.rows.size(), 3u);
  const double dt = 1.0 / rate_hz;
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    const auto& r = csv.rows[k];
    ASSERT_EQ(r.size(), 1 + 2 * n);
    EXPECT_NEAR(r[0], static_cast<double>(k) * dt, 1e-6);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = r[1 + i], v = r[1 + n + i];
      if (!lim[i].continuous) {
        ASSERT_GE(x, lim[i].min_deg - 1e-6) << lim[i].name << " t " << r[0];
        ASSERT_LE(x, lim[i].max_deg + 1e-6) << lim[i].name << " t " << r[0];
      }
      ASSERT_LE(std::abs(v), lim[i].vel_dps * (1 + 1e-6)) << lim[i].name << " t " << r[0];
      if (k == 0) continue;
      const auto& p = csv.rows[k - 1];
      const double step_v = (x - p[1 + i]) / dt;
      ASSERT_LE(std::abs(step_v), lim[i].vel_dps * (1 + 1e-6)) << lim[i].name << " t " << r[0];
      ASSERT_LE(std::abs(v - p[1 + n + i]) / dt, lim[i].acc_dps2 * (1 + 1e-6) + 1e-3) << lim[i].name << " t " << r[0];
      if (k < 2) continue;
      const double prev_step_v = (p[1 + i] - csv.rows[k - 2][1 + i]) / dt;
      ASSERT_LE(std::abs(step_v - prev_step_v) / dt, lim[i].acc_dps2 * (1 + 1e-6) + 1e-3)
          << lim[i].name << " t " << r[0];
    }
  }
}

std::string header_for(const std::vector<Limits>& lim) {
  std::string h = "t";
  for (const auto& a : lim) h += "," + a.name + "_deg";
  for (const auto& a : lim) h += "," + a.name + "_dps";
  return h;
}

TEST(JointsCli, DemoAt250HzKeepsEveryLimitOfEveryShippedDevice) {
  for (const char* name : {"pan_tilt", "gimbal3", "wrist3"}) {
    SCOPED_TRACE(name);
    const std::string args = config("programs/demo.yaml") + " --device " + device(name);
    const auto check = run_process(cli() + " check " + args + " --rate 250 --retime", false);
    EXPECT_EQ(check.exit_code, 0) << check.output;
    EXPECT_NE(check.output.find("retimed: duration "), std::string::npos) << check.output;
    EXPECT_NE(check.output.find("feasible: 0 violations"), std::string::npos) << check.output;

    const auto joints = run_process(cli() + " joints " + args + " --rate 250 --retime", false);
    ASSERT_EQ(joints.exit_code, 0);
    const auto lim = limits_of(name);
    EXPECT_EQ(joints.output.substr(0, joints.output.find('\n')), header_for(lim));
    expect_stream_within_limits(parse_csv_text(joints.output), lim, 250);
  }
}

TEST(JointsCli, ZenithPassNeverStepsAboveMaxVelocityTimesPeriod) {
  // config/programs/zenith_pass.yaml passes 0.4° from the zenith; at the device's 100 Hz and
  // at 250 Hz, not retimed: the pan cannot follow exactly, but it never jumps.
  const auto lim = limits_of("pan_tilt");
  for (double rate : {100.0, 250.0}) {
    const auto r = run_process(cli() + " joints " + config("programs/zenith_pass.yaml") + " --device " +
                                   device("pan_tilt") + " --rate " + std::to_string(rate) + " --extra",
                               false);
    EXPECT_EQ(r.exit_code, 1);  // the stream is printed, but the pointing lag is a violation
    const auto csv = parse_csv_text(r.output);
    ASSERT_EQ(csv.header.size(), 7u);
    EXPECT_EQ(csv.header[5], "dropped_roll_deg");
    EXPECT_EQ(csv.header[6], "pointing_error_deg");
    double worst_step[2] = {0, 0};
    for (std::size_t k = 1; k < csv.rows.size(); ++k)
      for (std::size_t i = 0; i < 2; ++i) {
        const double step = std::abs(csv.rows[k][1 + i] - csv.rows[k - 1][1 + i]);
        worst_step[i] = std::max(worst_step[i], step);
        ASSERT_LE(step, lim[i].vel_dps / rate * (1 + 1e-6)) << lim[i].name << " t " << csv.rows[k][0];
        ASSERT_GE(csv.rows[k][1 + i], lim[i].min_deg - 1e-6);
        ASSERT_LE(csv.rows[k][1 + i], lim[i].max_deg + 1e-6);
      }
    EXPECT_GT(worst_step[0], 0.8 * lim[0].vel_dps / rate);  // the pan did work at its limit
  }
  // Retimed, it follows within the pointing tolerance, and still never steps too far.
  const auto r = run_process(cli() + " joints " + config("programs/zenith_pass.yaml") + " --device " +
                                 device("pan_tilt") + " --retime --extra",
                             false);
  ASSERT_EQ(r.exit_code, 0);
  const auto csv = parse_csv_text(r.output);
  for (const auto& row : csv.rows) EXPECT_LE(row[6], 0.5 + 1e-9) << row[0];
}

TEST(CheckCli, TooFastProgramIsRefusedWithItsViolationsThenRetimed) {
  const std::string args = config("programs/whip_too_fast.yaml") + " --device " + device("pan_tilt");
  const auto r = run_process(cli() + " check " + args, false);
  EXPECT_EQ(r.exit_code, 1);
  const auto violations = lines_starting(r.output, "violation ");
  ASSERT_FALSE(violations.empty()) << r.output;
  bool pan_velocity = false;
  for (const auto& line : violations) {
    auto f = fields(line);
    for (const char* key : {"t", "axis", "quantity", "value", "limit", "unit", "from", "to"})
      EXPECT_TRUE(f.count(key)) << key << " missing in: " << line;
    EXPECT_GT(std::abs(std::stod(f["value"])), std::abs(std::stod(f["limit"]))) << line;
    EXPECT_LE(std::stod(f["from"]), std::stod(f["t"]));
    EXPECT_LE(std::stod(f["t"]), std::stod(f["to"]));
    // The whip pan (90° in 0.8 s) peaks at its middle, 0.4 s, around 170°/s > 120°/s.
    if (f["axis"] == "pan" && f["quantity"] == "velocity" && std::stod(f["t"]) < 0.8) {
      pan_velocity = true;
      EXPECT_NEAR(std::stod(f["t"]), 0.4, 0.05);
      EXPECT_EQ(f["limit"], "120.000");
      EXPECT_EQ(f["unit"], "deg/s");
      EXPECT_GT(std::stod(f["value"]), 150.0);
    }
  }
  EXPECT_TRUE(pan_velocity) << r.output;
  EXPECT_NE(r.output.find("infeasible:"), std::string::npos);

  const auto fixed = run_process(cli() + " check " + args + " --retime", false);
  EXPECT_EQ(fixed.exit_code, 0) << fixed.output;
  EXPECT_TRUE(lines_starting(fixed.output, "violation ").empty()) << fixed.output;
  const auto summary = lines_starting(fixed.output, "retimed: duration ");
  ASSERT_EQ(summary.size(), 1u);
  EXPECT_NE(summary[0].find("(was 1.600 s)"), std::string::npos) << summary[0];
  const double duration = std::stod(summary[0].substr(std::string("retimed: duration ").size()));
  EXPECT_GT(duration, 1.6);
  EXPECT_LT(duration, 4.0);
  // The retimed stream keeps every limit when sampled at 250 Hz too.
  const auto joints = run_process(cli() + " joints " + args + " --retime --rate 250", false);
  ASSERT_EQ(joints.exit_code, 0);
  expect_stream_within_limits(parse_csv_text(joints.output), limits_of("pan_tilt"), 250);
}

TEST(CheckCli, FeasibleProgramExitsZeroAndRetimeFlagInTheProgramWorksToo) {
  const auto ok =
      run_process(cli() + " check " + config("programs/demo.yaml") + " --device " + device("gimbal3"), false);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_TRUE(lines_starting(ok.output, "violation ").empty());
  // `retime: true` in the program file does what --retime does.
  std::ifstream in(config("programs/whip_too_fast.yaml"));
  std::stringstream text;
  text << in.rdbuf() << "retime: true\n";
  TempFile program(text.str(), "whip.yaml");
  const auto r = run_process(cli() + " check " + program.path() + " --device " + device("pan_tilt"), false);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(lines_starting(r.output, "retimed: duration ").size(), 1u);
}

TEST(CheckCli, SpinOnALimitedAxisIsRefusedEvenWithRetime) {
  // Two turns of yaw, as eight quarter turns: the pan-tilt's cable-wrapped pan (±170°) cannot
  // follow, and time does not fix travel.
  std::string keys;
  for (int i = 0; i <= 8; ++i)
    keys += "  - {t: " + std::to_string(1.5 * i) +
            ", axis_angle_deg: {axis: [0, 0, 1], angle: " + std::to_string(90 * i) + "}}\n";
  TempFile program("name: spin\nkeyframes:\n" + keys, "spin.yaml");
  const auto pt =
      run_process(cli() + " check " + program.path() + " --device " + device("pan_tilt") + " --retime", false);
  EXPECT_EQ(pt.exit_code, 1) << pt.output;
  bool travel = false;
  for (const auto& line : lines_starting(pt.output, "violation ")) {
    auto f = fields(line);
    if (f["quantity"] == "travel" && f["axis"] == "pan") {
      travel = true;
      EXPECT_EQ(f["limit"], "170.000");
    }
  }
  EXPECT_TRUE(travel) << pt.output;
  // The gimbal's yaw is a slip ring: two turns are fine, and the stream unwraps to 720°.
  const auto g = run_process(cli() + " joints " + program.path() + " --device " + device("gimbal3"), false);
  EXPECT_EQ(g.exit_code, 0);
  const auto csv = parse_csv_text(g.output);
  EXPECT_NEAR(csv.rows.back()[1], 720.0, 1e-6);
}

TEST(PreviewCli, WritesAnSvgWithCurvesLimitsKeysAndViolations) {
  TempFile out("", "preview.svg");
  const auto r = run_process(cli() + " preview " + config("programs/whip_too_fast.yaml") + " --device " +
                                 device("pan_tilt") + " --out " + out.path(),
                             false);
  EXPECT_EQ(r.exit_code, 1);  // written, but the program breaks limits
  std::ifstream in(out.path());
  std::stringstream svg;
  svg << in.rdbuf();
  const std::string s = svg.str();
  EXPECT_EQ(s.rfind("<svg", 0), 0u);
  EXPECT_NE(s.find("</svg>"), std::string::npos);
  for (const char* title : {"pan angle [deg]", "pan velocity [deg/s]", "pan acceleration [deg/s²]", "tilt angle [deg]",
                            "pointing error [deg]", "boresight: elevation"})
    EXPECT_NE(s.find(title), std::string::npos) << title;
  EXPECT_NE(s.find(">+120<"), std::string::npos);               // the pan's velocity limit line label
  EXPECT_NE(s.find(">max 170<"), std::string::npos);            // its travel
  EXPECT_NE(s.find(">k2<"), std::string::npos);                 // keyframes marked
  EXPECT_NE(s.find("fill-opacity='0.18'"), std::string::npos);  // violation bands
  EXPECT_GE(std::count(s.begin(), s.end(), '\n'), 50);

  const auto ok = run_process(cli() + " preview " + config("programs/whip_too_fast.yaml") + " --device " +
                                  device("pan_tilt") + " --out " + out.path() + " --retime",
                              false);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  std::ifstream again(out.path());
  std::stringstream svg2;
  svg2 << again.rdbuf();
  EXPECT_EQ(svg2.str().find("fill-opacity='0.18'"), std::string::npos);  // nothing to mark
}

TEST(JointsCli, BadInputExitsTwoWithFileLineColumnAndField) {
  const auto missing = run_process(cli() + " joints " + config("programs/demo.yaml") + " --device /nonexistent.yaml");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.output.find("/nonexistent.yaml"), std::string::npos) << missing.output;
  TempFile bad(R"(name: bad
kinematics: wrist3
axes:
  - {name: a, axis: [1, 0, 0], min_deg: -90, max_deg: 90, max_vel_dps: 100, max_acc_dps2: 100}
  - {name: b, axis: [1, 1, 0], min_deg: -90, max_deg: 90, max_vel_dps: 100, max_acc_dps2: 100}
  - {name: c, axis: [1, 0, 0], continuous: true, max_vel_dps: 100, max_acc_dps2: 100}
)",
               "dev.yaml");
  const auto r = run_process(cli() + " check " + config("programs/demo.yaml") + " --device " + bad.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("dev.yaml:5:21: axes[1].axis: must be perpendicular to axes[0].axis"), std::string::npos)
      << r.output;
  const auto no_out = run_process(cli() + " preview " + config("programs/demo.yaml") + " --device " +
                                  device("gimbal3") + " --out /nonexistent-dir/x.svg");
  EXPECT_EQ(no_out.exit_code, 1) << "a failed write (issue 9 class 3: exit 1 with the path and the reason)";
  EXPECT_NE(no_out.output.find("qservo preview: --out: cannot write /nonexistent-dir/x.svg: No such file or directory"),
            std::string::npos)
      << no_out.output;
  const auto no_device = run_process(cli() + " check " + config("programs/demo.yaml"));
  EXPECT_EQ(no_device.exit_code, 2);
}

}  // namespace

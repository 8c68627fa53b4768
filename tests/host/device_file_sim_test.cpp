// The device file's optional `sim:` section: defaults, units, and located errors.
#include <gtest/gtest.h>

#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"
#include "support/load_error.hpp"
#include "support/temp_file.hpp"

namespace qservo::host {
namespace {
using test::TempFile;

const std::string kDevice = R"(kinematics: pan_tilt
axes:
  - {name: pan,  axis: [0, 0, 1], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400}
  - {name: tilt, axis: [0, 1, 0], min_deg: -90,  max_deg: 30,  max_vel_dps: 90,  max_acc_dps2: 300}
)";

std::string error_of(const std::string& yaml) {
  return test::load_error(yaml, "dev.yaml", [](const std::string& path) { return load_device_file(path); });
}

TEST(DeviceFileSim, AbsentSectionGivesDefaults) {
  TempFile f(kDevice);
  const auto r = load_device_file(f.path());
  ASSERT_TRUE(r) << r.error().what();
  const sim::SimParams d;
  EXPECT_EQ(r->sim.position_gain_per_s, d.position_gain_per_s);
  EXPECT_EQ(r->sim.watchdog_ms, 200);
  ASSERT_EQ(r->sim.start_rad.size(), 2u);
  EXPECT_EQ(r->sim.start_rad[1], 0.0);
}

TEST(DeviceFileSim, ReadsEveryFieldWithItsUnit) {
  TempFile f(kDevice + R"(sim:
  position_gain_per_s: 25
  velocity_gain_per_s: 300
  inertia_kg_m2: 0.01
  damping_nm_s_per_rad: 0.02
  torque_limit_nm: 5
  limit_margin: 1.5
  following_error_deg: 4
  noise_mdeg: 2.5
  seed: 99
  step_us: 500
  watchdog_ms: 0
  start_deg: [10, -45]
)");
  const auto r = load_device_file(f.path());
  ASSERT_TRUE(r) << r.error().what();
  const sim::SimParams& p = r->sim;
  EXPECT_EQ(p.position_gain_per_s, 25);
  EXPECT_EQ(p.velocity_gain_per_s, 300);
  EXPECT_EQ(p.inertia_kg_m2, 0.01);
  EXPECT_EQ(p.damping_nm_s_per_rad, 0.02);
  EXPECT_EQ(p.torque_limit_nm, 5);
  EXPECT_EQ(p.limit_margin, 1.5);
  EXPECT_EQ(p.following_error_deg, 4);
  EXPECT_EQ(p.noise_mdeg, 2.5);
  EXPECT_EQ(p.seed, 99u);
  EXPECT_EQ(p.step, std::chrono::microseconds(500));
  EXPECT_EQ(p.watchdog_ms, 0);
  EXPECT_DOUBLE_EQ(p.start_rad[0], 10 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(p.start_rad[1], -45 * kRadPerDeg);
}

TEST(DeviceFileSim, BadFieldsNameLineColumnAndField) {
  EXPECT_EQ(error_of(kDevice + "sim: {stiffness: 3}\n"), "5:7: sim.stiffness: unknown field");
  EXPECT_EQ(error_of(kDevice + "sim: 3\n"), "5:6: sim: expected a mapping of fields, found '3'");
  EXPECT_EQ(error_of(kDevice + "sim:\n  inertia_kg_m2: 0\n"), "6:18: sim.inertia_kg_m2: must be positive");
  EXPECT_EQ(error_of(kDevice + "sim:\n  step_us: 7\n"), "6:12: sim.step_us: must be in 10..5000");
  EXPECT_EQ(error_of(kDevice + "sim:\n  start_deg: [0]\n"),
            "6:14: sim.start_deg: expected a list of 2 numbers, found a list of 1");
  EXPECT_EQ(error_of(kDevice + "sim:\n  start_deg: [0, 40]\n"),
            "6:14: sim.start_deg: axis tilt starts outside its travel limits");
  EXPECT_EQ(error_of(kDevice + "sim:\n  noise_mdeg: lots\n"), "6:15: sim.noise_mdeg: expected a number, found 'lots'");
}

}  // namespace
}  // namespace qservo::host

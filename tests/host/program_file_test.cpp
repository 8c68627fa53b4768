#include "qservo/config/program_file.hpp"

#include <gtest/gtest.h>

#include "qservo/base/units.hpp"
#include "qservo/rotation/conversions.hpp"
#include "support/load_error.hpp"
#include "support/temp_file.hpp"

namespace qservo::host {
namespace {
using test::TempFile;

std::string error_of(const std::string& yaml) {
  return test::load_error(yaml, "prog.yaml", [](const std::string& path) { return load_program_file(path); });
}

std::string two_keys(const std::string& second) {
  return "keyframes:\n  - {t: 0, quat: [1, 0, 0, 0]}\n  - " + second + "\n";
}

TEST(ProgramFile, EveryNotationOfTheInterfaceLoads) {
  TempFile f(R"(name: all
method: c2
retime: true
keyframes:
  - {t: 0.0, quat: [2, 0, 0, 0]}
  - {t: 1.0, euler_deg: {seq: ZYX, angles: [30, -10, 0]}}
  - {t: 2.0, euler_rad: {seq: zxz, angles: [0.1, 0.2, 0.3]}}
  - {t: 3.0, axis_angle_deg: {axis: [0, 0, 1], angle: 90}}
  - {t: 4.0, rotvec: [0, 0, 1.2]}
  - {t: 5.0, matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
  - {t: 6.0, look_at: [1, 1, 0], hold: 1.5}
)");
  const auto p = load_program_file(f.path());
  ASSERT_TRUE(p) << p.error().what();
  EXPECT_EQ(p->name, "all");
  EXPECT_EQ(p->method, Method::kC2);
  EXPECT_TRUE(p->retime);
  ASSERT_EQ(p->keyframes.size(), 7u);
  EXPECT_EQ(p->keyframes[0].q.w(), 1.0);  // normalised
  EXPECT_DOUBLE_EQ(p->keyframes[6].hold_s, 1.5);
  const Quat want = *quat_from_euler(*parse_euler_sequence("ZYX"), Vec3(30, -10, 0) * kRadPerDeg);
  EXPECT_LT(angle_between(p->keyframes[1].q, want), 1e-15);
  EXPECT_LT(angle_between(p->keyframes[6].q, *quat_look_at(Vec3(1, 1, 0))), 1e-15);
  for (std::size_t i = 1; i < p->keyframes.size(); ++i) EXPECT_GE(dot(p->keyframes[i - 1].q, p->keyframes[i].q), 0.0);
}

// Issue 9 classes 1 and 2: keys a hair apart cannot be played; huge directions still mean one.
TEST(ProgramFile, IntervalsShorterThanAMillisecondAreRefused) {
  const std::string turn = "euler_deg: {seq: ZYX, angles: [90, 0, 0]}";
  EXPECT_EQ(error_of(two_keys("{t: 1.0e-20, " + turn + "}")),
            "3:9: keyframes[1].t: 1e-20 s after the previous keyframe, closer than 1 ms, the shortest interval a "
            "program may contain (no device could play it)");
  EXPECT_EQ(error_of(two_keys("{t: 1.0e-12, " + turn + "}")).substr(0, 50),
            "3:9: keyframes[1].t: 1e-12 s after the previous ke");
  EXPECT_EQ(error_of(two_keys("{t: 0.000999, " + turn + "}")).substr(0, 30), "3:9: keyframes[1].t: 0.000999 ");
  EXPECT_EQ(error_of(two_keys("{t: 0.001, " + turn + "}")), "(no error)") << "exactly 1 ms";
  EXPECT_EQ(error_of("keyframes:\n  - {t: 1000, quat: [1, 0, 0, 0]}\n  - {t: 1000.001, quat: [1, 0, 0, 0]}\n"),
            "(no error)")
      << "1 ms apart far from 0, where the difference rounds below 1 ms";
  EXPECT_EQ(
      error_of("keyframes:\n  - {t: 0, quat: [1, 0, 0, 0], hold: 1}\n  - {t: 1.0005, quat: [1, 0, 0, 0]}\n"),
      "3:9: keyframes[1].t: 0.0005 s after the previous keyframe's hold, closer than 1 ms, the shortest interval a "
      "program may contain (no device could play it)");
  EXPECT_EQ(
      error_of("keyframes:\n  - {t: 0, quat: [1, 0, 0, 0], hold: 1.0e-20}\n"),
      "2:38: keyframes[0].hold: 1e-20 s is shorter than 1 ms, the shortest interval a program may contain (give 0 "
      "for no hold)");
  EXPECT_EQ(error_of(two_keys("{t: 1, look_at: [1.0e308, 1.0e308, 0]}")), "(no error)");
  TempFile f(two_keys("{t: 1, look_at: [1.0e308, 1.0e308, 0]}"), "prog.yaml");
  const auto p = load_program_file(f.path());
  ASSERT_TRUE(p);
  EXPECT_LT(angle_between(p->keyframes[1].q, *quat_look_at(Vec3(1, 1, 0))), 1e-15) << "45° azimuth, not the identity";
  EXPECT_EQ(error_of(two_keys("{t: 1, rotvec: [1.0e308, 0, 0]}")).substr(0, 50),
            "3:20: keyframes[1].rotvec: rotation vector's angle");
  EXPECT_EQ(error_of(two_keys("{t: 1, quat: [1, 0, 0, 0]}") + "keyframes: []\n").substr(0, 30),
            "4:1: keyframes: appears twice ");
  EXPECT_EQ(error_of(two_keys("{t: 0x10, quat: [1, 0, 0, 0]}")).substr(0, 45),
            "3:9: keyframes[1].t: expected a number, found");
}

TEST(ProgramFile, BadInputNamesLineColumnFieldAndProblem) {
  EXPECT_EQ(error_of(two_keys("{t: 1, quat: [0, 0, 0, 0]}")),
            "3:18: keyframes[1].quat: quaternion has zero norm, so it is no rotation");
  EXPECT_EQ(error_of(two_keys("{t: 1, quat: [1, .nan, 0, 0]}")),
            "3:22: keyframes[1].quat[1]: must be a finite number, found '.nan'");
  EXPECT_EQ(error_of(two_keys("{t: .inf, quat: [1, 0, 0, 0]}")),
            "3:9: keyframes[1].t: must be a finite number, found '.inf'");
  EXPECT_EQ(error_of(two_keys("{t: 0, quat: [0, 0, 0, 1]}")),
            "3:9: keyframes[1].t: times must increase strictly (0.000000 s follows 0.000000 s)");
  EXPECT_EQ(error_of(two_keys("{t: 1, quat: [0, 0, 0, 1], colour: red}")), "3:32: keyframes[1].colour: unknown field");
  EXPECT_EQ(error_of(two_keys("{t: 1, euler_deg: {seq: ZQX, angles: [1, 2, 3]}}")),
            "3:29: keyframes[1].euler_deg.seq: Euler sequence 'ZQX' has 'Q', only x, y and z are axes");
  EXPECT_EQ(error_of("keyframes:\n  - {t: 0, quat: [1, 0, 0, 0]}\n"),
            "2:3: keyframes: a program needs two keyframes, or one with a hold");
  EXPECT_EQ(error_of("keyframes:\n  - {t: 0, quat: [1, 0, 0, 0], hold: 2}\n"), "(no error)");
  EXPECT_EQ(
      error_of(two_keys("{t: 1, quat: [0, 1, 0, 0]}")),
      "3:5: keyframes[1]: is a half turn (180°) from the previous keyframe, so the direction of the turn is ambiguous; "
      "add a keyframe in between");
  EXPECT_EQ(error_of(two_keys("{t: 1, quat: [1e-7, 1, 0, 0]}")).substr(0, 20),
            "3:5: keyframes[1]: i");  // within 1e-6 rad
  EXPECT_EQ(error_of(two_keys("{t: 1, quat: [1e-5, 1, 0, 0]}")), "(no error)");
  EXPECT_EQ(error_of(two_keys("{t: 1, quat: [1, 0, 0, 0], rotvec: [0, 0, 1]}")),
            "3:40: keyframes[1].rotvec: a keyframe takes one orientation, but has both quat and rotvec");
  EXPECT_EQ(error_of(two_keys("{t: 1}")).substr(0, 42), "3:5: keyframes[1]: keyframe has no orienta");
  EXPECT_EQ(error_of("method: cubic\n" + two_keys("{t: 1, quat: [1, 0, 0, 0]}")).substr(0, 40),
            "1:9: method: unknown method 'cubic' (kno");
  EXPECT_EQ(error_of("keyframes:\n  - {t: 0, quat: [1, 0, 0, 0], hold: 2}\n  - {t: 1, quat: [1, 0, 0, 0]}\n"),
            "3:9: keyframes[1].t: comes before the previous keyframe's hold ends at 2.000000 s");
  EXPECT_EQ(error_of("keyframes: [1, 2]\n").substr(0, 55), "1:13: keyframes[0]: expected a mapping of fields, found");
  EXPECT_NE(error_of("keyframes: [\n").find("malformed YAML"), std::string::npos);
  // Finite but absurd times are refused before anything samples them.
  EXPECT_EQ(error_of(two_keys("{t: 1e300, quat: [1, 0, 0, 0]}")),
            "3:9: keyframes[1].t: the program would end after 1000000 s, the longest accepted");
  EXPECT_EQ(error_of(two_keys("{t: 1, quat: [1, 0, 0, 0], hold: 2e6}")),
            "3:38: keyframes[1].hold: the program would end after 1000000 s, the longest accepted");
}

TEST(ProgramFile, ShippedProgramsLoad) {
  for (const char* name : {"demo", "dam6_uniform", "dam6_mild", "dam6_strong"}) {
    const auto p = load_program_file(std::string(QSERVO_CONFIG_DIR) + "/programs/" + name + ".yaml");
    EXPECT_TRUE(p) << (p ? "" : p.error().what());
  }
}

}  // namespace
}  // namespace qservo::host

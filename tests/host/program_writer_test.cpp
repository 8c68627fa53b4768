// The human-friendly program writer (firmware_host/config/include/qservo/config/program_writer.hpp): the text people
// read, its round trip through load_program_file for every method, the atomic write and its
// errors, and `qservo check` on a written file.
#include "qservo/config/program_writer.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "qservo/base/units.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/interpolation/program_rounding.hpp"
#include "qservo/rotation/conversions.hpp"
#include "support/process.hpp"
#include "support/temp_file.hpp"

namespace qservo::host {
namespace {
using test::run_process;
using test::TempFile;

Quat ypr_deg(double yaw, double pitch, double roll) {
  return *quat_from_euler(*parse_euler_sequence("ZYX"), Vec3(yaw, pitch, roll) * kRadPerDeg);
}

// Times as a recording gives them (not round), a hold, orientations a gimbal can reach.
Program recorded(Method m) {
  Program p;
  p.name = "pan-left";
  p.method = m;
  p.keyframes = {{0.0, ypr_deg(0, 0, 0)},
                 {1.2345678, ypr_deg(30.123456789, -10.5, 1.25)},
                 {2.5012, ypr_deg(55, -20, -3), 0.7499},
                 {4.333333333, ypr_deg(10, 12.5, 0.3)},
                 {6.0, ypr_deg(-40, 4, 2)}};
  return p;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void expect_round_trip(const Program& original, const std::string& path) {
  const auto rounded = round_key_times(original);
  ASSERT_TRUE(rounded);
  const auto loaded = load_program_file(path);
  ASSERT_TRUE(loaded) << loaded.error().what() << "\n" << read_all(path);
  EXPECT_EQ(loaded->name, original.name);
  EXPECT_EQ(loaded->method, original.method);
  EXPECT_EQ(loaded->retime, original.retime);
  ASSERT_EQ(loaded->keyframes.size(), original.keyframes.size());
  for (std::size_t i = 0; i < original.keyframes.size(); ++i) {
    SCOPED_TRACE("keyframe " + std::to_string(i));
    EXPECT_EQ(loaded->keyframes[i].t_s, rounded->program.keyframes[i].t_s);
    EXPECT_EQ(loaded->keyframes[i].hold_s, rounded->program.keyframes[i].hold_s);
    EXPECT_LT(angle_between(loaded->keyframes[i].q, original.keyframes[i].q), 1e-6 * kRadPerDeg);
  }
}

TEST(ProgramWriter, EveryMethodLoadsBackWithTheSameKeys) {
  TempFile dir("", "unused");
  for (Method m : kAllMethods) {
    SCOPED_TRACE(std::string(to_string(m)));
    const Program p = recorded(m);
    const std::string path = dir.dir() + "/" + std::string(to_string(m)) + ".yaml";
    const auto written = write_program_file(path, p, {"camera-gimbal", "2026-12-17 05:12 UTC", 0.031, "test"});
    ASSERT_TRUE(written) << written.error().what();
    EXPECT_EQ(*written, path);
    expect_round_trip(p, path);
  }
}

TEST(ProgramWriter, TheTextIsForPeople) {
  Program p = recorded(Method::kSquad);
  p.retime = true;
  const std::string text =
      format_program(p, {"camera-gimbal", "2026-12-17 05:12 UTC", 0.031, "recorded with qservo teach"});
  std::cout << text;
  EXPECT_EQ(text.rfind("# program: pan-left\n"
                       "# device: camera-gimbal\n"
                       "# created: 2026-12-17 05:12 UTC\n"
                       "# recorded with qservo teach\n"
                       "# pointing tolerance achieved: 0.031 deg\n"
                       "name: pan-left\n"
                       "method: squad\n"
                       "retime: true\n"
                       "keyframes:",
                       0),
            0u)
      << text;
  EXPECT_NE(text.find("  - {t: 0.00, quat: [1, 0, 0, 0]}  "), std::string::npos) << text;
  EXPECT_NE(text.find("# yaw 0.00, pitch 0.00, roll 0.00 deg (ZYX)\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  - {t: 1.23, quat: ["), std::string::npos) << text;
  EXPECT_NE(text.find("# yaw 30.12, pitch -10.50, roll 1.25 deg (ZYX)\n"), std::string::npos) << text;
  EXPECT_NE(text.find("{t: 2.50, quat: ["), std::string::npos) << text;
  EXPECT_NE(text.find("], hold: 0.75}"), std::string::npos) << text;
  EXPECT_NE(text.find("# yaw -40.00, pitch 4.00, roll 2.00 deg (ZYX)\n"), std::string::npos) << text;
  // Without the optional header fields, and without retime, those lines are left out.
  p.retime = false;
  const std::string bare = format_program(p, {});
  EXPECT_EQ(bare.rfind("# program: pan-left\nname: pan-left\nmethod: squad\nkeyframes:", 0), 0u) << bare;
  // A name YAML would read as something else is quoted, and a line break cannot end a comment.
  p.name = "yes: \"no\"\nx";
  const auto reloaded = parse_program_text(format_program(p, {"dev\nice", "", {}, ""}), "quoted.yaml");
  ASSERT_TRUE(reloaded) << reloaded.error().what();
  EXPECT_EQ(reloaded->name, p.name);
}

TEST(ProgramWriter, TimesKeepTheirOrderWhereHundredthsWouldNot) {
  TempFile dir("", "unused");
  // 3 ms apart in one hundredth: hundredths would merge the keys, milliseconds keep them.
  Program p = recorded(Method::kSlerp);
  p.keyframes[1].t_s = 1.231;
  p.keyframes.insert(p.keyframes.begin() + 2, Keyframe{1.234, ypr_deg(31, -10, 1)});
  const std::string ms_path = dir.dir() + "/ms.yaml";
  ASSERT_TRUE(write_program_file(ms_path, p, {}));
  EXPECT_NE(read_all(ms_path).find("{t: 1.231, quat:"), std::string::npos) << read_all(ms_path);
  EXPECT_NE(read_all(ms_path).find("{t: 1.234, quat:"), std::string::npos) << read_all(ms_path);
  expect_round_trip(p, ms_path);
  // A hold of 1.6 ms from 2.0006 s and a key 1 ms after it: rounded to milliseconds the hold
  // would end on the next key, so the times are written in full.
  p = recorded(Method::kSlerp);
  p.keyframes[2].t_s = 2.0006;
  p.keyframes[2].hold_s = 0.0016;
  p.keyframes.insert(p.keyframes.begin() + 3, Keyframe{2.0032, ypr_deg(56, -20, -3)});
  const auto rounded = round_key_times(p);
  ASSERT_TRUE(rounded);
  EXPECT_EQ(rounded->decimals, -1);
  const std::string full_path = dir.dir() + "/full.yaml";
  ASSERT_TRUE(write_program_file(full_path, p, {}));
  EXPECT_NE(read_all(full_path).find("{t: 2.000"), std::string::npos) << read_all(full_path);
  EXPECT_NE(read_all(full_path).find("{t: 1.2345678"), std::string::npos) << read_all(full_path);
  expect_round_trip(p, full_path);
}

TEST(ProgramWriter, WritesAtomicallyAndSaysWhyItCannot) {
  TempFile existing("old contents\n", "prog.yaml");
  const Program p = recorded(Method::kSquad);
  ASSERT_TRUE(write_program_file(existing.path(), p, {}));
  EXPECT_EQ(read_all(existing.path()), format_program(p, {}));
  // No temporary file is left beside it.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(existing.dir())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
  const std::string missing = existing.dir() + "/no/such/dir/prog.yaml";
  auto r = write_program_file(missing, p, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::kFailed);
  EXPECT_EQ(r.error().what(), "cannot write " + missing + ": No such file or directory");
  Program bad = p;
  bad.keyframes[2].t_s = bad.keyframes[1].t_s;
  r = write_program_file(existing.dir() + "/bad.yaml", bad, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::kInvalid);
  EXPECT_NE(r.error().what().find("keyframes[2].t: times must increase strictly"), std::string::npos)
      << r.error().what();
}

TEST(ProgramWriter, QservoCheckAcceptsAWrittenProgram) {
  TempFile dir("", "unused");
  const std::string path = dir.dir() + "/recorded.yaml";
  ASSERT_TRUE(write_program_file(path, recorded(Method::kSquad),
                                 {"camera-gimbal", "2026-12-17 05:12 UTC", 0.031, "recorded with qservo teach"}));
  const auto r = run_process(std::string(QSERVO_CLI) + " check " + path + " --device " +
                                 std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3.yaml",
                             false);
  EXPECT_EQ(r.exit_code, 0) << r.output << "\n" << read_all(path);
}

}  // namespace
}  // namespace qservo::host

// `qservo compare` on docs/reference/interpolation.md's reference programs: the velocity jumps at interior keys are
// the figures the interpolation issue is judged by.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "support/process.hpp"
#include "support/temp_file.hpp"

namespace {
using qservo::test::run_process;

struct Row {
  double energy, peak_w, peak_a, w_jump, a_jump, build_ms, sample_ns;
};

std::map<std::string, Row> compare(const std::string& program, const std::string& extra = "") {
  const auto r = run_process(std::string(QSERVO_CLI) + " compare --quick " + std::string(QSERVO_CONFIG_DIR) +
                                 "/programs/" + program + " " + extra,
                             false);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::map<std::string, Row> rows;
  std::istringstream in(r.output);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string name;
    Row row{};
    if (ls >> name >> row.energy >> row.peak_w >> row.peak_a >> row.w_jump >> row.a_jump >> row.build_ms >>
        row.sample_ns)
      rows[name] = row;
  }
  return rows;
}

TEST(CompareCli, StrongSpacingShowsClassicSquadJumpAndTheFixedMethodsNone) {
  const auto rows = compare("dam6_strong.yaml");
  ASSERT_EQ(rows.size(), 7u);
  EXPECT_GT(rows.at("squad-shoemake").w_jump, 3.0);
  EXPECT_NEAR(rows.at("squad-shoemake").w_jump, 3.13, 0.02);
  for (const char* m : {"squad", "spring", "c2"}) EXPECT_LT(rows.at(m).w_jump, 1e-6) << m;
  EXPECT_LT(rows.at("c2").a_jump, 1e-5);
  EXPECT_LT(rows.at("spring").energy, rows.at("squad").energy);
  EXPECT_LT(rows.at("c2").energy, rows.at("squad").energy);
  EXPECT_GT(rows.at("spring").build_ms, 0.0);
}

TEST(CompareCli, MildSpacingInProportion) {
  const auto rows = compare("dam6_mild.yaml");
  EXPECT_NEAR(rows.at("squad-shoemake").w_jump, 0.44, 0.01);
  for (const char* m : {"squad", "spring", "c2"}) EXPECT_LT(rows.at(m).w_jump, 1e-6) << m;
}

TEST(CompareCli, UniformSpacingEveryVariantOfSquadIsC1) {
  const auto rows = compare("dam6_uniform.yaml");
  EXPECT_LT(rows.at("squad-shoemake").w_jump, 1e-6);
  EXPECT_NEAR(rows.at("squad-shoemake").energy, rows.at("squad").energy, 1e-6 * rows.at("squad").energy);
}

TEST(CompareCli, WritesAnSvgWithEveryMethodAndTheKeys) {
  qservo::test::TempFile out("", "compare.svg");
  (void)compare("demo.yaml", "--svg " + out.path());
  std::ifstream in(out.path());
  const std::string svg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  for (const char* m : {">squad<", ">squad-shoemake<", ">slerp<", ">nlerp<", ">euler<", ">spring<", ">c2<", ">key<"})
    EXPECT_NE(svg.find(m), std::string::npos) << m;
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

}  // namespace

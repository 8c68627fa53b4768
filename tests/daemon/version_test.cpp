// `--version` on each of the three programs: "NAME VERSION" on stdout, exit 0, before anything
// else is asked for (qservo needs a subcommand, qservod and qservo-sim a device), and the
// version the one written in the top-level CMakeLists.txt's project() (QSERVO_PROJECT_VERSION).
#include <gtest/gtest.h>

#include <string>

#include "support/process.hpp"

namespace qservo::test {
namespace {

struct Program {
  const char* path;
  const char* name;
};

class Version : public ::testing::TestWithParam<Program> {};

TEST_P(Version, PrintsTheProjectVersionAndExitsZero) {
  const Program p = GetParam();
  const ProcessResult r = run_process(std::string(p.path) + " --version", /*merge_stderr=*/false);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, std::string(p.name) + " " + QSERVO_PROJECT_VERSION + "\n");
}

TEST_P(Version, HelpNamesTheFlag) {
  const ProcessResult r = run_process(std::string(GetParam().path) + " --help", /*merge_stderr=*/false);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--version"), std::string::npos) << r.output;
}

INSTANTIATE_TEST_SUITE_P(EveryProgram, Version,
                         ::testing::Values(Program{QSERVO_CLI, "qservo"}, Program{QSERVOD, "qservod"},
                                           Program{QSERVO_SIM, "qservo-sim"}),
                         [](const auto& param_info) {
                           std::string n = param_info.param.name;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

}  // namespace
}  // namespace qservo::test

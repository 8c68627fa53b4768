// ROS_LOCALHOST_ONLY=1 as ROS 2 reads it, on both ends: a real qservod --dds and a real
// `qservo ctl --dds` with the same setting find each other, with no CYCLONEDDS_URI to help
// (both join the domain through one function, firmware_host/dds/src/ros_participant.cpp).
#include <gtest/gtest.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "daemon/daemon_fixture.hpp"
#include "dds/dds_env.hpp"
#include "support/process.hpp"

namespace qservo::test {
namespace {

TEST(CtlDdsLocalhostOnly, FindsADaemonStartedWithTheSameSetting) {
  setenv("ROS_DOMAIN_ID", std::to_string(test_domain_id()).c_str(), 1);
  setenv("ROS_LOCALHOST_ONLY", "1", 1);
  unsetenv("CYCLONEDDS_URI");
  Daemon daemon(Daemon::sim_gimbal(), {"--dds", "--no-realtime", "--ros-namespace", "cam_lo"});
  ASSERT_EQ(daemon.wait_state("idle", 20).value("state", ""), "idle");

  const ProcessResult status =
      run_process(std::string(QSERVO_CLI) + " ctl --dds --expect 1 --timeout 20 --target cam_lo status");
  ASSERT_EQ(status.exit_code, 0) << status.output;
  std::istringstream lines(status.output);
  int answers = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line.front() != '{') continue;
    const nlohmann::json reply = nlohmann::json::parse(line, nullptr, false);
    EXPECT_EQ(reply.value("ns", ""), "cam_lo") << line;
    EXPECT_EQ(reply.value("state", ""), "idle") << line;
    ++answers;
  }
  EXPECT_EQ(answers, 1) << status.output;
  (void)daemon.process->stop(SIGTERM, std::chrono::seconds(10));
  unsetenv("ROS_LOCALHOST_ONLY");
}

}  // namespace
}  // namespace qservo::test

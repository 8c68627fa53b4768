// `qservo inputs` as a process, and opening a HID device on a machine that may have none.
#include <gtest/gtest.h>

#include <algorithm>

#include "qservo/drivers/hid_jog.hpp"
#include "support/process.hpp"

namespace qservo::host {
namespace {

bool has_device() {
  const auto d = drivers::enumerate_hid_devices();
  return d && !d->empty();
}

TEST(QservoInputs, ListsDevicesOrSaysNoneFound) {
  const auto r = test::run_process(std::string(QSERVO_CLI) + " inputs");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  if (has_device()) GTEST_SKIP() << "this machine has HID devices: " << r.output;
  EXPECT_EQ(r.output, "no HID input device found\n");
}

TEST(QservoInputs, WatchSaysWhenThereIsNoSpaceMouse) {
  const std::string cli = std::string(QSERVO_CLI) + " inputs";
  auto r = test::run_process(cli + " --device " + QSERVO_CONFIG_DIR + "/devices/pan_tilt.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output, "qservo inputs: --device goes with --watch\n");
  r = test::run_process(cli + " --watch 0.01");
  EXPECT_EQ(r.exit_code, 2) << r.output;  // at least 0.1 s
  const auto devices = drivers::enumerate_hid_devices();
  ASSERT_TRUE(devices);
  if (std::any_of(devices->begin(), devices->end(), [](const auto& d) { return d.spacemouse.has_value(); }))
    GTEST_SKIP() << "a SpaceMouse is present: watching it is not asserted";
  r = test::run_process(cli + " --watch 0.5 --device " + QSERVO_CONFIG_DIR + "/devices/pan_tilt.yaml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, "qservo inputs: no SpaceMouse found (qservo inputs lists the HID devices present)\n");
}

// The real-hardware path: without a SpaceMouse, opening the first one says so (no crash, no
// hang); with one, it opens and answers a poll.
TEST(HidJog, OpensTheFirstSpaceMouseOrSaysThereIsNone) {
  const auto devices = drivers::enumerate_hid_devices();
  ASSERT_TRUE(devices) << devices.error().what();
  const bool spacemouse =
      std::any_of(devices->begin(), devices->end(), [](const auto& d) { return d.spacemouse.has_value(); });
  auto in = drivers::open_jog_input(jog::JogSettings{});
  if (!spacemouse) {
    ASSERT_FALSE(in);
    EXPECT_EQ(in.error().kind, ErrorKind::kUnreachable);
    EXPECT_EQ(in.error().message, "no SpaceMouse found (qservo inputs lists the HID devices present)");
    jog::JogSettings by_id;
    by_id.device = "256f:c62e";
    const auto by = drivers::open_jog_input(by_id);
    ASSERT_FALSE(by);
    EXPECT_EQ(by.error().message, "no HID device 256f:c62e found (qservo inputs lists the devices present)");
    jog::JogSettings by_path;
    by_path.device = "/dev/hidraw-none";
    const auto bp = drivers::open_jog_input(by_path);
    ASSERT_FALSE(bp);
    EXPECT_EQ(bp.error().message.rfind("cannot open /dev/hidraw-none: ", 0), 0u) << bp.error().message;
    GTEST_SKIP() << "no SpaceMouse on this machine: the open and poll of a real device are not tried";
  }
  if (!in) GTEST_SKIP() << "a SpaceMouse is present but cannot be opened: " << in.error().what();
  const jog::JogCommand c = (*in)->poll(0.0);
  EXPECT_NE(c.stop, jog::JogStop::kGone) << (*in)->stop_reason(c.stop);
}

}  // namespace
}  // namespace qservo::host

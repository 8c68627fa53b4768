// ROS 2 names as qservod uses them on DDS (ros_names.hpp): namespace validation and the default
// from a device name, topic and frame names, the namespace in USER_DATA, the domain id.
#include "qservo/dds/ros_names.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "qservo/config/device_file.hpp"

namespace qservo::ros {
namespace {

TEST(RosNames, AcceptsValidNamespaces) {
  for (const char* ns : {"cam", "camera_gimbal", "_cam", "cam_a", "rig/cam_1", "a/b/c", "A9", "x"}) {
    const auto checked = check_namespace(ns);
    ASSERT_TRUE(checked) << ns << ": " << checked.error().what();
    EXPECT_EQ(*checked, ns);
  }
}

TEST(RosNames, RefusesInvalidNamespacesSayingWhy) {
  struct Case {
    const char* ns;
    const char* reason;
  };
  for (const Case& c :
       {Case{"", "empty"}, Case{"/cam", "leading '/'"}, Case{"cam/", "ends with '/'"}, Case{"a//b", "empty token"},
        Case{"a__b", "'__'"}, Case{"1cam", "digit"}, Case{"rig/2cam", "digit"}, Case{"camera-gimbal", "'-'"},
        Case{"cam era", "' '"}, Case{"cäm", "character 2"}}) {
    const auto checked = check_namespace(c.ns);
    ASSERT_FALSE(checked) << c.ns;
    EXPECT_NE(checked.error().what().find(c.reason), std::string::npos) << c.ns << ": " << checked.error().what();
  }
}

TEST(RosNames, TheDefaultNamespaceOfADeviceNameIsValid) {
  EXPECT_EQ(namespace_from_device_name("camera-gimbal"), "camera_gimbal");
  EXPECT_EQ(namespace_from_device_name("3axis"), "_3axis");
  EXPECT_EQ(namespace_from_device_name("a--b  c"), "a_b_c");
  for (const char* name : {"camera-gimbal", "9", "-", "__", "a b/c", "x\xff\xfey", "a__b", "ümlaut"})
    EXPECT_TRUE(check_namespace(namespace_from_device_name(name)))
        << name << " -> " << namespace_from_device_name(name);
  EXPECT_TRUE(check_namespace(namespace_from_device_name("")));

  // Every device file the project ships.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(QSERVO_CONFIG_DIR) + "/devices")) {
    if (entry.path().extension() != ".yaml") continue;
    const auto config = host::load_device_file(entry.path().string());
    ASSERT_TRUE(config) << entry.path() << ": " << config.error().what();
    const std::string ns = namespace_from_device_name(config->model.name);
    const auto checked = check_namespace(ns);
    EXPECT_TRUE(checked) << config->model.name << " -> " << ns << ": " << (checked ? "" : checked.error().what());
    ++files;
  }
  EXPECT_GE(files, 3);
}

TEST(RosNames, TopicAndFrameNames) {
  EXPECT_EQ(topic_name("cam", "joint_states"), "rt/cam/joint_states");
  EXPECT_EQ(topic_name("rig/cam", "reply"), "rt/rig/cam/reply");
  EXPECT_EQ(kCommandAllTopic, "rt/qservo/command");
  EXPECT_EQ(base_frame("cam"), "cam/base");
}

TEST(RosNames, TheNamespaceRoundTripsThroughUserData) {
  for (const char* ns : {"cam", "rig/cam_a", "_x"}) {
    EXPECT_EQ(namespace_from_user_data(namespace_user_data(ns)), ns);
    EXPECT_EQ(namespace_from_user_data("other=1;" + namespace_user_data(ns) + "more=2;"), ns);
  }
  EXPECT_EQ(namespace_user_data("cam"), "qservo_ns=cam;");
  EXPECT_EQ(namespace_from_user_data(""), "");
  EXPECT_EQ(namespace_from_user_data("enclave=/;"), "");
  EXPECT_EQ(namespace_from_user_data("qservo_ns=cam"), "cam");  // without its ';'
}

TEST(RosNames, DomainIdFromTheEnvironment) {
  EXPECT_EQ(*domain_id_from_env(nullptr), 0u);
  EXPECT_EQ(*domain_id_from_env(""), 0u);
  EXPECT_EQ(*domain_id_from_env("0"), 0u);
  EXPECT_EQ(*domain_id_from_env("42"), 42u);
  EXPECT_EQ(*domain_id_from_env("232"), 232u);
  for (const char* bad : {"233", "-1", "abc", "1x", " 1", "99999999999"}) {
    const auto id = domain_id_from_env(bad);
    ASSERT_FALSE(id) << bad;
    EXPECT_EQ(id.error().field, "ROS_DOMAIN_ID");
    EXPECT_NE(id.error().message.find(bad), std::string::npos) << id.error().message;
  }
}

}  // namespace
}  // namespace qservo::ros

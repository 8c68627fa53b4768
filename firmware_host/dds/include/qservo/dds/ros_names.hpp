#pragma once
// ROS 2 names as qservod uses them on DDS (docs/guide/ros2.md).
//
//  - A namespace NS is one or more tokens [A-Za-z_][A-Za-z0-9_]* joined by '/', with no "__",
//    no leading or trailing '/' (ROS 2's name rules, the leading '/' of a ROS name left out).
//  - ROS topic /NS/leaf is DDS topic "rt/NS/leaf"; the orientation's frame is "NS/base".
//  - The domain comes from ROS_DOMAIN_ID as for ROS 2 (unset or empty: 0); at most 232, the
//    largest whose default UDP ports stay below 65536 (7400 + 250·domain + offsets).
#include <cstdint>
#include <string>
#include <string_view>

#include "qservo/base/expected.hpp"

namespace qservo::ros {

inline constexpr std::uint32_t kMaxDomainId = 232;
/// The topic every daemon in the domain reads Commands from (besides its own /NS/command).
inline constexpr std::string_view kCommandAllTopic = "rt/qservo/command";
/// The USER_DATA a daemon's command readers carry ("qservo_ns=NS;"), so `qservo ctl --dds`
/// learns the namespaces of the daemons it reaches from discovery alone.
inline constexpr std::string_view kNamespaceUserDataKey = "qservo_ns=";

/// Whether `ns` is a valid namespace (rules above); the error says which rule it breaks.
[[nodiscard]] Expected<std::string> check_namespace(std::string_view ns);
/// The default namespace for a device name: each character other than a letter, digit or '_'
/// becomes '_', runs of '_' collapse to one, a leading digit gets a '_' before it
/// ("camera-gimbal" -> "camera_gimbal"). Always valid for a non-empty name.
[[nodiscard]] std::string namespace_from_device_name(std::string_view device_name);

/// DDS topic name of ROS topic /NS/leaf: "rt/NS/leaf".
[[nodiscard]] std::string topic_name(std::string_view ns, std::string_view leaf);
/// The frame_id of the orientation: "NS/base".
[[nodiscard]] std::string base_frame(std::string_view ns);
/// The USER_DATA text naming a namespace, and the namespace read back from one (empty when
/// the text carries none).
[[nodiscard]] std::string namespace_user_data(std::string_view ns);
[[nodiscard]] std::string namespace_from_user_data(std::string_view user_data);

/// The domain id from ROS_DOMAIN_ID's value (nullptr or empty: 0); the error names the variable.
[[nodiscard]] Expected<std::uint32_t> domain_id_from_env(const char* value);

}  // namespace qservo::ros

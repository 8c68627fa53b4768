#pragma once
// Cyclone DDS in a test process: a participant in the test's domain (dds_env.hpp) and ROS 2's
// default QoS as qservod uses it (RELIABLE, KEEP_LAST 10, VOLATILE, XCDR1), written for the
// tests from docs/guide/ros2.md, not taken from the daemon's code.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include "dds/dds_env.hpp"

namespace qservo::test {

/// ROS 2's default QoS; the caller deletes it (dds_delete_qos).
inline dds_qos_t* ros_default_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(q, 1, xcdr1);
  return q;
}

/// A participant in the test's DDS environment, deleted (with all it owns) at scope end.
class TestParticipant {
 public:
  TestParticipant() {
    enter_test_dds_environment();
    pp_ = dds_create_participant(test_domain_id(), nullptr, nullptr);
    EXPECT_GT(pp_, 0) << "dds_create_participant: " << dds_strretcode(pp_);
  }
  ~TestParticipant() {
    if (pp_ > 0) dds_delete(pp_);
  }
  TestParticipant(const TestParticipant&) = delete;
  TestParticipant& operator=(const TestParticipant&) = delete;
  [[nodiscard]] dds_entity_t get() const { return pp_; }

  /// A reader or writer on `topic` with ROS 2's default QoS plus `extra` (may be null).
  dds_entity_t reader(const dds_topic_descriptor_t* type, const std::string& topic, const dds_qos_t* extra = nullptr) {
    return endpoint(type, topic, extra, false);
  }
  dds_entity_t writer(const dds_topic_descriptor_t* type, const std::string& topic, const dds_qos_t* extra = nullptr) {
    return endpoint(type, topic, extra, true);
  }

 private:
  dds_entity_t endpoint(const dds_topic_descriptor_t* type, const std::string& topic, const dds_qos_t* extra,
                        bool is_writer) {
    dds_qos_t* q = ros_default_qos();
    if (extra != nullptr) dds_merge_qos(q, extra);
    const dds_entity_t t = dds_create_topic(pp_, type, topic.c_str(), q, nullptr);
    EXPECT_GT(t, 0) << topic << ": " << dds_strretcode(t);
    const dds_entity_t e = is_writer ? dds_create_writer(pp_, t, q, nullptr) : dds_create_reader(pp_, t, q, nullptr);
    EXPECT_GT(e, 0) << topic << ": " << dds_strretcode(e);
    dds_delete_qos(q);
    return e;
  }

  dds_entity_t pp_ = 0;
};

}  // namespace qservo::test

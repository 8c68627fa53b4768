#include "dds/fastdds_peer.hpp"

#include <time.h>

#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <mutex>

#include "qservo_ros2PubSubTypes.h"

namespace qservo::test {

namespace dds = eprosima::fastdds::dds;
using JointStateMsg = sensor_msgs::msg::dds_::JointState_;
using JointTrajectoryMsg = trajectory_msgs::msg::dds_::JointTrajectory_;

std::int64_t realtime_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

namespace {

// ROS 2's default QoS profile for topics.
template <class Qos>
void ros2_default_qos(Qos& q) {
  q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 10;
  q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
  q.data_sharing().off();
}

}  // namespace

struct FastDdsPeer::Impl : public dds::DataReaderListener, public dds::DataWriterListener {
  std::string error;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  dds::TypeSupport joint_state_type{new sensor_msgs::msg::dds_::JointState_PubSubType()};
  dds::TypeSupport joint_trajectory_type{new trajectory_msgs::msg::dds_::JointTrajectory_PubSubType()};
  dds::DataReader* joint_state_reader = nullptr;
  dds::DataWriter* joint_trajectory_writer = nullptr;

  mutable std::mutex mutex;
  std::condition_variable changed;
  std::vector<JointStateSample> samples;
  int reader_matched = 0;
  int writer_matched = 0;

  void on_data_available(dds::DataReader* reader) override {
    JointStateMsg m;
    dds::SampleInfo info;
    while (reader->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      JointStateSample s;
      s.received_ns = realtime_now_ns();
      s.name = m.name();
      s.position = m.position();
      s.velocity = m.velocity();
      s.stamp_ns = static_cast<std::int64_t>(m.header().stamp().sec()) * 1'000'000'000 + m.header().stamp().nanosec();
      {
        const std::lock_guard<std::mutex> lock(mutex);
        samples.push_back(std::move(s));
      }
      changed.notify_all();
    }
  }
  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& status) override {
    {
      const std::lock_guard<std::mutex> lock(mutex);
      reader_matched = status.current_count;
    }
    changed.notify_all();
  }
  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& status) override {
    {
      const std::lock_guard<std::mutex> lock(mutex);
      writer_matched = status.current_count;
    }
    changed.notify_all();
  }

  bool wait(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex);
    return changed.wait_for(lock, timeout, done);
  }

  dds::Topic* topic(const std::string& name, dds::TypeSupport& type) {
    if (dds::TopicDescription* existing = participant->lookup_topicdescription(name))
      return dynamic_cast<dds::Topic*>(existing);
    if (type.register_type(participant) != ReturnCode_t::RETCODE_OK) return nullptr;
    return participant->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  }
};

FastDdsPeer::FastDdsPeer(std::uint32_t domain_id, const std::string& profile_path) : impl_(std::make_unique<Impl>()) {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  // A file loaded once is not parsed again; a failure shows as the missing profile below.
  (void)factory->load_XML_profiles_file(profile_path);
  impl_->participant = factory->create_participant_with_profile(domain_id, "qservo_test");
  if (impl_->participant == nullptr) {
    impl_->error =
        "no participant in domain " + std::to_string(domain_id) + " with profile qservo_test of " + profile_path;
    return;
  }
  impl_->publisher = impl_->participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (impl_->publisher == nullptr || impl_->subscriber == nullptr) impl_->error = "no publisher or subscriber";
}

FastDdsPeer::~FastDdsPeer() {
  // Entities first: their listeners (impl_) must outlive them.
  if (impl_->participant != nullptr) {
    impl_->participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
  }
}

bool FastDdsPeer::ok() const { return impl_->participant != nullptr && impl_->error.empty(); }
const std::string& FastDdsPeer::error() const { return impl_->error; }

bool FastDdsPeer::subscribe_joint_states(const std::string& ns) {
  if (!ok()) return false;
  dds::Topic* t = impl_->topic("rt/" + ns + "/joint_states", impl_->joint_state_type);
  if (t == nullptr) return false;
  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  ros2_default_qos(q);
  impl_->joint_state_reader = impl_->subscriber->create_datareader(t, q, impl_.get());
  return impl_->joint_state_reader != nullptr;
}

bool FastDdsPeer::advertise_joint_trajectory(const std::string& ns) {
  if (!ok()) return false;
  dds::Topic* t = impl_->topic("rt/" + ns + "/joint_trajectory", impl_->joint_trajectory_type);
  if (t == nullptr) return false;
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  ros2_default_qos(q);
  impl_->joint_trajectory_writer = impl_->publisher->create_datawriter(t, q, impl_.get());
  return impl_->joint_trajectory_writer != nullptr;
}

bool FastDdsPeer::wait_joint_states_matched(std::chrono::milliseconds timeout) {
  return impl_->joint_state_reader != nullptr && impl_->wait([this] { return impl_->reader_matched > 0; }, timeout);
}

bool FastDdsPeer::wait_joint_trajectory_matched(std::chrono::milliseconds timeout) {
  return impl_->joint_trajectory_writer != nullptr &&
         impl_->wait([this] { return impl_->writer_matched > 0; }, timeout);
}

bool FastDdsPeer::publish_joint_trajectory(const std::vector<std::string>& joint_names,
                                           const std::vector<TrajectoryPointSpec>& points, std::int64_t stamp_ns) {
  if (impl_->joint_trajectory_writer == nullptr) return false;
  JointTrajectoryMsg m;
  m.header().stamp().sec(static_cast<std::int32_t>(stamp_ns / 1'000'000'000));
  m.header().stamp().nanosec(static_cast<std::uint32_t>(stamp_ns % 1'000'000'000));
  m.joint_names() = joint_names;
  for (const TrajectoryPointSpec& p : points) {
    trajectory_msgs::msg::dds_::JointTrajectoryPoint_ point;
    point.positions() = p.positions;
    const auto ns = static_cast<std::int64_t>(p.time_from_start_s * 1e9);
    point.time_from_start().sec(static_cast<std::int32_t>(ns / 1'000'000'000));
    point.time_from_start().nanosec(static_cast<std::uint32_t>(ns % 1'000'000'000));
    m.points().push_back(std::move(point));
  }
  return impl_->joint_trajectory_writer->write(&m);
}

std::vector<JointStateSample> FastDdsPeer::joint_states() const {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->samples;
}

std::size_t FastDdsPeer::joint_state_count() const {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->samples.size();
}

bool FastDdsPeer::wait_joint_states(const std::function<bool(const std::vector<JointStateSample>&)>& done,
                                    std::chrono::milliseconds timeout) {
  return impl_->wait([&] { return done(impl_->samples); }, timeout);
}

}  // namespace qservo::test

#include "qservo/dds/dds_bridge.hpp"

#include <dds/dds.h>
#include <spdlog/spdlog.h>
#include <time.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <thread>
#include <utility>
#include <vector>

#include "qservo/dds/command_bridge.hpp"
#include "qservo/dds/ros_names.hpp"
#include "qservo/dds/trajectory_check.hpp"
#include "qservo/runtime/spsc_ring.hpp"
#include "qservo_ros2.h"
#include "ros_participant.hpp"
#include "ros_qos.hpp"

namespace qservo::dds {
namespace {

using JointStateMsg = sensor_msgs_msg_dds__JointState_;
using OrientationMsg = geometry_msgs_msg_dds__QuaternionStamped_;
using TrajectoryMsg = trajectory_msgs_msg_dds__JointTrajectory_;
using CommandMsg = qservo_msgs_msg_dds__Command_;
using ReplyMsg = qservo_msgs_msg_dds__Reply_;

/// Commands remembered for answering a resent id without running it again.
constexpr std::size_t kRememberedCommands = 64;
/// Samples taken per dds_take call.
constexpr std::size_t kTakeBatch = 8;
/// At most this many names or points are copied out of a received JointTrajectory: one more
/// than check_trajectory accepts, so it refuses the message instead of the copy cutting it.
constexpr std::uint32_t kMaxCopiedPoints = static_cast<std::uint32_t>(ros::kMaxTrajectoryPoints) + 1;
constexpr std::uint32_t kMaxCopiedNames = 64;

/// Time of day [s] (CLOCK_REALTIME), for the ROS stamps.
double realtime_now_s() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

/// CLOCK_REALTIME minus CLOCK_MONOTONIC now [ns]: adds to a loop-clock time to stamp it.
std::int64_t realtime_minus_monotonic_ns() noexcept {
  timespec rt{}, mono{};
  clock_gettime(CLOCK_REALTIME, &rt);
  clock_gettime(CLOCK_MONOTONIC, &mono);
  return (static_cast<std::int64_t>(rt.tv_sec) - static_cast<std::int64_t>(mono.tv_sec)) * 1'000'000'000 +
         (static_cast<std::int64_t>(rt.tv_nsec) - static_cast<std::int64_t>(mono.tv_nsec));
}

builtin_interfaces_msg_dds__Time_ ros_time(std::int64_t realtime_ns) noexcept {
  builtin_interfaces_msg_dds__Time_ t{};
  t.sec = static_cast<std::int32_t>(realtime_ns / 1'000'000'000);
  t.nanosec = static_cast<std::uint32_t>(realtime_ns % 1'000'000'000);
  return t;
}

std::string dds_error(const std::string& what, dds_return_t rc) { return what + ": " + dds_strretcode(rc); }

std::string_view text_of(const char* s) noexcept { return s != nullptr ? std::string_view(s) : std::string_view(); }

}  // namespace

struct DdsBridge::Impl {
  runtime::Session* session = nullptr;
  daemon::ControlCommands* commands = nullptr;
  BridgeOptions options;
  std::vector<std::string> axis_names;
  std::string frame;
  std::string reply_topic;

  RosParticipant ros;                                             ///< the domain joined as a ROS 2 node joins it
  dds_entity_t participant = 0;                                   ///< ros.get() once joined
  dds_entity_t joint_states = 0, orientation = 0, replies = 0;    // writers
  dds_entity_t trajectory = 0, command_all = 0, command_own = 0;  // readers
  dds_entity_t waitset = 0, wake = 0;

  std::uint64_t listener_id = 0;
  runtime::SpscRing<runtime::CycleRecord, 1024> records;
  std::atomic<std::uint64_t> dropped{0};
  std::thread thread;
  bool stopped = false;

  // The DDS thread's own.
  std::int64_t next_due_ns = 0;                              ///< measurement time the next published record should have
  std::deque<std::pair<std::string, std::string>> answered;  ///< (id, reply), newest last
  std::vector<double> position, velocity;
  std::vector<char*> name_pointers;

  ~Impl() { leave(); }
  void leave() {
    ros.leave();
    participant = 0;
  }

  Expected<bool> create();
  void run();
  void publish_records();
  void publish(const runtime::CycleRecord& r, std::int64_t rt_offset_ns);
  void take_commands(dds_entity_t reader, ros::CommandTopic topic);
  void answer(const CommandMsg& command, ros::CommandTopic topic);
  void take_trajectories();
  void follow(const ros::TrajectoryGoal& goal);
};

Expected<bool> DdsBridge::Impl::create() {
  if (auto joined = ros.join(options.domain_id); !joined) return joined.error();
  participant = ros.get();
  dds_qos_t* qos = ros_default_qos();
  dds_qos_t* command_qos = ros_default_qos();
  const std::string user_data = ros::namespace_user_data(options.ns);
  dds_qset_userdata(command_qos, user_data.data(), user_data.size());
  const std::string& ns = options.ns;
  struct Made {
    dds_entity_t* entity;
    const dds_topic_descriptor_t* type;
    std::string topic;
    bool writer;
    const dds_qos_t* qos;
  };
  const Made made[] = {
      {&joint_states, &sensor_msgs_msg_dds__JointState__desc, ros::topic_name(ns, "joint_states"), true, qos},
      {&orientation, &geometry_msgs_msg_dds__QuaternionStamped__desc, ros::topic_name(ns, "orientation"), true, qos},
      {&replies, &qservo_msgs_msg_dds__Reply__desc, reply_topic, true, qos},
      {&trajectory, &trajectory_msgs_msg_dds__JointTrajectory__desc, ros::topic_name(ns, "joint_trajectory"), false,
       qos},
      {&command_all, &qservo_msgs_msg_dds__Command__desc, std::string(ros::kCommandAllTopic), false, command_qos},
      {&command_own, &qservo_msgs_msg_dds__Command__desc, ros::topic_name(ns, "command"), false, command_qos},
  };
  std::string error;
  for (const Made& m : made) {
    const dds_entity_t topic = dds_create_topic(participant, m.type, m.topic.c_str(), qos, nullptr);
    if (topic < 0) {
      error = dds_error("cannot create topic " + m.topic, topic);
      break;
    }
    *m.entity = m.writer ? dds_create_writer(participant, topic, m.qos, nullptr)
                         : dds_create_reader(participant, topic, m.qos, nullptr);
    if (*m.entity < 0) {
      error =
          dds_error(std::string("cannot create the ") + (m.writer ? "writer" : "reader") + " of " + m.topic, *m.entity);
      break;
    }
  }
  dds_delete_qos(qos);
  dds_delete_qos(command_qos);
  if (!error.empty()) return fail(error, ErrorKind::kFailed);

  waitset = dds_create_waitset(participant);
  wake = dds_create_guardcondition(participant);
  if (waitset < 0 || wake < 0) return fail("cannot create the DDS waitset", ErrorKind::kFailed);
  const dds_entity_t readers[] = {trajectory, command_all, command_own};
  for (const dds_entity_t reader : readers) {
    const dds_entity_t condition = dds_create_readcondition(reader, DDS_ANY_STATE);
    if (condition < 0 || dds_waitset_attach(waitset, condition, reader) < 0)
      return fail("cannot wait on a DDS reader", ErrorKind::kFailed);
  }
  if (dds_waitset_attach(waitset, wake, 0) < 0) return fail("cannot wait on the stop condition", ErrorKind::kFailed);
  return true;
}

void DdsBridge::Impl::run() {
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(1e9 / options.rate_hz)));
  auto next_publish = std::chrono::steady_clock::now();
  std::array<dds_attach_t, 4> triggered{};
  for (;;) {
    const auto now = std::chrono::steady_clock::now();
    const auto wait = next_publish > now ? next_publish - now : std::chrono::nanoseconds(0);
    const dds_return_t n = dds_waitset_wait(waitset, triggered.data(), triggered.size(),
                                            std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count());
    bool stopping = false;
    for (dds_return_t i = 0; i < n; ++i) {
      const auto which = static_cast<dds_entity_t>(triggered[static_cast<std::size_t>(i)]);
      if (which == 0) stopping = true;
    }
    if (stopping) {
      bool set = false;
      dds_read_guardcondition(wake, &set);
      if (set) return;
    }
    // Every reader is drained on each wake-up (a trigger for one does not hide the others).
    take_commands(command_all, ros::CommandTopic::kAll);
    take_commands(command_own, ros::CommandTopic::kOwn);
    take_trajectories();
    if (std::chrono::steady_clock::now() >= next_publish) {
      publish_records();
      next_publish += period;
      // Behind by more than a period (a long request held the thread): pick up from now
      // rather than publishing a burst.
      if (next_publish < std::chrono::steady_clock::now()) next_publish = std::chrono::steady_clock::now() + period;
    }
  }
}

void DdsBridge::Impl::publish_records() {
  const std::int64_t rt_offset_ns = realtime_minus_monotonic_ns();
  // Every record the ring holds is looked at; one goes out when its measurement time reaches
  // the next due time (less half a control period, for the exchange's jitter), which then
  // moves on by one telemetry period: the rate asked for on average, and every record when it
  // is the device's. After a gap (a long request held the thread) the schedule starts afresh.
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / options.rate_hz));
  const auto slack_ns = static_cast<std::int64_t>(std::llround(0.5e9 * session->period_s()));
  runtime::CycleRecord r;
  while (records.pop(r)) {
    if (!r.feedback_valid || r.measured_ns == 0) continue;
    if (next_due_ns != 0 && r.measured_ns < next_due_ns - slack_ns) continue;
    publish(r, rt_offset_ns);
    next_due_ns = next_due_ns == 0 || r.measured_ns - next_due_ns > period_ns ? r.measured_ns + period_ns
                                                                              : next_due_ns + period_ns;
  }
}

void DdsBridge::Impl::publish(const runtime::CycleRecord& r, std::int64_t rt_offset_ns) {
  const auto n = static_cast<std::size_t>(r.axis_count);
  position.assign(r.feedback_rad.begin(), r.feedback_rad.begin() + static_cast<std::ptrdiff_t>(n));
  velocity.assign(r.feedback_rad_s.begin(), r.feedback_rad_s.begin() + static_cast<std::ptrdiff_t>(n));
  const auto stamp = ros_time(r.measured_ns + rt_offset_ns);

  JointStateMsg js{};
  js.header.stamp = stamp;
  js.header.frame_id = const_cast<char*>("");
  js.name._buffer = name_pointers.data();
  js.name._length = js.name._maximum = static_cast<std::uint32_t>(std::min(n, name_pointers.size()));
  js.position._buffer = position.data();
  js.position._length = js.position._maximum = static_cast<std::uint32_t>(n);
  js.velocity._buffer = velocity.data();
  js.velocity._length = js.velocity._maximum = static_cast<std::uint32_t>(n);
  if (const dds_return_t rc = dds_write(joint_states, &js); rc < 0)
    spdlog::debug("dds: joint_states not written: {}", dds_strretcode(rc));

  JointVector x = JointVector::Zero(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) x[static_cast<Eigen::Index>(i)] = r.feedback_rad[i];
  const Quat q = session->chain().forward(x);
  OrientationMsg o{};
  o.header.stamp = stamp;
  o.header.frame_id = frame.data();
  o.quaternion.x = q.x();
  o.quaternion.y = q.y();
  o.quaternion.z = q.z();
  o.quaternion.w = q.w();
  if (const dds_return_t rc = dds_write(orientation, &o); rc < 0)
    spdlog::debug("dds: orientation not written: {}", dds_strretcode(rc));
}

void DdsBridge::Impl::take_commands(dds_entity_t reader, ros::CommandTopic topic) {
  for (;;) {
    std::array<void*, kTakeBatch> samples{};
    std::array<dds_sample_info_t, kTakeBatch> infos{};
    const dds_return_t n = dds_take(reader, samples.data(), infos.data(), kTakeBatch, kTakeBatch);
    if (n <= 0) return;
    for (dds_return_t i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (infos[k].valid_data) answer(*static_cast<const CommandMsg*>(samples[k]), topic);
    }
    dds_return_loan(reader, samples.data(), n);
  }
}

void DdsBridge::Impl::answer(const CommandMsg& command, ros::CommandTopic topic) {
  const ros::CommandEnvelope envelope{text_of(command.id), text_of(command.target), text_of(command.request)};
  const ros::CommandDecision decision = ros::route_command(envelope, options.ns, topic);
  if (decision.route == ros::CommandRoute::kIgnore) return;
  const std::string id(envelope.id.substr(0, ros::kMaxIdBytes));
  std::string text;
  bool repeated = false;
  for (const auto& [seen, reply_text] : answered)
    if (!id.empty() && seen == id) {
      text = reply_text;
      repeated = true;
    }
  if (!repeated) {
    if (decision.route == ros::CommandRoute::kReply) {
      text = decision.reply;
      spdlog::warn("dds: refused a Command (id '{}'): {}", id, text);
    } else {
      spdlog::info("dds: {} (Command id '{}')", decision.request.cmd, id);
      text = ros::reply_text(commands->handle(decision.request));
    }
    answered.emplace_back(id, text);
    if (answered.size() > kRememberedCommands) answered.pop_front();
  }
  ReplyMsg msg{};
  msg.id = const_cast<char*>(id.c_str());
  msg.reply = text.data();
  if (const dds_return_t rc = dds_write(replies, &msg); rc < 0)
    spdlog::warn("dds: the reply to Command id '{}' was not written: {}", id, dds_strretcode(rc));
}

void DdsBridge::Impl::take_trajectories() {
  for (;;) {
    std::array<void*, kTakeBatch> samples{};
    std::array<dds_sample_info_t, kTakeBatch> infos{};
    const dds_return_t n = dds_take(trajectory, samples.data(), infos.data(), kTakeBatch, kTakeBatch);
    if (n <= 0) return;
    // Only the newest goal counts, as with joint_trajectory_controller: a later one replaces
    // an earlier one anyway.
    const TrajectoryMsg* newest = nullptr;
    for (dds_return_t i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (infos[k].valid_data) newest = static_cast<const TrajectoryMsg*>(samples[k]);
    }
    if (newest != nullptr) {
      ros::JointTrajectory t;
      t.stamp = {newest->header.stamp.sec, newest->header.stamp.nanosec};
      for (std::uint32_t i = 0; i < std::min(newest->joint_names._length, kMaxCopiedNames); ++i)
        t.joint_names.emplace_back(text_of(newest->joint_names._buffer[i]));
      for (std::uint32_t i = 0; i < std::min(newest->points._length, kMaxCopiedPoints); ++i) {
        const auto& p = newest->points._buffer[i];
        ros::TrajectoryPoint point;
        point.positions.assign(p.positions._buffer, p.positions._buffer + p.positions._length);
        point.velocities.assign(p.velocities._buffer, p.velocities._buffer + p.velocities._length);
        point.accelerations.assign(p.accelerations._buffer, p.accelerations._buffer + p.accelerations._length);
        point.time_from_start = {p.time_from_start.sec, p.time_from_start.nanosec};
        t.points.push_back(std::move(point));
      }
      const auto goal = ros::check_trajectory(t, axis_names, session->chain().limits(), realtime_now_s());
      if (!goal)
        spdlog::warn("dds: {}: refused: {}", ros::topic_name(options.ns, "joint_trajectory"), goal.error().what());
      else
        follow(*goal);
    }
    dds_return_loan(trajectory, samples.data(), n);
  }
}

void DdsBridge::Impl::follow(const ros::TrajectoryGoal& goal) {
  const KinematicChain& chain = session->chain();
  const Eigen::Index n = chain.axis_count();
  auto joints_of = [n](const std::array<double, kMaxJoints>& p) {
    JointVector x = JointVector::Zero(n);
    for (Eigen::Index i = 0; i < n; ++i) x[i] = p[static_cast<std::size_t>(i)];
    return x;
  };
  const std::string source = ros::topic_name(options.ns, "joint_trajectory");
  nlohmann::json reply;
  if (goal.start_now && goal.positions_rad.size() == 1) {
    // One point from now: goto's splice, the move taking at least time_from_start.
    reply = commands->go_to_joints(joints_of(goal.positions_rad.front()), goal.times_s.front());
  } else {
    // A program from the measured pose through each point (FK), checked like `load` without
    // retiming (a goal the limits cannot follow is refused, not slowed), started at the stamp.
    const runtime::CycleRecord now = session->latest();
    std::array<double, kMaxJoints> here{};
    for (Eigen::Index i = 0; i < n; ++i)
      here[static_cast<std::size_t>(i)] = now.feedback_rad[static_cast<std::size_t>(i)];
    Program program;
    program.name = "joint_trajectory";
    program.keyframes.push_back({0.0, chain.forward(joints_of(here)), 0.0});
    for (std::size_t i = 0; i < goal.positions_rad.size(); ++i)
      program.keyframes.push_back({goal.times_s[i], chain.forward(joints_of(goal.positions_rad[i])), 0.0});
    auto valid = validate(std::move(program));
    if (!valid) {
      spdlog::warn("dds: {}: refused: {}", source, valid.error().what());
      return;
    }
    reply = commands->load_program(*valid, false, source);
    if (reply.value("ok", false)) {
      daemon::Request start{"start", {{"cmd", "start"}}};
      if (!goal.start_now) start.body["at"] = goal.start_realtime_s;
      reply = commands->handle(start);
    }
  }
  if (reply.value("ok", false))
    spdlog::info("dds: following a JointTrajectory of {} point(s), {:.3f} s", goal.positions_rad.size(),
                 goal.times_s.back());
  else
    spdlog::warn("dds: {}: refused: {}", source, reply.value("error", std::string("refused")));
}

DdsBridge::DdsBridge(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

DdsBridge::~DdsBridge() { stop(); }

Expected<std::unique_ptr<DdsBridge>> DdsBridge::open(runtime::Session& session, daemon::ControlCommands& commands,
                                                     const BridgeOptions& options) {
  if (auto ns = ros::check_namespace(options.ns); !ns) return ns.error();
  if (!(options.rate_hz > 0.0)) return fail_at("rate_hz", "must be positive");
  auto impl = std::make_unique<Impl>();
  impl->session = &session;
  impl->commands = &commands;
  impl->options = options;
  impl->frame = ros::base_frame(options.ns);
  impl->reply_topic = ros::topic_name(options.ns, "reply");
  for (const AxisSpec& a : session.config().model.axes) impl->axis_names.push_back(a.name);
  for (std::string& name : impl->axis_names) impl->name_pointers.push_back(name.data());
  if (auto created = impl->create(); !created) return created.error();

  Impl* raw = impl.get();
  raw->listener_id = session.add_listener([raw](const runtime::CycleRecord& r) {
    if (!raw->records.push(r)) raw->dropped.fetch_add(1, std::memory_order_relaxed);
  });
  raw->thread = std::thread([raw] { raw->run(); });
  spdlog::info("dds: domain {}, namespace {}: publishing /{}/joint_states and /{}/orientation at {:g} Hz",
               options.domain_id, options.ns, options.ns, options.ns, options.rate_hz);
  return std::unique_ptr<DdsBridge>(new DdsBridge(std::move(impl)));
}

void DdsBridge::stop() {
  if (!impl_ || impl_->stopped) return;
  impl_->stopped = true;
  impl_->session->remove_listener(impl_->listener_id);
  dds_set_guardcondition(impl_->wake, true);
  if (impl_->thread.joinable()) impl_->thread.join();
  if (const std::uint64_t dropped = impl_->dropped.load(); dropped > 0)
    // Harmless for the topics (they carry the newest records), worth knowing about the thread.
    spdlog::info("dds: {} loop records skipped while the DDS thread was busy (a long request, a stall)", dropped);
  impl_->leave();
}

}  // namespace qservo::dds

#include "qservo/dds/ctl_client.hpp"

#include <dds/dds.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <thread>

#include "qservo/dds/ros_names.hpp"
#include "qservo_ros2.h"
#include "ros_participant.hpp"
#include "ros_qos.hpp"

namespace qservo::dds {
namespace {

using Clock = std::chrono::steady_clock;

/// A Cyclone entity deleted with its scope (deleting the participant deletes all it owns).
class Entity {
 public:
  explicit Entity(dds_entity_t e) : e_(e) {}
  ~Entity() {
    if (e_ > 0) dds_delete(e_);
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  [[nodiscard]] dds_entity_t get() const { return e_; }

 private:
  dds_entity_t e_;
};

bool same_guid(const dds_guid_t& a, const dds_guid_t& b) { return std::memcmp(a.v, b.v, sizeof a.v) == 0; }
bool guid_less(const dds_guid_t& a, const dds_guid_t& b) { return std::memcmp(a.v, b.v, sizeof a.v) < 0; }

/// A daemon found in discovery: its participant and namespace.
struct Found {
  dds_guid_t participant{};
  std::string ns;
};

/// The matched readers of `writer` that name a namespace in their USER_DATA (a reader without
/// one is not a qservod, e.g. `ros2 topic echo /qservo/command`).
std::vector<Found> matched_daemons(dds_entity_t writer) {
  std::vector<Found> found;
  std::vector<dds_instance_handle_t> handles(16);
  dds_return_t n = dds_get_matched_subscriptions(writer, handles.data(), handles.size());
  if (n > static_cast<dds_return_t>(handles.size())) {
    handles.resize(static_cast<std::size_t>(n) + 16);
    n = dds_get_matched_subscriptions(writer, handles.data(), handles.size());
  }
  if (n <= 0) return found;
  for (std::size_t i = 0; i < std::min(static_cast<std::size_t>(n), handles.size()); ++i) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(writer, handles[i]);
    if (ep == nullptr) continue;
    void* data = nullptr;
    std::size_t size = 0;
    std::string ns;
    if (ep->qos != nullptr && dds_qget_userdata(ep->qos, &data, &size) && data != nullptr) {
      ns = ros::namespace_from_user_data(std::string(static_cast<const char*>(data), size));
      dds_free(data);
    }
    if (!ns.empty()) found.push_back({ep->participant_key, ns});
    dds_builtintopic_free_endpoint(ep);
  }
  std::sort(found.begin(), found.end(), [](const Found& a, const Found& b) {
    return a.ns != b.ns ? a.ns < b.ns : guid_less(a.participant, b.participant);
  });
  return found;
}

bool same_set(const std::vector<Found>& a, const std::vector<Found>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](const Found& x, const Found& y) {
           return x.ns == y.ns && same_guid(x.participant, y.participant);
         });
}

/// The participants of the writers matched with `reader`.
std::vector<dds_guid_t> matched_writer_participants(dds_entity_t reader) {
  std::vector<dds_guid_t> out;
  std::array<dds_instance_handle_t, 32> handles{};
  const dds_return_t n = dds_get_matched_publications(reader, handles.data(), handles.size());
  for (std::size_t i = 0; n > 0 && i < std::min(static_cast<std::size_t>(n), handles.size()); ++i) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, handles[i]);
    if (ep == nullptr) continue;
    out.push_back(ep->participant_key);
    dds_builtintopic_free_endpoint(ep);
  }
  return out;
}

/// A Command id no other ctl shares: host-pid-counter.
std::string fresh_id() {
  static std::atomic<unsigned> counter{0};
  std::array<char, 256> host{};
  if (gethostname(host.data(), host.size() - 1) != 0) std::strcpy(host.data(), "host");
  return std::string(host.data()) + "-" + std::to_string(getpid()) + "-" + std::to_string(++counter);
}

constexpr auto kPoll = std::chrono::milliseconds(20);
/// How often an unanswered Command is sent again (the same id: a daemon runs it once).
constexpr auto kResend = std::chrono::milliseconds(250);

}  // namespace

Expected<CtlOutcome> send_to_daemons(const CtlRequest& request) {
  const auto start = Clock::now();
  const auto deadline =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(request.timeout_s));
  if (!request.target.empty()) {
    if (auto ns = ros::check_namespace(request.target); !ns) return ns.error().within("--target");
  }
  const auto domain = ros::domain_id_from_env(std::getenv("ROS_DOMAIN_ID"));
  if (!domain) return domain.error();

  CtlOutcome out;
  out.domain_id = *domain;
  // Joined as qservod joins it (ROS_LOCALHOST_ONLY included), or the two would not meet.
  RosParticipant participant;
  if (auto joined = participant.join(*domain); !joined) return joined.error();
  dds_qos_t* qos = ros_default_qos();
  const dds_entity_t command_topic = dds_create_topic(participant.get(), &qservo_msgs_msg_dds__Command__desc,
                                                      std::string(ros::kCommandAllTopic).c_str(), qos, nullptr);
  const dds_entity_t writer =
      command_topic < 0 ? command_topic : dds_create_writer(participant.get(), command_topic, qos, nullptr);
  if (writer < 0) {
    dds_delete_qos(qos);
    return fail(std::string("cannot create the Command writer: ") + dds_strretcode(writer), ErrorKind::kUnreachable);
  }

  // 2. Discovery.
  const auto discovery_end =
      request.expect > 0
          ? deadline
          : std::min(deadline,
                     start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kDiscoveryS)));
  const auto steady = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kSteadyS));
  std::vector<Found> daemons;
  auto changed = Clock::now();
  for (;;) {
    std::vector<Found> now = matched_daemons(writer);
    if (!request.target.empty())
      now.erase(std::remove_if(now.begin(), now.end(), [&](const Found& f) { return f.ns != request.target; }),
                now.end());
    const auto t = Clock::now();
    if (!same_set(now, daemons)) {
      daemons = std::move(now);
      changed = t;
    }
    if (request.expect > 0 && daemons.size() >= request.expect) break;
    if (request.expect == 0 && !daemons.empty() && t - changed >= steady) break;
    if (t >= discovery_end) break;
    std::this_thread::sleep_for(kPoll);
  }
  out.discovery_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (daemons.empty()) {
    dds_delete_qos(qos);
    return out;
  }

  // 3. One reply reader per namespace, matched with each daemon's reply writer before the write.
  std::map<std::string, dds_entity_t> reply_readers;
  const dds_entity_t waitset = dds_create_waitset(participant.get());
  for (const Found& d : daemons) {
    if (reply_readers.count(d.ns) != 0) continue;
    const dds_entity_t topic = dds_create_topic(participant.get(), &qservo_msgs_msg_dds__Reply__desc,
                                                ros::topic_name(d.ns, "reply").c_str(), qos, nullptr);
    const dds_entity_t reader = topic < 0 ? topic : dds_create_reader(participant.get(), topic, qos, nullptr);
    if (reader < 0) {
      dds_delete_qos(qos);
      return fail("cannot create a reader on " + ros::topic_name(d.ns, "reply") + ": " + dds_strretcode(reader),
                  ErrorKind::kUnreachable);
    }
    reply_readers[d.ns] = reader;
    const dds_entity_t cond = dds_create_readcondition(reader, DDS_ANY_STATE);
    dds_waitset_attach(waitset, cond, reader);
  }
  dds_delete_qos(qos);
  const auto match_end = std::min(
      deadline, Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kDiscoveryS)));
  for (;;) {
    bool all = true;
    for (const Found& d : daemons) {
      const auto writers = matched_writer_participants(reply_readers[d.ns]);
      all = all && std::any_of(writers.begin(), writers.end(),
                               [&](const dds_guid_t& g) { return same_guid(g, d.participant); });
    }
    if (all || Clock::now() >= match_end) break;
    std::this_thread::sleep_for(kPoll);
  }
  // 4. The Command, and its replies. A reader's match is this side's view only: a daemon whose
  // reply writer or command reader has not processed our discovery yet loses that copy (a
  // VOLATILE topic keeps nothing for endpoints it does not know). So the Command is resent,
  // under the same id, until every daemon has answered; a daemon runs an id once and answers
  // a repeat from memory (dds_bridge.hpp).
  const std::string id = fresh_id();
  const std::string target = request.target.empty() ? std::string("*") : request.target;
  qservo_msgs_msg_dds__Command_ command{};
  command.id = const_cast<char*>(id.c_str());
  command.target = const_cast<char*>(target.c_str());
  command.request = const_cast<char*>(request.request.c_str());
  auto next_send = Clock::now();
  std::vector<std::optional<std::string>> replies(daemons.size());
  std::size_t answered = 0;
  while (answered < daemons.size()) {
    const auto now = Clock::now();
    if (now >= deadline) break;
    if (now >= next_send) {
      if (const dds_return_t rc = dds_write(writer, &command); rc != DDS_RETCODE_OK)
        return fail(std::string("cannot write the Command: ") + dds_strretcode(rc), ErrorKind::kUnreachable);
      next_send = now + kResend;
    }
    const auto wake = std::min(deadline, next_send);
    const dds_time_t until = dds_time() + std::chrono::duration_cast<std::chrono::nanoseconds>(wake - now).count();
    if (dds_waitset_wait_until(waitset, nullptr, 0, until) < 0) break;
    for (const auto& [ns, reader] : reply_readers) {
      for (;;) {
        std::array<void*, 8> samples{};
        std::array<dds_sample_info_t, 8> infos{};
        const dds_return_t n = dds_take(reader, samples.data(), infos.data(), samples.size(), samples.size());
        if (n <= 0) break;
        for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
          if (!infos[k].valid_data) continue;
          const auto* r = static_cast<const qservo_msgs_msg_dds__Reply_*>(samples[k]);
          if (r->id == nullptr || id != r->id) continue;
          // The writer names the daemon; one that has left since (it replied, then exited) is
          // known only by its namespace, which is enough when just one daemon has it.
          dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, infos[k].publication_handle);
          std::size_t with_ns = 0;
          for (const Found& d : daemons) with_ns += d.ns == ns ? 1u : 0u;
          for (std::size_t i = 0; i < daemons.size(); ++i) {
            const bool from = daemons[i].ns == ns &&
                              (ep != nullptr ? same_guid(daemons[i].participant, ep->participant_key) : with_ns == 1);
            if (from && !replies[i]) {
              replies[i] = std::string(r->reply != nullptr ? r->reply : "");
              ++answered;
            }
          }
          if (ep != nullptr) dds_builtintopic_free_endpoint(ep);
        }
        dds_return_loan(reader, samples.data(), n);
      }
    }
  }
  for (std::size_t i = 0; i < daemons.size(); ++i) out.answers.push_back({daemons[i].ns, replies[i]});
  return out;
}

}  // namespace qservo::dds

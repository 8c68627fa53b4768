// `qservo ctl --dds` (a real process) against fake daemons in the test process: Cyclone
// participants that read Commands on rt/qservo/command with the USER_DATA "qservo_ns=NS;" a
// qservod carries, and answer (or refuse, or stay silent) on rt/NS/reply. This proves the
// client's discovery, targeting, reply collection and exit codes on their own.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds/dds_participant.hpp"
#include "qservo/dds/ros_names.hpp"
#include "qservo_ros2.h"
#include "support/process.hpp"

namespace qservo::test {
namespace {

enum class Answer { kOk, kRefuse, kSilent };

/// One fake qservod: its own participant, so the client sees one daemon per fake.
class FakeDaemon {
 public:
  FakeDaemon(std::string ns, Answer answer) : ns_(std::move(ns)), answer_(answer) {
    dds_qos_t* ud = dds_create_qos();
    const std::string text = ros::namespace_user_data(ns_);
    dds_qset_userdata(ud, text.data(), text.size());
    commands_ = pp_.reader(&qservo_msgs_msg_dds__Command__desc, std::string(ros::kCommandAllTopic), ud);
    dds_delete_qos(ud);
    replies_ = pp_.writer(&qservo_msgs_msg_dds__Reply__desc, ros::topic_name(ns_, "reply"));
    waitset_ = dds_create_waitset(pp_.get());
    stop_ = dds_create_guardcondition(pp_.get());
    dds_waitset_attach(waitset_, dds_create_readcondition(commands_, DDS_ANY_STATE), 0);
    dds_waitset_attach(waitset_, stop_, 1);
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeDaemon() {
    dds_set_guardcondition(stop_, true);
    thread_.join();
  }
  FakeDaemon(const FakeDaemon&) = delete;
  FakeDaemon& operator=(const FakeDaemon&) = delete;

  /// The requests of the Commands addressed to this daemon, as received.
  std::vector<nlohmann::json> requests() {
    std::lock_guard<std::mutex> lock(mutex_);
    return requests_;
  }
  /// How many Commands (distinct ids) reached it, addressed to it or not.
  int seen() const { return seen_.load(); }

 private:
  void serve() {
    for (;;) {
      dds_attach_t fired[2];
      if (dds_waitset_wait(waitset_, fired, 2, DDS_SECS(60)) < 0) return;
      bool stop = false;
      if (dds_read_guardcondition(stop_, &stop) == DDS_RETCODE_OK && stop) return;
      void* samples[4] = {nullptr, nullptr, nullptr, nullptr};
      dds_sample_info_t infos[4];
      const dds_return_t n = dds_take(commands_, samples, infos, 4, 4);
      for (dds_return_t k = 0; k < n; ++k) {
        if (!infos[k].valid_data) continue;
        const auto* c = static_cast<const qservo_msgs_msg_dds__Command_*>(samples[k]);
        // As qservod: an id runs once; a resent copy (the client resends until answered) is
        // answered again without counting as a new request.
        const bool repeat = !ids_.insert(c->id).second;
        if (!repeat) ++seen_;
        const std::string target = c->target;
        if (target != "*" && target != ns_) continue;
        const nlohmann::json request = nlohmann::json::parse(c->request, nullptr, false);
        if (!repeat) {
          std::lock_guard<std::mutex> lock(mutex_);
          requests_.push_back(request);
        }
        if (answer_ == Answer::kSilent) continue;
        const nlohmann::json reply =
            answer_ == Answer::kOk
                ? nlohmann::json{{"ok", true}, {"cmd", request.is_object() ? request.value("cmd", "") : ""}}
                : nlohmann::json{{"ok", false}, {"error", "refused by the fake daemon"}};
        const std::string text = reply.dump();
        qservo_msgs_msg_dds__Reply_ r{};
        r.id = c->id;
        r.reply = const_cast<char*>(text.c_str());
        EXPECT_EQ(dds_write(replies_, &r), DDS_RETCODE_OK);
      }
      if (n > 0) dds_return_loan(commands_, samples, n);
    }
  }

  std::string ns_;
  Answer answer_;
  TestParticipant pp_;
  dds_entity_t commands_ = 0, replies_ = 0, waitset_ = 0, stop_ = 0;
  std::mutex mutex_;
  std::vector<nlohmann::json> requests_;
  std::set<std::string> ids_;  ///< serve()'s own
  std::atomic<int> seen_{0};
  std::thread thread_;
};

struct CtlRun {
  int exit_code = -1;
  std::vector<nlohmann::json> lines;  ///< the JSON lines on stdout
  std::string output;                 ///< everything it printed (stderr too)
};

/// Runs `qservo ctl --dds ARGS` in the test's DDS environment.
CtlRun ctl_dds(const std::string& args) {
  enter_test_dds_environment();
  const ProcessResult p = run_process(std::string(QSERVO_CLI) + " ctl --dds " + args);
  CtlRun r{p.exit_code, {}, p.output};
  std::istringstream in(p.output);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() == '{') r.lines.push_back(nlohmann::json::parse(line, nullptr, false));
  return r;
}

TEST(CtlDds, EveryDaemonAnswersOneLineEachSortedByNamespace) {
  FakeDaemon b("cam_b", Answer::kOk), a("cam_a", Answer::kOk);
  const CtlRun r = ctl_dds("status --timeout 20");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(r.lines.size(), 2u) << r.output;
  EXPECT_EQ(r.lines[0].value("ns", ""), "cam_a");
  EXPECT_EQ(r.lines[1].value("ns", ""), "cam_b");
  for (const auto& l : r.lines) {
    EXPECT_TRUE(l.value("ok", false)) << l;
    EXPECT_EQ(l.value("cmd", ""), "status") << l;
  }
  // One Command, received once by each.
  EXPECT_EQ(a.requests().size(), 1u);
  EXPECT_EQ(b.requests().size(), 1u);
}

TEST(CtlDds, FieldsAreParsedAsOnTheSocket) {
  FakeDaemon a("cam_a", Answer::kOk);
  const CtlRun r = ctl_dds("start at=1234.5 note=hello 'q=[1, 0, 0, 0]' --expect 1 --timeout 20");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const auto got = a.requests();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], (nlohmann::json{{"cmd", "start"}, {"at", 1234.5}, {"note", "hello"}, {"q", {1, 0, 0, 0}}}));
}

TEST(CtlDds, TargetReachesOnlyThatDaemon) {
  FakeDaemon a("cam_a", Answer::kOk), b("cam_b", Answer::kOk);
  const CtlRun r = ctl_dds("status --target cam_b --timeout 20");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(r.lines.size(), 1u) << r.output;
  EXPECT_EQ(r.lines[0].value("ns", ""), "cam_b");
  EXPECT_EQ(b.requests().size(), 1u);
  EXPECT_TRUE(a.requests().empty()) << "cam_a answered a Command for cam_b";
}

TEST(CtlDds, OneRefusalMakesExitOne) {
  FakeDaemon a("cam_a", Answer::kOk), b("cam_b", Answer::kRefuse);
  const CtlRun r = ctl_dds("resume --expect 2 --timeout 20");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  ASSERT_EQ(r.lines.size(), 2u) << r.output;
  EXPECT_TRUE(r.lines[0].value("ok", false));
  EXPECT_FALSE(r.lines[1].value("ok", true));
  EXPECT_EQ(r.lines[1].value("ns", ""), "cam_b");
  EXPECT_EQ(r.lines[1].value("error", ""), "refused by the fake daemon");
}

TEST(CtlDds, ADaemonThatNeverAnswersIsPrintedAsMissing) {
  FakeDaemon a("cam_a", Answer::kOk), b("cam_b", Answer::kSilent);
  const CtlRun r = ctl_dds("status --expect 2 --timeout 4");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  ASSERT_EQ(r.lines.size(), 2u) << r.output;
  EXPECT_TRUE(r.lines[0].value("ok", false)) << r.output;
  EXPECT_EQ(r.lines[1], (nlohmann::json{{"ok", false}, {"ns", "cam_b"}, {"error", "no reply within 4 s"}}));
  EXPECT_EQ(b.requests().size(), 1u) << "the silent daemon got the Command";
}

TEST(CtlDds, NoDaemonIsExitTwo) {
  const CtlRun r = ctl_dds("status --timeout 1");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(r.lines.empty()) << r.output;
  EXPECT_NE(r.output.find("no qservod found in DDS domain " + std::to_string(test_domain_id()) + " within 1 s"),
            std::string::npos)
      << r.output;
}

TEST(CtlDds, ATargetNoDaemonHasIsExitTwo) {
  FakeDaemon a("cam_a", Answer::kOk);
  const CtlRun r = ctl_dds("status --target cam_z --timeout 1");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no qservod with namespace cam_z found"), std::string::npos) << r.output;
  EXPECT_EQ(a.seen(), 0) << "no Command is written when no daemon is found";
}

TEST(CtlDds, BadArgumentsAreExitTwo) {
  EXPECT_EQ(ctl_dds("subscribe --timeout 1").exit_code, 2);
  EXPECT_EQ(ctl_dds("status --socket /tmp/x.sock").exit_code, 2);
  EXPECT_EQ(ctl_dds("status --target 'bad//ns'").exit_code, 2);
  EXPECT_EQ(ctl_dds("status nokey").exit_code, 2);
  const ProcessResult p = run_process(std::string(QSERVO_CLI) + " ctl status --target cam_a");
  EXPECT_EQ(p.exit_code, 2) << p.output;
}

}  // namespace
}  // namespace qservo::test

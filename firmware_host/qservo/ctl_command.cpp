#include "ctl_command.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "qservo/cli/exit_codes.hpp"
#include "qservo/cli/number_option.hpp"
#if QSERVO_HAS_DDS
#include <algorithm>

#include "qservo/dds/ctl_client.hpp"
#endif

namespace qservo::app {
namespace {

// Reads one line; false on EOF, error or timeout.
bool read_line(int fd, std::string& buffer, std::string& line, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const auto nl = buffer.find('\n');
    if (nl != std::string::npos) {
      line = buffer.substr(0, nl);
      buffer.erase(0, nl + 1);
      return true;
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    char buf[8192];
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return false;
    buffer.append(buf, static_cast<std::size_t>(n));
  }
}

}  // namespace

void CtlCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("ctl", "Send one request to qservod's control socket (or over DDS) and print the reply");
  command->add_option("--socket", socket, "the daemon's control socket");
  command->add_flag("--dds", dds, "send to every qservod in the DDS domain ($ROS_DOMAIN_ID) instead of one socket");
  command->add_option("--target", target, "--dds: only the qservod with this ROS namespace");
  command->add_option("--expect", expect, "--dds: stop looking for daemons once this many are found")
      ->check(decimal_number())
      ->check(CLI::Range(1, 100'000));
  command->add_option("CMD", cmd, "status, load, start, pause, resume, stop, goto, reset, subscribe, ...")->required();
  command->add_option("FIELDS", fields, "key=value fields of the request (values as JSON when they parse)");
  command->add_option("--count", count, "subscribe: print this many telemetry lines, then exit (0: until closed)")
      ->check(decimal_number())
      ->check(CLI::Range(0, 1'000'000'000));
  command->add_flag("--progress", progress, "subscribe: print progress (time, keyframe, tracking error), not JSON");
  command->add_flag("--until-done", until_done, "subscribe: exit when the play ends (1 on a fault)");
  command
      ->add_option("--timeout", timeout_s,
                   "seconds to wait for the reply (default 60; with --dds 10, discovery included)")
      ->check(decimal_number())
      ->check(CLI::Range(0.001, 1e6));
}

int CtlCommand::run() const {
  if (dds == !socket.empty()) {
    std::cerr << "qservo ctl: give exactly one of --socket PATH and --dds\n";
    return kExitBadInput;
  }
  if (!dds && (!target.empty() || expect > 0)) {
    std::cerr << "qservo ctl: --target and --expect go with --dds\n";
    return kExitBadInput;
  }
  nlohmann::json request;
  request["cmd"] = cmd;
  for (const std::string& f : fields) {
    const auto eq = f.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::cerr << "qservo ctl: " << f << ": expected key=value\n";
      return kExitBadInput;
    }
    const std::string key = f.substr(0, eq), value = f.substr(eq + 1);
    nlohmann::json v = nlohmann::json::parse(value, nullptr, false);
    request[key] = v.is_discarded() ? nlohmann::json(value) : v;
  }
  const std::string line = request.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return dds ? run_dds(line) : run_socket(line + "\n");
}

int CtlCommand::run_dds(const std::string& line) const {
#if QSERVO_HAS_DDS
  if (cmd == "subscribe") {
    std::cerr << "qservo ctl: subscribe is not carried over DDS; each daemon's telemetry is the topic "
                 "/NS/joint_states (ros2 topic echo /NS/joint_states)\n";
    return kExitBadInput;
  }
  const bool timeout_given = command != nullptr && command->get_option("--timeout")->count() > 0;
  dds::CtlRequest r;
  r.request = line;
  r.target = target;
  r.expect = static_cast<std::size_t>(expect);
  r.timeout_s = timeout_given ? timeout_s : 10.0;
  const auto outcome = dds::send_to_daemons(r);
  if (!outcome) {
    std::cerr << "qservo ctl: " << outcome.error().what() << "\n";
    return kExitBadInput;
  }
  char seconds[32];
  if (outcome->answers.empty()) {
    std::snprintf(seconds, sizeof seconds, "%g", r.expect > 0 ? r.timeout_s : std::min(r.timeout_s, dds::kDiscoveryS));
    std::cerr << "qservo ctl: no qservod " << (target.empty() ? std::string() : "with namespace " + target + " ")
              << "found in DDS domain " << outcome->domain_id << " within " << seconds << " s\n";
    return kExitBadInput;
  }
  std::snprintf(seconds, sizeof seconds, "%g", r.timeout_s);
  bool all_ok = true;
  for (const dds::DaemonAnswer& a : outcome->answers) {
    nlohmann::ordered_json j;
    if (!a.reply) {
      j = {{"ok", false}, {"ns", a.ns}, {"error", std::string("no reply within ") + seconds + " s"}};
    } else {
      j = nlohmann::ordered_json::parse(*a.reply, nullptr, false);
      if (j.is_discarded() || !j.is_object())
        j = {{"ok", false}, {"ns", a.ns}, {"error", "the reply is not a JSON object: " + *a.reply}};
      else
        j["ns"] = a.ns;
    }
    const auto ok = j.find("ok");
    all_ok = all_ok && ok != j.end() && ok->is_boolean() && ok->get<bool>();
    std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  }
  std::cout << std::flush;
  return all_ok ? kExitOk : kExitRefused;
#else
  (void)line;
  std::cerr << "qservo ctl: --dds: built without DDS (QSERVO_DDS=OFF)\n";
  return kExitBadInput;
#endif
}

int CtlCommand::run_socket(const std::string& line) const {
  sockaddr_un a{};
  if (socket.empty() || socket.size() >= sizeof a.sun_path) {
    std::cerr << "qservo ctl: --socket: path empty or too long\n";
    return kExitBadInput;
  }
  a.sun_family = AF_UNIX;
  std::memcpy(a.sun_path, socket.data(), socket.size());
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    std::cerr << "qservo ctl: no daemon at " << socket << ": " << std::strerror(errno) << "\n";
    if (fd >= 0) close(fd);
    return kExitBadInput;
  }
  if (::send(fd, line.data(), line.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(line.size())) {
    std::cerr << "qservo ctl: sending to " << socket << " failed\n";
    close(fd);
    return kExitBadInput;
  }
  std::string buffer, reply;
  if (!read_line(fd, buffer, reply, timeout_s)) {
    std::cerr << "qservo ctl: no reply from " << socket << "\n";
    close(fd);
    return kExitBadInput;
  }
  std::cout << reply << "\n" << std::flush;
  const nlohmann::json r = nlohmann::json::parse(reply, nullptr, false);
  const bool ok = !r.is_discarded() && r.is_object() && r.value("ok", false);
  bool fault = false;
  if (ok && cmd == "subscribe") {
    std::string event;
    bool moved = false;
    std::string last_line;
    for (int i = 0; (count <= 0 || i < count) && read_line(fd, buffer, event, timeout_s); ++i) {
      const nlohmann::json e = nlohmann::json::parse(event, nullptr, false);
      const std::string state = e.is_object() ? e.value("state", "") : "";
      if (progress && e.is_object()) {
        char text[240];
        const double err = e.value("pointing_error_deg", 0.0);
        std::snprintf(text, sizeof text, "%-11s t=%7.2f/%.2f s  keyframe %d  tracking error %.4f deg%s%s",
                      state.c_str(), e.value("t", 0.0), e.value("duration", 0.0), e.value("keyframe", -1) + 1, err,
                      e["fault"].is_string() ? "  fault: " : "",
                      e["fault"].is_string() ? e["fault"].get<std::string>().c_str() : "");
        if (text != last_line) std::cout << text << "\n" << std::flush;
        last_line = text;
      } else {
        std::cout << event << "\n" << std::flush;
      }
      if (state == "approaching" || state == "playing" || state == "paused" || state == "stopping") moved = true;
      if (state == "fault") fault = true;
      if (until_done && (state == "fault" || (moved && (state == "holding" || state == "idle")))) break;
    }
  }
  close(fd);
  if (until_done && fault) return kExitRefused;
  return ok ? kExitOk : kExitRefused;
}

}  // namespace qservo::app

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
  command = app.add_subcommand("ctl", "Send one request to qservod's control socket and print the reply");
  command->add_option("--socket", socket, "the daemon's control socket")->required();
  command->add_option("CMD", cmd, "status, load, start, pause, resume, stop, goto, reset, subscribe, ...")->required();
  command->add_option("FIELDS", fields, "key=value fields of the request (values as JSON when they parse)");
  command->add_option("--count", count, "subscribe: print this many telemetry lines, then exit (0: until closed)")
      ->check(decimal_number())
      ->check(CLI::Range(0, 1'000'000'000));
  command->add_flag("--progress", progress, "subscribe: print progress (time, keyframe, tracking error), not JSON");
  command->add_flag("--until-done", until_done, "subscribe: exit when the play ends (1 on a fault)");
  command->add_option("--timeout", timeout_s, "seconds to wait for the reply (default 60)")
      ->check(decimal_number())
      ->check(CLI::Range(0.001, 1e6));
}

int CtlCommand::run() const {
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
  const std::string line = request.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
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
  close(fd);
  return ok ? kExitOk : kExitRefused;
}

}  // namespace qservo::app

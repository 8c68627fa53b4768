#pragma once
// A real child process (no shell) whose stdout is read line by line, stopped by signal.
// For tests that start a server (qservo-sim) and talk to it over a real transport.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "support/line_reader.hpp"

namespace qservo::test {

class ChildProcess {
 public:
  /// Starts argv[0] with the arguments; stdout comes back through a pipe, stderr is inherited
  /// (so the child's logs appear in the test's output), or appended to `stderr_path` when one
  /// is given (for a test that reads the child's log).
  explicit ChildProcess(const std::vector<std::string>& argv, const std::string& stderr_path = "") {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) return;
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ == 0) {
      // A test that crashes or aborts must not leave its child running: it would hold the
      // test's output open (ctest then waits out the timeout) and its socket, port or pty.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(127);
      dup2(fds[1], STDOUT_FILENO);
      if (!stderr_path.empty()) {
        const int err = open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (err >= 0) dup2(err, STDERR_FILENO);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
    out_lines_.reset(out_);
  }
  ~ChildProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0) close(out_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  [[nodiscard]] bool started() const { return pid_ > 0; }

  /// The next line of stdout, or nothing after `timeout` or at end of output.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) { return out_lines_.read_line(timeout); }

  /// Reads lines until one contains `needle`; returns it.
  std::optional<std::string> wait_for(const std::string& needle, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto line =
          read_line(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
      if (!line) return std::nullopt;
      if (line->find(needle) != std::string::npos) return line;
    }
    return std::nullopt;
  }

  /// Sends `sig` and waits up to `timeout` for the exit; returns the exit status, -1 when it
  /// died of a signal, or nothing when it did not stop in time (it is then killed).
  std::optional<int> stop(int sig, std::chrono::milliseconds timeout) {
    if (pid_ <= 0 || exited_) return std::nullopt;
    kill(pid_, sig);
    return wait_exit(timeout);
  }

  /// Sends `sig` without waiting (SIGSTOP and SIGCONT freeze and thaw the child).
  bool send_signal(int sig) { return pid_ > 0 && !exited_ && kill(pid_, sig) == 0; }

  /// Waits for the child to exit by itself (bad input); nothing on timeout.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    if (pid_ <= 0 || exited_) return std::nullopt;  // waitpid(-1) would reap another child
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      usleep(10000);
    }
    return std::nullopt;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  bool exited_ = false;
  LineReader out_lines_;
};

}  // namespace qservo::test

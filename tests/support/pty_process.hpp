#pragma once
// A real child process on a pseudo-terminal (forkpty): the test types into it and reads the
// screen it draws, for full-screen programs (`qservo teach`). Everything it wrote is kept, so
// a test waits for text after a mark and finally inspects the whole output.
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qservo::test {

class PtyProcess {
 public:
  /// Starts argv[0] with the arguments on a new pty of `rows` x `columns`.
  explicit PtyProcess(const std::vector<std::string>& argv, int rows = 40, int columns = 120) {
    winsize ws{};
    ws.ws_row = static_cast<unsigned short>(rows);
    ws.ws_col = static_cast<unsigned short>(columns);
    pid_ = forkpty(&master_, nullptr, nullptr, &ws);
    if (pid_ == 0) {
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~PtyProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (master_ >= 0) close(master_);
  }
  PtyProcess(const PtyProcess&) = delete;
  PtyProcess& operator=(const PtyProcess&) = delete;

  [[nodiscard]] bool started() const { return pid_ > 0 && master_ >= 0; }

  /// Types `bytes` (as the terminal would send them for keys).
  bool send(std::string_view bytes) {
    while (!bytes.empty()) {
      const ssize_t n = write(master_, bytes.data(), bytes.size());
      if (n <= 0) return false;
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }

  /// Everything the child wrote so far.
  [[nodiscard]] const std::string& output() const { return output_; }
  /// Where the output ends now: wait_for(text, ..., mark()) waits for text written after it.
  [[nodiscard]] std::size_t mark() const { return output_.size(); }

  /// Reads until `text` appears at or after `from`; its position, or nothing after `timeout`
  /// or at the end of the output.
  std::optional<std::size_t> wait_for(std::string_view text, std::chrono::milliseconds timeout, std::size_t from = 0) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const std::size_t at = output_.find(text, from);
      if (at != std::string::npos) return at;
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0 || !read_some(left)) return std::nullopt;
    }
  }

  /// Reads for `duration` (keeps the pty drained while the test waits).
  void pump(std::chrono::milliseconds duration) {
    const auto deadline = std::chrono::steady_clock::now() + duration;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0 || !read_some(left)) return;
    }
  }

  /// Waits for the child to exit, reading its output meanwhile; its exit status, -1 when a
  /// signal ended it, nothing on timeout.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    if (pid_ <= 0 || exited_) return std::nullopt;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        pump(std::chrono::milliseconds(100));  // what it wrote last
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      read_some(std::chrono::milliseconds(20));
    }
    return std::nullopt;
  }

  bool send_signal(int sig) { return pid_ > 0 && !exited_ && kill(pid_, sig) == 0; }

 private:
  /// One read within `timeout`; false at the end of the output (the child closed the pty).
  bool read_some(std::chrono::milliseconds timeout) {
    pollfd p{master_, POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>(timeout.count()));
    if (r <= 0) return r == 0;
    char buf[4096];
    const ssize_t n = read(master_, buf, sizeof buf);
    if (n <= 0) return false;  // EIO once the child's side is closed
    output_.append(buf, static_cast<std::size_t>(n));
    return true;
  }

  pid_t pid_ = -1;
  int master_ = -1;
  bool exited_ = false;
  std::string output_;
};

}  // namespace qservo::test

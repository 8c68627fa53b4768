#include "terminal.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

namespace qservo::app::term {

const char* to_string(KeyCode code) noexcept {
  switch (code) {
    case KeyCode::kChar: return "char";
    case KeyCode::kUp: return "up";
    case KeyCode::kDown: return "down";
    case KeyCode::kRight: return "right";
    case KeyCode::kLeft: return "left";
    case KeyCode::kPageUp: return "page-up";
    case KeyCode::kPageDown: return "page-down";
    case KeyCode::kHome: return "home";
    case KeyCode::kEnd: return "end";
    case KeyCode::kInsert: return "insert";
    case KeyCode::kDelete: return "delete";
    case KeyCode::kBackspace: return "backspace";
    case KeyCode::kEnter: return "enter";
    case KeyCode::kTab: return "tab";
    case KeyCode::kEscape: return "escape";
    case KeyCode::kUnknown: return "unknown";
  }
  return "?";
}

namespace {
constexpr char kEsc = '\x1b';
/// Longer than any key's sequence (`ESC [ 1 ; 5 ~` and the like); past it the bytes are
/// given up as one unknown key rather than buffered without end.
constexpr std::size_t kMaxSequence = 16;

Key plain_key(char c) noexcept {
  switch (c) {
    case '\x7f':
    case '\x08': return key(KeyCode::kBackspace);
    case '\r':
    case '\n': return key(KeyCode::kEnter);
    case '\t': return key(KeyCode::kTab);
    default: return char_key(c);
  }
}

bool is_final(unsigned char c) noexcept { return c >= 0x40 && c <= 0x7e; }
/// Parameter (0x30-0x3f) and intermediate (0x20-0x2f) bytes of a control sequence.
bool is_inner(unsigned char c) noexcept { return c >= 0x20 && c <= 0x3f; }
}  // namespace

void KeyDecoder::feed(std::string_view bytes, std::vector<Key>& out) {
  for (const char c : bytes) feed_byte(c, out);
}

void KeyDecoder::feed_byte(char c, std::vector<Key>& out) {
  if (discarding_) {  // the rest of an over-long sequence, up to its final byte
    const auto u = static_cast<unsigned char>(c);
    if (is_inner(u)) return;
    discarding_ = false;
    if (is_final(u)) return;
  }
  if (pending_.empty()) {
    if (c == kEsc)
      pending_.push_back(c);
    else
      out.push_back(plain_key(c));
    return;
  }
  if (pending_.size() == 1) {  // after ESC: a sequence's introducer, another ESC, or Alt+key
    if (c == '[' || c == 'O') {
      pending_.push_back(c);
    } else if (c == kEsc) {
      out.push_back(key(KeyCode::kEscape));  // the first ESC was alone; the second may start one
    } else {
      pending_.clear();
      out.push_back(key(KeyCode::kEscape));
      out.push_back(plain_key(c));
    }
    return;
  }
  const auto u = static_cast<unsigned char>(c);
  // The Linux console's function keys are ESC [ [ A..E: the second '[' is not a final byte there.
  const bool console_fkey = pending_ == "\x1b[[";
  if (is_final(u) && !(pending_ == "\x1b[" && c == '[')) {
    pending_.push_back(c);
    if (console_fkey) {
      pending_.clear();
      out.push_back(key(KeyCode::kUnknown));
    } else {
      finish_sequence(out);
    }
    return;
  }
  if (is_inner(u) || c == '[') {
    pending_.push_back(c);
    if (pending_.size() > kMaxSequence) {
      pending_.clear();
      discarding_ = true;
      out.push_back(key(KeyCode::kUnknown));
    }
    return;
  }
  // A control byte inside a sequence ends it unfinished; the byte is a key of its own.
  pending_.clear();
  out.push_back(key(KeyCode::kUnknown));
  feed_byte(c, out);
}

void KeyDecoder::finish_sequence(std::vector<Key>& out) {
  const char intro = pending_[1];
  const char final_byte = pending_.back();
  int first = -1;  // the first numeric parameter, -1 when none
  for (std::size_t i = 2; i + 1 < pending_.size() && pending_[i] >= '0' && pending_[i] <= '9'; ++i)
    first = (first < 0 ? 0 : first * 10) + (pending_[i] - '0');
  pending_.clear();
  KeyCode code = KeyCode::kUnknown;
  if (final_byte == '~' && intro == '[') {
    switch (first) {
      case 1:
      case 7: code = KeyCode::kHome; break;
      case 2: code = KeyCode::kInsert; break;
      case 3: code = KeyCode::kDelete; break;
      case 4:
      case 8: code = KeyCode::kEnd; break;
      case 5: code = KeyCode::kPageUp; break;
      case 6: code = KeyCode::kPageDown; break;
      default: break;
    }
  } else {
    switch (final_byte) {
      case 'A': code = KeyCode::kUp; break;
      case 'B': code = KeyCode::kDown; break;
      case 'C': code = KeyCode::kRight; break;
      case 'D': code = KeyCode::kLeft; break;
      case 'H': code = KeyCode::kHome; break;
      case 'F': code = KeyCode::kEnd; break;
      default: break;
    }
  }
  out.push_back(key(code));
}

void KeyDecoder::expire(std::vector<Key>& out) {
  if (pending_.empty()) return;
  out.push_back(key(pending_.size() == 1 ? KeyCode::kEscape : KeyCode::kUnknown));
  pending_.clear();
}

std::string frame_text(const std::vector<std::string>& lines, int rows, int columns, bool clear_first) {
  std::string s;
  if (clear_first) s += "\x1b[2J";
  s += "\x1b[H";
  // One column short of the width: a character in the last column may wrap (and scroll) on
  // terminals without deferred wrap.
  const std::size_t width = static_cast<std::size_t>(std::max(columns - 1, 1));
  const std::size_t count = std::min(lines.size(), static_cast<std::size_t>(std::max(rows, 1)));
  for (std::size_t i = 0; i < count; ++i) {
    s.append(lines[i], 0, std::min(lines[i].size(), width));
    s += "\x1b[K";
    if (i + 1 < count) s += "\r\n";
  }
  s += "\x1b[J";
  return s;
}

// ---------------------------------------------------------------------------------------------
// RawTerminal. The signal handlers share this state with the program; they use only
// async-signal-safe calls (write, tcsetattr, tcgetpgrp, getpgrp, sigaction, sigprocmask, raise,
// _exit) and flags of type volatile sig_atomic_t.
namespace {
constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGTSTP, SIGCONT, SIGWINCH};

struct SignalShared {
  int in_fd = -1;
  int out_fd = -1;
  termios saved{};
  termios raw{};
  int wake[2] = {-1, -1};
  volatile sig_atomic_t open = 0;
  volatile sig_atomic_t active = 0;  ///< raw mode and the alternate screen are on
  volatile sig_atomic_t left = 0;    ///< the program left the screen for good
  volatile sig_atomic_t terminate_signal = 0;
  volatile sig_atomic_t redraw = 0;
};
SignalShared g_term;

void write_all(int fd, const char* p, std::size_t n) noexcept {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return;  // a hung-up terminal: nothing more to do
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

void leave_now() noexcept {
  if (g_term.active == 0) return;
  g_term.active = 0;
  write_all(g_term.out_fd, kLeaveScreen.data(), kLeaveScreen.size());
  tcsetattr(g_term.in_fd, TCSADRAIN, &g_term.saved);
}

/// Back in raw mode and on the alternate screen, when in the foreground (a job continued in
/// the background would be stopped by SIGTTOU for touching the terminal: fg continues it again).
void enter_now() noexcept {
  if (g_term.terminate_signal != 0 || g_term.left != 0 || tcgetpgrp(g_term.in_fd) != getpgrp()) return;
  tcsetattr(g_term.in_fd, TCSADRAIN, &g_term.raw);  // again after SIGSTOP: the shell may have reset it
  if (g_term.active == 0) {
    write_all(g_term.out_fd, kEnterScreen.data(), kEnterScreen.size());
    g_term.active = 1;
  }
  g_term.redraw = 1;
}

void wake() noexcept {
  const char c = 0;
  [[maybe_unused]] const ssize_t n = ::write(g_term.wake[1], &c, 1);
}

extern "C" void on_terminate(int sig) {
  const int saved_errno = errno;
  if (g_term.terminate_signal != 0) {  // the second one: do not wait for the program
    leave_now();
    _exit(128 + sig);
  }
  g_term.terminate_signal = sig;
  leave_now();
  wake();
  errno = saved_errno;
}

void install(int sig, void (*handler)(int)) noexcept {
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(sig, &sa, nullptr);
}

extern "C" void on_stop(int /*sig*/) {
  const int saved_errno = errno;
  leave_now();
  install(SIGTSTP, SIG_DFL);
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTSTP);
  sigprocmask(SIG_UNBLOCK, &set, nullptr);
  raise(SIGTSTP);  // stops here until SIGCONT
  install(SIGTSTP, on_stop);
  enter_now();
  wake();
  errno = saved_errno;
}

extern "C" void on_continue(int /*sig*/) {
  const int saved_errno = errno;
  enter_now();
  wake();
  errno = saved_errno;
}

extern "C" void on_resize(int /*sig*/) {
  const int saved_errno = errno;
  g_term.redraw = 1;
  wake();
  errno = saved_errno;
}

/// Blocks the terminal's signals in this thread for a scope, so a frame is never written after
/// a handler left the screen.
class SignalsBlocked {
 public:
  SignalsBlocked() noexcept {
    sigset_t set;
    sigemptyset(&set);
    for (const int s : kSignals) sigaddset(&set, s);
    pthread_sigmask(SIG_BLOCK, &set, &previous_);
  }
  ~SignalsBlocked() { pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }
  SignalsBlocked(const SignalsBlocked&) = delete;
  SignalsBlocked& operator=(const SignalsBlocked&) = delete;

 private:
  sigset_t previous_{};
};
}  // namespace

Expected<std::unique_ptr<RawTerminal>> RawTerminal::open(int in_fd, int out_fd) {
  if (isatty(in_fd) == 0) return fail("standard input is not a terminal");
  if (isatty(out_fd) == 0) return fail("standard output is not a terminal");
  if (g_term.open != 0) return fail("a raw terminal is open already");
  termios saved{};
  if (tcgetattr(in_fd, &saved) != 0) return fail("cannot read the terminal's modes");
  int wake[2];
  if (pipe2(wake, O_CLOEXEC | O_NONBLOCK) != 0) return fail("cannot make a pipe", ErrorKind::kFailed);

  termios raw = saved;
  // No echo, no line editing, no Ctrl-V and no flow control (Ctrl-S would freeze the screen);
  // CR stays CR. ISIG stays: Ctrl-C and Ctrl-Z send their signals. One byte is enough for a read.
  raw.c_lflag &= ~static_cast<tcflag_t>(ECHO | ICANON | IEXTEN);
  raw.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL | INLCR | IGNCR | ISTRIP | BRKINT);
  raw.c_cc[VMIN] = 1;
  raw.c_cc[VTIME] = 0;

  auto terminal = std::unique_ptr<RawTerminal>(new RawTerminal(in_fd, out_fd));
  SignalsBlocked blocked;
  g_term.in_fd = in_fd;
  g_term.out_fd = out_fd;
  g_term.saved = saved;
  g_term.raw = raw;
  g_term.wake[0] = wake[0];
  g_term.wake[1] = wake[1];
  g_term.terminate_signal = 0;
  g_term.redraw = 0;
  g_term.active = 0;
  g_term.left = 0;
  g_term.open = 1;
  struct sigaction sa {};
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  void (*handlers[])(int) = {on_terminate, on_terminate, on_terminate, on_stop, on_continue, on_resize};
  for (std::size_t i = 0; i < std::size(kSignals); ++i) {
    sa.sa_handler = handlers[i];
    sigaction(kSignals[i], &sa, &terminal->previous_[i]);
  }
  if (tcsetattr(in_fd, TCSADRAIN, &raw) != 0) return fail("cannot set the terminal's modes");
  write_all(out_fd, kEnterScreen.data(), kEnterScreen.size());
  g_term.active = 1;
  return terminal;
}

RawTerminal::~RawTerminal() {
  leave();
  {
    SignalsBlocked blocked;
    for (std::size_t i = 0; i < std::size(kSignals); ++i) sigaction(kSignals[i], &previous_[i], nullptr);
    g_term.open = 0;
  }
  ::close(g_term.wake[0]);
  ::close(g_term.wake[1]);
  g_term.wake[0] = g_term.wake[1] = -1;
}

void RawTerminal::leave() noexcept {
  if (left_) return;
  left_ = true;
  SignalsBlocked blocked;
  g_term.left = 1;  // a later SIGCONT must not bring the screen back
  leave_now();
}

int RawTerminal::wake_fd() const noexcept { return g_term.wake[0]; }

RawTerminal::Events RawTerminal::take_events() noexcept {
  char buf[64];
  while (::read(g_term.wake[0], buf, sizeof buf) > 0) {
  }
  SignalsBlocked blocked;
  Events e;
  e.terminate_signal = static_cast<int>(g_term.terminate_signal);
  e.redraw = g_term.redraw != 0;
  g_term.redraw = 0;
  return e;
}

TerminalSize RawTerminal::size() const noexcept {
  winsize ws{};
  TerminalSize s;
  if (ioctl(out_fd_, TIOCGWINSZ, &ws) == 0 && ws.ws_row > 0 && ws.ws_col > 0) {
    s.rows = ws.ws_row;
    s.columns = ws.ws_col;
  }
  return s;
}

bool RawTerminal::draw(const std::vector<std::string>& lines, bool clear_first) {
  const TerminalSize s = size();
  const std::string text = frame_text(lines, s.rows, s.columns, clear_first);
  SignalsBlocked blocked;
  if (g_term.active == 0) return true;  // left, or stopped: nothing to draw on
  const char* p = text.data();
  std::size_t n = text.size();
  while (n > 0) {
    const ssize_t w = ::write(out_fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

bool RawTerminal::read_input(std::string& bytes) {
  char buf[256];
  const ssize_t n = ::read(in_fd_, buf, sizeof buf);
  if (n > 0) {
    bytes.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  if (n < 0 && (errno == EINTR || errno == EAGAIN)) return true;
  return false;
}

}  // namespace qservo::app::term

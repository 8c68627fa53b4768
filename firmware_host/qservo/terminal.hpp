#pragma once
// A full-screen terminal program's three pieces, kept apart from what it shows:
//  - KeyDecoder: bytes read from the terminal -> keys. Pure (no clock, no file): the caller
//    says when no byte came within kEscapeTimeout, so a lone ESC is a key and not a hang.
//  - RawTerminal: raw input (no echo, no line editing), the alternate screen and a hidden
//    cursor, restored on every exit path: the destructor, SIGINT/SIGTERM/SIGHUP (restored in
//    the handler with async-signal-safe calls, then reported to the program so it can stop
//    its device before it exits), and SIGTSTP/SIGCONT (restored before the stop, re-entered
//    after it). One RawTerminal per process.
//  - frame_text: one screen as text that overwrites the previous one in place (cursor home,
//    each line cleared to its end, the rest of the screen cleared), so redrawing at 20 Hz
//    does not flicker.
//
// Conventions: keys from xterm-style terminals (CSI `ESC [` and SS3 `ESC O` forms, with or
// without modifier parameters, e.g. `ESC [ 1 ; 5 C` is still Right); DEL (0x7f) and BS (0x08)
// are Backspace; CR and LF are Enter. ISIG stays on, so Ctrl-C and Ctrl-Z send their signals.
#include <termios.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "qservo/base/expected.hpp"

namespace qservo::app::term {

enum class KeyCode : std::uint8_t {
  kChar = 0,  ///< an ordinary byte, in Key::ch
  kUp = 1,
  kDown = 2,
  kRight = 3,
  kLeft = 4,
  kPageUp = 5,
  kPageDown = 6,
  kHome = 7,
  kEnd = 8,
  kInsert = 9,
  kDelete = 10,
  kBackspace = 11,
  kEnter = 12,
  kTab = 13,
  kEscape = 14,   ///< a lone ESC (nothing followed within kEscapeTimeout)
  kUnknown = 15,  ///< an escape sequence without a name here, consumed whole
};
[[nodiscard]] const char* to_string(KeyCode code) noexcept;

struct Key {
  KeyCode code = KeyCode::kUnknown;
  char ch = 0;  ///< kChar only
  friend bool operator==(const Key&, const Key&) = default;
};
[[nodiscard]] constexpr Key key(KeyCode code) noexcept { return Key{code, 0}; }
[[nodiscard]] constexpr Key char_key(char c) noexcept { return Key{KeyCode::kChar, c}; }

/// How long an unfinished escape sequence waits for its next byte before it is given up (a
/// terminal sends a key's sequence in one write; a person cannot type ESC [ A in 50 ms).
inline constexpr std::chrono::milliseconds kEscapeTimeout{50};

/// Turns bytes into keys. A read may end inside a sequence: the rest comes with the next feed.
class KeyDecoder {
 public:
  /// Appends the keys `bytes` complete to `out`.
  void feed(std::string_view bytes, std::vector<Key>& out);
  /// Whether an unfinished escape sequence waits for more bytes (then call expire() when none
  /// came within kEscapeTimeout).
  [[nodiscard]] bool pending() const noexcept { return !pending_.empty(); }
  /// Gives up the unfinished sequence: a lone ESC becomes kEscape, a truncated CSI or SS3
  /// sequence kUnknown. (ESC followed at once by an ordinary byte, Alt+key, is kEscape and
  /// that key without waiting.)
  void expire(std::vector<Key>& out);

 private:
  void feed_byte(char c, std::vector<Key>& out);
  void finish_sequence(std::vector<Key>& out);

  std::string pending_;      ///< starts with ESC when not empty
  bool discarding_ = false;  ///< dropping the rest of an over-long sequence (already reported)
};

/// One screen: each line truncated to `columns` bytes (ASCII text), at most `rows` lines,
/// written over the previous screen in place. `clear_first` starts from a cleared screen (after
/// a resize or a return from the background).
[[nodiscard]] std::string frame_text(const std::vector<std::string>& lines, int rows, int columns, bool clear_first);

/// The escape sequences written on entering and leaving (tests look for the latter).
inline constexpr std::string_view kEnterScreen = "\x1b[?1049h\x1b[?25l\x1b[H\x1b[2J";
inline constexpr std::string_view kLeaveScreen = "\x1b[?25h\x1b[?1049l";

struct TerminalSize {
  int rows = 24;
  int columns = 80;
};

class RawTerminal {
 public:
  /// Enters raw mode on `in_fd` and the alternate screen on `out_fd`, and installs the signal
  /// handlers. Fails (kInvalid) when `in_fd` or `out_fd` is not a terminal, or when another
  /// RawTerminal is open.
  [[nodiscard]] static Expected<std::unique_ptr<RawTerminal>> open(int in_fd, int out_fd);
  /// Leaves (as leave()) and puts the previous signal handlers back.
  ~RawTerminal();
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;

  /// Restores the terminal's modes, shows the cursor and leaves the alternate screen. Once only.
  void leave() noexcept;

  /// Readable when a signal arrived (SIGINT, SIGTERM, SIGHUP, SIGCONT, SIGWINCH): poll it next
  /// to the input. Reading it is take_events()'s job.
  [[nodiscard]] int wake_fd() const noexcept;
  struct Events {
    int terminate_signal = 0;  ///< SIGINT, SIGTERM or SIGHUP arrived (the screen is already left)
    bool redraw = false;       ///< resized or back from a stop: draw the whole screen again
  };
  /// What happened since the last call; drains wake_fd().
  [[nodiscard]] Events take_events() noexcept;

  [[nodiscard]] TerminalSize size() const noexcept;
  /// Writes a frame (see frame_text) unless the screen was left. False when the write failed.
  bool draw(const std::vector<std::string>& lines, bool clear_first);
  /// One read of what is available on the input (call it after poll said it is readable);
  /// false at end of input or on an error other than EINTR/EAGAIN.
  bool read_input(std::string& bytes);

  [[nodiscard]] int in_fd() const noexcept { return in_fd_; }

 private:
  RawTerminal(int in_fd, int out_fd) : in_fd_(in_fd), out_fd_(out_fd) {}
  int in_fd_;
  int out_fd_;
  struct sigaction previous_[6] = {};
  bool left_ = false;
};

}  // namespace qservo::app::term

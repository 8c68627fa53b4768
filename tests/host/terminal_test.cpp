// The terminal module of `qservo teach`: the key decoder (byte sequences, split reads, a lone
// ESC), the screen writer's frame, and RawTerminal on a real pseudo-terminal (modes set and
// restored, the alternate screen left on exit and on SIGTERM).
#include "terminal.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <csignal>
#include <random>
#include <string>
#include <vector>

#include "support/seeded.hpp"

namespace {
using namespace qservo::app::term;

std::vector<Key> decode(std::string_view bytes) {
  KeyDecoder d;
  std::vector<Key> keys;
  d.feed(bytes, keys);
  d.expire(keys);
  return keys;
}

std::string names(const std::vector<Key>& keys) {
  std::string s;
  for (const Key& k : keys) {
    if (!s.empty()) s += ' ';
    s += k.code == KeyCode::kChar ? std::string("'") + k.ch + "'" : to_string(k.code);
  }
  return s;
}

TEST(KeyDecoder, OrdinaryBytesAreKeysOfTheirOwn) {
  EXPECT_EQ(names(decode("q s1+")), "'q' ' ' 's' '1' '+'");
  EXPECT_EQ(names(decode("\x7f\x08")), "backspace backspace");
  EXPECT_EQ(names(decode("\r\n\t")), "enter enter tab");
}

TEST(KeyDecoder, ArrowsInBothForms) {
  EXPECT_EQ(names(decode("\x1b[A\x1b[B\x1b[C\x1b[D")), "up down right left");
  EXPECT_EQ(names(decode("\x1bOA\x1bOB\x1bOC\x1bOD")), "up down right left");  // application cursor mode
  EXPECT_EQ(names(decode("\x1b[1;5C\x1b[1;2D")), "right left");                // with Ctrl, Shift
}

TEST(KeyDecoder, PageHomeEndDelete) {
  EXPECT_EQ(names(decode("\x1b[5~\x1b[6~")), "page-up page-down");
  EXPECT_EQ(names(decode("\x1b[H\x1b[F\x1bOH\x1bOF\x1b[1~\x1b[4~\x1b[7~\x1b[8~")),
            "home end home end home end home end");
  EXPECT_EQ(names(decode("\x1b[3~\x1b[2~\x1b[5;5~")), "delete insert page-up");
}

TEST(KeyDecoder, AKeySplitOverReadsWaitsForItsLastByte) {
  KeyDecoder d;
  std::vector<Key> keys;
  for (const char c : std::string_view("\x1b[5")) {
    d.feed(std::string_view(&c, 1), keys);
    EXPECT_TRUE(keys.empty());
    EXPECT_TRUE(d.pending());
  }
  d.feed("~x", keys);
  EXPECT_FALSE(d.pending());
  EXPECT_EQ(names(keys), "page-up 'x'");
}

// Any split of a stream of keys gives the keys the whole stream gives (seeded split points).
TEST(KeyDecoder, SplitsAnywhereGiveTheSameKeys) {
  const std::string stream = "ab\x1b[A\x1bOC\x1b[5~ \x7f\x1b[1;5D\x1b[6~q\x1b[H\r";
  const std::string whole = names(decode(stream));
  ASSERT_EQ(whole, "'a' 'b' up right page-up ' ' backspace left page-down 'q' home enter");
  auto rng = qservo::test::seeded_rng();
  SCOPED_TRACE(qservo::test::seed_note());
  for (int trial = 0; trial < qservo::test::iterations(); ++trial) {
    KeyDecoder d;
    std::vector<Key> keys;
    std::size_t at = 0;
    while (at < stream.size()) {
      const std::size_t n = std::uniform_int_distribution<std::size_t>(1, 4)(rng);
      d.feed(std::string_view(stream).substr(at, n), keys);
      at += n;
    }
    EXPECT_FALSE(d.pending());
    EXPECT_EQ(names(keys), whole) << "trial " << trial;
  }
}

TEST(KeyDecoder, ALoneEscIsAKeyOnlyWhenItExpires) {
  KeyDecoder d;
  std::vector<Key> keys;
  d.feed("\x1b", keys);
  EXPECT_TRUE(keys.empty());
  EXPECT_TRUE(d.pending());
  d.expire(keys);
  EXPECT_FALSE(d.pending());
  EXPECT_EQ(names(keys), "escape");
  d.expire(keys);  // nothing pending: nothing more
  EXPECT_EQ(keys.size(), 1u);
}

TEST(KeyDecoder, EscFollowedByAnotherKey) {
  EXPECT_EQ(names(decode("\x1b\x1b[A")), "escape up");  // ESC, then an arrow
  EXPECT_EQ(names(decode("\x1bx")), "escape 'x'");      // Alt+x
  EXPECT_EQ(names(decode("\x1b ")), "escape ' '");
}

TEST(KeyDecoder, UnknownAndBrokenSequencesAreConsumed) {
  EXPECT_EQ(names(decode("\x1b[15~x")), "unknown 'x'");        // F5
  EXPECT_EQ(names(decode("\x1b[[Ax")), "unknown 'x'");         // the Linux console's F1
  EXPECT_EQ(names(decode("\x1b[1\rq")), "unknown enter 'q'");  // a control byte ends it
  EXPECT_EQ(names(decode("\x1b[5")), "unknown");               // truncated, then expired
  EXPECT_EQ(names(decode("\x1bO")), "unknown");
  // Over-long: one unknown key, the rest of it dropped up to its final byte.
  EXPECT_EQ(names(decode("\x1b[" + std::string(40, '1') + "Aq\x1b[B")), "unknown 'q' down");
}

TEST(FrameText, OverwritesInPlace) {
  const std::string f = frame_text({"first", "second line"}, 24, 80, false);
  EXPECT_EQ(f, "\x1b[Hfirst\x1b[K\r\nsecond line\x1b[K\x1b[J");
  EXPECT_EQ(frame_text({"x"}, 24, 80, true), "\x1b[2J\x1b[Hx\x1b[K\x1b[J");
}

TEST(FrameText, FitsTheScreen) {
  // Lines one column short of the width (no wrap), no more lines than rows (no scroll).
  EXPECT_EQ(frame_text({"abcdefghij", "2", "3"}, 2, 6, false), "\x1b[Habcde\x1b[K\r\n2\x1b[K\x1b[J");
}

// ---- RawTerminal on a pseudo-terminal ----

struct Pty {
  int master = -1;
  int slave = -1;
  Pty() { EXPECT_EQ(openpty(&master, &slave, nullptr, nullptr, nullptr), 0); }
  ~Pty() {
    close(master);
    close(slave);
  }
  /// What the program wrote so far.
  [[nodiscard]] std::string output() const {
    std::string s;
    pollfd p{master, POLLIN, 0};
    char buf[1024];
    while (poll(&p, 1, 100) > 0 && (p.revents & POLLIN) != 0) {
      const ssize_t n = read(master, buf, sizeof buf);
      if (n <= 0) break;
      s.append(buf, static_cast<std::size_t>(n));
    }
    return s;
  }
  [[nodiscard]] termios modes() const {
    termios t{};
    tcgetattr(slave, &t);
    return t;
  }
};

bool ends_with(const std::string& s, std::string_view tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

TEST(RawTerminal, EntersRawModeAndRestoresIt) {
  Pty pty;
  const termios before = pty.modes();
  ASSERT_NE(before.c_lflag & ECHO, 0u);
  {
    auto t = RawTerminal::open(pty.slave, pty.slave);
    ASSERT_TRUE(t) << t.error().what();
    const termios raw = pty.modes();
    EXPECT_EQ(raw.c_lflag & (ECHO | ICANON), 0u);
    EXPECT_NE(raw.c_lflag & ISIG, 0u);  // Ctrl-C and Ctrl-Z still signal
    EXPECT_EQ(pty.output().find(kEnterScreen), 0u);
    EXPECT_TRUE((*t)->draw({"hello"}, false));
    EXPECT_NE(pty.output().find("hello\x1b[K"), std::string::npos);
    EXPECT_FALSE(RawTerminal::open(pty.slave, pty.slave));  // one at a time
  }
  const termios after = pty.modes();
  EXPECT_EQ(after.c_lflag, before.c_lflag);
  EXPECT_EQ(after.c_iflag, before.c_iflag);
  EXPECT_TRUE(ends_with(pty.output(), kLeaveScreen));
}

TEST(RawTerminal, RefusesWhatIsNotATerminal) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  auto t = RawTerminal::open(fds[0], fds[1]);
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().what(), "standard input is not a terminal");
  close(fds[0]);
  close(fds[1]);
}

TEST(RawTerminal, SigtermRestoresTheTerminalInTheHandlerAndIsReported) {
  Pty pty;
  const termios before = pty.modes();
  struct sigaction original {};
  sigaction(SIGTERM, nullptr, &original);
  {
    auto t = RawTerminal::open(pty.slave, pty.slave);
    ASSERT_TRUE(t) << t.error().what();
    (void)pty.output();
    raise(SIGTERM);
    EXPECT_EQ(pty.modes().c_lflag, before.c_lflag);  // restored before the program acts on it
    EXPECT_EQ(pty.output(), kLeaveScreen);
    pollfd p{(*t)->wake_fd(), POLLIN, 0};
    EXPECT_EQ(poll(&p, 1, 1000), 1);
    EXPECT_EQ((*t)->take_events().terminate_signal, SIGTERM);
    EXPECT_TRUE((*t)->draw({"after"}, false));  // nothing drawn on the normal screen
    EXPECT_EQ(pty.output(), "");
  }
  struct sigaction now {};
  sigaction(SIGTERM, nullptr, &now);
  EXPECT_EQ(now.sa_handler, original.sa_handler);  // the previous handler is back
}

}  // namespace

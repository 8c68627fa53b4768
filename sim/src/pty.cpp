#include "pty.hpp"

#include <fcntl.h>
#include <pty.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace qservo::sim::detail {

std::string errno_text() { return std::strerror(errno); }

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

bool write_all(int fd, const std::uint8_t* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::send(fd, data, n, MSG_NOSIGNAL);
    if (w < 0 && errno == ENOTSOCK) {
      const ssize_t v = ::write(fd, data, n);
      if (v < 0 && errno == EINTR) continue;
      if (v <= 0) return false;
      data += v;
      n -= static_cast<std::size_t>(v);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

Expected<Pty> open_pty() {
  Pty p;
  std::array<char, 128> name{};
  if (openpty(&p.master, &p.slave, name.data(), nullptr, nullptr) != 0)
    return fail("cannot create a pseudo-terminal: " + errno_text());
  p.name = name.data();
  termios tio{};
  tcgetattr(p.slave, &tio);
  cfmakeraw(&tio);  // no echo, no line editing: bytes pass untouched both ways
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  tcsetattr(p.slave, TCSANOW, &tio);
  fcntl(p.master, F_SETFD, FD_CLOEXEC);
  fcntl(p.slave, F_SETFD, FD_CLOEXEC);
  return p;
}

Expected<bool> point_link(const std::string& link, const std::string& target) {
  struct stat st {};
  if (lstat(link.c_str(), &st) == 0 && !S_ISLNK(st.st_mode))
    return fail(link + " exists and is not a symlink; refusing to replace it");
  const std::string tmp = link + ".tmp" + std::to_string(getpid());
  ::unlink(tmp.c_str());
  if (symlink(target.c_str(), tmp.c_str()) != 0) return fail("cannot create the symlink " + link + ": " + errno_text());
  if (rename(tmp.c_str(), link.c_str()) != 0) {
    ::unlink(tmp.c_str());
    return fail("cannot create the symlink " + link + ": " + errno_text());
  }
  return true;
}

std::string link_target(const std::string& link) {
  std::array<char, 512> buf{};
  const ssize_t n = readlink(link.c_str(), buf.data(), buf.size() - 1);
  return n > 0 ? std::string(buf.data(), static_cast<std::size_t>(n)) : std::string();
}

PtyLink::~PtyLink() {
  if (!link_.empty() && !pty_.name.empty() && link_target(link_) == pty_.name) ::unlink(link_.c_str());
  close_fd(pty_.master);
  close_fd(pty_.slave);
}

Expected<bool> PtyLink::open(const std::string& link) {
  auto p = open_pty();
  if (!p) return p.error();
  pty_ = *p;
  auto l = point_link(link, pty_.name);
  if (!l) return l.error();
  link_ = link;
  return true;
}

bool PtyLink::hang_up() {
  auto p = open_pty();
  if (!p) {
    spdlog::error("cannot create a new pty: {}", p.error().what());
    return false;
  }
  if (auto l = point_link(link_, p->name); !l) spdlog::error("{}", l.error().what());
  Pty old = pty_;
  pty_ = *p;
  close_fd(old.master);
  close_fd(old.slave);
  return true;
}

}  // namespace qservo::sim::detail

// SPDX-License-Identifier: Apache-2.0
// systemd notify for real: the test plays the service manager with a unix datagram socket named by
// NOTIFY_SOCKET and checks the exact messages libsystemd sends; WATCHDOG_USEC parsing; nothing
// sent without NOTIFY_SOCKET; stderr_is_journal against JOURNAL_STREAM.

#include "booth/device/notify.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>

namespace booth::device {
namespace {

namespace fs = std::filesystem;

// The service manager's end: a datagram socket bound to a path in the test's temp folder.
class NotifySocket {
 public:
  NotifySocket() {
    path_ = fs::path(testing::TempDir()) / ("booth-notify-" + std::to_string(getpid()));
    fs::remove(path_);
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      throw std::runtime_error("bind " + path_.string() + ": " + std::strerror(errno));
    }
    timeval tv{2, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~NotifySocket() {
    ::close(fd_);
    std::error_code ec;
    fs::remove(path_, ec);
  }
  [[nodiscard]] const fs::path& path() const { return path_; }
  // The next datagram, or nullopt after `wait` (blocking up to 2 s) or at once (!wait).
  std::optional<std::string> receive(bool wait = true) const {
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, wait ? 0 : MSG_DONTWAIT);
    if (n < 0) return std::nullopt;
    return std::string(buf, static_cast<std::size_t>(n));
  }

 private:
  fs::path path_;
  int fd_ = -1;
};

class Notify : public testing::Test {
 protected:
  void SetUp() override {
    for (const char* v : {"NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID", "JOURNAL_STREAM"}) {
      ::unsetenv(v);
    }
  }
  void TearDown() override { SetUp(); }
};

TEST_F(Notify, SendsTheExactMessagesToNotifySocket) {
  NotifySocket sock;
  ::setenv("NOTIFY_SOCKET", sock.path().c_str(), 1);
  const ServiceNotifier n;
  EXPECT_TRUE(n.under_systemd());
  EXPECT_FALSE(n.watchdog_interval().has_value());
  n.ready();
  EXPECT_EQ(sock.receive(), "READY=1");
  n.status("Processing: fusion 40%");
  EXPECT_EQ(sock.receive(), "STATUS=Processing: fusion 40%");
  n.status("two\nlines");  // a newline would start a second assignment
  EXPECT_EQ(sock.receive(), "STATUS=two lines");
  n.watchdog();
  EXPECT_EQ(sock.receive(), "WATCHDOG=1");
  n.stopping();
  EXPECT_EQ(sock.receive(), "STOPPING=1");
  EXPECT_FALSE(sock.receive(false).has_value());
}

TEST_F(Notify, WatchdogIntervalIsHalfOfWatchdogUsec) {
  NotifySocket sock;
  ::setenv("NOTIFY_SOCKET", sock.path().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "4000000", 1);  // WatchdogSec=4s
  EXPECT_EQ(ServiceNotifier().watchdog_interval(), std::chrono::microseconds(2000000));
  ::setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);  // meant for us
  EXPECT_EQ(ServiceNotifier().watchdog_interval(), std::chrono::microseconds(2000000));
  ::setenv("WATCHDOG_PID", std::to_string(getpid() + 1).c_str(), 1);  // for another process
  EXPECT_FALSE(ServiceNotifier().watchdog_interval().has_value());
  ::unsetenv("WATCHDOG_PID");
  ::setenv("WATCHDOG_USEC", "soon", 1);
  EXPECT_FALSE(ServiceNotifier().watchdog_interval().has_value());
  ::setenv("WATCHDOG_USEC", "0", 1);
  EXPECT_FALSE(ServiceNotifier().watchdog_interval().has_value());
}

TEST_F(Notify, WithoutNotifySocketEverythingIsANoOp) {
  NotifySocket sock;  // exists, but nobody names it
  ::setenv("WATCHDOG_USEC", "4000000", 1);
  const ServiceNotifier n;
  EXPECT_FALSE(n.under_systemd());
  EXPECT_FALSE(n.watchdog_interval().has_value());
  n.ready();
  n.status("x");
  n.watchdog();
  n.stopping();
  EXPECT_FALSE(sock.receive(false).has_value());
  ::setenv("NOTIFY_SOCKET", "", 1);
  EXPECT_FALSE(ServiceNotifier().under_systemd());
}

TEST_F(Notify, StderrIsJournalComparesJournalStreamWithStderr) {
  EXPECT_FALSE(stderr_is_journal());  // unset
  struct stat st {};
  ASSERT_EQ(::fstat(2, &st), 0);
  const std::string dev = std::to_string(st.st_dev);
  const std::string ino = std::to_string(st.st_ino);
  ::setenv("JOURNAL_STREAM", (dev + ":" + ino).c_str(), 1);
  EXPECT_TRUE(stderr_is_journal());
  ::setenv("JOURNAL_STREAM", (dev + ":" + std::to_string(st.st_ino + 1)).c_str(), 1);
  EXPECT_FALSE(stderr_is_journal());  // inherited from a parent whose stderr was the journal
  for (const char* bad : {"", "12", "12:", ":34", "a:b", "12:34x"}) {
    ::setenv("JOURNAL_STREAM", bad, 1);
    EXPECT_FALSE(stderr_is_journal()) << bad;
  }
}

}  // namespace
}  // namespace booth::device

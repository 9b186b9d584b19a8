// SPDX-License-Identifier: Apache-2.0
#include "child_process.hpp"

#include <malloc.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <system_error>

namespace booth::bench {
namespace {

std::optional<std::size_t> status_kib(const char* key) {
  std::ifstream status("/proc/self/status");
  std::string line;
  const std::size_t key_length = std::strlen(key);
  while (std::getline(status, line)) {
    if (line.compare(0, key_length, key) == 0 && line.size() > key_length &&
        line[key_length] == ':') {
      return static_cast<std::size_t>(std::stoull(line.substr(key_length + 1))) * 1024;
    }
  }
  return std::nullopt;
}

void write_all(int fd, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

CpuPin::CpuPin() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) return;
  for (int cpu = CPU_SETSIZE - 1; cpu >= 0; --cpu) {
    if (!CPU_ISSET(cpu, &allowed)) continue;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    if (sched_setaffinity(0, sizeof one, &one) != 0) return;
    const auto* bytes = reinterpret_cast<const unsigned char*>(&allowed);
    saved_.assign(bytes, bytes + sizeof allowed);
    return;
  }
}

CpuPin::~CpuPin() {
  if (saved_.size() != sizeof(cpu_set_t)) return;
  cpu_set_t allowed;
  std::memcpy(&allowed, saved_.data(), sizeof allowed);
  sched_setaffinity(0, sizeof allowed, &allowed);
}

std::optional<std::size_t> resident_bytes() {
  return status_kib("VmRSS");
}
std::optional<std::size_t> peak_resident_bytes() {
  return status_kib("VmHWM");
}

void release_free_heap() {
  malloc_trim(0);
}

bool reset_peak_resident() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.flush();
  return static_cast<bool>(clear);
}

ChildOutcome run_in_child(const std::function<std::string()>& work) {
  release_free_heap();
  std::fflush(nullptr);
  int fds[2];
  if (::pipe(fds) != 0) throw std::system_error(errno, std::generic_category(), "pipe");
  const pid_t pid = ::fork();
  if (pid < 0) throw std::system_error(errno, std::generic_category(), "fork");
  if (pid == 0) {
    ::close(fds[0]);
    // A one-letter tag, then the payload. (Appending rather than operator+ keeps GCC 12's
    // -Wrestrict false positive on string concatenation, PR 105329, out of the build.)
    std::string message;
    try {
      std::string data = work();
      message.reserve(data.size() + 1);
      message += 'O';
      message += data;
    } catch (const std::exception& e) {
      message = "E";
      message += e.what();
    } catch (...) {
      message = "Eunknown exception";
    }
    write_all(fds[1], message);
    ::close(fds[1]);
    std::fflush(nullptr);
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string received;
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    received.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  ChildOutcome outcome;
  if (WIFSIGNALED(status)) {
    outcome.error = std::string("child killed by signal ") + std::to_string(WTERMSIG(status)) +
                    " (" + strsignal(WTERMSIG(status)) + ")";
  } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    outcome.error = "child exited with status " + std::to_string(WEXITSTATUS(status));
  } else if (received.empty()) {
    outcome.error = "child sent nothing";
  } else if (received[0] == 'E') {
    outcome.error = received.substr(1);
  } else {
    outcome.ok = true;
    outcome.data = received.substr(1);
  }
  return outcome;
}

}  // namespace booth::bench

// SPDX-License-Identifier: Apache-2.0
#include "booth/storage/file_io.hpp"

#include "booth/storage/unique_fd.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>
#include <string>
#include <system_error>
#include <utility>

namespace booth::storage {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& path, std::string_view operation, const std::string& why,
                       int err = errno) {
  throw FileError(path.string() + ": " + std::string(operation) + ": " + why, err);
}

std::string errno_text() {
  return std::strerror(errno);
}

}  // namespace

void sync_directory(const fs::path& dir_in) {
  const fs::path dir = dir_in.empty() ? fs::path(".") : dir_in;
  UniqueFd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!fd.valid()) fail(dir, "sync folder", "cannot open: " + errno_text());
  if (::fsync(fd.get()) != 0) fail(dir, "sync folder", "cannot sync: " + errno_text());
}

void write_file_atomically(const fs::path& path, std::string_view bytes) {
  fs::path tmp = path;
  tmp += ".tmp";
  // A temporary left by a writer that was killed is ours and stale: gone first (a FUSE FAT
  // driver refuses to truncate one a killed process had open).
  ::unlink(tmp.c_str());
  UniqueFd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (!fd.valid()) fail(path, "write", "cannot create " + tmp.string() + ": " + errno_text());
  auto abandon = [&](const std::string& why) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(path, "write", why, err);
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) abandon("cannot write " + tmp.string() + ": " + errno_text());
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd.get()) != 0) abandon("cannot sync " + tmp.string() + ": " + errno_text());
  // The data is on the device: drop its clean pages, so that a read-back (the stick's SHA-256
  // check) reads what the device holds rather than what the page cache remembers.
  (void)::posix_fadvise(fd.get(), 0, 0, POSIX_FADV_DONTNEED);
  if (fd.close() != 0) abandon("cannot close " + tmp.string() + ": " + errno_text());
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) abandon("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
  sync_directory(path.parent_path());
}

std::uint64_t copy_file_atomically(const fs::path& from, const fs::path& to) {
  UniqueFd in(::open(from.c_str(), O_RDONLY | O_CLOEXEC));
  if (!in.valid()) fail(from, "copy", errno == ENOENT ? "no such file" : errno_text());
  fs::path tmp = to;
  tmp += ".tmp";
  ::unlink(tmp.c_str());  // a stale temporary of a killed writer (see write_file_atomically)
  UniqueFd out(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (!out.valid()) fail(to, "copy", "cannot create " + tmp.string() + ": " + errno_text());
  auto abandon = [&](const std::string& why) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(to, "copy", why, err);
  };
  std::string buffer(std::size_t{1} << 20, '\0');  // fixed: the file may be larger than memory
  std::uint64_t total = 0;
  for (;;) {
    const ssize_t n = ::read(in.get(), buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) abandon("cannot read " + from.string() + ": " + errno_text());
    if (n == 0) break;
    std::size_t done = 0;
    while (done < static_cast<std::size_t>(n)) {
      const ssize_t w =
          ::write(out.get(), buffer.data() + done, static_cast<std::size_t>(n) - done);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) abandon("cannot write " + tmp.string() + ": " + errno_text());
      done += static_cast<std::size_t>(w);
    }
    total += static_cast<std::uint64_t>(n);
  }
  if (::fsync(out.get()) != 0) abandon("cannot sync " + tmp.string() + ": " + errno_text());
  if (out.close() != 0) abandon("cannot close " + tmp.string() + ": " + errno_text());
  std::error_code ec;
  fs::rename(tmp, to, ec);
  if (ec) abandon("cannot rename " + tmp.string() + " to " + to.string() + ": " + ec.message());
  sync_directory(to.parent_path());
  return total;
}

std::string read_whole_file(const fs::path& path) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd.valid()) fail(path, "read", errno == ENOENT ? "no such file" : errno_text());
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) fail(path, "read", "cannot stat: " + errno_text());
  if (!S_ISREG(info.st_mode)) fail(path, "read", "not a regular file");
  std::string bytes(static_cast<std::size_t>(info.st_size), '\0');
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(path, "read", errno_text());
    if (n == 0) break;  // the file shrank while it was read
    done += static_cast<std::size_t>(n);
  }
  bytes.resize(done);
  return bytes;
}

namespace {

// The registry of remove_on_signal: fixed slots, so that the handler only reads memory and calls
// unlink(2), both async-signal-safe.
constexpr std::size_t kSignalSlots = 32;
constexpr std::size_t kSignalPathMax = 4096;
std::array<std::array<char, kSignalPathMax>, kSignalSlots> g_signal_paths{};
std::array<std::atomic<bool>, kSignalSlots> g_signal_used{};
std::atomic<bool> g_signal_handlers{false};
std::mutex g_signal_m;  // registration only: the handler takes no lock
// DeferredTermination: how many live, and the signal that came meanwhile (0: none).
std::atomic<int> g_defer_depth{0};
std::atomic<int> g_deferred_signal{0};

void remove_registered_and_raise(int sig) {
  for (std::size_t i = 0; i < kSignalSlots; ++i) {
    if (g_signal_used[i].load()) ::unlink(g_signal_paths[i].data());
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

// Whether the handler leaves `sig` to the last DeferredTermination. The signal is stored, then the
// depth read again: if the last guard went meanwhile, whichever of the two takes the stored signal
// back (exchange) acts on it, so that it is acted on once and never lost.
bool deferred(int sig) {
  if (g_defer_depth.load() == 0) return false;
  g_deferred_signal.store(sig);
  if (g_defer_depth.load() > 0) return true;
  return g_deferred_signal.exchange(0) == 0;
}

extern "C" void remove_registered_and_die(int sig) {
  const int saved_errno = errno;  // a handler leaves errno as it found it
  if (!deferred(sig)) remove_registered_and_raise(sig);
  errno = saved_errno;
}

void install_signal_handlers_once() {
  if (g_signal_handlers.exchange(true)) return;
  for (const int sig : {SIGTERM, SIGINT, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_DFL) {
      std::signal(sig, remove_registered_and_die);
    }
  }
}

}  // namespace

bool remove_on_signal(const fs::path& path) {
  const std::string s = fs::absolute(path).string();
  if (s.size() >= kSignalPathMax) return false;
  install_signal_handlers_once();
  const std::lock_guard<std::mutex> lock(g_signal_m);
  for (std::size_t i = 0; i < kSignalSlots; ++i) {
    if (g_signal_used[i].load()) continue;
    std::memcpy(g_signal_paths[i].data(), s.c_str(), s.size() + 1);
    g_signal_used[i].store(true);
    return true;
  }
  return false;
}

void forget_on_signal(const fs::path& path) {
  const std::string s = fs::absolute(path).string();
  const std::lock_guard<std::mutex> lock(g_signal_m);
  for (std::size_t i = 0; i < kSignalSlots; ++i) {
    if (g_signal_used[i].load() && s == g_signal_paths[i].data()) g_signal_used[i].store(false);
  }
}

DeferredTermination::DeferredTermination() {
  g_defer_depth.fetch_add(1);
}

DeferredTermination::~DeferredTermination() {
  if (g_defer_depth.fetch_sub(1) != 1) return;
  const int sig = g_deferred_signal.exchange(0);
  if (sig != 0) remove_registered_and_raise(sig);
}

TemporaryFile::TemporaryFile(fs::path path) : path_(std::move(path)) {
  remove_on_signal(path_);
}

TemporaryFile::~TemporaryFile() {
  if (path_.empty()) return;
  std::error_code ec;
  fs::remove(path_, ec);
  forget_on_signal(path_);
}

void TemporaryFile::keep() {
  forget_on_signal(path_);
  path_.clear();
}

}  // namespace booth::storage

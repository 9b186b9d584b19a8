// SPDX-License-Identifier: Apache-2.0
#include "booth/storage/safe_dir.hpp"

#include <fcntl.h>
#include <linux/openat2.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "booth/storage/sha256.hpp"
#include "booth/storage/unique_fd.hpp"

namespace booth::storage {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& path, std::string_view operation, const std::string& why,
                       int err) {
  throw FileError(path.string() + ": " + std::string(operation) + ": " + why, err);
}

std::string describe(int err) {
  // ELOOP from O_NOFOLLOW is "Too many levels of symbolic links": say what it means here.
  if (err == ELOOP) return "is a symbolic link; the booth does not follow links on a stick";
  return std::strerror(err);
}

// Debian 12's glibc (2.36) has no openat2 wrapper. ENOSYS (a kernel before 5.6, or a seccomp
// filter that does not know the call) switches to openat for the rest of the process.
std::atomic<bool> g_have_openat2{true};

int open_one(int dir, const std::string& name, int flags, mode_t mode) {
  flags |= O_NOFOLLOW | O_CLOEXEC;
  if (g_have_openat2.load(std::memory_order_relaxed)) {
    open_how how{};
    how.flags = static_cast<std::uint64_t>(flags);
    how.mode = (flags & O_CREAT) != 0 ? mode : 0;
    how.resolve = RESOLVE_BENEATH | RESOLVE_NO_SYMLINKS | RESOLVE_NO_MAGICLINKS;
    for (;;) {
      const long fd = ::syscall(SYS_openat2, dir, name.c_str(), &how, sizeof how);
      if (fd >= 0) return static_cast<int>(fd);
      if (errno == EINTR || errno == EAGAIN) continue;  // EAGAIN: a rename raced the lookup
      if (errno != ENOSYS && errno != EPERM) return -1;
      break;
    }
    g_have_openat2.store(false, std::memory_order_relaxed);
  }
  int fd = -1;
  do {
    fd = ::openat(dir, name.c_str(), flags, mode);
  } while (fd < 0 && errno == EINTR);
  return fd;
}

void check_name(const fs::path& dir, std::string_view operation, std::string_view name) {
  if (!safe_name(name)) {
    std::string shown;
    for (const char c : name.substr(0, 80)) {
      const auto u = static_cast<unsigned char>(c);
      shown += (u >= 0x20 && u < 0x7f) ? std::string(1, c) : "?";
    }
    fail(dir, operation,
         "\"" + shown + (name.size() > 80 ? "...\"" : "\"") +
             " is not a plain file name the booth uses",
         EINVAL);
  }
}

// A regular file opened for reading, never through a link.
UniqueFd open_regular(const SafeDir& d, std::string_view name, std::string_view operation,
                      struct stat& info) {
  check_name(d.path(), operation, name);
  const fs::path p = d.path() / std::string(name);
  UniqueFd fd(open_one(d.fd(), std::string(name), O_RDONLY | O_NONBLOCK, 0));
  if (!fd.valid()) {
    const int err = errno;
    fail(p, operation, err == ENOENT ? "no such file" : describe(err), err);
  }
  if (::fstat(fd.get(), &info) != 0) fail(p, operation, std::strerror(errno), errno);
  // O_NONBLOCK above: a FIFO planted on the stick must not hang the open.
  if (!S_ISREG(info.st_mode)) fail(p, operation, "not a regular file", 0);
  return fd;
}

}  // namespace

SafeDir SafeDir::open_root(const fs::path& root) {
  const int fd = ::open(root.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail(root, "open folder", std::strerror(errno), errno);
  return SafeDir(fd, root);
}

SafeDir::SafeDir(SafeDir&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) {
  other.fd_ = -1;
}

SafeDir& SafeDir::operator=(SafeDir&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    other.fd_ = -1;
  }
  return *this;
}

SafeDir::~SafeDir() {
  if (fd_ >= 0) ::close(fd_);
}

SafeDir SafeDir::open_dir(std::string_view relative, bool create) const {
  if (!safe_relative_path(relative)) {
    check_name(path_, "open folder", relative);  // names the bad part
    fail(path_ / std::string(relative), "open folder", "not a relative path of plain names",
         EINVAL);
  }
  // Each component from the one before, by descriptor: a link anywhere is refused.
  int parent = fd_;
  UniqueFd owned(-1);
  fs::path where = path_;
  std::size_t start = 0;
  for (;;) {
    const std::size_t slash = relative.find('/', start);
    const std::string part(
        relative.substr(start, slash == std::string_view::npos ? relative.npos : slash - start));
    where /= part;
    bool made = false;
    if (create) {
      if (::mkdirat(parent, part.c_str(), 0755) == 0) {
        made = true;
      } else if (errno != EEXIST) {
        fail(where, "create folder", describe(errno), errno);
      }
    }
    UniqueFd next(open_one(parent, part, O_RDONLY | O_DIRECTORY, 0));
    if (!next.valid()) {
      int err = errno;
      // O_DIRECTORY | O_NOFOLLOW on a link is ENOTDIR: say that it is a link.
      struct stat info {};
      if (err == ENOTDIR && ::fstatat(parent, part.c_str(), &info, AT_SYMLINK_NOFOLLOW) == 0 &&
          S_ISLNK(info.st_mode)) {
        err = ELOOP;
      }
      fail(where, "open folder",
           err == ENOTDIR  ? "is not a folder"
           : err == ENOENT ? "no such folder"
                           : describe(err),
           err);
    }
    if (made && ::fsync(parent) != 0) fail(where, "create folder", std::strerror(errno), errno);
    owned = std::move(next);
    parent = owned.get();
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return SafeDir(owned.release(), where);
}

EntryKind SafeDir::kind(std::string_view name) const {
  check_name(path_, "look up", name);
  struct stat info {};
  if (::fstatat(fd_, std::string(name).c_str(), &info, AT_SYMLINK_NOFOLLOW) != 0) {
    if (errno == ENOENT) return EntryKind::kMissing;
    fail(path_ / std::string(name), "look up", std::strerror(errno), errno);
  }
  if (S_ISLNK(info.st_mode)) return EntryKind::kLink;
  if (S_ISDIR(info.st_mode)) return EntryKind::kFolder;
  if (S_ISREG(info.st_mode)) return EntryKind::kFile;
  return EntryKind::kOther;
}

std::string SafeDir::read_file(std::string_view name, std::uint64_t max_bytes) const {
  struct stat info {};
  const UniqueFd fd = open_regular(*this, name, "read", info);
  const fs::path p = path_ / std::string(name);
  if (static_cast<std::uint64_t>(info.st_size) > max_bytes) {
    fail(p, "read",
         "is " + std::to_string(info.st_size) + " bytes, more than the " +
             std::to_string(max_bytes) + " the booth reads",
         EFBIG);
  }
  std::string bytes(static_cast<std::size_t>(info.st_size), '\0');
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(p, "read", std::strerror(errno), errno);
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  bytes.resize(done);
  return bytes;
}

std::string SafeDir::sha256(std::string_view name) const {
  struct stat info {};
  const UniqueFd fd = open_regular(*this, name, "hash", info);
  return sha256_fd(fd.get(), path_ / std::string(name));
}

namespace {

// Creates "<name>.tmp" afresh (a stale one of a killed writer, or whatever was planted there, is
// unlinked first) with O_EXCL: never an existing file, never a link.
UniqueFd create_temporary(const SafeDir& d, const std::string& tmp, std::string_view operation,
                          const fs::path& target) {
  (void)::unlinkat(d.fd(), tmp.c_str(), 0);
  UniqueFd fd(open_one(d.fd(), tmp, O_WRONLY | O_CREAT | O_EXCL, 0644));
  if (!fd.valid()) {
    const int err = errno;
    fail(target, operation, "cannot create " + tmp + ": " + describe(err), err);
  }
  return fd;
}

void write_all(int fd, const char* data, std::size_t size, const std::function<void(int)>& bad) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) bad(errno);
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

void SafeDir::write_file_atomically(std::string_view name, std::string_view bytes) const {
  check_name(path_, "write", name);
  const fs::path target = path_ / std::string(name);
  const std::string tmp = std::string(name) + ".tmp";
  check_name(path_, "write", tmp);
  UniqueFd fd = create_temporary(*this, tmp, "write", target);
  auto abandon = [&](const std::string& why, int err) {
    (void)::unlinkat(fd_, tmp.c_str(), 0);
    fail(target, "write", why + ": " + describe(err), err);
  };
  write_all(fd.get(), bytes.data(), bytes.size(),
            [&](int err) { abandon("cannot write " + tmp, err); });
  if (::fsync(fd.get()) != 0) abandon("cannot sync " + tmp, errno);
  (void)::posix_fadvise(fd.get(), 0, 0, POSIX_FADV_DONTNEED);
  if (fd.close() != 0) abandon("cannot close " + tmp, errno);
  if (::renameat(fd_, tmp.c_str(), fd_, std::string(name).c_str()) != 0) {
    abandon("cannot rename " + tmp + " to " + std::string(name), errno);
  }
  sync();
}

std::uint64_t SafeDir::copy_file_atomically(const fs::path& from, std::string_view name) const {
  check_name(path_, "copy", name);
  const fs::path target = path_ / std::string(name);
  const std::string tmp = std::string(name) + ".tmp";
  check_name(path_, "copy", tmp);
  // `from` is the board's own file (the spool): opened by path.
  UniqueFd in(::open(from.c_str(), O_RDONLY | O_CLOEXEC));
  if (!in.valid()) {
    fail(from, "copy", errno == ENOENT ? "no such file" : std::strerror(errno), errno);
  }
  UniqueFd out = create_temporary(*this, tmp, "copy", target);
  auto abandon = [&](const std::string& why, int err) {
    (void)::unlinkat(fd_, tmp.c_str(), 0);
    fail(target, "copy", why + ": " + describe(err), err);
  };
  std::vector<char> buffer(std::size_t{1} << 20);  // fixed: memory does not grow with the file
  std::uint64_t total = 0;
  for (;;) {
    const ssize_t n = ::read(in.get(), buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) abandon("cannot read " + from.string(), errno);
    if (n == 0) break;
    write_all(out.get(), buffer.data(), static_cast<std::size_t>(n),
              [&](int err) { abandon("cannot write " + tmp, err); });
    total += static_cast<std::uint64_t>(n);
  }
  if (::fsync(out.get()) != 0) abandon("cannot sync " + tmp, errno);
  (void)::posix_fadvise(out.get(), 0, 0, POSIX_FADV_DONTNEED);
  if (out.close() != 0) abandon("cannot close " + tmp, errno);
  if (::renameat(fd_, tmp.c_str(), fd_, std::string(name).c_str()) != 0) {
    abandon("cannot rename " + tmp + " to " + std::string(name), errno);
  }
  sync();
  return total;
}

void SafeDir::remove_file(std::string_view name) const {
  check_name(path_, "remove", name);
  if (::unlinkat(fd_, std::string(name).c_str(), 0) != 0 && errno != ENOENT) {
    fail(path_ / std::string(name), "remove", describe(errno), errno);
  }
}

int SafeDir::lock(std::string_view name) const {
  check_name(path_, "lock", name);
  const fs::path p = path_ / std::string(name);
  UniqueFd fd(open_one(fd_, std::string(name), O_RDWR | O_CREAT, 0644));
  if (!fd.valid()) fail(p, "lock", describe(errno), errno);
  while (::flock(fd.get(), LOCK_EX) != 0) {
    if (errno != EINTR) fail(p, "lock", std::strerror(errno), errno);
  }
  return fd.release();
}

bool SafeDir::is_same_folder(std::string_view name, const fs::path& other) const {
  check_name(path_, "look up", name);
  struct stat here {};
  struct stat there {};
  if (::fstatat(fd_, std::string(name).c_str(), &here, AT_SYMLINK_NOFOLLOW) != 0) return false;
  if (::stat(other.c_str(), &there) != 0) return false;
  return S_ISDIR(here.st_mode) && here.st_dev == there.st_dev && here.st_ino == there.st_ino;
}

void SafeDir::sync() const {
  if (::fsync(fd_) != 0) fail(path_, "sync folder", "cannot sync: " + describe(errno), errno);
}

}  // namespace booth::storage

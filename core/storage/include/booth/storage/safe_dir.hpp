// SPDX-License-Identifier: Apache-2.0
#pragma once
// A folder on an untrusted file system (a USB stick), reached and changed only through a file
// descriptor: every access is openat/mkdirat/renameat/unlinkat/fstatat of one plain name relative
// to an open folder, with O_NOFOLLOW (and O_DIRECTORY for folders), so that a symbolic link on the
// stick is never followed, ".." never climbs out, and a folder swapped for a link after it was
// checked is not followed either (the descriptor stays on the folder that was opened). Where the
// kernel has openat2 (Linux 5.6+), each open also carries RESOLVE_BENEATH | RESOLVE_NO_SYMLINKS |
// RESOLVE_NO_MAGICLINKS; without it (ENOSYS) the one-name openat with O_NOFOLLOW is the same
// guarantee.
//
// Writes never go into a file that exists: a new file is created with O_CREAT | O_EXCL under
// "<name>.tmp" (a stale one unlinked first; unlinkat removes a link, not what it points to),
// fsynced, renamed over the name (renameat replaces a link, it does not write through it), and the
// folder fsynced. So a hard link or a symbolic link planted at a name the booth writes is replaced,
// and nothing outside the folder changes.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "booth/config/names.hpp"
#include "booth/storage/file_io.hpp"

namespace booth::storage {

// The stick's name rules (booth/config/names.hpp): safe_name, safe_relative_path.
using config::safe_name;
using config::safe_relative_path;

// What is at a name, without following a link.
enum class EntryKind { kMissing, kFile, kFolder, kLink, kOther };

// An open folder. Errors are FileError, what() "<path>: <operation>: <reason>" with the errno in
// FileError::error_number() (ELOOP or ENOTDIR for a link where a folder or file was expected).
class SafeDir {
 public:
  // Opens `root` (a trusted path: a mount point from the kernel's mount table, a configured
  // folder) as a folder. Links in `root` itself are followed: it is the board's path, not the
  // stick's.
  static SafeDir open_root(const std::filesystem::path& root);

  SafeDir(SafeDir&& other) noexcept;
  SafeDir& operator=(SafeDir&& other) noexcept;
  SafeDir(const SafeDir&) = delete;
  SafeDir& operator=(const SafeDir&) = delete;
  ~SafeDir();

  // The sub-folder `relative` (safe_relative_path), each component opened without following a
  // link; with `create`, missing components are made (mkdirat, 0755; a made one is synced into its
  // parent). Throws FileError for an unsafe name, a link or a non-folder on the way.
  [[nodiscard]] SafeDir open_dir(std::string_view relative, bool create) const;

  [[nodiscard]] EntryKind kind(std::string_view name) const;

  // The whole regular file `name`, at most `max_bytes`. Throws FileError for a missing file, a
  // link, a non-regular file or a larger one.
  [[nodiscard]] std::string read_file(std::string_view name, std::uint64_t max_bytes) const;

  // SHA-256 (lowercase hex) of the regular file `name`, read in 1 MiB blocks, without following a
  // link. Throws FileError.
  [[nodiscard]] std::string sha256(std::string_view name) const;

  // write_file_atomically / copy_file_atomically (file_io.hpp) into this folder, as described
  // above. The written pages are dropped after the fsync so that a read-back reads the device.
  void write_file_atomically(std::string_view name, std::string_view bytes) const;
  std::uint64_t copy_file_atomically(const std::filesystem::path& from,
                                     std::string_view name) const;

  // Removes the file or link `name` (unlinkat; never what a link points to). A missing name is
  // not an error.
  void remove_file(std::string_view name) const;

  // An exclusive flock(2) on the file `name` (created, never truncated, never followed), held
  // until the returned descriptor is closed.
  [[nodiscard]] int lock(std::string_view name) const;

  // True when `name` is the folder `other` (same device and inode; links not followed).
  [[nodiscard]] bool is_same_folder(std::string_view name,
                                    const std::filesystem::path& other) const;

  void sync() const;

  [[nodiscard]] int fd() const { return fd_; }
  // For messages only: where the folder was when it was opened.
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  SafeDir(int fd, std::filesystem::path path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::filesystem::path path_;
};

}  // namespace booth::storage

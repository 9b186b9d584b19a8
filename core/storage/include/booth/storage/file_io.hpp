// SPDX-License-Identifier: Apache-2.0
#pragma once
// Whole-file reads and crash-safe writes for the files the booth hands on (LOD sets, manifests,
// the library's index). Power may be cut at any moment: a reader sees the old file or the new one,
// never a half-written file that looks whole.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include "booth/config/errors.hpp"

namespace booth::storage {

// A file could not be read or written. what() reads "<path>: <operation>: <reason>", for example
// "lod/manifest.json: write: cannot sync lod/manifest.json.tmp: No space left on device".
// error_number() is the errno of the failed call (ENOSPC, EROFS, ELOOP, ENOTCONN, ...), 0 when the
// failure was not a system call's (a file that is not regular, too large, a bad name).
class FileError : public booth::InputError {
 public:
  explicit FileError(const std::string& what, int error_number = 0)
      : booth::InputError(what), error_number_(error_number) {}
  [[nodiscard]] int error_number() const { return error_number_; }

 private:
  int error_number_;
};

// Writes `bytes` to "<path>.tmp", fsyncs it, renames it over path and fsyncs the folder (the
// rename reaches the disk only with the folder). The temporary is removed on failure. fsync
// because the booth is power-cycled: without it the rename can reach the disk before the data.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

// Copies `from` to `to` the same way (through "<to>.tmp", fsync, rename, fsync of the folder), in
// 1 MiB pieces: memory does not grow with the file. Returns the bytes copied. Throws FileError.
std::uint64_t copy_file_atomically(const std::filesystem::path& from,
                                   const std::filesystem::path& to);

// The whole file. Throws FileError for a missing, unreadable or non-regular file.
[[nodiscard]] std::string read_whole_file(const std::filesystem::path& path);

// fsync of a folder, so that the entries created or renamed in it are on the disk. Throws
// FileError when the folder cannot be opened or synced.
void sync_directory(const std::filesystem::path& dir);

// Temporaries that must not outlive a command ended by a signal: `path` is unlinked if SIGTERM,
// SIGINT or SIGHUP ends the process before forget_on_signal(path). The first call installs a
// handler for each of those signals that is still at its default (a program with its own, as
// boothd's graceful stop, keeps it); the handler unlinks, then ends the process by the signal.
// At most 32 paths at once (more are not registered: false), each under 4,096 bytes.
bool remove_on_signal(const std::filesystem::path& path);
void forget_on_signal(const std::filesystem::path& path);

// Termination by SIGTERM, SIGINT or SIGHUP put off while the object lives, where remove_on_signal's
// handler is installed: a signal that comes meanwhile is acted on (the registered temporaries
// removed, the process ended by that signal) when the last such object goes. For a step in which
// another thread creates a registered temporary (a library's worker opening it by name), so that
// it cannot be created again after the handler removed it. Keep the step short and bounded.
class DeferredTermination {
 public:
  DeferredTermination();
  DeferredTermination(const DeferredTermination&) = delete;
  DeferredTermination& operator=(const DeferredTermination&) = delete;
  ~DeferredTermination();
};

// A temporary file of the caller's: removed when the object goes, or by a signal that ends the
// process first (remove_on_signal). keep() hands the file over (renamed into place, say): then
// nothing is removed.
class TemporaryFile {
 public:
  explicit TemporaryFile(std::filesystem::path path);
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  ~TemporaryFile();
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  void keep();

 private:
  std::filesystem::path path_;
};

}  // namespace booth::storage

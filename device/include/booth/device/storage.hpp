// SPDX-License-Identifier: Apache-2.0
#pragma once
// The USB stick: found as a mounted filesystem under the configured media root, from the kernel's
// mount table (/proc/self/mountinfo), so that a folder that merely exists (an automount point
// with nothing mounted, a stick pulled out) is never taken for a stick. The systemd automount
// rules of systemd/ mount sticks at <media root>/<label or uuid>.
//
// For replays and tests, a plain folder can stand in for the stick (StickOptions::folder).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>
#include "booth/config/errors.hpp"

namespace booth::device {

class StorageError : public booth::DeviceError {
 public:
  using booth::DeviceError::DeviceError;
};

// One line of /proc/self/mountinfo, the parts the booth reads.
struct MountEntry {
  std::filesystem::path mount_point;  // octal escapes (\040 for a space) decoded
  std::string fs_type;                // "vfat", "exfat", "fuse.fusefat", ...
  std::string source;                 // "/dev/sda1", "fusefat", ...
  bool read_only = false;             // the mount's or the superblock's "ro"
};

// Parses mountinfo text (proc(5)); lines that do not parse are skipped.
[[nodiscard]] std::vector<MountEntry> parse_mountinfo(std::string_view text);

struct StickInfo {
  std::filesystem::path root;  // where the booth writes (the mount point, or the folder)
  std::string fs_type;         // "folder" for a stand-in folder
  std::string source;
  bool read_only = false;
  std::uint64_t free_bytes = 0;
  std::uint64_t total_bytes = 0;
  // False when the filesystem reports no size (some FUSE drivers, fusefat among them): then only
  // a failed write tells that the stick is full.
  bool space_known = true;
};

struct StickOptions {
  std::filesystem::path media_root = "/media/booth";
  // True: media_root itself is the stick when it is a folder (replays, tests); no mount needed.
  bool folder = false;
  // The mount table to read (tests point it at a file).
  std::filesystem::path mountinfo = "/proc/self/mountinfo";
};

// The stick to export to: the first mount at or below media_root (by mount point name, writable
// ones first), or nullopt when none is mounted. Throws StorageError when the mount table cannot
// be read.
[[nodiscard]] std::optional<StickInfo> find_stick(const StickOptions& options);

// Flushes the stick's filesystem (syncfs) and unmounts it; without the privilege to (boothd under
// systemd), writes /run/booth/eject, which booth-eject.path turns into an unmount by root. Returns
// what was done, for the log. Throws StorageError when the stick cannot even be synced.
std::string eject_stick(const StickInfo& stick);

}  // namespace booth::device

// SPDX-License-Identifier: Apache-2.0
#include "booth/device/storage.hpp"

#include <fcntl.h>
#include <sys/mount.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

namespace booth::device {
namespace {

// mountinfo escapes space, tab, newline and backslash as \ooo.
std::string unescape(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && s.size() - i >= 4 && s[i + 1] >= '0' && s[i + 1] <= '3' &&
        s[i + 2] >= '0' && s[i + 2] <= '7' && s[i + 3] >= '0' && s[i + 3] <= '7') {
      out += static_cast<char>((s[i + 1] - '0') * 64 + (s[i + 2] - '0') * 8 + (s[i + 3] - '0'));
      i += 3;
    } else {
      out += s[i];
    }
  }
  return out;
}

bool has_option(std::string_view options, std::string_view opt) {
  std::size_t start = 0;
  while (start <= options.size()) {
    const std::size_t end = std::min(options.find(',', start), options.size());
    if (options.substr(start, end - start) == opt) return true;
    start = end + 1;
  }
  return false;
}

bool within(const std::filesystem::path& p, const std::filesystem::path& root) {
  auto r = root.begin();
  auto q = p.begin();
  for (; r != root.end(); ++r, ++q) {
    if (r->empty()) continue;  // a trailing slash
    if (q == p.end() || *q != *r) return false;
  }
  return true;
}

void fill_space(StickInfo& info) {
  struct statvfs st {};
  if (::statvfs(info.root.c_str(), &st) == 0) {
    info.free_bytes = static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize;
    info.total_bytes = static_cast<std::uint64_t>(st.f_blocks) * st.f_frsize;
    if ((st.f_flag & ST_RDONLY) != 0) info.read_only = true;
    info.space_known = st.f_blocks > 0;
  } else {
    info.space_known = false;
  }
}

}  // namespace

std::vector<MountEntry> parse_mountinfo(std::string_view text) {
  // "36 35 98:0 /mnt1 /mnt2 rw,noatime master:1 - ext3 /dev/root rw,errors=continue"
  std::vector<MountEntry> out;
  std::istringstream in{std::string(text)};
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<std::string> f;
    for (std::string w; ls >> w;) f.push_back(w);
    const auto dash = std::find(f.begin(), f.end(), "-");
    if (f.size() < 10 || dash == f.end() || dash - f.begin() < 6 || f.end() - dash < 4) continue;
    MountEntry e;
    e.mount_point = unescape(f[4]);
    e.read_only = has_option(f[5], "ro") || has_option(*(dash + 3), "ro");
    e.fs_type = *(dash + 1);
    e.source = unescape(*(dash + 2));
    out.push_back(std::move(e));
  }
  return out;
}

std::optional<StickInfo> find_stick(const StickOptions& options) {
  const std::filesystem::path root = options.media_root.lexically_normal();
  if (options.folder) {
    std::error_code ec;
    if (!std::filesystem::is_directory(root, ec)) return std::nullopt;
    StickInfo info;
    info.root = root;
    info.fs_type = "folder";
    info.source = root.string();
    fill_space(info);
    if (::access(root.c_str(), W_OK) != 0) info.read_only = true;
    return info;
  }
  std::ifstream in(options.mountinfo);
  if (!in) {
    throw StorageError(options.mountinfo.string() + ": read mount table: " + std::strerror(errno));
  }
  std::stringstream text;
  text << in.rdbuf();
  std::vector<MountEntry> mounts = parse_mountinfo(text.str());
  // Mounts stack: the last one at a mount point is the visible one.
  std::vector<MountEntry> candidates;
  for (auto it = mounts.rbegin(); it != mounts.rend(); ++it) {
    if (!within(it->mount_point.lexically_normal(), root)) continue;
    const bool seen = std::any_of(candidates.begin(), candidates.end(), [&](const MountEntry& c) {
      return c.mount_point == it->mount_point;
    });
    // An autofs trigger is a mount point waiting for a stick, not a stick.
    if (!seen) candidates.push_back(*it);
  }
  candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                  [](const MountEntry& c) { return c.fs_type == "autofs"; }),
                   candidates.end());
  std::sort(candidates.begin(), candidates.end(), [](const MountEntry& a, const MountEntry& b) {
    if (a.read_only != b.read_only) return !a.read_only;
    return a.mount_point < b.mount_point;
  });
  if (candidates.empty()) return std::nullopt;
  StickInfo info;
  info.root = candidates.front().mount_point;
  info.fs_type = candidates.front().fs_type;
  info.source = candidates.front().source;
  info.read_only = candidates.front().read_only;
  fill_space(info);
  return info;
}

std::string eject_stick(const StickInfo& stick) {
  const int fd = ::open(stick.root.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    throw StorageError(stick.root.string() + ": eject: cannot open: " + std::strerror(errno));
  }
  const int rc = ::syncfs(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw StorageError(stick.root.string() + ": eject: sync: " + std::strerror(err));
  if (stick.fs_type == "folder")
    return "synced " + stick.root.string() + " (a folder: nothing to unmount)";
  if (::umount2(stick.root.c_str(), 0) == 0) {
    return "synced and unmounted " + stick.root.string();
  }
  const std::string refused = std::strerror(errno);
  // Under systemd boothd has no capabilities: it asks booth-eject.path, which watches this file,
  // to have root unmount the sticks (systemd/README.md).
  const std::filesystem::path request = "/run/booth/eject";
  std::error_code ec;
  if (std::filesystem::is_directory(request.parent_path(), ec)) {
    std::ofstream(request, std::ios::trunc) << stick.root.string() << "\n";
    return "synced " + stick.root.string() + "; asked booth-eject to unmount it (" + refused + ")";
  }
  return "synced " + stick.root.string() + "; unmount refused: " + refused;
}

}  // namespace booth::device

// SPDX-License-Identifier: Apache-2.0
#include "outputs.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <system_error>

namespace booth::firmware {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void refuse(const OutputFile& out, const std::string& why) {
  throw OutputError(out.flag + " " + out.path.string() + ": " + why);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Both paths name the same file: the same inode where both exist, else the same absolute path.
bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::equivalent(a, b, ec) && !ec) return true;
  const fs::path abs_a = fs::weakly_canonical(fs::absolute(a), ec);
  if (ec) return false;
  const fs::path abs_b = fs::weakly_canonical(fs::absolute(b), ec);
  return !ec && abs_a == abs_b;
}

void check_extension(const OutputFile& out) {
  if (out.extensions.empty()) return;
  const std::string ext = lower(out.path.extension().string());
  if (std::find(out.extensions.begin(), out.extensions.end(), ext) == out.extensions.end()) {
    refuse(out, (ext.empty() ? std::string("no extension") : "the extension '" + ext + "'") +
                    ": must be " + joined(out.extensions));
  }
}

void check_destination(const OutputFile& out) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(out.path, ec);
  if (!ec && st.type() != fs::file_type::not_found && st.type() != fs::file_type::regular) {
    refuse(out,
           "exists and is not a regular file (a folder, a device, a FIFO or a link): the "
           "booth replaces only files");
  }
  fs::path folder = fs::absolute(out.path).parent_path();
  if (!fs::is_directory(folder, ec))
    refuse(out, "its folder " + folder.string() + " does not exist");
  if (::access(folder.c_str(), W_OK) != 0) {
    refuse(out, "cannot write in its folder " + folder.string() + ": " + std::strerror(errno));
  }
}

// The absolute path with symbolic links and dot components resolved as far as it exists, without
// a trailing separator.
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) r = fs::absolute(p).lexically_normal();
  while (!r.has_filename() && r.has_relative_path()) r = r.parent_path();
  return r;
}

// `path` is `folder` or lies below it.
bool within(const fs::path& path, const fs::path& folder) {
  const fs::path p = resolved(path), f = resolved(folder);
  const auto [fi, pi] = std::mismatch(f.begin(), f.end(), p.begin(), p.end());
  return fi == f.end();
}

}  // namespace

void check_output_folder(const std::vector<fs::path>& inputs, const std::string& flag,
                         const fs::path& folder) {
  const OutputFile out{flag, folder, {}};
  if (folder.empty()) throw OutputError(flag + ": empty: name a folder");
  std::error_code ec;
  const fs::file_status link = fs::symlink_status(folder, ec);
  const fs::file_status st = fs::status(folder, ec);
  if (link.type() == fs::file_type::symlink && st.type() == fs::file_type::not_found) {
    refuse(out, "is a link to nothing");
  }
  if (st.type() != fs::file_type::not_found && st.type() != fs::file_type::directory) {
    refuse(out, "exists and is not a folder");
  }
  fs::path existing = fs::absolute(folder).lexically_normal();
  while (!fs::exists(existing, ec) && existing.has_relative_path()) {
    existing = existing.parent_path();
  }
  if (!fs::is_directory(existing, ec)) refuse(out, existing.string() + " is not a folder");
  if (::access(existing.c_str(), W_OK) != 0) {
    refuse(out, "cannot write in " + existing.string() + ": " + std::strerror(errno));
  }
  for (const fs::path& in : inputs) {
    if (!in.empty() && within(in, folder)) {
      refuse(out, "holds " + in.string() +
                      ", an input of the command: its files go into a folder of their own");
    }
  }
}

void check_outside(const fs::path& folder, const std::string& what, const std::string& why,
                   const std::vector<OutputFile>& outputs) {
  for (const OutputFile& out : outputs) {
    if (!out.path.empty() && within(out.path, folder)) {
      refuse(out, "lies inside " + what + " " + folder.string() + ", " + why);
    }
  }
}

std::vector<std::string> mesh_extensions() {
  return {".ply", ".obj"};
}

void check_outputs(const std::vector<fs::path>& inputs, const std::vector<OutputFile>& outputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const OutputFile& out = outputs[i];
    if (out.path.empty()) continue;
    check_destination(out);
    check_extension(out);
    for (const fs::path& in : inputs) {
      if (!in.empty() && same_file(in, out.path)) refuse(out, "is an input of the command");
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (!outputs[k].path.empty() && same_file(outputs[k].path, out.path)) {
        refuse(out, "is also " + outputs[k].flag);
      }
    }
  }
}

void warn_unkept(const char* tool, const std::filesystem::path& output,
                 const core::AttributedMesh& source, core::KeptAttributes kept) {
  if (!source.skin.empty() && !kept.skin) {
    spdlog::warn("{}: {} holds no skin weights: write a .ply to keep them", tool, output.string());
  }
  if (!source.colours.empty() && !kept.colours) {
    spdlog::warn("{}: {} holds no colours: write a .ply to keep them", tool, output.string());
  }
}

}  // namespace booth::firmware

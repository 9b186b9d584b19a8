// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for what the booth reads back from a stick's library (core/lod_library.hpp):
// the input is written as both "<library>/index.json" and "<set>/manifest.json" and read with
// read_index, read_manifest and read_manifest_levels. Each must either return values that keep
// its contract (valid set ids, a manifest's levels not empty, its files plain names with 64-digit
// hashes) or throw LodLibraryError naming the file; anything else (a crash, another exception such
// as one of nlohmann::json's own, a contract broken on success) is a finding.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "booth/core/lod_library.hpp"

namespace {

namespace fs = std::filesystem;
using booth::core::LodLibraryError;

void write(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

void expect_names(const LodLibraryError& e, const fs::path& file) {
  if (std::string_view(e.what()).substr(0, file.native().size()) != file.native()) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fs::path dir = [] {
    fs::path d = "/dev/shm/fuzz-lod-index-" + std::to_string(::getpid());
    fs::create_directories(d);
    return d;
  }();
  // Removed at exit (a static's destructor), so that runs leave nothing in /dev/shm.
  static const struct Cleanup {
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup;
  write(dir / "index.json", data, size);
  write(dir / "manifest.json", data, size);
  try {
    const auto index = booth::core::read_index(dir);
    for (const auto& e : index.sets) {
      if (!booth::core::valid_set_id(e.set_id)) std::abort();
    }
  } catch (const LodLibraryError& e) {
    expect_names(e, dir / "index.json");
  }
  try {
    const auto m = booth::core::read_manifest(dir);
    if (!booth::core::valid_set_id(m.set_id) || m.faces.empty()) std::abort();
    for (const auto& f : m.files) {
      if (f.path.empty() || f.path.find('/') != std::string::npos || f.sha256.size() != 64) {
        std::abort();
      }
    }
  } catch (const LodLibraryError& e) {
    expect_names(e, dir / "manifest.json");
  }
  try {
    const auto levels = booth::core::read_manifest_levels(dir);
    if (levels.empty()) std::abort();
    for (const auto& l : levels) {
      if (l.glb.empty() || l.glb.find('/') != std::string::npos) std::abort();
    }
  } catch (const LodLibraryError& e) {
    expect_names(e, dir / "manifest.json");
  }
  return 0;
}

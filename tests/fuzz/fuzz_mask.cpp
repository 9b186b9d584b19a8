// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the mask file parser: any input must either parse into regions that keep
// the contract of mask_file.hpp or throw config::ConfigError naming the source; anything else (a
// crash, another exception, a contract broken on success) is a finding.
// Built and run by firmware/scripts/fuzz (tests/fuzz/README.md); its corpus and crash inputs
// are replayed in every build by the ctest fuzz.fuzz_mask.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <string_view>

#include "booth/config/mask_file.hpp"

namespace {

bool finite3(const std::array<double, 3>& v, bool positive) {
  for (double x : v) {
    if (!std::isfinite(x) || (positive && !(x > 0.0))) return false;
  }
  return true;
}

void check_contract(const booth::config::MaskFile& mask) {
  std::set<std::string> names;
  for (const auto& r : mask.regions) {
    if (r.name.empty() || !names.insert(r.name).second) std::abort();
    if (!std::isfinite(r.a) || r.a < 0.0) std::abort();
    switch (r.shape) {
      case booth::config::RegionShape::kSphere:
        if (!finite3(r.center, false) || !std::isfinite(r.radius) || !(r.radius > 0.0)) {
          std::abort();
        }
        break;
      case booth::config::RegionShape::kEllipsoid:
        if (!finite3(r.center, false) || !finite3(r.radii, true)) std::abort();
        break;
      case booth::config::RegionShape::kVertices:
        if (r.vertices.empty()) std::abort();
        break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    check_contract(booth::config::parse_mask(text, "fuzz.toml"));
  } catch (const booth::config::ConfigError& e) {
    // Every message starts with the source name: "fuzz.toml:<line>:<column>: ...".
    if (std::string_view(e.what()).substr(0, 10) != "fuzz.toml:") std::abort();
  }
  return 0;
}

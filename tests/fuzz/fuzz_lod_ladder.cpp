// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the LOD ladder parser: any input must either parse into a ladder that keeps
// the contract of lod_ladder.hpp or throw config::ConfigError naming the source; anything else (a
// crash, another exception, a contract broken on success) is a finding.
// Built and run by firmware/scripts/fuzz (tests/fuzz/README.md); its corpus and crash inputs
// are replayed in every build by the ctest fuzz.fuzz_lod_ladder.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <string_view>

#include "booth/config/lod_ladder.hpp"

namespace {

void check_contract(const booth::config::LodLadder& l) {
  if (!(l.vertical_fov_deg > 0.0 && l.vertical_fov_deg < 180.0)) std::abort();
  if (!std::isfinite(l.avatar_height_m) || !(l.avatar_height_m > 0.0)) std::abort();
  if (l.levels.empty() || l.levels.size() > booth::config::kMaxLadderLevels) std::abort();
  std::set<std::string> names;
  for (std::size_t i = 0; i < l.levels.size(); ++i) {
    const auto& v = l.levels[i];
    if (v.name.empty() || !names.insert(v.name).second) std::abort();
    if (!std::isfinite(v.switch_distance_m)) std::abort();
    if (v.a && !(std::isfinite(*v.a) && *v.a >= 0.0)) std::abort();
    if (v.faces && *v.faces < booth::config::kMinLevelFaces) std::abort();
    if (i == 0) {
      if (v.switch_distance_m != 0.0) std::abort();
      continue;
    }
    const auto& before = l.levels[i - 1];
    if (!v.faces || !(v.switch_distance_m > before.switch_distance_m)) std::abort();
    if (before.faces && !(*v.faces < *before.faces)) std::abort();
    const double c = booth::config::screen_coverage(l, v.switch_distance_m);
    if (!(c > 0.0 && c <= 1.0)) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    check_contract(booth::config::parse_lod_ladder(text, "fuzz.toml", "/nonexistent"));
  } catch (const booth::config::ConfigError& e) {
    // Every message starts with the source name: "fuzz.toml:<line>:<column>: ...".
    if (std::string_view(e.what()).substr(0, 10) != "fuzz.toml:") std::abort();
  }
  return 0;
}

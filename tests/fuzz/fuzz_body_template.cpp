// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the body template parser: any input must either parse into a template that
// keeps the contract of body_template.hpp (and reads back the same through its own formatter) or
// throw config::ConfigError naming the source; anything else (a crash, another exception, a
// contract broken on success) is a finding.
// Built and run by firmware/scripts/fuzz (tests/fuzz/README.md); its corpus and crash inputs
// are replayed in every build by the ctest fuzz.fuzz_body_template.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "booth/config/body_template.hpp"

namespace {

using booth::config::BodyTemplate;

bool finite3(const std::array<double, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

void check_contract(const BodyTemplate& t) {
  if (t.name.empty() || t.licence.empty() || t.mesh.empty()) std::abort();
  if (t.up.index == t.front.index) std::abort();
  if (!finite3(t.neck.center) || !finite3(t.neck.normal)) std::abort();
  const auto& n = t.neck.normal;
  if (std::abs(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) - 1.0) > 1e-12) std::abort();
  if (!(t.neck.radius > 0.0) || !std::isfinite(t.neck.radius)) std::abort();
  if (!(t.head_scale.min > 0.0 && t.head_scale.min <= t.head_scale.max)) std::abort();
  // What the formatter writes parses back to the same values.
  const BodyTemplate back =
      booth::config::parse_body_template(booth::config::format_body_template(t), "again", "/");
  if (back.name != t.name || back.licence != t.licence || back.mesh != t.mesh ||
      back.units != t.units || !(back.up == t.up) || !(back.front == t.front) ||
      back.neck.center != t.neck.center || back.neck.radius != t.neck.radius ||
      back.head_scale.min != t.head_scale.min || back.head_scale.max != t.head_scale.max) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    check_contract(booth::config::parse_body_template(text, "fuzz.toml", "/tpl"));
  } catch (const booth::config::ConfigError& e) {
    // Every message starts with the source name: "fuzz.toml:<line>:<column>: ...".
    if (std::string_view(e.what()).substr(0, 10) != "fuzz.toml:") std::abort();
  }
  return 0;
}

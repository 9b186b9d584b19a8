// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the booth's settings file (config/booth_config.hpp): any input applied over
// the code defaults must either give settings that to_toml writes out and apply_booth_config_text
// reads back to the same values, and that check_booth_config accepts or refuses with ConfigError,
// or throw ConfigError naming the source; anything else (a crash, another exception, a round trip
// that changes a value) is a finding. The defaults' presets are the source tree's config/ folder
// (BOOTH_FUZZ_CONFIG_DIR), so that the cross-key checks get as far as the preset files.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "booth/config/booth_config.hpp"
#include "booth/config/config_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace booth::config;
  static const BoothConfig defaults = default_booth_config(BOOTH_FUZZ_CONFIG_DIR);
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  BoothConfig config = defaults;
  try {
    apply_booth_config_text(config, text, "fuzz.toml", BOOTH_FUZZ_CONFIG_DIR);
  } catch (const ConfigError& e) {
    // Every message starts with the source name: "fuzz.toml:<line>:<column>: ...".
    if (std::string_view(e.what()).substr(0, 10) != "fuzz.toml:") std::abort();
    return 0;
  }
  BoothConfig back = defaults;
  apply_booth_config_text(back, to_toml(config), "again.toml", "/elsewhere");
  if (!(back == config)) std::abort();
  try {
    check_booth_config(config);
  } catch (const ConfigError&) {
  }
  return 0;
}

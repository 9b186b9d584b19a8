// SPDX-License-Identifier: Apache-2.0
#pragma once
// Where boothd and `booth` find their settings: the code's defaults (with the presets in the data
// folder), then the config file, then --set overrides, checked as a whole before any device is
// opened (config/include/booth/config/booth_config.hpp).

#include <filesystem>
#include <string>
#include <vector>

#include "booth/config/booth_config.hpp"

namespace booth::firmware {

// The folder holding masks/, bodies/ and ladders/: <prefix>/share/booth beside an installed
// binary, else the source tree's config/ (a build-tree binary).
[[nodiscard]] std::filesystem::path data_dir();

// The default config file: /etc/booth/booth.toml when it exists, else none (code defaults).
[[nodiscard]] std::filesystem::path default_config_file();

// Defaults, then `file` (when not empty), then each of `overrides`, then check_booth_config, then
// the presets it names (ladder, mask preset, body template) parsed. Throws config::ConfigError
// naming the file, the key and the reason.
[[nodiscard]] config::BoothConfig load_settings(const std::filesystem::path& file,
                                                const std::vector<std::string>& overrides);

}  // namespace booth::firmware

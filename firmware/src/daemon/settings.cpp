// SPDX-License-Identifier: Apache-2.0
#include "settings.hpp"

#include <unistd.h>

#include "booth/config/body_template.hpp"
#include "booth/config/lod_ladder.hpp"
#include "booth/config/mask_file.hpp"

#include <array>
#include <system_error>

namespace booth::firmware {

std::filesystem::path data_dir() {
  std::array<char, 4096> buf{};
  const ssize_t n = ::readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n > 0) {
    const std::filesystem::path exe(std::string(buf.data(), static_cast<std::size_t>(n)));
    const std::filesystem::path installed = exe.parent_path().parent_path() / "share" / "booth";
    std::error_code ec;
    if (std::filesystem::is_directory(installed / "ladders", ec)) return installed;
  }
  return BOOTH_SOURCE_CONFIG_DIR;
}

std::filesystem::path default_config_file() {
  const std::filesystem::path etc = "/etc/booth/booth.toml";
  std::error_code ec;
  return std::filesystem::is_regular_file(etc, ec) ? etc : std::filesystem::path{};
}

config::BoothConfig load_settings(const std::filesystem::path& file,
                                  const std::vector<std::string>& overrides) {
  const std::filesystem::path data = data_dir();
  config::BoothConfig c = config::default_booth_config(data);
  if (!file.empty()) config::apply_booth_config_file(c, file);
  // A path given on the command line means what the shell would: relative to the current folder.
  for (const std::string& o : overrides) {
    config::apply_booth_override(c, o, std::filesystem::current_path());
  }
  config::check_booth_config(c);
  // The presets are parsed now too (check_booth_config sees only that they exist): a damaged
  // ladder, mask preset or body template is refused before any device is opened, not after a scan.
  auto preset = [](const char* key, const std::filesystem::path& path, auto load) {
    try {
      (void)load(path);
    } catch (const config::ConfigError& e) {
      throw config::ConfigError(std::string(key) + " = \"" + path.string() + "\": " + e.what());
    }
  };
  preset("pipeline.ladder", c.pipeline.ladder, config::load_lod_ladder);
  preset("pipeline.mask_preset", c.pipeline.mask_preset, config::load_mask_file);
  preset("pipeline.body_template", c.pipeline.body_template, config::load_body_template);
  if (c.pipeline.require_rig && !config::load_body_template(c.pipeline.body_template).rig) {
    throw config::ConfigError("pipeline.require_rig = true: the body template \"" +
                              c.pipeline.body_template.string() +
                              "\" has no [rig] (the rigged ones: pipeline.body = \"female\" or "
                              "\"male\")");
  }
  return c;
}

}  // namespace booth::firmware

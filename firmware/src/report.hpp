// SPDX-License-Identifier: Apache-2.0
#pragma once
// Helpers the subcommands share for their reports.

#include <filesystem>
#include <nlohmann/json.hpp>

namespace booth::firmware {

// Peak resident memory of this process so far, in MiB (getrusage's ru_maxrss).
[[nodiscard]] double peak_rss_mb();

// Writes `report` as indented JSON to "<path>.tmp", then renames it over path. Throws
// std::runtime_error naming the path and the reason.
void write_json_report(const std::filesystem::path& path, const nlohmann::json& report);

}  // namespace booth::firmware

// SPDX-License-Identifier: Apache-2.0
#pragma once
// Command-line forms of vectors and planes that the subcommands share.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "booth/core/cut.hpp"
#include "booth/core/mesh.hpp"

namespace booth::firmware {

// "x,y,z": three finite numbers, nothing else; nullopt otherwise.
[[nodiscard]] std::optional<core::Vec3d> parse_vec3(const std::string& text);

// "point:x,y,z normal:x,y,z" (either order, separated by spaces). Throws CLI::ValidationError
// for `option` naming the text and what is wrong (the form, a number, a zero normal).
[[nodiscard]] core::Plane parse_plane(const std::string& option, const std::string& text);

// "(x, y, z)" with 6 significant digits, for messages; [x, y, z] for reports.
[[nodiscard]] std::string vec_text(const core::Vec3d& v);
[[nodiscard]] nlohmann::json vec_json(const core::Vec3d& v);

}  // namespace booth::firmware

// SPDX-License-Identifier: Apache-2.0
#include "vector_options.hpp"

#include <spdlog/fmt/fmt.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <exception>
#include <sstream>

namespace booth::firmware {

std::optional<core::Vec3d> parse_vec3(const std::string& text) {
  std::array<double, 3> v{};
  std::size_t at = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t comma = text.find(',', at);
    if ((i < 2) == (comma == std::string::npos)) return std::nullopt;
    const std::string part = text.substr(at, comma == std::string::npos ? comma : comma - at);
    std::size_t used = 0;
    try {
      v[i] = std::stod(part, &used);
    } catch (const std::exception&) {
      return std::nullopt;
    }
    if (used != part.size() || !std::isfinite(v[i])) return std::nullopt;
    at = comma + 1;
  }
  return core::Vec3d(v[0], v[1], v[2]);
}

core::Plane parse_plane(const std::string& option, const std::string& text) {
  std::istringstream in(text);
  std::string word;
  std::optional<core::Vec3d> point;
  std::optional<core::Vec3d> normal;
  const std::string form = "expected \"point:x,y,z normal:x,y,z\"";
  while (in >> word) {
    const std::size_t colon = word.find(':');
    const std::string key = word.substr(0, colon);
    if (colon == std::string::npos || (key != "point" && key != "normal")) {
      throw CLI::ValidationError(option, "\"" + text + "\": " + form + ", got \"" + word + "\"");
    }
    const std::optional<core::Vec3d> v = parse_vec3(word.substr(colon + 1));
    if (!v) {
      throw CLI::ValidationError(option, "\"" + text + "\": " + key +
                                             " needs 3 finite numbers x,y,z, got \"" +
                                             word.substr(colon + 1) + "\"");
    }
    (key == "point" ? point : normal) = v;
  }
  if (!point || !normal) throw CLI::ValidationError(option, "\"" + text + "\": " + form);
  if (normal->norm() == 0.0) {
    throw CLI::ValidationError(option, "\"" + text + "\": the normal must not be 0");
  }
  return core::Plane{*point, *normal};
}

std::string vec_text(const core::Vec3d& v) {
  return fmt::format("({:.6g}, {:.6g}, {:.6g})", v.x(), v.y(), v.z());
}

nlohmann::json vec_json(const core::Vec3d& v) {
  return {v.x(), v.y(), v.z()};
}

}  // namespace booth::firmware

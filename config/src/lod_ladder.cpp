// SPDX-License-Identifier: Apache-2.0
#include "booth/config/lod_ladder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <system_error>

#include <toml++/toml.h>

#include "toml_check.hpp"

namespace booth::config {
namespace {

using detail::echo;
using detail::echo_float;

constexpr std::string_view kTopKeys =
    "name, vertical_fov_deg, avatar_height_m, mask, switch_ssim, switch_view_height_px, level";
constexpr std::string_view kLevelKeys = "name, faces, switch_distance_m, a";

class Validator : detail::TomlChecker {
 public:
  Validator(std::string_view source_name, std::filesystem::path base_dir)
      : TomlChecker(source_name), base_dir_(std::move(base_dir)) {}

  LodLadder ladder(const toml::table& root) const {
    if (const toml::key* key = first_key(root, [](const toml::key& k) {
          return k != "name" && k != "vertical_fov_deg" && k != "avatar_height_m" && k != "mask" &&
                 k != "switch_ssim" && k != "switch_view_height_px" && k != "level";
        })) {
      fail(key->source(), std::string(key->str()), echo(*root.get(key->str())),
           "unknown key (accepted: " + std::string(kTopKeys) + ")");
    }
    LodLadder out;
    if (const toml::node* name = root.get("name")) out.name = string(*name, "name", true);
    if (const toml::node* fov = root.get("vertical_fov_deg")) {
      out.vertical_fov_deg = number(*fov, "vertical_fov_deg");
      if (out.vertical_fov_deg <= 0.0 || out.vertical_fov_deg >= 180.0) {
        fail(*fov, "vertical_fov_deg", "must be greater than 0 and less than 180 (degrees)");
      }
    }
    if (const toml::node* h = root.get("avatar_height_m")) {
      out.avatar_height_m = positive(*h, "avatar_height_m");
    }
    if (const toml::node* mask = root.get("mask")) out.mask = mask_path(*mask);
    switch_check(root, out);

    const toml::node* levels = root.get("level");
    if (levels == nullptr) {
      missing(root, "level", "a ladder needs at least one [[level]] table");
    }
    const toml::array* arr = levels->as_array();
    if (arr == nullptr || !arr->is_array_of_tables()) {
      fail(*levels, "level", "must be an array of tables: write [[level]]");
    }
    if (arr->empty()) fail(*levels, "level", "a ladder needs at least one [[level]] table");
    if (arr->size() > kMaxLadderLevels) {
      fail(*levels, "level",
           "has " + std::to_string(arr->size()) + " levels, at most " +
               std::to_string(kMaxLadderLevels) + " are allowed");
    }
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::table& tbl = *arr->get(i)->as_table();
      out.levels.push_back(level(tbl, i, out.levels));
    }
    return out;
  }

 private:
  // The level-switch check's keys: an SSIM in (0, 1] and a view of 16 to 8192 pixels high.
  void switch_check(const toml::table& root, LodLadder& out) const {
    if (const toml::node* ssim = root.get("switch_ssim")) {
      const double v = number(*ssim, "switch_ssim");
      if (!(v > 0.0 && v <= 1.0))
        fail(*ssim, "switch_ssim", "must be greater than 0 and at most 1");
      out.switch_ssim = v;
    }
    if (const toml::node* h = root.get("switch_view_height_px")) {
      const double v = number(*h, "switch_view_height_px");
      if (!(v >= 16.0 && v <= 8192.0) || v != std::floor(v)) {
        fail(*h, "switch_view_height_px", "must be a whole number of pixels from 16 to 8192");
      }
      out.switch_view_height_px = static_cast<int>(v);
    }
  }

  LodLadderLevel level(const toml::table& tbl, std::size_t i,
                       const std::vector<LodLadderLevel>& before) const {
    const std::string path = "level[" + std::to_string(i) + "]";
    if (const toml::key* key = first_key(tbl, [](const toml::key& k) {
          return k != "name" && k != "faces" && k != "switch_distance_m" && k != "a";
        })) {
      fail(key->source(), path + "." + std::string(key->str()), echo(*tbl.get(key->str())),
           "unknown key (accepted: " + std::string(kLevelKeys) + ")");
    }
    LodLadderLevel l;

    const toml::node* name = tbl.get("name");
    if (name == nullptr) missing(tbl, path + ".name", "every level needs a name");
    l.name = string(*name, path + ".name", false);
    for (std::size_t j = 0; j < before.size(); ++j) {
      if (before[j].name == l.name) {
        fail(*name, path + ".name",
             "duplicate name: level[" + std::to_string(j) + "] has it already");
      }
    }

    const toml::node* faces = tbl.get("faces");
    if (faces == nullptr) {
      missing(tbl, path + ".faces", "every level needs a face count (an integer, or \"full\")");
    }
    if (const auto* s = faces->as_string()) {
      if (s->get() != "full") fail(*faces, path + ".faces", "must be an integer or \"full\"");
      if (i > 0) {
        fail(*faces, path + ".faces",
             "only level[0] may be \"full\": each level must have fewer faces than the one "
             "before");
      }
    } else if (const auto* n = faces->as_integer()) {
      if (n->get() < static_cast<std::int64_t>(kMinLevelFaces)) {
        fail(*faces, path + ".faces", "must be at least " + std::to_string(kMinLevelFaces));
      }
      if (n->get() > std::numeric_limits<std::uint32_t>::max()) {
        fail(*faces, path + ".faces", "must be less than 2^32");
      }
      l.faces = static_cast<std::size_t>(n->get());
      if (i > 0 && before.back().faces && *l.faces >= *before.back().faces) {
        fail(*faces, path + ".faces",
             "must be less than level[" + std::to_string(i - 1) + "].faces (" +
                 std::to_string(*before.back().faces) + ")");
      }
    } else {
      fail(*faces, path + ".faces", "must be an integer or \"full\"");
    }

    const toml::node* dist = tbl.get("switch_distance_m");
    if (dist == nullptr) {
      missing(tbl, path + ".switch_distance_m",
              "every level needs the viewing distance it is shown from, in metres");
    }
    l.switch_distance_m = number(*dist, path + ".switch_distance_m");
    if (i == 0 && l.switch_distance_m != 0.0) {
      fail(*dist, path + ".switch_distance_m",
           "must be 0: the finest level is shown from the camera on");
    }
    if (i > 0 && l.switch_distance_m <= before.back().switch_distance_m) {
      fail(*dist, path + ".switch_distance_m",
           "must be greater than level[" + std::to_string(i - 1) + "].switch_distance_m (" +
               echo_float(before.back().switch_distance_m) + ")");
    }

    if (const toml::node* a = tbl.get("a")) {
      l.a = number(*a, path + ".a");
      if (*l.a < 0.0) fail(*a, path + ".a", "must be at least 0");
    }
    return l;
  }

  std::string string(const toml::node& node, const std::string& key, bool may_be_empty) const {
    const auto* s = node.as_string();
    if (s == nullptr) fail(node, key, "must be a string");
    if (!may_be_empty && s->get().empty()) fail(node, key, "must not be empty");
    return s->get();
  }

  std::filesystem::path mask_path(const toml::node& node) const {
    const std::string text = string(node, "mask", false);
    std::filesystem::path p = (base_dir_ / text).lexically_normal();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(p, ec)) {
      fail(node, "mask", "no such file (looked for " + p.string() + ")");
    }
    return p;
  }

  std::filesystem::path base_dir_;
};

}  // namespace

double screen_coverage(const LodLadder& ladder, double distance_m) {
  const double half_fov = ladder.vertical_fov_deg * std::numbers::pi / 360.0;
  const double visible = 2.0 * distance_m * std::tan(half_fov);
  if (visible <= ladder.avatar_height_m) return 1.0;
  return ladder.avatar_height_m / visible;
}

LodLadder default_ladder() {
  LodLadder l;
  l.name = "paper";
  l.levels = {
      {.name = "fine", .faces = 43000, .switch_distance_m = 0.0, .a = std::nullopt},
      {.name = "medium", .faces = 3200, .switch_distance_m = 40.0, .a = 1.0},
      {.name = "rough", .faces = 1000, .switch_distance_m = 100.0, .a = 0.0},
  };
  return l;
}

LodLadder parse_lod_ladder(std::string_view text, std::string_view source_name,
                           const std::filesystem::path& base_dir) {
  return Validator(source_name, base_dir).ladder(detail::parse_toml(text, source_name));
}

LodLadder load_lod_ladder(const std::filesystem::path& path) {
  return parse_lod_ladder(detail::read_config_file(path, "ladder file"), path.string(),
                          path.parent_path());
}

}  // namespace booth::config

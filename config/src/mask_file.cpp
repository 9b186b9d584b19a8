// SPDX-License-Identifier: Apache-2.0
#include "booth/config/mask_file.hpp"

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include <toml++/toml.h>

#include "toml_check.hpp"

namespace booth::config {
namespace {

using detail::echo;
using detail::echo_float;

constexpr std::string_view kShapeNames = R"("sphere", "ellipsoid", "vertices")";
constexpr std::string_view kAllRegionKeys = "name, shape, a, center, radius, radii, vertices";

class Validator : detail::TomlChecker {
 public:
  explicit Validator(std::string_view source_name) : TomlChecker(source_name) {}

  MaskFile mask(const toml::table& root) const {
    if (const toml::key* key =
            first_key(root, [](const toml::key& k) { return k != "region" && k != "frame"; })) {
      fail(key->source(), std::string(key->str()), echo(*root.get(key->str())),
           "unknown key (a mask file holds only frame and [[region]] tables)");
    }
    MaskFile mask;
    if (const toml::node* frame = root.get("frame")) {
      const std::optional<std::string_view> v = frame->value<std::string_view>();
      if (v == "mesh") {
        mask.frame = MaskFrame::kMesh;
      } else if (v == "head") {
        mask.frame = MaskFrame::kHead;
      } else {
        fail(*frame, "frame", R"(must be "mesh" or "head")");
      }
    }
    const toml::node* regions = root.get("region");
    if (regions == nullptr) return mask;  // an empty mask is valid: nothing is preserved
    const toml::array* arr = regions->as_array();
    if (arr == nullptr) fail(*regions, "region", "must be an array of tables: write [[region]]");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string path = "region[" + std::to_string(i) + "]";
      const toml::node& node = *arr->get(i);
      const toml::table* tbl = node.as_table();
      if (tbl == nullptr) fail(node, path, "must be a table");
      MaskRegion r = region(*tbl, path);
      if (mask.frame == MaskFrame::kHead && r.shape == RegionShape::kVertices) {
        fail(*tbl->get("shape"), path + ".shape",
             "a preset in head coordinates (frame = \"head\") cannot list mesh vertices");
      }
      for (std::size_t j = 0; j < mask.regions.size(); ++j) {
        if (mask.regions[j].name == r.name) {
          const toml::node& name = *tbl->get("name");
          fail(name, path + ".name",
               "duplicate name: region[" + std::to_string(j) + "] has it already");
        }
      }
      mask.regions.push_back(std::move(r));
    }
    return mask;
  }

 private:
  MaskRegion region(const toml::table& tbl, const std::string& path) const {
    reject_unknown_keys(tbl, path);
    MaskRegion r;

    const toml::node* name = tbl.get("name");
    if (name == nullptr) missing(tbl, path + ".name", "every region needs a name");
    if (!name->is_string()) fail(*name, path + ".name", "must be a string");
    r.name = name->as_string()->get();
    if (r.name.empty()) fail(*name, path + ".name", "must not be empty");

    const toml::node* shape = tbl.get("shape");
    if (shape == nullptr) {
      missing(tbl, path + ".shape", "must be one of " + std::string(kShapeNames));
    }
    const std::optional<std::string_view> shape_name = shape->value<std::string_view>();
    if (shape_name == "sphere") {
      r.shape = RegionShape::kSphere;
    } else if (shape_name == "ellipsoid") {
      r.shape = RegionShape::kEllipsoid;
    } else if (shape_name == "vertices") {
      r.shape = RegionShape::kVertices;
    } else {
      fail(*shape, path + ".shape", "must be one of " + std::string(kShapeNames));
    }
    const std::string shape_label = "shape \"" + std::string(*shape_name) + "\"";
    reject_keys_of_other_shapes(tbl, path, r.shape, shape_label);

    // `a` is optional: absent, it keeps MaskRegion's default 4.0, the value the bundled masks use
    // (the paper fixes no value; a large a keeps a region intact, a small one lets it simplify).
    if (const toml::node* a = tbl.get("a")) {
      r.a = number(*a, path + ".a");
      if (r.a < 0.0) fail(*a, path + ".a", "must be at least 0");
    }

    switch (r.shape) {
      case RegionShape::kSphere:
        r.center = vec3(require(tbl, "center", path, shape_label), path + ".center", false);
        r.radius = positive(require(tbl, "radius", path, shape_label), path + ".radius");
        break;
      case RegionShape::kEllipsoid:
        r.center = vec3(require(tbl, "center", path, shape_label), path + ".center", false);
        r.radii = vec3(require(tbl, "radii", path, shape_label), path + ".radii", true);
        break;
      case RegionShape::kVertices:
        r.vertices = indices(require(tbl, "vertices", path, shape_label), path + ".vertices");
        break;
    }
    return r;
  }

  void reject_unknown_keys(const toml::table& tbl, const std::string& path) const {
    const toml::key* first = first_key(tbl, [](const toml::key& k) {
      return k != "name" && k != "shape" && k != "a" && k != "center" && k != "radius" &&
             k != "radii" && k != "vertices";
    });
    if (first != nullptr) {
      fail(first->source(), path + "." + std::string(first->str()), echo(*tbl.get(first->str())),
           "unknown key (accepted: " + std::string(kAllRegionKeys) + ")");
    }
  }

  void reject_keys_of_other_shapes(const toml::table& tbl, const std::string& path,
                                   RegionShape shape, const std::string& shape_label) const {
    std::string_view own;
    switch (shape) {
      case RegionShape::kSphere:
        own = "name, shape, a, center, radius";
        break;
      case RegionShape::kEllipsoid:
        own = "name, shape, a, center, radii";
        break;
      case RegionShape::kVertices:
        own = "name, shape, a, vertices";
        break;
    }
    const toml::key* first = first_key(tbl, [shape](const toml::key& k) {
      return (k == "center" && shape == RegionShape::kVertices) ||
             (k == "radius" && shape != RegionShape::kSphere) ||
             (k == "radii" && shape != RegionShape::kEllipsoid) ||
             (k == "vertices" && shape != RegionShape::kVertices);
    });
    if (first != nullptr) {
      fail(first->source(), path + "." + std::string(first->str()), echo(*tbl.get(first->str())),
           "does not apply to " + shape_label + " (its keys: " + std::string(own) + ")");
    }
  }

  const toml::node& require(const toml::table& tbl, std::string_view key, const std::string& path,
                            const std::string& shape_label) const {
    const toml::node* node = tbl.get(key);
    if (node == nullptr) missing(tbl, path + "." + std::string(key), "required for " + shape_label);
    return *node;
  }

  std::vector<std::uint32_t> indices(const toml::node& node, const std::string& key) const {
    const toml::array* arr = node.as_array();
    if (arr == nullptr) fail(node, key, "must be an array of vertex indices");
    if (arr->empty()) fail(node, key, "must not be empty");
    std::vector<std::uint32_t> out;
    out.reserve(arr->size());
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::node& el = *arr->get(i);
      const std::string element = key + "[" + std::to_string(i) + "]";
      const auto* v = el.as_integer();
      if (v == nullptr) fail(el, element, "must be an integer vertex index");
      if (v->get() < 0) fail(el, element, "must not be negative");
      if (v->get() > std::numeric_limits<std::uint32_t>::max()) {
        fail(el, element, "must be less than 2^32");
      }
      out.push_back(static_cast<std::uint32_t>(v->get()));
    }
    return out;
  }
};

// config/masks/presets/default-face.toml, verbatim.
constexpr std::string_view kDefaultFacePreset = R"toml(
# The booth's default feature masks: nose, eyes, mouth and ears, preserved with the paper's
# Algorithm 1 constant a = 4.0 (ears 2.0: their shape matters less than the face's).
#
# frame = "head": head-normalised coordinates (core/head_frame.hpp): origin on the face's
# symmetry plane at the chin's height and the nose tip's depth; x to the person's left (the
# viewer's right), y up, z forward (so z < 0 behind the nose tip); one unit = the head's
# chin-to-crown height. `booth masks HEAD OUT.toml` places them on a head's vertices.
#
# Where the numbers come from: the face regions are config/masks/igea-face.toml's (drawn by hand on
# the bundled head scan) measured in this frame on that scan as booth synth places it (the
# bounding box of each region's vertices in head coordinates: nose x -0.09..0.11, y 0.21..0.47,
# z -0.12..0; eyes x +-(0.03..0.24), y 0.34..0.52, z -0.20..-0.02; mouth x -0.14..0.15,
# y 0.08..0.25, z -0.16..-0.04), made left-right symmetric and rounded; depth radii have a margin
# for other faces. The ears (igea-face.toml has none) are from adult proportions: centred on the
# head's sides (half its width, 0.33-0.37 of the height), level with the eyes to the nose's base,
# about half a head height behind the nose tip, 0.25-0.3 of the height tall.
# tests/unit/test_head_frame.cpp checks how much of igea-face.toml's vertices this covers.
frame = "head"

[[region]]
name = "nose"
shape = "ellipsoid"
center = [0.0, 0.34, -0.06]
radii = [0.1, 0.135, 0.09]
a = 4.0

[[region]]
name = "right_eye"
shape = "ellipsoid"
center = [-0.135, 0.43, -0.11]
radii = [0.11, 0.095, 0.11]
a = 4.0

[[region]]
name = "left_eye"
shape = "ellipsoid"
center = [0.135, 0.43, -0.11]
radii = [0.11, 0.095, 0.11]
a = 4.0

[[region]]
name = "mouth"
shape = "ellipsoid"
center = [0.0, 0.17, -0.1]
radii = [0.15, 0.09, 0.09]
a = 4.0

[[region]]
name = "right_ear"
shape = "ellipsoid"
center = [-0.36, 0.4, -0.5]
radii = [0.1, 0.15, 0.12]
a = 2.0

[[region]]
name = "left_ear"
shape = "ellipsoid"
center = [0.36, 0.4, -0.5]
radii = [0.1, 0.15, 0.12]
a = 2.0
)toml";

}  // namespace

MaskFile default_face_preset() {
  return parse_mask(kDefaultFacePreset, "default-face.toml (built in)");
}

MaskFile parse_mask(std::string_view text, std::string_view source_name) {
  return Validator(source_name).mask(detail::parse_toml(text, source_name));
}

MaskFile load_mask_file(const std::filesystem::path& path) {
  return parse_mask(detail::read_config_file(path, "mask file"), path.string());
}

std::string format_mask(const MaskFile& mask, std::string_view header) {
  std::string out;
  std::size_t begin = 0;
  while (begin < header.size()) {
    std::size_t end = header.find('\n', begin);
    if (end == std::string_view::npos) end = header.size();
    const std::string_view line = header.substr(begin, end - begin);
    out += line.empty() ? "#\n" : "# " + std::string(line) + "\n";
    begin = end + 1;
  }
  if (!out.empty()) out += "\n";
  if (mask.frame == MaskFrame::kHead) out += "frame = \"head\"\n\n";
  auto vec = [](const std::array<double, 3>& v) {
    std::string text(1, '[');
    for (std::size_t i = 0; i < 3; ++i) {
      if (i > 0) text.append(", ");
      text.append(echo_float(v[i]));
    }
    text.push_back(']');
    return text;
  };
  for (const MaskRegion& r : mask.regions) {
    out += "[[region]]\nname = " + detail::echo_string(r.name) + "\n";
    switch (r.shape) {
      case RegionShape::kSphere:
        out += "shape = \"sphere\"\ncenter = " + vec(r.center) +
               "\nradius = " + echo_float(r.radius) + "\n";
        break;
      case RegionShape::kEllipsoid:
        out +=
            "shape = \"ellipsoid\"\ncenter = " + vec(r.center) + "\nradii = " + vec(r.radii) + "\n";
        break;
      case RegionShape::kVertices:
        out += "shape = \"vertices\"\nvertices = [";
        for (std::size_t i = 0; i < r.vertices.size(); ++i) {
          if (i > 0) out += ",";
          out += i % 16 == 0 ? "\n  " : " ";
          out += std::to_string(r.vertices[i]);
        }
        out += ",\n]\n";
        break;
    }
    out += "a = " + echo_float(r.a) + "\n\n";
  }
  return out;
}

}  // namespace booth::config

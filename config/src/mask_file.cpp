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

constexpr std::string_view kShapeNames = R"("sphere", "ellipsoid", "vertices")";
constexpr std::string_view kAllRegionKeys = "name, shape, a, center, radius, radii, vertices";

class Validator : detail::TomlChecker {
 public:
  explicit Validator(std::string_view source_name) : TomlChecker(source_name) {}

  MaskFile mask(const toml::table& root) const {
    if (const toml::key* key = first_key(root, [](const toml::key& k) { return k != "region"; })) {
      fail(key->source(), std::string(key->str()), echo(*root.get(key->str())),
           "unknown key (a mask file holds only [[region]] tables)");
    }
    MaskFile mask;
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

}  // namespace

MaskFile parse_mask(std::string_view text, std::string_view source_name) {
  return Validator(source_name).mask(detail::parse_toml(text, source_name));
}

MaskFile load_mask_file(const std::filesystem::path& path) {
  return parse_mask(detail::read_config_file(path, "mask file"), path.string());
}

}  // namespace booth::config

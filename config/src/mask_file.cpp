#include "booth/config/mask_file.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>

#include <toml++/toml.h>

namespace booth::config {
namespace {

constexpr std::string_view kShapeNames = R"("sphere", "ellipsoid", "vertices")";
constexpr std::string_view kAllRegionKeys = "name, shape, a, center, radius, radii, vertices";
// Echoes are for humans: a long vertex list is cut rather than pasted whole into the message.
constexpr std::size_t kMaxEchoElements = 8;

std::string echo_float(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest form that round-trips
  std::string s(buf, res.ptr);
  // Keep a float looking like a TOML float, so that "-1.0" is not echoed as the integer "-1".
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string echo_string(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04X",
                        static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

// The value as TOML would write it, on one line.
std::string echo(const toml::node& node) {
  if (const auto* s = node.as_string()) return echo_string(s->get());
  if (const auto* i = node.as_integer()) return std::to_string(i->get());
  if (const auto* f = node.as_floating_point()) return echo_float(f->get());
  if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* arr = node.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < arr->size(); ++i) {
      if (i > 0) out += ", ";
      if (i == kMaxEchoElements) {
        out += "... (" + std::to_string(arr->size()) + " elements)";
        break;
      }
      out += echo(*arr->get(i));
    }
    return out + "]";
  }
  if (const auto* tbl = node.as_table()) {
    std::string out = "{";
    std::size_t n = 0;
    for (auto&& [key, value] : *tbl) {
      out += n == 0 ? " " : ", ";
      if (n++ == kMaxEchoElements) {
        out += "...";
        break;
      }
      out += std::string(key.str()) + " = " + echo(value);
    }
    return out + (n == 0 ? "}" : " }");
  }
  std::ostringstream os;  // dates and times: toml++'s own form
  node.visit([&os](auto&& v) { os << v; });
  return os.str();
}

class Validator {
 public:
  explicit Validator(std::string_view source_name) : source_(source_name) {}

  [[noreturn]] void fail(const toml::source_region& at, const std::string& key,
                         const std::string& value, std::string_view reason) const {
    throw ConfigError(source_ + ":" + std::to_string(at.begin.line) + ":" +
                      std::to_string(at.begin.column) + ": " + key + " = " + value + ": " +
                      std::string(reason));
  }
  [[noreturn]] void fail(const toml::node& node, const std::string& key,
                         std::string_view reason) const {
    fail(node.source(), key, echo(node), reason);
  }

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

  // The key earliest in the file for which `pred` holds, or nullptr: a message names what the
  // reader meets first, while toml::table iterates in key order.
  template <typename Pred>
  static const toml::key* first_key(const toml::table& tbl, Pred pred) {
    const toml::key* first = nullptr;
    for (auto&& [key, value] : tbl) {
      if (!pred(key)) continue;
      const toml::source_position at = key.source().begin;
      if (first == nullptr || at.line < first->source().begin.line ||
          (at.line == first->source().begin.line && at.column < first->source().begin.column)) {
        first = &key;
      }
    }
    return first;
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

  // A missing key has no place of its own: the message points at its region's table.
  [[noreturn]] void missing(const toml::table& tbl, const std::string& key,
                            std::string_view reason) const {
    fail(tbl.source(), key, "(missing)", reason);
  }

  const toml::node& require(const toml::table& tbl, std::string_view key, const std::string& path,
                            const std::string& shape_label) const {
    const toml::node* node = tbl.get(key);
    if (node == nullptr) missing(tbl, path + "." + std::string(key), "required for " + shape_label);
    return *node;
  }

  // Integers are accepted wherever a number is (TOML writes 45 and 45.0 differently).
  double number(const toml::node& node, const std::string& key) const {
    double v = 0.0;
    if (const auto* i = node.as_integer()) {
      v = static_cast<double>(i->get());
    } else if (const auto* f = node.as_floating_point()) {
      v = f->get();
    } else {
      fail(node, key, "must be a number");
    }
    if (!std::isfinite(v)) fail(node, key, "must be finite");
    return v;
  }

  double positive(const toml::node& node, const std::string& key) const {
    const double v = number(node, key);
    if (v <= 0.0) fail(node, key, "must be greater than 0");
    return v;
  }

  std::array<double, 3> vec3(const toml::node& node, const std::string& key,
                             bool each_positive) const {
    const toml::array* arr = node.as_array();
    if (arr == nullptr) fail(node, key, "must be an array of 3 numbers");
    if (arr->size() != 3) {
      fail(node, key, "must be an array of 3 numbers, has " + std::to_string(arr->size()));
    }
    std::array<double, 3> out{};
    for (std::size_t i = 0; i < 3; ++i) {
      const std::string element = key + "[" + std::to_string(i) + "]";
      out[i] = each_positive ? positive(*arr->get(i), element) : number(*arr->get(i), element);
    }
    return out;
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

  std::string source_;
};

}  // namespace

MaskFile parse_mask(std::string_view text, std::string_view source_name) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(std::string(source_name) + ":" + std::to_string(e.source().begin.line) + ":" +
                      std::to_string(e.source().begin.column) +
                      ": syntax error: " + std::string(e.description()));
  }
  return Validator(source_name).mask(root);
}

MaskFile load_mask_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError(name + ": cannot open mask file: " + std::generic_category().message(EISDIR));
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;  // set by the open(2) under the stream
    throw ConfigError(name + ": cannot open mask file: " +
                      (err != 0 ? std::generic_category().message(err) : "unknown error"));
  }
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw ConfigError(name + ": cannot read mask file");
  return parse_mask(text, name);
}

}  // namespace booth::config

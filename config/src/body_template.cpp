// SPDX-License-Identifier: Apache-2.0
#include "booth/config/body_template.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <string>
#include <system_error>

#include "toml_check.hpp"

namespace booth::config {
namespace {

using detail::echo_float;
using detail::echo_string;

constexpr std::string_view kRootKeys =
    "name, licence, mesh, units, up, front, neck, head_scale, rig";
constexpr std::string_view kRigKeys = "name, head, joint";
constexpr std::string_view kJointKeys = "name, parent, position";
constexpr std::string_view kNeckKeys = "center, normal, radius";
constexpr std::string_view kScaleKeys = "min, max";
constexpr std::string_view kUnitNames = R"("m", "dm", "cm", "mm")";
constexpr std::string_view kAxisNames = R"("+x", "-x", "+y", "-y", "+z", "-z")";

class Validator : public detail::TomlChecker {
 public:
  Validator(std::string_view source_name, std::filesystem::path base_dir, bool check_mesh_exists)
      : TomlChecker(source_name), base_dir_(std::move(base_dir)), check_mesh_(check_mesh_exists) {}

  BodyTemplate body(const toml::table& root) const {
    reject_unknown(root, "", kRootKeys, "a body template holds only");
    BodyTemplate t;
    t.name = text(root, "name", "every body template needs a display name");
    t.licence = text(root, "licence", "every body template needs the licence line of its mesh");

    t.mesh = text(root, "mesh", "the body mesh file, relative to this file");
    t.mesh_path = mesh_file(*root.get("mesh"), "mesh", t.mesh, ".ply, .obj or .off");

    const toml::node& units = require(root, "units", "must be one of " + std::string(kUnitNames));
    const std::optional<LengthUnit> unit = parse_length_unit(units.value_or(std::string_view{}));
    if (!units.is_string() || !unit) {
      fail(units, "units", "must be one of " + std::string(kUnitNames));
    }
    t.units = *unit;

    t.up = axis(require(root, "up", "must be one of " + std::string(kAxisNames)), "up");
    const toml::node& front = require(root, "front", "must be one of " + std::string(kAxisNames));
    t.front = axis(front, "front");
    if (t.front.index == t.up.index) {
      fail(front, "front", "must be on another axis than up = \"" + to_string(t.up) + "\"");
    }

    const toml::node& neck_node = require(root, "neck", "every body template needs its neck hole");
    const toml::table* neck = neck_node.as_table();
    if (neck == nullptr) fail(neck_node, "neck", "must be a table: write [neck]");
    reject_unknown(*neck, "neck.", kNeckKeys, "accepted:");
    t.neck.center = vec3(require(*neck, "center", "required", "neck."), "neck.center");
    const toml::node& normal = require(*neck, "normal", "required", "neck.");
    std::array<double, 3> n = vec3(normal, "neck.normal");
    // Scaled by the largest component first, so that [1e300, 1e300, 0] does not overflow.
    const double big = std::max({std::abs(n[0]), std::abs(n[1]), std::abs(n[2])});
    if (big == 0.0) fail(normal, "neck.normal", "must not be the zero vector");
    for (double& c : n) c /= big;
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& c : n) c /= len;
    t.neck.normal = n;
    t.neck.radius = positive(require(*neck, "radius", "required", "neck."), "neck.radius");

    if (const toml::node* scale_node = root.get("head_scale")) {
      const toml::table* scale = scale_node->as_table();
      if (scale == nullptr) fail(*scale_node, "head_scale", "must be a table: write [head_scale]");
      reject_unknown(*scale, "head_scale.", kScaleKeys, "accepted:");
      t.head_scale.min =
          positive(require(*scale, "min", "required", "head_scale."), "head_scale.min");
      const toml::node& max = require(*scale, "max", "required", "head_scale.");
      t.head_scale.max = positive(max, "head_scale.max");
      if (t.head_scale.max < t.head_scale.min) {
        fail(max, "head_scale.max",
             "must be at least head_scale.min = " + echo_float(t.head_scale.min));
      }
    }
    if (const toml::node* rig_node = root.get("rig")) t.rig = rig(*rig_node);
    if (t.rig && !has_extension(t.mesh, ".ply")) {
      fail(*root.get("mesh"), "mesh", "must be a .ply file with [rig]: it carries the weights");
    }
    return t;
  }

 private:
  static bool has_extension(const std::filesystem::path& file, std::string_view accepted) {
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return !ext.empty() && accepted.find(ext) != std::string_view::npos;
  }

  // A mesh file named by `key`: relative, of an accepted extension, existing where checked.
  std::filesystem::path mesh_file(const toml::node& node, const std::string& key,
                                  const std::string& value, std::string_view accepted) const {
    const std::filesystem::path rel(value);
    if (rel.is_absolute()) fail(node, key, "must be relative to the template file's folder");
    if (!has_extension(rel, accepted)) {
      fail(node, key, "must name a " + std::string(accepted) + " file");
    }
    std::filesystem::path path = base_dir_ / rel;
    if (check_mesh_) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(path, ec)) {
        fail(node, key, "no such file (looked for " + path.string() + ")");
      }
    }
    return path;
  }

  TemplateRig rig(const toml::node& node) const {
    const toml::table* tbl = node.as_table();
    if (tbl == nullptr) fail(node, "rig", "must be a table: write [rig]");
    reject_unknown(*tbl, "rig.", kRigKeys, "accepted:");
    TemplateRig r;
    r.name = text(*tbl, "name", "the rig's name", "rig.");
    r.head = text(*tbl, "head", "the template's own head, with its weights", "rig.");
    r.head_path = mesh_file(*tbl->get("head"), "rig.head", r.head, ".ply");
    const toml::node& joints_node =
        require(*tbl, "joint", "a rig needs its joints: [[rig.joint]]", "rig.");
    const toml::array* joints = joints_node.as_array();
    if (joints == nullptr || joints->empty() || !joints->is_array_of_tables()) {
      fail(joints_node, "rig.joint", "must be an array of tables: write [[rig.joint]]");
    }
    for (std::size_t i = 0; i < joints->size(); ++i) {
      r.joints.push_back(joint(*joints->get(i)->as_table(), r.joints));
    }
    return r;
  }

  RigJointSpec joint(const toml::table& tbl, const std::vector<RigJointSpec>& before) const {
    reject_unknown(tbl, "rig.joint.", kJointKeys, "accepted:");
    RigJointSpec j;
    j.name = text(tbl, "name", "every joint needs a name", "rig.joint.");
    const bool taken = std::any_of(before.begin(), before.end(),
                                   [&j](const RigJointSpec& b) { return b.name == j.name; });
    if (taken) fail(*tbl.get("name"), "rig.joint.name", "is the name of an earlier joint");
    if (tbl.get("parent") != nullptr) {
      j.parent = text(tbl, "parent", "", "rig.joint.");
      const bool known = std::any_of(before.begin(), before.end(),
                                     [&j](const RigJointSpec& b) { return b.name == j.parent; });
      if (!known) {
        fail(*tbl.get("parent"), "rig.joint.parent",
             "is not a joint before this one (parents come first)");
      }
    }
    j.position = vec3(require(tbl, "position", "required", "rig.joint."), "rig.joint.position");
    return j;
  }

  // `intro` begins the list of accepted keys in the message: "a body template holds only" or
  // "accepted:".
  void reject_unknown(const toml::table& tbl, const std::string& prefix, std::string_view allowed,
                      std::string_view intro) const {
    const toml::key* first = first_key(tbl, [allowed](const toml::key& k) {
      // `allowed` is a ", "-separated list of plain keys.
      std::string_view rest = allowed;
      while (!rest.empty()) {
        const std::size_t comma = rest.find(", ");
        if (rest.substr(0, comma) == k.str()) return false;
        if (comma == std::string_view::npos) break;
        rest.remove_prefix(comma + 2);
      }
      return true;
    });
    if (first != nullptr) {
      fail(first->source(), prefix + std::string(first->str()),
           detail::echo(*tbl.get(first->str())),
           "unknown key (" + std::string(intro) + " " + std::string(allowed) + ")");
    }
  }

  const toml::node& require(const toml::table& tbl, std::string_view key, const std::string& reason,
                            const std::string& prefix = "") const {
    const toml::node* node = tbl.get(key);
    if (node == nullptr) missing(tbl, prefix + std::string(key), reason);
    return *node;
  }

  std::string text(const toml::table& tbl, std::string_view key, const std::string& reason,
                   const std::string& prefix = "") const {
    const toml::node& node = require(tbl, key, reason, prefix);
    const std::string name = prefix + std::string(key);
    if (!node.is_string()) fail(node, name, "must be a string");
    std::string s = node.as_string()->get();
    if (s.empty()) fail(node, name, "must not be empty");
    return s;
  }

  Axis axis(const toml::node& node, const std::string& key) const {
    const std::optional<Axis> a = parse_axis(node.value_or(std::string_view{}));
    if (!node.is_string() || !a) fail(node, key, "must be one of " + std::string(kAxisNames));
    return *a;
  }

  std::filesystem::path base_dir_;
  bool check_mesh_;
};

BodyTemplate parse(std::string_view text, std::string_view source_name,
                   const std::filesystem::path& base_dir, bool check_mesh_exists) {
  const toml::table root = detail::parse_toml(text, source_name);
  return Validator(source_name, base_dir, check_mesh_exists).body(root);
}

std::string vec3_text(const std::array<double, 3>& v) {
  // Appended piece by piece: `"[" + std::string&&` trips GCC 12's -Wrestrict false positive.
  std::string s = "[";
  for (std::size_t i = 0; i < 3; ++i) {
    if (i > 0) s += ", ";
    s += echo_float(v[i]);
  }
  s += "]";
  return s;
}

std::string format_rig(const TemplateRig& r) {
  std::string s =
      "\n# The skeleton that rigs the mesh: each joint's bind position in the mesh's units and "
      "axes,\n# every parent before its children. Both meshes carry their skin weights as PLY "
      "vertex\n# properties joint0..3 and weight0..3; `head` is the body's own head, what a "
      "scanned head binds to.\n";
  s += "[rig]\n";
  s += "name = " + echo_string(r.name) + "\n";
  s += "head = " + echo_string(r.head) + "\n";
  for (const RigJointSpec& j : r.joints) {
    s += "\n[[rig.joint]]\nname = " + echo_string(j.name) + "\n";
    if (!j.parent.empty()) s += "parent = " + echo_string(j.parent) + "\n";
    s += "position = " + vec3_text(j.position) + "\n";
  }
  return s;
}

[[noreturn]] void write_failed(const std::filesystem::path& path, const std::string& what,
                               int err) {
  throw ConfigError(path.string() + ": write: " + what + ": " +
                    std::generic_category().message(err));
}

}  // namespace

double metres_per_unit(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMetre:
      return 1.0;
    case LengthUnit::kDecimetre:
      return 0.1;
    case LengthUnit::kCentimetre:
      return 0.01;
    case LengthUnit::kMillimetre:
      return 0.001;
  }
  return 1.0;
}

std::optional<LengthUnit> parse_length_unit(std::string_view text) {
  if (text == "m") return LengthUnit::kMetre;
  if (text == "dm") return LengthUnit::kDecimetre;
  if (text == "cm") return LengthUnit::kCentimetre;
  if (text == "mm") return LengthUnit::kMillimetre;
  return std::nullopt;
}

std::string_view to_string(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMetre:
      return "m";
    case LengthUnit::kDecimetre:
      return "dm";
    case LengthUnit::kCentimetre:
      return "cm";
    case LengthUnit::kMillimetre:
      return "mm";
  }
  return "m";
}

std::optional<Axis> parse_axis(std::string_view text) {
  int sign = 1;
  if (!text.empty() && (text.front() == '+' || text.front() == '-')) {
    sign = text.front() == '-' ? -1 : 1;
    text.remove_prefix(1);
  }
  if (text.size() != 1) return std::nullopt;
  const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(text.front())));
  if (c < 'x' || c > 'z') return std::nullopt;
  return Axis{c - 'x', sign};
}

std::string to_string(Axis axis) {
  std::string s = axis.sign < 0 ? "-" : "+";
  s += static_cast<char>('x' + axis.index);
  return s;
}

BodyTemplate parse_body_template(std::string_view text, std::string_view source_name,
                                 const std::filesystem::path& base_dir) {
  return parse(text, source_name, base_dir, false);
}

BodyTemplate load_body_template(const std::filesystem::path& path) {
  const std::string text = detail::read_config_file(path, "body template");
  return parse(text, path.string(), path.parent_path(), true);
}

std::string format_body_template(const BodyTemplate& t, std::string_view comment) {
  std::string s;
  while (!comment.empty()) {
    const std::size_t eol = comment.find('\n');
    const std::string_view line = comment.substr(0, eol);
    s += line.empty() ? "#\n" : "# " + std::string(line) + "\n";
    if (eol == std::string_view::npos) break;
    comment.remove_prefix(eol + 1);
  }
  s += "# Body template: a closed body mesh with one hole at the neck.\n";
  s += "# config/include/booth/config/body_template.hpp says what each key means.\n";
  s += "name = " + echo_string(t.name) + "\n";
  s += "licence = " + echo_string(t.licence) + "\n";
  s += "mesh = " + echo_string(t.mesh) + "\n";
  s += "units = " + echo_string(to_string(t.units)) + "\n";
  s += "up = " + echo_string(to_string(t.up)) + "\n";
  s += "front = " + echo_string(to_string(t.front)) + "\n";
  s += "\n# The neck hole as measured on the mesh, in its units and axes: centroid of the "
       "boundary\n";
  s += "# loop, outward normal (body -> head), radius of the disc of the hole's area.\n";
  s += "[neck]\n";
  s += "center = " + vec3_text(t.neck.center) + "\n";
  s += "normal = " + vec3_text(t.neck.normal) + "\n";
  s += "radius = " + echo_float(t.neck.radius) + "\n";
  s += "\n# The factor a head in metres may be scaled by to meet the neck hole.\n";
  s += "[head_scale]\n";
  s += "min = " + echo_float(t.head_scale.min) + "\n";
  s += "max = " + echo_float(t.head_scale.max) + "\n";
  if (t.rig) s += format_rig(*t.rig);
  return s;
}

void write_body_template(const std::filesystem::path& path, const BodyTemplate& tpl,
                         std::string_view comment) {
  const std::string text = format_body_template(tpl, comment);
  const std::filesystem::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) write_failed(path, "cannot create " + tmp.string(), errno);
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      write_failed(path, "cannot write " + tmp.string(), err);
    }
    done += static_cast<std::size_t>(n);
  }
  // fsync before the rename: the booth is power-cycled, and without it the rename can reach the
  // disk before the data.
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    write_failed(path, "cannot sync " + tmp.string(), err);
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    write_failed(path, "cannot rename " + tmp.string(), err);
  }
}

}  // namespace booth::config

// SPDX-License-Identifier: Apache-2.0
#pragma once
// A body template: a closed body mesh with one hole at the neck, which the fusion (issue 3,
// section 3) closes with a scanned head, plus this small TOML file that says how to read the
// mesh. config/bodies/ holds the shipped ones; `booth template` makes one from a whole body. The
// form:
//
//   name = "MakeHuman base mesh"          # display name, not empty
//   licence = "CC0 1.0; ..."              # licence line of the mesh, not empty
//   mesh = "makehuman.ply"                # .ply, .obj or .off, relative to this file's folder
//   units = "m"                           # the mesh file's units: "m", "dm", "cm" or "mm"
//   up = "+y"                             # the mesh file's up and front axes: "+x", "-x", ...,
//   front = "+z"                          #   "z" = "+z"; up and front on different axes
//
//   [neck]                                # the neck hole, as measured on the mesh
//   center = [0.0, 1.6, 0.02]             # centroid of the hole's boundary loop
//   normal = [0.0, 1.0, 0.0]              # outward: from the body through the hole, to where
//                                         #   the head goes; any length but 0, stored unit
//   radius = 0.05                         # of the disc with the hole's area, > 0
//
//   [head_scale]                          # optional: the factor a head in metres may be
//   min = 0.8                             #   scaled by to meet this neck hole; 0 < min <= max;
//   max = 1.25                            #   absent, [0.8, 1.25]
//
// Units and frame: neck.center and neck.radius are in the mesh file's own units and axes (as the
// file is written), like every coordinate of a config file that describes a mesh; the booth's
// own frame is metres, +Y up, facing +Z, and core::to_booth_frame converts. head_scale is a pure
// factor: 1 keeps a real head (in metres) at its real size.
//
// Why the scale range. The neck loops of the scanned head and of the template hardly ever have
// the same size; the alignment scales the head by their ratio, but only within this range, so
// that a bad cut or a child on an adult body gives a visible, reported clamp rather than a giant
// or tiny head. Default range: adult neck circumferences span about 32 to 43 cm, a ratio of 1.34
// from the thinnest to the thickest; [0.8, 1.25] lets any adult neck meet an average one.
//
//   [rig]                                 # optional: the skeleton that rigs the mesh (issue 16)
//   name = "rig.game_engine"              # the rig's name, not empty
//   head = "female-head.ply"              # the head the body's was, cut off at the neck, with
//                                         #   its weights: what a scanned head's vertices bind to
//   [[rig.joint]]                         # one per joint, every parent before its children
//   name = "pelvis"                       # unique, not empty
//   parent = "Root"                       # absent for a root
//   position = [0.0, 0.95, 0.01]          # bind pose, in the mesh file's units and axes
//
// With [rig] both meshes are PLY files that carry each vertex's skin as vertex properties joint0..3
// and weight0..3 (core/include/booth/core/skin.hpp); core::load_template reads and checks them.
//
// Unknown keys are errors, as are a missing name, licence, mesh, units, up, front or [neck].

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/config_error.hpp"

namespace booth::config {

enum class LengthUnit { kMetre, kDecimetre, kCentimetre, kMillimetre };

// 1, 0.1, 0.01, 0.001.
[[nodiscard]] double metres_per_unit(LengthUnit unit);
// "m", "dm", "cm", "mm"; nullopt for anything else (case-sensitive, as SI symbols are).
[[nodiscard]] std::optional<LengthUnit> parse_length_unit(std::string_view text);
[[nodiscard]] std::string_view to_string(LengthUnit unit);

// A signed coordinate axis: index 0, 1, 2 for x, y, z; sign +1 or -1.
struct Axis {
  int index = 1;
  int sign = 1;
  friend bool operator==(const Axis&, const Axis&) = default;
};
inline constexpr Axis kPlusX{0, 1}, kMinusX{0, -1}, kPlusY{1, 1}, kMinusY{1, -1}, kPlusZ{2, 1},
    kMinusZ{2, -1};

// "+x", "-x", "x" (= "+x"), likewise y and z, either case; nullopt for anything else.
[[nodiscard]] std::optional<Axis> parse_axis(std::string_view text);
// "+y", "-z", ...
[[nodiscard]] std::string to_string(Axis axis);

struct NeckHole {
  std::array<double, 3> center{0.0, 0.0, 0.0};  // mesh units and axes
  std::array<double, 3> normal{0.0, 1.0, 0.0};  // unit, outward (body -> head)
  double radius = 0.0;                          // mesh units, > 0
};

struct HeadScaleRange {
  double min = 0.8;   // > 0
  double max = 1.25;  // >= min
};

struct RigJointSpec {
  std::string name;
  std::string parent;                             // empty for a root
  std::array<double, 3> position{0.0, 0.0, 0.0};  // mesh units and axes
};

struct TemplateRig {
  std::string name;
  std::string head;                  // as written: relative to the template file's folder
  std::filesystem::path head_path;   // resolved
  std::vector<RigJointSpec> joints;  // parents first
};

struct BodyTemplate {
  std::string name;
  std::string licence;
  std::string mesh;                 // as written in the file: relative to its folder
  std::filesystem::path mesh_path;  // resolved: the template file's folder / mesh
  LengthUnit units = LengthUnit::kMetre;
  Axis up = kPlusY;
  Axis front = kPlusZ;
  NeckHole neck;
  HeadScaleRange head_scale;
  std::optional<TemplateRig> rig;  // nullopt: a static body (the avatar is not rigged)
};

// Reads and validates a template file; also checks that its mesh file exists (the message then
// points at the `mesh` key and gives the path looked for). Throws ConfigError "<file>:<line>:
// <column>: <key> = <value>: <reason>" for a syntax error, a missing or unknown key, a wrong type
// or an out-of-range value; a missing template file is a ConfigError naming the path.
BodyTemplate load_body_template(const std::filesystem::path& path);

// The same from text, without the existence check; `source_name` stands for the file name in
// messages and `base_dir` for its folder (mesh_path = base_dir / mesh).
BodyTemplate parse_body_template(std::string_view text, std::string_view source_name,
                                 const std::filesystem::path& base_dir);

// The template as a TOML file with comments, which parse_body_template reads back to the same
// values (numbers in their shortest round-trip form). mesh_path is not written (mesh is).
// `comment` (for example how the template was made), if not empty, opens the file, each of its
// lines as a TOML comment.
[[nodiscard]] std::string format_body_template(const BodyTemplate& tpl,
                                               std::string_view comment = {});

// Writes format_body_template(tpl, comment) to "<path>.tmp", fsyncs it and renames it over path,
// so a reader sees the old file or the new one. Throws ConfigError "<path>: write: <reason>".
void write_body_template(const std::filesystem::path& path, const BodyTemplate& tpl,
                         std::string_view comment = {});

}  // namespace booth::config

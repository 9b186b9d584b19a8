// SPDX-License-Identifier: Apache-2.0
#pragma once
// Preserved feature regions (the paper's Algorithm 1) as a TOML file that technicians and tools
// write. The form:
//
//   [[region]]
//   name = "nose"
//   shape = "sphere"          # or "ellipsoid" (then radii = [rx, ry, rz]) or "vertices"
//   center = [0.0, -170.0, 10.0]
//   radius = 45.0
//   a = 4.0
//   # vertices = [12, 13, 40]  # for shape = "vertices"
//
// Coordinates are in the mesh's own units and frame. Unknown keys are errors.
//
// A preset (config/masks/presets/) says `frame = "head"` before its regions: its spheres and
// ellipsoids are then in head-normalised coordinates (core/head_frame.hpp: x to the person's left,
// y up, z forward, origin on the symmetry plane at the chin's height and the nose tip's depth, one
// unit = the head's chin-to-crown height), placed on a mesh by core::map_mask_preset; "vertices"
// regions make no sense there and are refused. `frame = "mesh"` (the default) is the form above.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/config_error.hpp"

namespace booth::config {

enum class RegionShape { kSphere, kEllipsoid, kVertices };

struct MaskRegion {
  std::string name;
  RegionShape shape = RegionShape::kSphere;
  std::array<double, 3> center{0.0, 0.0, 0.0};  // sphere, ellipsoid
  double radius = 0.0;                          // sphere; > 0
  std::array<double, 3> radii{0.0, 0.0, 0.0};   // ellipsoid, axis-aligned; each > 0
  std::vector<std::uint32_t> vertices;          // vertices; not empty
  double a = 4.0;                               // Algorithm 1's constant; >= 0; 4.0 if absent
};

// What a mask file's coordinates refer to.
enum class MaskFrame {
  kMesh,  // the mesh's own units and frame: vertex_preserve_weights reads it directly
  kHead,  // head-normalised (a preset): core::map_mask_preset turns it into a kMesh file first
};

struct MaskFile {
  MaskFrame frame = MaskFrame::kMesh;
  std::vector<MaskRegion> regions;
};

// Parses and validates a mask file. Throws ConfigError (file, line, column, key, value, reason) for
// a syntax error, a missing or unknown key, a wrong type or an out-of-range value; a missing file
// is a ConfigError naming the path.
MaskFile load_mask_file(const std::filesystem::path& path);

// The booth's default preset, the same as config/masks/presets/default-face.toml (built in, so
// the tool needs no installed file; tests/unit/test_head_frame.cpp checks that the two agree):
// nose, both eyes, mouth and both ears in head-normalised coordinates.
[[nodiscard]] MaskFile default_face_preset();

// The same from text; `source_name` stands for the file name in messages.
MaskFile parse_mask(std::string_view text, std::string_view source_name);

// The mask as a mask file that parse_mask reads back to the same values (doubles in their
// shortest round-trip form; "vertices" lists 16 indices to a line). `header` is written first as
// '#' comment lines, one per line of it. Names are written as TOML basic strings, escaped.
[[nodiscard]] std::string format_mask(const MaskFile& mask, std::string_view header = {});

}  // namespace booth::config

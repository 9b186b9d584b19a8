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

struct MaskFile {
  std::vector<MaskRegion> regions;
};

// Parses and validates a mask file. Throws ConfigError (file, line, column, key, value, reason) for
// a syntax error, a missing or unknown key, a wrong type or an out-of-range value; a missing file
// is a ConfigError naming the path.
MaskFile load_mask_file(const std::filesystem::path& path);

// The same from text; `source_name` stands for the file name in messages.
MaskFile parse_mask(std::string_view text, std::string_view source_name);

}  // namespace booth::config

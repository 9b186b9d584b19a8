// SPDX-License-Identifier: Apache-2.0
#pragma once
// The head frame (issue 4, section 4): where a reconstructed head looks, which way is up, its
// crown, chin, nose tip, a neck cut plane and its chin-to-crown height; and preset feature masks
// in head-normalised coordinates placed on its vertices for the simplifier.
//
// Input frame: any right-handed metric frame; the booth's reconstruction is in the first camera
// frame (x right, y down, z forward, metres), in which the person faced the camera. So by default
// up is the camera's -y and the face looks back at the camera centre (the origin).
//
// Method (head_frame):
//  1. up0 = the hint (an accelerometer, the config; default camera -y); front0 = the direction
//     from the mesh's centroid to the viewpoint, made perpendicular to up0.
//  2. The bilateral symmetry plane: a coarse search over turns about up0 (+-max_yaw_deg, 3 degree
//     steps; each scored by the mean truncated distance of mirrored vertices to the mesh), then an
//     ICP-like refinement of the plane (normal and offset) from mirrored nearest-vertex pairs.
//     left = the plane's normal; up = up0 made perpendicular to it (the hint keeps the nod, the
//     symmetry fixes the turn and the sideways tilt); front = left x up.
//  3. The midline profile: slices across up, in each the front-most of the vertices near the
//     symmetry plane and of the mesh's section by the plane (its segments offered to every slice
//     they span, so a decimated mesh with edges longer than a slice has a full profile too).
//     Walking down from the crown, the running maximum of that profile is the nose tip; the face
//     ends at the throat, the first slice more than a quarter of the head's depth behind the
//     running maximum (or the mesh's lowest slice). The chin is the bottom of the chin: of the
//     profile's points from 2 cm (a tenth of the head's depth) below the nose tip down to the
//     throat, the one extreme along front - 3 up, i.e. where the profile turns from the face
//     (steep) to the underside of the jaw (within 18 degrees of horizontal). The throat must lie
//     at least 2.5% of the head's depth (about 5 mm) behind that point's line of slope 3, or there
//     is no chin (a sphere, an ellipsoid, a wrong up). A support point does not depend on the
//     slice height nor on how sharp the corner is: a reconstruction's smoothed chin gives the
//     same chin as the mesh it was scanned from, within a few millimetres.
//  4. crown = the vertex highest along up; height = (crown - chin) . up; the neck plane is
//     perpendicular to up, neck_below_chin * height below the chin (clamped to just above the
//     mesh's lowest point), with normal -up (away from the head: prepare_head's convention).
//  5. Steps 2 and 3 are repeated once with the symmetry fitted to the part above the neck plane
//     only, so shoulders or a turned torso do not set the head's front.
// Cost: O(V + F) per step; the symmetry's nearest points are the vertices thinned to one per
// 1.4 mm voxel on a uniform grid, so its cost does not grow with the mesh's density: `booth
// masks` (read, frame, map) takes 1.3 s CPU on the 134k-vertex bundled head and on its 346k-vertex
// reconstruction alike (3.6 s on the latter with every vertex a nearest-point candidate).
//
// Head-normalised coordinates (the presets): origin on the symmetry plane, at the chin's height
// and the nose tip's depth; axes (left, up, front), so x > 0 is the person's left (the viewer's
// right), y up, z forward (z < 0 behind the nose tip); one unit = the chin-to-crown height.

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/config/mask_file.hpp"
#include "booth/core/cut.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// The mesh cannot give a head frame (empty, too few vertices, no chin in the profile, a zero or
// non-finite hint, ...). what() names the operation and the reason with the values involved.
class HeadFrameError : public booth::DataError {
 public:
  using booth::DataError::DataError;
};

struct HeadFrameParams {
  std::optional<Vec3d> up_hint;     // any length > 0, in the mesh's frame; nullopt: camera -y
  Vec3d viewpoint = Vec3d::Zero();  // the camera centre the person faced, mesh frame
  bool use_symmetry = true;         // false: left, up, front from the hint and viewpoint alone
  double max_yaw_deg = 30.0;        // how far the face may turn away from the viewpoint, (0, 90]
  double neck_below_chin = 0.18;    // neck plane depth below the chin, in head heights, [0, 1]
};

struct HeadFrame {
  Vec3d up = -Vec3d::UnitY();     // unit
  Vec3d front = -Vec3d::UnitZ();  // unit, perpendicular to up
  Vec3d left = Vec3d::UnitX();    // unit, up x front: the person's left, the viewer's right
  Vec3d origin = Vec3d::Zero();   // of head-normalised coordinates (see the top of this file)
  Vec3d crown = Vec3d::Zero();    // mesh positions (metres in the booth)
  Vec3d chin = Vec3d::Zero();
  Vec3d nose_tip = Vec3d::Zero();
  Plane neck;           // point on it, normal -up (away from the head)
  double height = 0.0;  // chin to crown along up, mesh units (> 0)
};

struct HeadFrameReport {
  HeadFrame frame;
  std::string up_source;          // "hint" or "camera -y (no hint)"
  double up_change_deg = 0.0;     // angle between the hint (or camera -y) and the final up
  double front_change_deg = 0.0;  // angle between front0 (toward the viewpoint) and front
  double symmetry_rms = 0.0;      // RMS distance of mirrored head vertices to the mesh, mesh units
  double symmetry_rms_rel = 0.0;  // the same in head heights
  bool neck_clamped = false;  // the mesh ends above the wanted neck plane: the plane is at its end
  std::size_t head_vertices = 0;  // vertices above the neck plane
  std::size_t vertices = 0;       // referenced vertices of the mesh
};

// Computes the head frame of a head mesh (see the top of this file). Throws HeadFrameError for an
// empty mesh, fewer than 100 referenced vertices, a non-finite position, a zero or non-finite
// up hint or viewpoint, a viewpoint along up from the centroid (no front to face), parameters out
// of range, or a profile without a chin (no sharp drop below the nose: not a head, or up is
// wrong). O(V) per step.
[[nodiscard]] HeadFrameReport head_frame(const TriMesh& mesh, const HeadFrameParams& params = {});

// A mesh position in head-normalised coordinates, and back.
[[nodiscard]] Vec3d to_head_coordinates(const HeadFrame& frame, const Vec3d& p);
[[nodiscard]] Vec3d from_head_coordinates(const HeadFrame& frame, const Vec3d& q);

struct MappedRegion {
  std::string name;
  std::size_t vertices = 0;  // vertices inside it (0: left out of the mask)
};

struct MaskMapReport {
  config::MaskFile mask;              // frame kMesh, one "vertices" region per non-empty preset
  std::vector<MappedRegion> regions;  // every preset region, in the preset's order
  std::size_t masked_vertices = 0;    // vertices in at least one region
};

// Places a preset (frame = "head": spheres and ellipsoids in head-normalised coordinates) on the
// mesh's vertices above the frame's neck plane: each region becomes a "vertices" region with the
// same name and a, listing (ascending) the vertices inside it; a region holding no vertex is
// reported and left out. The result is what vertex_preserve_weights and `booth simplify --mask`
// take. Throws config::ConfigError when the preset is not in head coordinates. O(V * regions).
[[nodiscard]] MaskMapReport map_mask_preset(const TriMesh& mesh, const HeadFrame& frame,
                                            const config::MaskFile& preset);

}  // namespace booth::core

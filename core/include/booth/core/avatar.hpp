// SPDX-License-Identifier: Apache-2.0
#pragma once
// The head-to-avatar chain of the paper's 2.3, written once: a head is placed in the booth's frame,
// cut at its neck with its other holes filled (head.hpp's prepare_head), aligned onto a body
// template's neck hole and fused with the body (fusion.hpp). `booth fuse` and boothd's fuse step
// both call it; where they differ (a reconstruction in a camera's frame, a head in the booth's
// frame already; where the neck is cut; a mask carried along) is a parameter.
//
// The chain has two halves, so that a caller can report the prepared head before the fusion runs:
// prepare_avatar_head() and fuse_avatar_head(); assemble_avatar() is the two in a row.

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/fusion.hpp"
#include "booth/core/head.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/skin.hpp"
#include "booth/core/topology.hpp"

namespace booth::core {

// Where the head's neck is cut.
enum class NeckCut {
  kOwnLoop,    // nothing is cut: the head's one boundary loop is its neck (std::invalid_argument
               // when it has another number of loops)
  kFraction,   // the plane across the head at `neck_fraction` of its height (head_neck_plane)
  kPlane,      // `plane`, in the booth's frame
  kHeadFrame,  // the head frame's neck plane, with the reconstruction's preparation
               // (reconstruction_prepare_params): what boothd does with a scan
};

struct AvatarParams {
  NeckCut neck = NeckCut::kFraction;
  double neck_fraction = 0.2;  // kFraction: in (0, 1)
  Plane plane;                 // kPlane: normal pointing away from the head
  // kHeadFrame: the hints for head_frame() (up, the viewpoint), in the head's frame as given.
  HeadFrameParams head_frame;
  // kHeadFrame: true when the head is in a camera's frame (a reconstruction): it is first turned
  // into the booth's frame by its own head frame (x its left, y up, z its front) and, when
  // head_height_m > 0, scaled to that chin-to-crown height (metres). false: the head is in the
  // booth's frame already (metres, +Y up, facing +Z).
  bool orient_by_head_frame = false;
  double head_height_m = 0.0;
  FusionParams fusion;
  // Per-vertex flags of the prepared head (in the booth's frame, before the alignment moves it)
  // that the fusion carries into the avatar (fuse()'s head_flags), for example a mask's regions.
  // Empty: no flags.
  std::function<std::vector<std::uint8_t>(const TriMesh& prepared)> head_flags;
};

// The first half's report.
struct PreparedHeadReport {
  std::size_t head_faces = 0;  // the head as given
  NeckCut neck = NeckCut::kFraction;
  std::string neck_text;  // where the neck was cut, for people: "at 0.2 of its height"
  std::optional<HeadFrameReport> head_frame;  // kHeadFrame: found on the head as given
  std::optional<PrepareReport> prepare;       // every cut but kOwnLoop
  // Lines for people, one per fact, without a trailing newline: the neck cut, the holes filled,
  // the repairs. warnings(): what a person should look at (holes reopened, self-intersections
  // left).
  [[nodiscard]] std::vector<std::string> summary() const;
  [[nodiscard]] std::vector<std::string> warnings() const;
};

struct PreparedHead {
  TriMesh mesh;                     // in the booth's frame, one boundary loop
  BoundaryLoop neck;                // that loop
  std::optional<HeadFrame> frame;   // kHeadFrame: the head's frame, in the booth's frame
  std::vector<std::uint8_t> flags;  // params.head_flags of mesh (empty without)
  VertexColours colours;            // of mesh, when the head came with colours (else empty)
  PreparedHeadReport report;
};

// The avatar's rig: the template's skeleton and a skin for every vertex of the avatar.
struct AvatarRig {
  std::string name;  // the template's rig
  Skeleton skeleton;
  SkinWeights skin;  // one per vertex of Avatar::mesh
};

struct AvatarRigReport {
  bool rigged = false;  // false: the template has no rig, the avatar is static
  std::string name;
  std::size_t joints = 0;
  // Of the avatar's vertices from the head: the share whose strongest joint is the head or the
  // neck (the rest lie at the neck's base, following the upper spine as the body there does).
  double head_on_head_or_neck = 0.0;
  double skin_ms = 0.0;
};

struct AvatarReport {
  PreparedHeadReport head;
  AlignReport align;
  FusionReport fusion;
  double band_width = 0.0;  // the fusion's band_width (0: bands of band_rings rings)
  TopologyReport topology;  // of the avatar
  AvatarRigReport rig;
  // A coloured head: the skin tone measured on its neck, which the body takes.
  std::optional<Rgb8> skin_tone;
  // The second half's lines (head.summary() has the first's): the alignment and the fusion (F1,
  // F2, Fc, the rims, the seam, the result's topology); warnings(): a clamped scale, a fallback,
  // a seam that still self-intersects.
  [[nodiscard]] std::vector<std::string> summary() const;
  [[nodiscard]] std::vector<std::string> warnings() const;
};

struct Avatar {
  TriMesh mesh;                     // closed and manifold (fuse()'s promise), booth's frame
  std::vector<std::uint8_t> flags;  // fuse()'s flags, one per vertex of mesh
  std::optional<HeadFrame> frame;   // kHeadFrame: the head's frame on the avatar
  std::optional<AvatarRig> rig;     // when the template has a rig
  // One per vertex of mesh when the head came with colours (else empty): the head's own, the
  // body in the skin tone measured on the neck, the two blended across the seam.
  VertexColours colours;
  AvatarReport report;
};

// The first half: places `head` in the booth's frame (orient_by_head_frame), finds its neck and
// prepares it (cut, other holes filled). Throws HeadFrameError (kHeadFrame: not a usable head),
// CutError and HoleError (prepare_head), std::invalid_argument for parameters out of range.
// With `colours` (one per vertex of head), the prepared head carries them (its vertices take the
// colour of the closest point of the head as given, once placed).
[[nodiscard]] PreparedHead prepare_avatar_head(TriMesh head, const AvatarParams& params,
                                               const VertexColours& colours = {});

// The second half: aligns the prepared head onto the template's neck hole and fuses the two.
// With a rigged template the avatar is rigged too: every vertex takes the skin of the closest
// point of the template's body or of its own head (skin.hpp, transfer_skin), so the body's
// vertices keep theirs exactly, the head's follow the head and neck joints as the template's head
// did, and the vertices the fusion made or moved interpolate across the seam.
// Throws FusionError (fuse()) and std::invalid_argument (align_head_to_template).
[[nodiscard]] Avatar fuse_avatar_head(PreparedHead head, const LoadedTemplate& body,
                                      const AvatarParams& params);

// Both halves: the avatar of `head` (coloured when `colours` is given, one per vertex) on `body`.
[[nodiscard]] Avatar assemble_avatar(TriMesh head, const LoadedTemplate& body,
                                     const AvatarParams& params, const VertexColours& colours = {});

// p' = s R p + t applied to a head frame: directions turn, points move, lengths scale.
[[nodiscard]] HeadFrame transformed(const HeadFrame& frame, double s, const Eigen::Matrix3d& r,
                                    const Vec3d& t);

}  // namespace booth::core

// SPDX-License-Identifier: Apache-2.0
#pragma once
// Head preparation for the fusion (issue 3, section 2), and the body template as the fusion sees
// it: the head is cut at its neck and its other holes filled, so it has exactly one boundary
// loop; then it is scaled, rotated and moved so that this loop meets the template's neck hole.
//
// Everything here is in the booth's frame (frame.hpp: metres, +Y up, facing +Z).
//
// Alignment. The head's neck loop has a centroid c_h, an outward normal n_h (LoopShape: out of
// the head, so about -Y) and a radius r_h; the template's hole has c_t, n_t (out of the body,
// about +Y) and r_t. The two surfaces join when the loops face each other, so the rotation R
// takes -n_h to n_t and the head's front, projected across the loop's plane, to the template's
// front projected likewise (the two directions fix R completely; no least squares is needed).
// The scale is s = r_t / r_h clamped to the template's head_scale range, and
//
//   p' = s R (p - c_h) + c_t,
//
// so the loop's centroid lands on the hole's centre exactly (a similarity moves a wire centroid
// with it). The loops need not match in shape or size beyond that: closing the gap is the
// fusion band's job (section 3).

#include <Eigen/Core>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "booth/config/body_template.hpp"
#include "booth/config/errors.hpp"
#include "booth/core/cut.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/skin.hpp"
#include "booth/core/untangle.hpp"

namespace booth::core {

// A template's neck hole in the booth's frame.
struct TemplateNeck {
  Vec3d center = Vec3d::Zero();   // metres
  Vec3d normal = Vec3d::UnitY();  // unit, outward: body -> head
  Vec3d front = Vec3d::UnitZ();   // unit: where the body faces (+Z in the booth's frame)
  double radius = 0.0;            // metres
  double scale_min = config::HeadScaleRange{}.min;  // the template's head_scale range
  double scale_max = config::HeadScaleRange{}.max;
};

// A body template does not hold what its TOML says. what() names the file and the reason.
class TemplateError : public booth::InputError {
 public:
  using booth::InputError::InputError;
};

// The TOML's neck hole converted into the booth's frame (its centre, normal and radius are in the
// mesh file's units and axes). Throws std::invalid_argument for up and front on one axis (the
// loader already refuses that).
[[nodiscard]] TemplateNeck template_neck(const config::BodyTemplate& tpl);

// A template's rig in the booth's frame: the skeleton, the body mesh's skin, and the template's
// own head (the part its body lost at the neck) with its skin, which a scanned head binds to.
struct TemplateRigging {
  std::string name;
  Skeleton skeleton;
  SkinWeights skin;  // one per vertex of LoadedTemplate::mesh
  TriMesh head;
  SkinWeights head_skin;
};

struct LoadedTemplate {
  TriMesh mesh;                        // in the booth's frame
  TemplateNeck neck;                   // from the TOML, in the booth's frame
  BoundaryLoop neck_loop;              // the mesh's one boundary loop
  LoopShape measured;                  // that loop as measured on the mesh
  std::optional<TemplateRigging> rig;  // when the TOML has [rig]
};

// Reads the template's mesh, converts it into the booth's frame and checks it: clean and
// manifold (check_topology), one component, exactly one boundary loop (the neck hole), and that
// loop agreeing with the TOML's [neck] (centres within 10% of the radius, normals within 10
// degrees, radii within 10%). Throws TemplateError naming the mesh file for each, for example
// "body.ply: the template mesh is closed: a body template needs exactly one boundary loop, its
// neck hole"; core::MeshIoError for a mesh that cannot be read. With [rig], also reads both meshes'
// skins and checks them against the skeleton (SkinError naming the file: a joint index beyond the
// skeleton, weights not summing to 1, a mesh without the weight properties), and TemplateError for
// a skeleton the walk cannot move (animation.hpp: it lacks the pelvis, a thigh or a calf).
[[nodiscard]] LoadedTemplate load_template(const config::BodyTemplate& tpl);

// A neck plane from the head's own frame: perpendicular to `up`, at `fraction` of the head's
// extent along up from its lowest point, normal -up (the part below, shoulders or a broken-off
// neck, is dropped). The default 0.2 is measured on the bundled head scan (Igea): along +y its
// neck runs from about 0.10 to 0.30 of its height (sections of nearly constant perimeter, about
// 0.16 of its units, one curve each), the chin begins at 0.32 and below 0.10 is the broken-off
// end; 0.2 is the middle of the neck, so that a fusion band on the head's side of the cut stays
// on the neck. fraction in (0, 1); throws CutError otherwise or for a zero up.
[[nodiscard]] Plane head_neck_plane(const TriMesh& head, double fraction = 0.2,
                                    const Vec3d& up = Vec3d::UnitY());

struct PrepareParams {
  CutParams cut;  // keep defaults to the largest component: the head, not a stray fragment
  FillParams fill;
  // When > 0: the neck plane may move up to this far into the head (along -normal, mesh units),
  // to the height where the section is cleanest (see prepare_head). 0 cuts at the plane given.
  double neck_search = 0.0;
  std::size_t neck_samples = 48;  // heights sampled across [0, neck_search], >= 2
  // A hole whose rim pinches (touches itself across an edge) has no manifold patch over its own
  // vertices. With rounds > 0, on such a HoleError the faces along every boundary are taken away
  // (one ring; the mesh is then repaired and its fragments removed), which opens a pinch into a
  // plain loop, and the preparation is tried again, up to this many times. The same rounds serve
  // patches that cross the head whichever way the filler makes them (FillReport::
  // patches_crossing): two rings are taken away around their rims only (the surface there folds
  // over the hole) and the preparation tried again; the round whose patches cross least is kept
  // (a later round that fails, or whose cut misses the shrunken mesh, leaves it standing).
  int reopen_rounds = 0;
  // When > 0: the prepared head (the preparation kept above) is checked whole for
  // self-intersections and repaired locally (untangle.hpp: the faces around each intersecting
  // pair taken away and the hole filled again with `fill`), up to this many rounds, the neck
  // loop's faces kept. 0: not checked.
  int untangle_rounds = 0;
};

// The preparation of a reconstructed head, the one default that boothd's fuse step
// (firmware/src/daemon/pipeline.cpp), bench_fusion --recon and the tests share. `frame` is the
// head's frame (head_frame.hpp) in the mesh's own coordinates, whatever they are.
//   - fill.max_loop_vertices = 8192, fill.refine: a reconstruction leaves holes where the camera
//     never looked, the crown (seen only at grazing angles) and under the chin, loops of up to
//     ~1,300 vertices on a 150k-face head, above the filler's cap for "small" holes; Liepa's
//     refinement and fairing close them at the rim's edge density with a surface that continues
//     the head's curvature (a dome at the crown, not a lid of long triangles); each patch checked
//     against the head and made another way where it crosses (FillParams::check_intersections).
//   - neck_search = 3/4 of the way from the frame's neck plane up to the chin (0 if the chin is
//     below it): a reconstruction's neck often ends within a few centimetres of the chin, in a
//     noisy cap that a plane there crosses many times; the cut moves to the cleanest section,
//     below the chin either way.
//   - reopen_rounds = 6: a few of a reconstruction's small holes pinch (the loop touches itself
//     across an existing edge) and have no manifold patch over their own vertices; their
//     boundaries are opened by a ring and the preparation tried again. Where the noisy surface
//     around a hole folds over it (under the chin), every patch crosses it; two rings are taken
//     away there and the preparation tried again (the 30k-face reconstruction needed 4 rounds).
//   - untangle_rounds = 6: what still crosses after that (a patch that crossed whichever way,
//     the noisy surface folding over itself beside the neck) is taken away around each pair and
//     filled again, so that the head brings no self-intersection to the fusion.
[[nodiscard]] PrepareParams reconstruction_prepare_params(const HeadFrame& frame);

struct PrepareReport {
  CutReport cut;
  FillReport fill;    // every hole but the neck: before the cut, and any left after it
  BoundaryLoop neck;  // the head's one boundary loop
  LoopShape neck_shape;
  double neck_shift = 0.0;         // how far the plane moved into the head, mesh units
  double neck_roundness = 0.0;     // 4 pi area / perimeter^2 of the section cut (SectionCurve)
  std::size_t sections_tried = 0;  // sections measured (1 without a search)
  int reopened = 0;                // rounds of reopen_rounds used (of the preparation kept)
  // The local repair of the prepared head (with untangle_rounds; vertex_map left empty):
  // untangle.pairs_after is the head's self-intersecting pairs as it is returned.
  UntangleReport untangle;
};

// Cuts the head at the neck plane (normal pointing away from the head) and fills every other
// hole, so that the head has exactly one boundary loop, the neck.
//
// A plane through a hole would join the hole's rim to the neck loop: on a reconstruction, whose
// neck ends in a noisy cap riddled with holes, that gave a "neck loop" four times as long as a
// circle of its area, whose band is no annulus. So when the plane (or, with neck_search, every
// height tried) crosses a hole, the holes with a vertex on the kept side are filled before the
// cut, and the cut crosses their patches.
//
// With neck_search, heights from the plane up to neck_search into the head are sampled; of those
// whose section is one closed curve enclosing at least half the area of the largest curve at any
// height tried (not a bump of the end cap), the lowest whose roundness is within 10% of the best
// is cut (a neck
// crossed by noise has several curves, or one zig-zag curve; the neck itself is round). The head
// as it is is searched first, then, if no height qualifies, the head with its holes filled; where
// none qualifies either, the plane given is cut.
//
// Throws CutError (see cut_by_plane: the plane misses, several loops on the plane, ...) or
// HoleError (a hole too large to fill, or pinched after reopen_rounds); on a throw the head is
// unchanged. O(F log F + holes + neck_samples F).
PrepareReport prepare_head(TriMesh& head, const Plane& neck_plane,
                           const PrepareParams& params = {});

struct AlignParams {
  Vec3d head_front = Vec3d::UnitZ();  // where the head faces, before alignment (booth: +Z)
};

struct AlignReport {
  double scale = 1.0;      // applied
  double raw_scale = 1.0;  // r_t / r_h before clamping
  bool clamped = false;
  std::string reason;  // says where the scale comes from and why it was clamped
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Vec3d translation = Vec3d::Zero();  // p' = scale * rotation * p + translation
  double rotation_deg = 0.0;          // the rotation's angle
  LoopShape before;                   // the head's neck loop before and after
  LoopShape after;
  double centroid_error = 0.0;    // |after.centroid - template centre|, metres (rounding only)
  double normal_error_deg = 0.0;  // angle between -after.normal and the template's normal
};

// Moves the head (in place) so that its neck loop meets the template's neck hole; see the top of
// this file. Throws std::invalid_argument when the loop has no area (no normal), when the scale
// range is not 0 < min <= max, or when a front direction is (within 1 degree) along its loop's
// normal (the turn about the normal would be undefined). O(V).
AlignReport align_head_to_template(TriMesh& head, const BoundaryLoop& neck, const TemplateNeck& tpl,
                                   const AlignParams& params = {});

}  // namespace booth::core

// SPDX-License-Identifier: Apache-2.0
// The head-to-avatar chain (avatar.hpp): place, find the neck, prepare, align, fuse.

#include <fmt/format.h>

#include <chrono>
#include <stdexcept>
#include <utility>

#include "avatar/avatar_colour.hpp"
#include "booth/core/avatar.hpp"
#include "booth/core/topology.hpp"

namespace booth::core {
namespace {

const char* plural_s(std::size_t n) {
  return n == 1 ? "" : "s";
}

void transform_mesh(TriMesh& m, double s, const Eigen::Matrix3d& r, const Vec3d& t) {
  for (Vec3f& p : m.positions) p = (s * (r * p.cast<double>()) + t).cast<float>();
}

// kHeadFrame with orient_by_head_frame: the head (in a camera's frame) turned so that its left,
// up and front are the booth's x, y and z, then scaled to head_height_m; the frame follows.
HeadFrame orient_by_frame(TriMesh& head, const HeadFrame& found, double head_height_m) {
  Eigen::Matrix3d r;
  r.row(0) = found.left.transpose();
  r.row(1) = found.up.transpose();
  r.row(2) = found.front.transpose();
  transform_mesh(head, 1.0, r, Vec3d::Zero());
  HeadFrame frame = transformed(found, 1.0, r, Vec3d::Zero());
  if (head_height_m > 0.0) {
    const double s = head_height_m / frame.height;
    transform_mesh(head, s, Eigen::Matrix3d::Identity(), Vec3d::Zero());
    frame = transformed(frame, s, Eigen::Matrix3d::Identity(), Vec3d::Zero());
  }
  return frame;
}

// The plane and the preparation of every cut but kOwnLoop; sets the report's neck_text.
struct NeckPlan {
  Plane plane;
  PrepareParams prepare;
};

NeckPlan plan_neck(const TriMesh& head, const AvatarParams& p,
                   const std::optional<HeadFrame>& frame, PreparedHeadReport& report) {
  NeckPlan plan;
  switch (p.neck) {
    case NeckCut::kPlane:
      plan.plane = p.plane;
      report.neck_text = "at the plane given";
      break;
    case NeckCut::kHeadFrame:
      plan.plane = frame->neck;
      plan.prepare = reconstruction_prepare_params(*frame);
      report.neck_text =
          fmt::format("at the head frame's neck plane (head height {:.3g} m)", frame->height);
      break;
    case NeckCut::kFraction:
      if (!(p.neck_fraction > 0.0 && p.neck_fraction < 1.0)) {
        throw std::invalid_argument(
            fmt::format("neck fraction {}: must be in (0, 1)", p.neck_fraction));
      }
      plan.plane = head_neck_plane(head, p.neck_fraction);
      report.neck_text = fmt::format("at {:.3g} of its height", p.neck_fraction);
      break;
    case NeckCut::kOwnLoop:
      break;
  }
  return plan;
}

BoundaryLoop own_neck_loop(const TriMesh& head) {
  std::vector<BoundaryLoop> loops = boundary_loops(head);
  if (loops.size() != 1) {
    throw std::invalid_argument(
        fmt::format("the head has {} boundary loop{}: only a head with one can keep it as its neck",
                    loops.size(), plural_s(loops.size())));
  }
  return std::move(loops[0]);
}

std::string prepare_text(const PrepareReport& r) {
  return fmt::format(
      "neck cut {:.1f} mm above the plane ({} height{} tried): one loop of {} "
      "vertices, radius {:.1f} mm, roundness {:.2f}; {} face{} split",
      r.neck_shift * 1e3, r.sections_tried, plural_s(r.sections_tried), r.neck.vertices.size(),
      r.neck_shape.radius * 1e3, r.neck_roundness, r.cut.faces_split, plural_s(r.cut.faces_split));
}

void add_fill_lines(const FillReport& f, std::vector<std::string>& out) {
  if (f.loops_filled > 0) {
    out.push_back(fmt::format("{} hole{} filled (largest {} vertices, {:.1f} cm^2)", f.loops_filled,
                              plural_s(f.loops_filled), f.largest_loop, f.area_added * 1e4));
  }
  if (f.patches_remade > 0) {
    out.push_back(fmt::format("{} hole patch{} made another way (the first crossed the head)",
                              f.patches_remade, f.patches_remade == 1 ? "" : "es"));
  }
}

void add_untangle_line(const PrepareReport& r, std::vector<std::string>& out) {
  const UntangleReport& u = r.untangle;
  if (u.pairs_before == 0) return;
  out.push_back(fmt::format(
      "the prepared head self-intersected ({} face pair{}, {} of them in {} hole patch{} that "
      "crossed whichever way made): {} round{} of local repair took {} faces away and refilled "
      "{} hole{}",
      u.pairs_before, plural_s(u.pairs_before), r.fill.intersections, r.fill.patches_crossing,
      r.fill.patches_crossing == 1 ? "" : "es", u.rounds, plural_s(u.rounds), u.faces_removed,
      u.holes_filled, plural_s(u.holes_filled)));
}

std::string band_text(std::size_t rings, double band_width) {
  return band_width > 0.0 ? fmt::format("within {:.4g} m of the loop: {} ring{}", band_width, rings,
                                        plural_s(rings))
                          : fmt::format("{} ring{}", rings, plural_s(rings));
}

std::string rig_text(const AvatarRigReport& rig) {
  if (!rig.rigged) return "rig: none (the body template has no [rig]): a static avatar";
  return fmt::format(
      "rig: {}, {} joints, four weights on every vertex; {:.1f}% of the head above the neck "
      "follows the head or neck joint ({:.0f} ms)",
      rig.name, rig.joints, 100.0 * rig.head_on_head_or_neck, rig.skin_ms);
}

std::string seam_text(const FusionReport& r) {
  std::string s =
      fmt::format("seam: {} self-intersecting face pair{} ({:.1f} ms)", r.seam_intersections,
                  plural_s(r.seam_intersections), r.seam_check_ms);
  if (r.untangle.pairs_before > 0) {
    s += fmt::format(
        "; the fusion made {}, repaired in {} round{} ({} faces taken away and "
        "refilled)",
        r.untangle.pairs_before, r.untangle.rounds, plural_s(r.untangle.rounds),
        r.untangle.faces_removed);
  }
  return s;
}

}  // namespace

HeadFrame transformed(const HeadFrame& f, double s, const Eigen::Matrix3d& r, const Vec3d& t) {
  HeadFrame o = f;
  auto point = [&](const Vec3d& p) -> Vec3d { return s * (r * p) + t; };
  o.up = r * f.up;
  o.front = r * f.front;
  o.left = r * f.left;
  o.origin = point(f.origin);
  o.crown = point(f.crown);
  o.chin = point(f.chin);
  o.nose_tip = point(f.nose_tip);
  o.neck.point = point(f.neck.point);
  o.neck.normal = r * f.neck.normal;
  o.height = s * f.height;
  return o;
}

PreparedHead prepare_avatar_head(TriMesh head, const AvatarParams& params,
                                 const VertexColours& colours) {
  if (!colours.empty() && colours.size() != head.positions.size()) {
    throw std::invalid_argument("prepare_avatar_head: " + std::to_string(colours.size()) +
                                " colours for " + std::to_string(head.positions.size()) +
                                " vertices");
  }
  PreparedHead out;
  PreparedHeadReport& report = out.report;
  report.head_faces = head.face_count();
  report.neck = params.neck;
  if (params.neck == NeckCut::kHeadFrame) {
    report.head_frame = head_frame(head, params.head_frame);
    out.frame = params.orient_by_head_frame
                    ? orient_by_frame(head, report.head_frame->frame, params.head_height_m)
                    : report.head_frame->frame;
  }
  TriMesh placed;  // the head as given, placed: where the prepared head's colours come from
  if (!colours.empty()) placed = head;
  if (params.neck == NeckCut::kOwnLoop) {
    out.neck = own_neck_loop(head);
    report.neck_text = "one boundary loop already: used as the neck";
  } else {
    const NeckPlan plan = plan_neck(head, params, out.frame, report);
    report.prepare = prepare_head(head, plan.plane, plan.prepare);
    out.neck = report.prepare->neck;
  }
  if (params.head_flags) out.flags = params.head_flags(head);
  if (!colours.empty()) out.colours = transfer_colours(placed, colours, head);
  out.mesh = std::move(head);
  return out;
}

namespace {

// Head vertices this far above the template's neck plane are counted in the report's share; below
// it the neck's base follows the upper spine, on the template's head as on its body.
constexpr double kAboveNeckM = 0.02;

// Jacobi steps of smooth_skin over the head and the seam: enough to spread a jump in the
// transferred weights over about a centimetre of a scan's 2-4 mm edges.
constexpr int kSkinSmoothing = 30;

// The smoothing leaves the seam as transferred: the fusion's vertices there sit between the
// template's, often microns apart, and only the transfer's interpolation keeps such neighbours'
// weights consistent. Above this height over the template's neck plane the head is smoothed.
constexpr double kSmoothAboveNeckM = 0.01;

// One flag per avatar vertex: 1 where its transferred skin stays as it is: the template's body
// (fuse() keeps its vertices) and everything below kSmoothAboveNeckM over the neck plane.
std::vector<std::uint8_t> kept_skin(const TriMesh& avatar, const TemplateNeck& neck) {
  std::vector<std::uint8_t> fixed(avatar.vertex_count(), 0);
  for (std::size_t v = 0; v < fixed.size(); ++v) {
    const Vec3d p = avatar.positions[v].cast<double>();
    fixed[v] = (p - neck.center).dot(neck.normal) < kSmoothAboveNeckM ? 1 : 0;
  }
  return fixed;
}

// The template's body and its own head as one surface, with their skins: what the avatar's
// vertices bind to.
SkinnedMesh binding_surface(const LoadedTemplate& body) {
  SkinnedMesh out;
  out.mesh = body.mesh;
  out.skin = body.rig->skin;
  const auto offset = static_cast<std::uint32_t>(out.mesh.vertex_count());
  out.mesh.positions.insert(out.mesh.positions.end(), body.rig->head.positions.begin(),
                            body.rig->head.positions.end());
  for (const Face& f : body.rig->head.faces) {
    out.mesh.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  }
  out.skin.insert(out.skin.end(), body.rig->head_skin.begin(), body.rig->head_skin.end());
  return out;
}

// The avatar's rig from its template's, and the report of it.
AvatarRig rig_avatar(const TriMesh& avatar, const LoadedTemplate& body, AvatarRigReport& report) {
  const auto t0 = std::chrono::steady_clock::now();
  const SkinnedMesh surface = binding_surface(body);
  AvatarRig rig;
  rig.name = body.rig->name;
  rig.skeleton = body.rig->skeleton;
  rig.skin = transfer_skin(surface.mesh, surface.skin, avatar);
  smooth_skin(avatar, rig.skin, kept_skin(avatar, body.neck), rig.skeleton.size(), kSkinSmoothing);
  report.rigged = true;
  report.name = rig.name;
  report.joints = rig.skeleton.size();
  const auto head_joint = rig.skeleton.find("head");
  const auto neck_joint = rig.skeleton.find("neck_01");
  std::size_t head_vertices = 0;
  std::size_t on_head = 0;
  for (std::size_t v = 0; v < rig.skin.size(); ++v) {
    const Vec3d p = avatar.positions[v].cast<double>();
    if ((p - body.neck.center).dot(body.neck.normal) < kAboveNeckM) continue;
    ++head_vertices;
    const std::size_t j = dominant_joint(rig.skin[v]);
    if (j == head_joint || j == neck_joint) ++on_head;
  }
  report.head_on_head_or_neck =
      head_vertices > 0 ? static_cast<double>(on_head) / static_cast<double>(head_vertices) : 0.0;
  report.skin_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return rig;
}

}  // namespace

Avatar fuse_avatar_head(PreparedHead head, const LoadedTemplate& body, const AvatarParams& params) {
  Avatar out;
  out.report.head = std::move(head.report);
  out.report.align = align_head_to_template(head.mesh, head.neck, body.neck);
  const AlignReport& a = out.report.align;
  if (head.frame) out.frame = transformed(*head.frame, a.scale, a.rotation, a.translation);
  FusionResult fused =
      fuse(head.mesh, head.neck, body.mesh, body.neck_loop, params.fusion, head.flags);
  out.mesh = std::move(fused.mesh);
  out.flags = std::move(fused.flags);
  out.report.fusion = fused.report;
  out.report.band_width = params.fusion.band_width;
  out.report.topology = check_topology(out.mesh);
  if (body.rig) out.rig = rig_avatar(out.mesh, body, out.report.rig);
  if (!head.colours.empty()) {
    const Rgb8 tone = avatar_parts::neck_skin_tone(head);
    out.report.skin_tone = tone;
    out.colours = avatar_parts::colour_avatar(out.mesh, head, body.mesh, tone);
  }
  return out;
}

Avatar assemble_avatar(TriMesh head, const LoadedTemplate& body, const AvatarParams& params,
                       const VertexColours& colours) {
  return fuse_avatar_head(prepare_avatar_head(std::move(head), params, colours), body, params);
}

std::vector<std::string> PreparedHeadReport::summary() const {
  std::vector<std::string> out;
  std::string head = fmt::format("head: {} faces; ", head_faces);
  head += prepare ? fmt::format("cut {}", neck_text) : neck_text;
  out.push_back(std::move(head));
  if (head_frame) {
    out.push_back(fmt::format("head frame: up from {} ({:.1f} deg from it after the symmetry)",
                              head_frame->up_source, head_frame->up_change_deg));
  }
  if (prepare) {
    out.push_back(prepare_text(*prepare));
    add_fill_lines(prepare->fill, out);
    add_untangle_line(*prepare, out);
  }
  return out;
}

std::vector<std::string> PreparedHeadReport::warnings() const {
  std::vector<std::string> out;
  if (!prepare) return out;
  if (prepare->reopened > 0) {
    out.push_back(fmt::format("{} round{} of opening pinched or folded holes wider",
                              prepare->reopened, plural_s(prepare->reopened)));
  }
  if (prepare->untangle.pairs_after > 0) {
    out.push_back(fmt::format("the head self-intersects: {} face pair{} left after the repair",
                              prepare->untangle.pairs_after,
                              plural_s(prepare->untangle.pairs_after)));
  }
  return out;
}

std::vector<std::string> AvatarReport::summary() const {
  std::vector<std::string> out;
  const FusionReport& r = fusion;
  out.push_back(
      fmt::format("align: head scale {:.4g}{}", align.scale, align.clamped ? " (clamped)" : ""));
  out.push_back(fmt::format("F1: {} vertices, {} faces ({})", r.f1_vertices, r.f1_faces,
                            band_text(r.head_rings, band_width)));
  out.push_back(fmt::format("F2: {} vertices, {} faces ({})", r.f2_vertices, r.f2_faces,
                            band_text(r.body_rings, band_width)));
  out.push_back(fmt::format(
      "Fc: {} vertices, {} faces ({} fusion: {} of F1, {} of F2, {} added at crossings; {} rim "
      "faces split)",
      r.fc_vertices, r.fc_faces, to_string(r.variant), r.inherited_f1, r.inherited_f2,
      r.vertices_added, r.rim_faces_split));
  out.push_back(
      fmt::format("rims: largest normal angle across A and B {:.1f} deg (inputs there {:.1f} deg)",
                  r.rim_angle_deg, r.input_rim_angle_deg));
  out.push_back(seam_text(r));
  out.push_back(fmt::format("result: {} vertices, {} faces; {}", r.output_vertices, r.output_faces,
                            topology.summary()));
  out.push_back(rig_text(rig));
  if (skin_tone) {
    out.push_back(fmt::format(
        "colour: the head's own; the body in the skin tone of the neck, sRGB ({}, {}, {})",
        skin_tone->r, skin_tone->g, skin_tone->b));
  }
  return out;
}

std::vector<std::string> AvatarReport::warnings() const {
  std::vector<std::string> out;
  if (align.clamped) out.push_back(align.reason);
  if (!fusion.fallback.empty()) out.push_back("no FCF fusion, fell back to the " + fusion.fallback);
  if (fusion.seam_intersections > 0) {
    out.push_back(fmt::format(
        "the fused seam self-intersects: {} face pair{} left ({} transition faces checked)",
        fusion.seam_intersections, plural_s(fusion.seam_intersections), fusion.fc_faces));
  }
  return out;
}

}  // namespace booth::core

// SPDX-License-Identifier: Apache-2.0
#include "booth/core/head.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>
#include <vector>

#include "booth/core/animation.hpp"
#include "booth/core/clean.hpp"
#include "booth/core/frame.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/skin.hpp"
#include "booth/core/topology.hpp"
#include "text_format.hpp"

namespace booth::core {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

using detail::num;
using detail::vec;

double angle_deg(const Vec3d& a, const Vec3d& b) {
  // atan2 of |a x b| and a.b: accurate also for tiny angles, where acos is not.
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kDeg;
}

// An orthonormal frame (side, up, front) as the columns of a matrix, from an up direction and a
// front projected across it.
Eigen::Matrix3d frame_of(const Vec3d& up, const Vec3d& front, const char* what) {
  const Vec3d f = front - front.dot(up) * up;
  if (!(f.norm() > std::sin(1.0 / kDeg) * front.norm())) {  // also for a zero front
    throw std::invalid_argument(std::string("align_head_to_template: ") + what + " " + vec(front) +
                                " lies along its neck normal " + vec(up) +
                                ": the turn about the normal is undefined");
  }
  Eigen::Matrix3d m;
  m.col(2) = f.normalized();
  m.col(1) = up;
  m.col(0) = up.cross(m.col(2));
  return m;
}
}  // namespace

TemplateNeck template_neck(const config::BodyTemplate& tpl) {
  const Eigen::Affine3d t = booth_frame_transform(tpl.up, tpl.front, tpl.units);
  const Eigen::Matrix3d rotation = t.linear() / config::metres_per_unit(tpl.units);
  TemplateNeck neck;
  neck.center = t * Vec3d(tpl.neck.center[0], tpl.neck.center[1], tpl.neck.center[2]);
  neck.normal =
      (rotation * Vec3d(tpl.neck.normal[0], tpl.neck.normal[1], tpl.neck.normal[2])).normalized();
  neck.front = Vec3d::UnitZ();  // the template's front axis, in the booth's frame by definition
  neck.radius = tpl.neck.radius * config::metres_per_unit(tpl.units);
  neck.scale_min = tpl.head_scale.min;
  neck.scale_max = tpl.head_scale.max;
  return neck;
}

namespace {

// The TOML's joints as a skeleton: parent names to indices (the loader checked that each parent
// comes first), positions in the mesh file's frame.
Skeleton skeleton_of(const config::TemplateRig& rig) {
  Skeleton skeleton;
  for (const config::RigJointSpec& spec : rig.joints) {
    Joint j;
    j.name = spec.name;
    j.parent = -1;
    if (!spec.parent.empty()) j.parent = static_cast<int>(*skeleton.find(spec.parent));
    j.position = Vec3d(spec.position[0], spec.position[1], spec.position[2]);
    skeleton.joints.push_back(std::move(j));
  }
  return skeleton;
}

// The rig of a template whose mesh has been read with its skin: the skeleton and the head, both
// moved into the booth's frame by `to_booth`, every skin checked against the skeleton.
TemplateRigging load_rigging(const config::TemplateRig& rig, SkinWeights body_skin,
                             const TriMesh& body, const std::string& body_name,
                             const Eigen::Affine3d& to_booth) {
  TemplateRigging out;
  out.name = rig.name;
  out.skeleton = skeleton_of(rig);
  check_skeleton(out.skeleton, rig.head_path.parent_path().string() + " [rig]");
  transform_skeleton(out.skeleton, to_booth);
  try {
    static_cast<void>(walk_cycle(out.skeleton));  // every rigged set carries the walk
  } catch (const SkinError& e) {
    throw TemplateError(body_name + ": [rig]: " + e.what());
  }
  check_skin(body_skin, body.vertex_count(), out.skeleton.size(), body_name);
  out.skin = std::move(body_skin);
  SkinnedMesh head = read_skinned_mesh(rig.head_path);
  check_skin(head.skin, head.mesh.vertex_count(), out.skeleton.size(), rig.head_path.string());
  if (head.mesh.empty())
    throw TemplateError(rig.head_path.string() + ": the rig's head has no faces");
  apply_transform(head.mesh, to_booth);
  out.head = std::move(head.mesh);
  out.head_skin = std::move(head.skin);
  return out;
}

}  // namespace

LoadedTemplate load_template(const config::BodyTemplate& tpl) {
  const std::string name = tpl.mesh_path.string();
  LoadedTemplate out;
  SkinWeights body_skin;
  if (tpl.rig) {
    SkinnedMesh skinned = read_skinned_mesh(tpl.mesh_path);
    out.mesh = std::move(skinned.mesh);
    body_skin = std::move(skinned.skin);
  } else {
    out.mesh = read_mesh(tpl.mesh_path);
  }
  const Eigen::Affine3d to_booth = to_booth_frame(out.mesh, tpl.up, tpl.front, tpl.units);
  if (tpl.rig) out.rig = load_rigging(*tpl.rig, std::move(body_skin), out.mesh, name, to_booth);
  out.neck = template_neck(tpl);
  const TopologyReport topo = check_topology(out.mesh);
  if (!topo.clean()) {
    throw TemplateError(name + ": the template mesh is not a clean manifold (" + topo.summary() +
                        ")");
  }
  if (topo.components != 1) {
    throw TemplateError(name + ": the template mesh has " + std::to_string(topo.components) +
                        " components, expected 1");
  }
  if (topo.boundary_loops == 0) {
    throw TemplateError(name +
                        ": the template mesh is closed: a body template needs exactly one "
                        "boundary loop, its neck hole");
  }
  if (topo.boundary_loops != 1) {
    throw TemplateError(name + ": the template mesh has " + std::to_string(topo.boundary_loops) +
                        " boundary loops: a body template needs exactly one, its neck hole");
  }
  out.neck_loop = boundary_loops(out.mesh).front();
  out.measured = measure_loop(out.mesh, out.neck_loop);
  const double dist = (out.measured.centroid - out.neck.center).norm();
  const double turn = angle_deg(out.measured.normal, out.neck.normal);
  const double ratio = out.measured.radius / out.neck.radius;
  if (dist > 0.1 * out.neck.radius || !(turn <= 10.0) || !(ratio >= 0.9 && ratio <= 1.1)) {
    throw TemplateError(name + ": the mesh's neck hole (centre " + vec(out.measured.centroid) +
                        ", normal " + vec(out.measured.normal) + ", radius " +
                        num(out.measured.radius) +
                        " m) does not match the template's [neck] "
                        "(centre " +
                        vec(out.neck.center) + ", normal " + vec(out.neck.normal) + ", radius " +
                        num(out.neck.radius) +
                        " m, in the booth's frame): allowed are 10% of the radius, 10 degrees "
                        "and 10% of the radius");
  }
  return out;
}

Plane head_neck_plane(const TriMesh& head, double fraction, const Vec3d& up) {
  const double len = up.norm();
  if (!(fraction > 0.0 && fraction < 1.0) || !std::isfinite(len) || len == 0.0) {
    throw CutError("head_neck_plane: fraction " + num(fraction) + ", up " + vec(up) +
                   ": the fraction must be in (0, 1), up finite and not zero");
  }
  const Vec3d u = up / len;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const Face& t : head.faces) {
    for (const std::uint32_t v : t) {
      const double h = u.dot(head.positions[v].cast<double>());
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  }
  if (!(lo < hi)) throw CutError("head_neck_plane: the head has no extent along up " + vec(up));
  return Plane{u * (lo + fraction * (hi - lo)), -u};
}

PrepareParams reconstruction_prepare_params(const HeadFrame& frame) {
  PrepareParams p;
  p.fill.max_loop_vertices = 8192;
  p.fill.refine = true;
  p.fill.check_intersections = true;
  p.neck_search = std::max(0.0, 0.75 * (frame.chin - frame.neck.point).dot(frame.up));
  p.reopen_rounds = 6;
  p.untangle_rounds = 6;
  return p;
}

namespace {

void add_fill(FillReport& to, const FillReport& r) {
  to.loops_filled += r.loops_filled;
  to.faces_added += r.faces_added;
  to.vertices_added += r.vertices_added;
  to.largest_loop = std::max(to.largest_loop, r.largest_loop);
  to.max_dihedral_deg = std::max(to.max_dihedral_deg, r.max_dihedral_deg);
  to.area_added += r.area_added;
  to.patches_remade += r.patches_remade;
  to.patches_crossing += r.patches_crossing;
  to.intersections += r.intersections;
  to.crossing_rims.insert(to.crossing_rims.end(), r.crossing_rims.begin(), r.crossing_rims.end());
}

// The plane of prepare_head's search (see head.hpp) on `head` as it is, or nullopt when no height
// qualifies; sets the report's shift, roundness and sections tried.
std::optional<Plane> search_neck_plane(const TriMesh& head, const Plane& plane,
                                       const PrepareParams& params, PrepareReport& r) {
  const Vec3d n = plane.normal.normalized();
  struct Sample {
    double shift = 0.0, area = 0.0, roundness = 0.0;
    bool one = false;  // one closed curve
  };
  std::vector<Sample> samples(params.neck_samples);
  double largest = 0.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    Sample& s = samples[i];
    s.shift = params.neck_search * static_cast<double>(i) / static_cast<double>(samples.size() - 1);
    const std::vector<SectionCurve> curves =
        plane_section(head, Plane{plane.point - s.shift * n, plane.normal});
    s.one = curves.size() == 1 && curves[0].closed;
    if (!curves.empty()) {
      s.area = curves[0].area;
      s.roundness = curves[0].roundness();
      // The largest curve at any height tried, one or not: a window where only a bump of the end
      // cap is one curve has no eligible height.
      largest = std::max(largest, s.area);
    }
  }
  r.sections_tried += samples.size();
  // One curve around most of the neck: not a bump of the end cap, not the neck crossed by noise
  // or by a hole.
  auto eligible = [&](const Sample& s) { return s.one && s.area >= 0.5 * largest; };
  double best = 0.0;
  for (const Sample& s : samples) {
    if (eligible(s)) best = std::max(best, s.roundness);
  }
  for (const Sample& s : samples) {
    if (eligible(s) && s.roundness >= 0.9 * best) {
      r.neck_shift = s.shift;
      r.neck_roundness = s.roundness;
      return Plane{plane.point - s.shift * n, plane.normal};
    }
  }
  return std::nullopt;
}

PrepareReport prepare_once(TriMesh& head, const Plane& neck_plane, const PrepareParams& params) {
  TriMesh work = head;
  PrepareReport r;
  std::optional<Plane> plane;
  if (params.neck_search > 0.0) plane = search_neck_plane(work, neck_plane, params, r);
  if (!plane) {
    // No height whose section is one closed curve (or no search): every hole reaching the kept
    // side is filled first, so that the cut crosses patches, not rims, and the search is made
    // again on the filled head.
    const Vec3d n = neck_plane.normal.normalized();
    std::vector<BoundaryLoop> before;
    for (BoundaryLoop& loop : boundary_loops(work)) {
      const bool kept =
          std::any_of(loop.vertices.begin(), loop.vertices.end(), [&](std::uint32_t v) {
            return n.dot(work.positions[v].cast<double>() - neck_plane.point) < 0.0;
          });
      if (kept) before.push_back(std::move(loop));
    }
    r.fill = fill_holes(work, before, params.fill);
    if (params.neck_search > 0.0) plane = search_neck_plane(work, neck_plane, params, r);
  }
  if (!plane) {
    plane = neck_plane;
    const std::vector<SectionCurve> curves = plane_section(work, *plane);
    if (!curves.empty()) r.neck_roundness = curves[0].roundness();
    r.sections_tried += 1;
  }
  CutParams cut = params.cut;
  cut.require_one_loop = true;
  r.cut = cut_by_plane(work, *plane, cut);
  std::vector<BoundaryLoop> holes;
  for (const BoundaryLoop& loop : boundary_loops(work)) {
    // Loops start at their smallest vertex, so the neck is the loop that starts where it does.
    if (loop.vertices.front() != r.cut.loop.vertices.front()) holes.push_back(loop);
  }
  add_fill(r.fill, fill_holes(work, holes, params.fill));
  r.neck = r.cut.loop;
  r.neck_shape = measure_loop(work, r.neck);
  head = std::move(work);
  return r;
}

}  // namespace

PrepareReport prepare_head(TriMesh& head, const Plane& neck_plane, const PrepareParams& params) {
  const double len = neck_plane.normal.norm();
  if (!std::isfinite(len) || len == 0.0 || !neck_plane.point.allFinite()) {
    throw CutError("prepare_head: neck plane through " + vec(neck_plane.point) + " with normal " +
                   vec(neck_plane.normal) + ": the normal must be finite and not zero");
  }
  if (!(params.neck_search >= 0.0 && std::isfinite(params.neck_search)) ||
      (params.neck_search > 0.0 && params.neck_samples < 2)) {
    throw CutError("prepare_head: neck_search = " + num(params.neck_search) +
                   ", neck_samples = " + std::to_string(params.neck_samples) +
                   ": the search must be finite and >= 0, with at least 2 samples");
  }
  TriMesh work = head;
  // The preparation kept, repaired locally where it still self-intersects (untangle.hpp).
  auto finish = [&](TriMesh& done, PrepareReport r) {
    if (params.untangle_rounds > 0) {
      std::vector<std::uint8_t> fixed(done.positions.size(), 0);
      for (const std::uint32_t v : r.neck.vertices) fixed[v] = 1;
      UntangleParams up;
      up.fill = params.fill;
      up.rounds = params.untangle_rounds;
      r.untangle = untangle(done, fixed, {}, up);
      for (std::uint32_t& v : r.neck.vertices) v = r.untangle.vertex_map[v];
      for (std::uint32_t& v : r.cut.loop.vertices) v = r.untangle.vertex_map[v];
      r.untangle.vertex_map.clear();
      r.neck_shape = measure_loop(done, r.neck);
    }
    head = std::move(done);
    return r;
  };
  // A preparation whose patches cross the head (FillReport::patches_crossing: every way of
  // making one crossed) is kept as the best so far and tried again reopened, like a pinch: the
  // folded, noisy rim around such a hole goes with the ring, and the wider hole's rim is plainer.
  std::optional<std::pair<TriMesh, PrepareReport>> best;
  std::vector<Vec3f> crossing;  // the rims to open wider in the next round (none: every rim)
  for (int round = 0;; ++round) {
    crossing.clear();
    try {
      TriMesh done = work;
      PrepareReport r = prepare_once(done, neck_plane, params);
      r.reopened = round;
      if (!best || r.fill.intersections < best->second.fill.intersections) {
        best.emplace(std::move(done), r);
      }
      if (best->second.fill.patches_crossing == 0 || round >= params.reopen_rounds) {
        return finish(best->first, best->second);
      }
      crossing = r.fill.crossing_rims;
    } catch (const HoleError&) {
      if (round >= params.reopen_rounds) {
        if (!best) throw;
        return finish(best->first, best->second);
      }
    } catch (const CutError&) {
      // After a reopening for crossing patches: the rings taken away reached the plane. The
      // best preparation so far stands.
      if (!best) throw;
      return finish(best->first, best->second);
    }
    {
      // Two rings of faces taken away around the rims of the patches that crossed (found by
      // position: the cut renumbered them), or, after a pinch, one around every boundary.
      std::vector<std::uint8_t> border(work.positions.size(), 0);
      std::size_t marked = 0;
      if (!crossing.empty()) {
        auto key = [](const Vec3f& p) { return std::array<float, 3>{p.x(), p.y(), p.z()}; };
        std::vector<std::array<float, 3>> rims;
        for (const Vec3f& p : crossing) rims.push_back(key(p));
        std::sort(rims.begin(), rims.end());
        for (std::size_t v = 0; v < work.positions.size(); ++v) {
          if (std::binary_search(rims.begin(), rims.end(), key(work.positions[v]))) {
            border[v] = 1;
            ++marked;
          }
        }
      }
      if (marked > 0) {
        // Two rings there: one often leaves the fold (a 30k-face reconstruction: 4 pairs after
        // the best round with one ring, none with two).
        std::vector<std::uint8_t> grown = border;
        for (const Face& f : work.faces) {
          if (border[f[0]] != 0 || border[f[1]] != 0 || border[f[2]] != 0) {
            for (const std::uint32_t v : f) grown[v] = 1;
          }
        }
        border = std::move(grown);
      }
      if (marked == 0) {
        for (const BoundaryLoop& loop : boundary_loops(work)) {
          for (const std::uint32_t v : loop.vertices) border[v] = 1;
        }
      }
      std::erase_if(work.faces, [&](const Face& f) {
        return border[f[0]] != 0 || border[f[1]] != 0 || border[f[2]] != 0;
      });
      (void)remove_unreferenced_vertices(work);
      (void)repair(work);
      (void)remove_fragments(work);
      // repair() splits a pinch into copies of the vertex at one place: the fans round them
      // touch there (a self-intersection, though no face crosses another). Their faces go too,
      // until no two vertices share a place (a few rounds at most).
      for (int pass = 0; pass < 4; ++pass) {
        std::vector<std::uint32_t> order(work.positions.size());
        for (std::uint32_t v = 0; v < order.size(); ++v) order[v] = v;
        auto place = [&](std::uint32_t v) {
          const Vec3f& p = work.positions[v];
          return std::array<float, 3>{p.x(), p.y(), p.z()};
        };
        std::sort(order.begin(), order.end(),
                  [&](std::uint32_t a, std::uint32_t b) { return place(a) < place(b); });
        std::vector<std::uint8_t> twin(work.positions.size(), 0);
        std::size_t twins = 0;
        for (std::size_t i = 1; i < order.size(); ++i) {
          if (place(order[i]) == place(order[i - 1])) {
            twin[order[i]] = twin[order[i - 1]] = 1;
            ++twins;
          }
        }
        if (twins == 0) break;
        std::erase_if(work.faces, [&](const Face& f) {
          return twin[f[0]] != 0 || twin[f[1]] != 0 || twin[f[2]] != 0;
        });
        (void)remove_unreferenced_vertices(work);
        (void)repair(work);
        (void)remove_fragments(work);
      }
    }
  }
}

AlignReport align_head_to_template(TriMesh& head, const BoundaryLoop& neck, const TemplateNeck& tpl,
                                   const AlignParams& params) {
  if (!(tpl.scale_min > 0.0 && tpl.scale_min <= tpl.scale_max) || !std::isfinite(tpl.scale_max)) {
    throw std::invalid_argument("align_head_to_template: head scale range [" + num(tpl.scale_min) +
                                ", " + num(tpl.scale_max) + "]: must be 0 < min <= max");
  }
  if (!(tpl.radius > 0.0) || tpl.normal.norm() == 0.0) {
    throw std::invalid_argument("align_head_to_template: the template's neck hole has radius " +
                                num(tpl.radius) + " and normal " + vec(tpl.normal) +
                                ": needs a radius > 0 and a normal");
  }
  AlignReport r;
  r.before = measure_loop(head, neck);
  if (!(r.before.area > 0.0)) {
    throw std::invalid_argument("align_head_to_template: the head's neck loop (" +
                                std::to_string(neck.vertices.size()) +
                                " vertices) encloses no area: it has no normal");
  }
  const Eigen::Matrix3d from = frame_of(-r.before.normal, params.head_front, "the head's front");
  const Eigen::Matrix3d to = frame_of(tpl.normal.normalized(), tpl.front, "the template's front");
  r.rotation = to * from.transpose();
  r.rotation_deg = Eigen::AngleAxisd(r.rotation).angle() * kDeg;

  r.raw_scale = tpl.radius / r.before.radius;
  r.scale = std::clamp(r.raw_scale, tpl.scale_min, tpl.scale_max);
  r.clamped = r.scale != r.raw_scale;
  const std::string ratio = "neck radius ratio " + num(r.raw_scale) + " (template " +
                            num(tpl.radius) + " m / head loop " + num(r.before.radius) + " m)";
  std::string range = "[";
  range += num(tpl.scale_min);
  range += ", ";
  range += num(tpl.scale_max);
  range += "]";
  if (!r.clamped) {
    r.reason = ratio + ", within the template's head_scale range " + range;
  } else if (r.raw_scale > tpl.scale_max) {
    r.reason = ratio + " is above the template's head_scale.max " + num(tpl.scale_max) +
               ": clamped to " + num(r.scale) + " (the head stays smaller than the hole)";
  } else {
    r.reason = ratio + " is below the template's head_scale.min " + num(tpl.scale_min) +
               ": clamped to " + num(r.scale) + " (the head stays larger than the hole)";
  }

  r.translation = tpl.center - r.scale * (r.rotation * r.before.centroid);
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  t.linear() = r.scale * r.rotation;
  t.translation() = r.translation;
  apply_transform(head, t);

  r.after = measure_loop(head, neck);
  r.centroid_error = (r.after.centroid - tpl.center).norm();
  r.normal_error_deg = angle_deg(-r.after.normal, tpl.normal);
  return r;
}

}  // namespace booth::core

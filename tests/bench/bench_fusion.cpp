// SPDX-License-Identifier: Apache-2.0
// bench_fusion: the paper's Table 1 on our meshes, and the fusion targets.
//
// The bundled Igea head (tests/data/igea-head.ply), simplified to --faces (default 50,000, the
// issue's "50,000-face head"), cut at its neck, holes filled, aligned onto the default template
// (config/bodies/makehuman) and fused with both variants (core/fusion.hpp). Printed per variant:
// F1, F2, Fc vertices and faces (Table 1), vertices added at crossings and as a share of the
// head's vertices, the largest normal angle across the rims, CGAL's count of self-intersecting
// face pairs, the fusion time (median of --runs runs on this one thread), then the time of a whole
// LOD set (default ladder) built from the improved fusion's result (median of --lod-runs) and each
// level's topology. Each time is printed twice: the wall clock (steady_clock) and the CPU time of
// this thread (CLOCK_THREAD_CPUTIME_ID), both medians of the same runs. On a shared machine the
// wall clock stretches with the load (the thread waits for a core) and the CPU time does not:
// the CPU time is the one-core figure the targets mean; the wall clock equals it on an idle core.
// With --recon FILE the head is a reconstruction in the first camera frame (as boothd's spool
// holds it: tests/data/igea-recon-30k.ply, or a job's head.ply) prepared by the avatar chain as the
// appliance's fuse step does (core/avatar.hpp, NeckCut::kHeadFrame: head frame, booth frame, neck
// cut with the search, holes filled and refined), at its own size unless --faces is given. "s.i."
// is CGAL's count of self-intersecting pairs in the whole result, "seam s.i." the product's own
// check of the seam (core/intersect.hpp; its time, of the last run, is "seam ms", included in "fuse
// ms"). With --compare FACES (and --recon): the same reconstruction simplified to FACES first,
// prepared, fused (improved) and given its LOD set; its LOD0 and the full head's are measured
// against the reconstruction itself, both ways (surface_distance.hpp), over the head above the
// fusion band, in the full head's aligned frame: what a smaller head before the fusion costs the
// finest level.
//
// usage: bench_fusion [--faces N] [--runs N] [--lod-runs N] [--band-width M] [--recon FILE]
//                     [--compare FACES]

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <spdlog/fmt/fmt.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <ctime>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/config/lod_ladder.hpp"
#include "booth/core/avatar.hpp"
#include "booth/core/fusion.hpp"
#include "booth/core/head.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/topology.hpp"

namespace {

using booth::core::TriMesh;

std::size_t self_intersections(const TriMesh& m) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
  Mesh sm;
  std::vector<Mesh::Vertex_index> vs;
  for (const booth::core::Vec3f& p : m.positions)
    vs.push_back(sm.add_vertex({p.x(), p.y(), p.z()}));
  for (const booth::core::Face& f : m.faces) (void)sm.add_face(vs[f[0]], vs[f[1]], vs[f[2]]);
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(pairs));
  return pairs.size();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// This thread's CPU time, milliseconds.
double thread_cpu_ms() {
  timespec t{};
  (void)clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

double wall_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Wall and CPU time of each of n calls of fn, medians.
struct Timing {
  double wall = 0.0, cpu = 0.0;
};

template <class Fn>
Timing time_runs(int n, Fn&& fn) {
  std::vector<double> wall;
  std::vector<double> cpu;
  for (int i = 0; i < std::max(1, n); ++i) {
    const double w0 = wall_ms();
    const double c0 = thread_cpu_ms();
    fn();
    cpu.push_back(thread_cpu_ms() - c0);
    wall.push_back(wall_ms() - w0);
  }
  return {median(wall), median(cpu)};
}

namespace core = booth::core;

// A head cut, filled and aligned onto the template by the avatar chain's first half
// (core::prepare_avatar_head, as `booth fuse` does for a head scan and boothd's fuse step for a
// reconstruction) and the alignment of its second; the fusion itself is timed apart, per variant.
struct Prepared {
  TriMesh head;
  core::BoundaryLoop neck;
  core::AlignReport align;
  std::string what;
  Eigen::Matrix3d r0 = Eigen::Matrix3d::Identity();  // into the booth's frame, before align
};

// The chain's parameters: a reconstruction is turned into the booth's frame by its head frame and
// cut at its neck plane with the search (NeckCut::kHeadFrame, as boothd); the bundled scan, in
// the booth's frame already, is cut at 0.2 of its height (NeckCut::kFraction, booth fuse's).
core::AvatarParams chain_params(bool recon) {
  core::AvatarParams ap;
  if (recon) {
    ap.neck = core::NeckCut::kHeadFrame;
    ap.orient_by_head_frame = true;
  }
  return ap;
}

// What the preparation did, for the bench's first line.
std::string prepared_text(const std::string& name, const core::PreparedHeadReport& r) {
  if (!r.head_frame) return name;
  const core::PrepareReport& prep = *r.prepare;
  const core::UntangleReport& u = prep.untangle;
  return fmt::format(
      "{} ({} faces), neck cut {:.1f} mm above the head frame's plane, roundness {:.2f}, {} "
      "holes filled ({} patches crossing, {} pairs), {} reopen rounds; untangled: {} -> {} "
      "pairs in {} rounds ({} faces taken away, {} holes refilled, {:.0f} ms)",
      name, r.head_faces, prep.neck_shift * 1e3, prep.neck_roundness, prep.fill.loops_filled,
      prep.fill.patches_crossing, prep.fill.intersections, prep.reopened, u.pairs_before,
      u.pairs_after, u.rounds, u.faces_removed, u.holes_filled, u.ms);
}

Prepared prepare(TriMesh head, bool recon, const std::string& name,
                 const core::LoadedTemplate& tpl) {
  core::PreparedHead ph = core::prepare_avatar_head(std::move(head), chain_params(recon));
  Prepared p;
  p.what = prepared_text(name, ph.report);
  if (ph.report.head_frame) {  // the rotation the chain turned the reconstruction by
    const core::HeadFrame& f = ph.report.head_frame->frame;
    p.r0.row(0) = f.left.transpose();
    p.r0.row(1) = f.up.transpose();
    p.r0.row(2) = f.front.transpose();
  }
  p.align = core::align_head_to_template(ph.mesh, ph.neck, tpl.neck);
  p.head = std::move(ph.mesh);
  p.neck = std::move(ph.neck);
  return p;
}

std::string distance_text(const core::SurfaceDistance& d) {
  return fmt::format(
      "A->B mean {:.3f} / RMS {:.3f} / max {:.2f} mm, B->A mean {:.3f} / RMS {:.3f} "
      "/ max {:.2f} mm",
      d.a_to_b.mean * 1e3, d.a_to_b.rms * 1e3, d.a_to_b.max * 1e3, d.b_to_a.mean * 1e3,
      d.b_to_a.rms * 1e3, d.b_to_a.max * 1e3);
}

// The source head's point p as the prepared, aligned head has it, and back.
booth::core::Vec3d to_aligned(const Prepared& p, const booth::core::Vec3d& x) {
  return p.align.scale * (p.align.rotation * (p.r0 * x)) + p.align.translation;
}
booth::core::Vec3d to_source(const Prepared& p, const booth::core::Vec3d& x) {
  return p.r0.transpose() * (p.align.rotation.transpose() * (x - p.align.translation)) /
         p.align.scale;
}

// The faces of m with every vertex above the plane y = y0 (the head above the fusion band).
TriMesh above(const TriMesh& m, double y0) {
  TriMesh out;
  out.positions = m.positions;
  for (const booth::core::Face& f : m.faces) {
    if (m.positions[f[0]].y() > y0 && m.positions[f[1]].y() > y0 && m.positions[f[2]].y() > y0) {
      out.faces.push_back(f);
    }
  }
  (void)booth::core::remove_unreferenced_vertices(out);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_fusion: Table 1 (original and improved FCF fusion) and the fusion targets"};
  std::size_t faces = 50000;
  int runs = 5;
  int lod_runs = 3;
  std::size_t compare = 0;
  double band_width = booth::core::FusionParams{}.band_width;
  app.add_option("--faces", faces, "simplify the head to this many faces first (default 50000)");
  app.add_option("--runs", runs, "fusions per variant; the median time is shown (default 5)");
  app.add_option("--lod-runs", lod_runs, "LOD sets built; the median time is shown (default 3)");
  app.add_option("--band-width", band_width, "FusionParams::band_width, metres (default 0.03)");
  std::string recon;
  auto* faces_opt = app.get_option("--faces");
  app.add_option("--recon", recon,
                 "a reconstructed head (first camera frame, metres), prepared as boothd does");
  app.add_option("--compare", compare,
                 "with --recon: also the head simplified to this many faces first, its LOD0 "
                 "measured against the full head's fused mesh and LOD0");
  CLI11_PARSE(app, argc, argv);
  const std::string root = BOOTH_SOURCE_DIR;

  const core::LoadedTemplate tpl = core::load_template(
      booth::config::load_body_template(root + "/config/bodies/makehuman/makehuman.toml"));
  TriMesh head = core::read_mesh(recon.empty() ? root + "/tests/data/igea-head.ply" : recon);
  const TriMesh source = head;
  if (recon.empty() || faces_opt->count() > 0) {
    core::SimplifyParams sp;
    sp.target_faces = faces;
    (void)core::simplify(head, sp);
  }
  const Prepared p = prepare(
      head, !recon.empty(),
      recon.empty() ? fmt::format("igea-head.ply simplified to {} faces", faces) : recon, tpl);
  fmt::print(
      "head: {}; cut and aligned: {} vertices, {} faces (scale {:.3g}{}), CGAL s.i. {}; body: "
      "makehuman, {} vertices, {} faces; band width {} m\n\n",
      p.what, p.head.vertex_count(), p.head.face_count(), p.align.scale,
      p.align.clamped ? ", clamped" : "", self_intersections(p.head), tpl.mesh.vertex_count(),
      tpl.mesh.face_count(), band_width);

  fmt::print(
      "{:<9} {:>7} {:>7} {:>6} {:>6} {:>7} {:>7} {:>6} {:>7} {:>7} {:>7} {:>6} {:>9} {:>9} "
      "{:>8} {:>8} {}\n",
      "variant", "F1 v", "F1 f", "F2 v", "F2 f", "Fc v", "Fc f", "added", "% head", "rim deg",
      "in deg", "s.i.", "seam s.i.", "untangle", "wall ms", "cpu ms", "fallback");
  TriMesh improved;
  Timing fuse_t[2];
  for (const core::FusionVariant variant :
       {core::FusionVariant::kOriginal, core::FusionVariant::kImproved}) {
    core::FusionParams params;
    params.variant = variant;
    params.band_width = band_width;
    core::FusionResult r;
    const Timing t =
        time_runs(runs, [&] { r = core::fuse(p.head, p.neck, tpl.mesh, tpl.neck_loop, params); });
    const core::FusionReport& rep = r.report;
    fuse_t[variant == core::FusionVariant::kImproved ? 1 : 0] = t;
    fmt::print(
        "{:<9} {:>7} {:>7} {:>6} {:>6} {:>7} {:>7} {:>6} {:>6.2f}% {:>7.1f} {:>7.1f} {:>6} "
        "{:>9} {:>9} {:>8.1f} {:>8.1f} {}\n",
        core::to_string(variant), rep.f1_vertices, rep.f1_faces, rep.f2_vertices, rep.f2_faces,
        rep.fc_vertices, rep.fc_faces, rep.vertices_added,
        100.0 * static_cast<double>(rep.vertices_added) /
            static_cast<double>(p.head.vertex_count()),
        rep.rim_angle_deg, rep.input_rim_angle_deg, self_intersections(r.mesh),
        rep.seam_intersections,
        fmt::format("{}->{}", rep.untangle.pairs_before, rep.untangle.pairs_after), t.wall, t.cpu,
        rep.fallback.empty() ? "none" : rep.fallback);
    if (variant == core::FusionVariant::kImproved) improved = r.mesh;
  }
  fmt::print("\nimproved / original fusion time: {:.2f} wall, {:.2f} CPU\n",
             fuse_t[1].wall / fuse_t[0].wall, fuse_t[1].cpu / fuse_t[0].cpu);
  fmt::print(
      "targets: improved adds <= 5% of the head's vertices; fusion < 100 ms; LOD set < 1 s; "
      "zero topology defects on every level\n\n");

  core::LodSet set;
  const Timing lod_t = time_runs(
      lod_runs, [&] { set = core::build_lod_set(improved, booth::config::default_ladder()); });
  fmt::print(
      "LOD set of the improved fusion ({} faces), default ladder, median of {}: {:.0f} ms wall, "
      "{:.0f} ms CPU\n",
      improved.face_count(), std::max(1, lod_runs), lod_t.wall, lod_t.cpu);
  for (const core::LodLevel& level : set.levels) {
    const core::TopologyReport topo = core::check_topology(level.mesh);
    fmt::print("  {:<6} {:>7} faces  {:>8.1f} ms  RMS {:.3f} mm  max {:.3f} mm  {}\n", level.name,
               level.mesh.face_count(), level.build_ms + level.error_ms, level.error.rms_m * 1e3,
               level.error.max_m * 1e3, topo.summary());
  }

  if (compare > 0 && !recon.empty()) {
    TriMesh small = source;
    core::SimplifyParams sp;
    sp.target_faces = compare;
    (void)core::simplify(small, sp);
    const Prepared q =
        prepare(small, true, fmt::format("{} simplified to {}", recon, compare), tpl);
    const core::FusionResult f = core::fuse(q.head, q.neck, tpl.mesh, tpl.neck_loop);
    const core::LodSet s2 = core::build_lod_set(f.mesh, booth::config::default_ladder());
    const TriMesh& lod0_full = set.levels.front().mesh;
    const TriMesh& lod0_small = s2.levels.front().mesh;
    fmt::print(
        "\nthe head at {} faces first: {}; fused {} faces, CGAL s.i. {}, seam s.i. {}; LOD0 {} "
        "faces\n",
        compare, q.what, f.mesh.face_count(), self_intersections(f.mesh),
        f.report.seam_intersections, lod0_small.face_count());
    // Both LOD0s against the reconstruction itself, in the full head's aligned frame (the small
    // head's LOD0 carried back through its own alignment and forward through the full head's:
    // the two preparations cut and align a little differently), over the head above the
    // fusion band (5 cm above the template's neck hole).
    const double y0 = tpl.neck.center.y() + 0.05;
    TriMesh ref = source;
    for (booth::core::Vec3f& v : ref.positions) v = to_aligned(p, v.cast<double>()).cast<float>();
    TriMesh small0 = lod0_small;
    for (booth::core::Vec3f& v : small0.positions) {
      v = to_aligned(p, to_source(q, v.cast<double>())).cast<float>();
    }
    const TriMesh ref_head = above(ref, y0);
    fmt::print(
        "  against the reconstruction ({} faces above y = {:.3f} m, the avatar's scale), A = LOD0 "
        "above it:\n",
        ref_head.face_count(), y0);
    fmt::print("    full head's LOD0:        {}\n",
               distance_text(core::surface_distance(above(lod0_full, y0), ref_head)));
    fmt::print("    head at {} first, LOD0: {}\n", compare,
               distance_text(core::surface_distance(above(small0, y0), ref_head)));
    fmt::print("    full head's fused mesh:  {}\n",
               distance_text(core::surface_distance(above(improved, y0), ref_head)));
  }
  return 0;
}

// bench_fusion: the paper's Table 1 on our meshes, and the fusion targets.
//
// The bundled Igea head (tests/data/igea-head.ply), simplified to --faces (default 50,000, the
// issue's "50,000-face head"), cut at its neck, holes filled, aligned onto the default template
// (config/bodies/makehuman) and fused with both variants (core/fusion.hpp). Printed per variant:
// F1, F2, Fc vertices and faces (Table 1), vertices added at crossings and as a share of the
// head's vertices, the largest normal angle across the rims, CGAL's count of self-intersecting
// face pairs, the fusion time (median of --runs runs on this one thread), then the time of a whole
// LOD set (default ladder) built from the improved fusion's result and each level's topology.
// Run it on a quiet machine for absolute times; the variants' ratio is measured in the same run.
// With --recon FILE the head is a reconstruction in the first camera frame (as boothd's spool
// holds it: tests/data/igea-recon-30k.ply, or a job's head.ply) prepared as the appliance's fuse
// step does (firmware/src/daemon/pipeline.cpp: head frame, booth frame, neck cut with the search,
// holes filled and refined), at its own size unless --faces is given. "s.i." is CGAL's count of
// self-intersecting pairs in the whole result, "seam s.i." the product's own check of the seam
// (core/intersect.hpp; its time, of the last run, is "seam ms", included in "fuse ms").
//
// usage: bench_fusion [--faces N] [--runs N] [--band-width M] [--recon FILE]

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <spdlog/fmt/fmt.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/config/lod_ladder.hpp"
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_fusion: Table 1 (original and improved FCF fusion) and the fusion targets"};
  std::size_t faces = 50000;
  int runs = 5;
  double band_width = booth::core::FusionParams{}.band_width;
  app.add_option("--faces", faces, "simplify the head to this many faces first (default 50000)");
  app.add_option("--runs", runs, "fusions per variant; the median time is shown (default 5)");
  app.add_option("--band-width", band_width, "FusionParams::band_width, metres (default 0.03)");
  std::string recon;
  auto* faces_opt = app.get_option("--faces");
  app.add_option("--recon", recon,
                 "a reconstructed head (first camera frame, metres), prepared as boothd does");
  CLI11_PARSE(app, argc, argv);
  namespace core = booth::core;
  const std::string root = BOOTH_SOURCE_DIR;

  const core::LoadedTemplate tpl = core::load_template(
      booth::config::load_body_template(root + "/config/bodies/makehuman/makehuman.toml"));
  TriMesh head = core::read_mesh(recon.empty() ? root + "/tests/data/igea-head.ply" : recon);
  if (recon.empty() || faces_opt->count() > 0) {
    core::SimplifyParams sp;
    sp.target_faces = faces;
    (void)core::simplify(head, sp);
  }
  core::PrepareReport prep;
  std::string what;
  if (recon.empty()) {
    prep = core::prepare_head(head, core::head_neck_plane(head));
    what = fmt::format("igea-head.ply simplified to {} faces", faces);
  } else {
    // As pipeline.cpp's fuse step: into the booth's frame, then its PrepareParams.
    const core::HeadFrameReport hf = core::head_frame(head);
    Eigen::Matrix3d r0;
    r0.row(0) = hf.frame.left.transpose();
    r0.row(1) = hf.frame.up.transpose();
    r0.row(2) = hf.frame.front.transpose();
    for (booth::core::Vec3f& p : head.positions) p = (r0 * p.cast<double>()).cast<float>();
    const core::PrepareParams pp = core::reconstruction_prepare_params(hf.frame);
    prep = core::prepare_head(head, {r0 * hf.frame.neck.point, r0 * hf.frame.neck.normal}, pp);
    what = fmt::format(
        "{} ({} faces), neck cut {:.1f} mm above the head frame's plane, roundness {:.2f}, {} "
        "holes filled",
        recon, head.face_count(), prep.neck_shift * 1e3, prep.neck_roundness,
        prep.fill.loops_filled);
  }
  const core::AlignReport align = core::align_head_to_template(head, prep.neck, tpl.neck);
  fmt::print(
      "head: {}, cut and aligned: {} vertices, {} faces (scale {:.3g}{}); body: makehuman, {} "
      "vertices, {} faces; band width {} m\n\n",
      what, head.vertex_count(), head.face_count(), align.scale, align.clamped ? ", clamped" : "",
      tpl.mesh.vertex_count(), tpl.mesh.face_count(), band_width);

  fmt::print(
      "{:<9} {:>7} {:>7} {:>6} {:>6} {:>7} {:>7} {:>6} {:>7} {:>9} {:>9} {:>6} {:>9} {:>9} {:>8} "
      "{}\n",
      "variant", "F1 v", "F1 f", "F2 v", "F2 f", "Fc v", "Fc f", "added", "% head", "rim deg",
      "input deg", "s.i.", "seam s.i.", "fuse ms", "seam ms", "fallback");
  TriMesh improved;
  double ms[2] = {0.0, 0.0};
  for (const core::FusionVariant variant :
       {core::FusionVariant::kOriginal, core::FusionVariant::kImproved}) {
    core::FusionParams params;
    params.variant = variant;
    params.band_width = band_width;
    std::vector<double> times;
    core::FusionResult r;
    for (int i = 0; i < runs; ++i) {
      r = core::fuse(head, prep.neck, tpl.mesh, tpl.neck_loop, params);
      times.push_back(r.report.fuse_ms);
    }
    const core::FusionReport& rep = r.report;
    const double t = median(times);
    ms[variant == core::FusionVariant::kImproved ? 1 : 0] = t;
    fmt::print(
        "{:<9} {:>7} {:>7} {:>6} {:>6} {:>7} {:>7} {:>6} {:>6.2f}% {:>9.1f} {:>9.1f} {:>6} "
        "{:>9} {:>9.1f} {:>8.1f} {}\n",
        core::to_string(variant), rep.f1_vertices, rep.f1_faces, rep.f2_vertices, rep.f2_faces,
        rep.fc_vertices, rep.fc_faces, rep.vertices_added,
        100.0 * static_cast<double>(rep.vertices_added) / static_cast<double>(head.vertex_count()),
        rep.rim_angle_deg, rep.input_rim_angle_deg, self_intersections(r.mesh),
        rep.seam_intersections, t, rep.seam_check_ms, rep.fallback.empty() ? "none" : rep.fallback);
    if (variant == core::FusionVariant::kImproved) improved = r.mesh;
  }
  fmt::print("\nimproved / original fusion time: {:.2f}\n", ms[1] / ms[0]);
  fmt::print(
      "targets: improved adds <= 5% of the head's vertices; fusion < 100 ms; LOD set < 1 s; "
      "zero topology defects on every level\n\n");

  const auto t0 = std::chrono::steady_clock::now();
  const core::LodSet set = core::build_lod_set(improved, booth::config::default_ladder());
  const double lod_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  fmt::print("LOD set of the improved fusion ({} faces), default ladder: {:.0f} ms\n",
             improved.face_count(), lod_ms);
  for (const core::LodLevel& level : set.levels) {
    const core::TopologyReport topo = core::check_topology(level.mesh);
    fmt::print("  {:<6} {:>7} faces  {:>8.1f} ms  {}\n", level.name, level.mesh.face_count(),
               level.build_ms + level.error_ms, topo.summary());
  }
  return 0;
}

// `booth fuse HEAD TEMPLATE OUT`: a scanned head onto a body template (issue 3, section 3). The
// head is read, converted into the booth's frame, cut at its neck unless it already has exactly
// one boundary loop (its other holes filled), aligned to the template's neck hole and fused
// (core/fusion.hpp).

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/core/cut.hpp"
#include "booth/core/frame.hpp"
#include "booth/core/fusion.hpp"
#include "booth/core/head.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/topology.hpp"
#include "commands.hpp"
#include "report.hpp"

namespace booth::firmware {
namespace {

struct FuseOptions {
  std::filesystem::path head;
  std::filesystem::path tpl;
  std::filesystem::path output;
  std::string units = "m";
  std::string up = "+y";
  std::string front = "+z";
  double neck_fraction = 0.2;
  double height = 0.0;  // 0: keep the head's size
  std::size_t band_rings = core::FusionParams{}.band_rings;
  double band_width = core::FusionParams{}.band_width;
  std::string fusion = core::to_string(core::FusionParams{}.variant);
  std::filesystem::path report;
};

void run_fuse(const FuseOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  if (!(o.neck_fraction > 0.0 && o.neck_fraction < 1.0)) {
    throw CLI::ValidationError("--neck-fraction",
                               fmt::format("{}: must be in (0, 1)", o.neck_fraction));
  }
  if (o.band_width == 0.0 && o.band_rings < 1) {
    throw CLI::ValidationError("--band-rings", "must be at least 1");
  }
  if (!(o.band_width >= 0.0)) throw CLI::ValidationError("--band-width", "must be at least 0");
  const config::LengthUnit units = *config::parse_length_unit(o.units);
  const config::Axis up = *config::parse_axis(o.up);
  const config::Axis front = *config::parse_axis(o.front);
  if (up.index == front.index) {
    throw CLI::ValidationError(
        "--front", "\"" + o.front + "\": must be on another axis than --up \"" + o.up + "\"");
  }
  try {
    const core::LoadedTemplate body = core::load_template(config::load_body_template(o.tpl));
    core::TriMesh head = core::read_mesh(o.head);
    const std::size_t head_faces_in = head.face_count();
    core::to_booth_frame(head, up, front, units);
    if (o.height > 0.0) {
      // Scale to a chin-to-crown height along +Y (as booth synth --height), for heads that are
      // not in real units, such as a sculpture's scan.
      const core::Aabb box = core::bounding_box(head);
      const float extent = box.max.y() - box.min.y();
      if (!(extent > 0.0f))
        throw std::invalid_argument(o.head.string() + ": --height: the head is flat");
      core::scale(head, static_cast<float>(o.height) / extent);
    }

    core::BoundaryLoop neck;
    std::string prep_text;
    const std::vector<core::BoundaryLoop> loops = core::boundary_loops(head);
    if (loops.size() == 1) {
      neck = loops[0];
      prep_text = "one boundary loop already: used as the neck";
    } else {
      const core::PrepareReport prep =
          core::prepare_head(head, core::head_neck_plane(head, o.neck_fraction));
      neck = prep.neck;
      prep_text = fmt::format(
          "cut at {:.3g} of its height ({} faces split), {} other hole{} filled", o.neck_fraction,
          prep.cut.faces_split, prep.fill.loops_filled, prep.fill.loops_filled == 1 ? "" : "s");
    }
    const core::AlignReport align = core::align_head_to_template(head, neck, body.neck);
    if (align.clamped) spdlog::warn("fuse: {}", align.reason);

    core::FusionParams params;
    params.band_rings = o.band_rings;
    params.band_width = o.band_width;
    params.variant = core::parse_fusion_variant(o.fusion);
    const core::FusionResult fused = core::fuse(head, neck, body.mesh, body.neck_loop, params);
    core::write_mesh(o.output, fused.mesh);
    const core::FusionReport& r = fused.report;
    const core::TopologyReport topo = core::check_topology(fused.mesh);
    const double total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

    fmt::print("{} + {} -> {}\n", o.head.string(), o.tpl.string(), o.output.string());
    fmt::print("  head:   {} faces; {}; scale {:.4g}{}\n", head_faces_in, prep_text, align.scale,
               align.clamped ? " (clamped)" : "");
    auto band = [&](std::size_t rings) {
      return o.band_width > 0.0 ? fmt::format("within {:.4g} m of the loop: {} ring{}",
                                              o.band_width, rings, rings == 1 ? "" : "s")
                                : fmt::format("{} ring{}", rings, rings == 1 ? "" : "s");
    };
    fmt::print("  F1:     {} vertices, {} faces ({})\n", r.f1_vertices, r.f1_faces,
               band(r.head_rings));
    fmt::print("  F2:     {} vertices, {} faces ({})\n", r.f2_vertices, r.f2_faces,
               band(r.body_rings));
    fmt::print(
        "  Fc:     {} vertices, {} faces ({} fusion: {} of F1, {} of F2, {} added at crossings; "
        "{} rim faces split)\n",
        r.fc_vertices, r.fc_faces, core::to_string(r.variant), r.inherited_f1, r.inherited_f2,
        r.vertices_added, r.rim_faces_split);
    fmt::print(
        "  rims:   largest normal angle across A and B {:.1f} deg (inputs there {:.1f} deg)\n",
        r.rim_angle_deg, r.input_rim_angle_deg);
    if (!r.fallback.empty()) spdlog::warn("fuse: no FCF fusion, fell back to the {}", r.fallback);
    fmt::print("  seam:   {} self-intersecting face pair{} ({:.1f} ms)", r.seam_intersections,
               r.seam_intersections == 1 ? "" : "s", r.seam_check_ms);
    if (r.untangle.pairs_before > 0) {
      fmt::print("; the fusion made {}, repaired in {} round{} ({} faces taken away and refilled)",
                 r.untangle.pairs_before, r.untangle.rounds, r.untangle.rounds == 1 ? "" : "s",
                 r.untangle.faces_removed);
    }
    fmt::print("\n");
    fmt::print("  result: {} vertices, {} faces; {}\n", r.output_vertices, r.output_faces,
               topo.summary());
    fmt::print("  time:   fuse {:.1f} ms, total {:.1f} ms, peak RSS {:.1f} MiB\n", r.fuse_ms,
               total_ms, peak_rss_mb());
    if (!o.report.empty()) {
      const nlohmann::json j = {
          {"head", o.head.string()},
          {"template", o.tpl.string()},
          {"output", o.output.string()},
          {"scale", align.scale},
          {"scale_clamped", align.clamped},
          {"fusion", core::to_string(r.variant)},
          {"F1", {{"vertices", r.f1_vertices}, {"faces", r.f1_faces}, {"rings", r.head_rings}}},
          {"F2", {{"vertices", r.f2_vertices}, {"faces", r.f2_faces}, {"rings", r.body_rings}}},
          {"Fc",
           {{"vertices", r.fc_vertices},
            {"faces", r.fc_faces},
            {"inherited_f1", r.inherited_f1},
            {"inherited_f2", r.inherited_f2}}},
          {"vertices_added", r.vertices_added},
          {"vertex_change", r.vertex_change},
          {"rim_faces_split", r.rim_faces_split},
          {"fallback", r.fallback},
          {"rim_angle_deg", r.rim_angle_deg},
          {"input_rim_angle_deg", r.input_rim_angle_deg},
          {"seam_intersections", r.seam_intersections},
          {"seam_check_ms", r.seam_check_ms},
          {"seam_repair",
           {{"pairs_before", r.untangle.pairs_before},
            {"rounds", r.untangle.rounds},
            {"faces_removed", r.untangle.faces_removed},
            {"holes_filled", r.untangle.holes_filled}}},
          {"output_vertices", r.output_vertices},
          {"output_faces", r.output_faces},
          {"boundary_edges", topo.boundary_edges},
          {"components", topo.components},
          {"clean", topo.clean()},
          {"fuse_ms", r.fuse_ms},
          {"total_ms", total_ms},
          {"peak_rss_mb", peak_rss_mb()},
      };
      write_json_report(o.report, j);
    }
  } catch (const core::MeshIoError& e) {
    spdlog::error("fuse: {}", e.what());
    throw CLI::RuntimeError(kExitInput);
  } catch (const core::CutError& e) {
    spdlog::error("fuse: {}: {}", o.head.string(), e.what());
    throw CLI::RuntimeError(kExitInput);
  } catch (const std::invalid_argument& e) {  // FusionError, TemplateError, ConfigError, ...
    spdlog::error("fuse: {}", e.what());
    throw CLI::RuntimeError(kExitInput);
  }
}

}  // namespace

void add_fuse_command(CLI::App& app) {
  auto opt = std::make_shared<FuseOptions>();
  CLI::App* sub = app.add_subcommand(
      "fuse",
      "Fuse a scanned head onto a body template: cut the head at its neck (unless it has one "
      "boundary loop already), fill its other holes, align its neck loop to the template's neck "
      "hole, replace the bands next to both loops by their FCF fusion (the paper's 2.3, "
      "eq. 6) and write one closed manifold mesh in the booth's frame.");
  sub->add_option("HEAD", opt->head, "head mesh (.ply, .obj or .off)")
      ->required()
      ->type_name("FILE");
  sub->add_option("TEMPLATE", opt->tpl, "body template (.toml)")->required()->type_name("FILE");
  sub->add_option("OUT", opt->output, "fused mesh to write")->required()->type_name("FILE");
  auto check_units = [](const std::string& s) -> std::string {
    return config::parse_length_unit(s) ? "" : "must be m, dm, cm or mm";
  };
  auto check_axis = [](const std::string& s) -> std::string {
    return config::parse_axis(s) ? "" : "must be an axis: +x, -x, +y, -y, +z or -z";
  };
  sub->add_option("--units", opt->units, "HEAD's units: m, dm, cm or mm (default m)")
      ->check(check_units)
      ->type_name("UNIT");
  sub->add_option("--up", opt->up, "HEAD's up axis (default +y)")
      ->check(check_axis)
      ->type_name("AXIS");
  sub->add_option("--front", opt->front, "HEAD's front axis: where the face looks (default +z)")
      ->check(check_axis)
      ->type_name("AXIS");
  sub->add_option("--height", opt->height,
                  "scale HEAD to this chin-to-crown height along its up axis, metres (default: "
                  "keep its size; 0.23 is an adult head)")
      ->check(CLI::Range(0.0, 10.0));
  sub->add_option("--neck-fraction", opt->neck_fraction,
                  "cut a closed head at this fraction of its height from the bottom (default 0.2)")
      ->type_name("F");
  sub->add_option("--fusion", opt->fusion,
                  "original (Kanai's overlay: every vertex of both bands and every edge "
                  "crossing) or improved (the head's band below the middle, the body's above: "
                  "crossings on one seam only); default improved")
      ->check(CLI::IsMember({"original", "improved"}))
      ->type_name("VARIANT");
  sub->add_option("--band-rings", opt->band_rings,
                  "with --band-width 0: width of each fusion band in rings of faces next to its "
                  "loop (default 2)")
      ->type_name("N");
  sub->add_option("--band-width", opt->band_width,
                  "width of each fusion band in metres along the edges from its loop (default "
                  "0.03; 0: use --band-rings)")
      ->type_name("M");
  sub->add_option("--report", opt->report, "also write a JSON report to this file")
      ->type_name("FILE.json");
  sub->callback([opt] { run_fuse(*opt); });
}

}  // namespace booth::firmware

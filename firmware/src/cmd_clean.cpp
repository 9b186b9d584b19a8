// SPDX-License-Identifier: Apache-2.0
// `booth clean IN OUT`: the paper's preprocessing (section 2.1) on a mesh file.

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

#include "booth/config/errors.hpp"
#include "booth/core/attributes.hpp"
#include "booth/core/clean.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"

namespace booth::firmware {
namespace {

struct CleanOptions {
  std::filesystem::path input;
  std::filesystem::path output;
  std::filesystem::path report;
  core::CleanParams params;
  bool no_hold_boundary = false;
};

nlohmann::json to_json(const core::CleanReport& r) {
  return {
      {"input_faces", r.input_faces},
      {"output_faces", r.output_faces},
      {"repair",
       {{"degenerate_faces_removed", r.repair.degenerate_faces_removed},
        {"duplicate_faces_removed", r.repair.duplicate_faces_removed},
        {"non_manifold_faces_removed", r.repair.non_manifold_faces_removed},
        {"non_manifold_vertices_split", r.repair.non_manifold_vertices_split}}},
      {"fragments",
       {{"components_found", r.fragments.components_found},
        {"components_removed", r.fragments.components_removed},
        {"faces_removed", r.fragments.faces_removed},
        {"vertices_removed", r.fragments.vertices_removed}}},
      {"smoothing",
       {{"iterations", r.smoothing.iterations},
        {"sigma", r.smoothing.sigma},
        {"mean_displacement", r.smoothing.mean_displacement},
        {"max_displacement", r.smoothing.max_displacement}}},
  };
}

nlohmann::json to_json(const core::CleanParams& p) {
  return {{"keep_share", p.fragments.keep_share},
          {"iterations", p.smoothing.iterations},
          {"sigma", p.smoothing.sigma},
          {"lambda", p.smoothing.lambda},
          {"taubin", p.smoothing.taubin},
          {"mu", p.smoothing.mu},
          {"hold_boundary", p.smoothing.hold_boundary}};
}

void run_clean(CleanOptions& opt) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  opt.params.smoothing.hold_boundary = !opt.no_hold_boundary;
  check_outputs({opt.input},
                {{"OUT", opt.output, mesh_extensions()}, {"--report", opt.report, kJsonExtension}});
  // Settings and the output name are checked before the input is read: a typo in a flag should
  // not cost a full read and clean. A dry run on an empty mesh runs clean()'s own validation.
  core::TriMesh dry_run;
  core::clean(dry_run, opt.params);
  if (core::format_from_path(opt.output) == core::MeshFormat::kOff) {
    throw core::MeshIoError(opt.output.string() +
                            ": write: OFF output is not supported; use .ply or .obj");
  }

  const core::AttributedMesh input = core::read_attributed_mesh(opt.input);
  core::TriMesh mesh = input.mesh;
  const std::size_t input_vertices = mesh.vertex_count();
  const auto cleaned_start = Clock::now();
  const core::CleanReport r = core::clean(mesh, opt.params);
  if (mesh.face_count() == 0) {
    throw booth::InputError(opt.input.string() + ": no face is left after cleaning (" +
                            std::to_string(r.input_faces) +
                            " in): nothing written, the input holds no surface");
  }
  const double clean_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - cleaned_start).count();
  // A skinned or coloured input keeps them (the cleaner's moved and new vertices interpolated).
  warn_unkept("clean", opt.output, input,
              core::write_mesh_keeping_attributes(opt.output, mesh, input));
  const double total_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();

  fmt::print("{} -> {}: {} -> {} faces, {} -> {} vertices\n", opt.input.string(),
             opt.output.string(), r.input_faces, r.output_faces, input_vertices,
             mesh.vertex_count());
  fmt::print(
      "  repair:    dropped {} degenerate, {} duplicate, {} non-manifold-edge faces; "
      "split {} non-manifold vertices\n",
      r.repair.degenerate_faces_removed, r.repair.duplicate_faces_removed,
      r.repair.non_manifold_faces_removed, r.repair.non_manifold_vertices_split);
  fmt::print(
      "  fragments: {} components found, {} removed ({} faces); {} unused vertices dropped\n",
      r.fragments.components_found, r.fragments.components_removed, r.fragments.faces_removed,
      r.fragments.vertices_removed);
  fmt::print(
      "  smoothing: {} iterations{}, sigma {:.6g}, displacement mean {:.6g} max {:.6g} "
      "(mesh units)\n",
      r.smoothing.iterations, opt.params.smoothing.taubin ? " (Taubin)" : "", r.smoothing.sigma,
      r.smoothing.mean_displacement, r.smoothing.max_displacement);
  fmt::print("  time:      {:.1f} ms total, {:.1f} ms cleaning, peak RSS {:.1f} MiB\n", total_ms,
             clean_ms, peak_rss_mb());

  if (!opt.report.empty()) {
    nlohmann::json j = to_json(r);
    j["input"] = opt.input.string();
    j["output"] = opt.output.string();
    j["params"] = to_json(opt.params);
    j["clean_ms"] = clean_ms;
    j["total_ms"] = total_ms;
    j["peak_rss_mb"] = peak_rss_mb();
    write_json_report(opt.report, j);
  }
}

}  // namespace

void add_clean_command(CLI::App& app) {
  auto opt = std::make_shared<CleanOptions>();
  const core::CleanParams defaults;
  CLI::App* sub = app.add_subcommand(
      "clean",
      "Preprocess a raw scan (paper section 2.1): repair degenerate, duplicate and non-manifold "
      "faces, remove fragments (keep the largest connected component), then Gauss-weighted "
      "Laplace smoothing. Lengths are in mesh units (metres for booth scans).");
  sub->add_option("IN", opt->input, "input mesh (.ply, .obj or .off)")
      ->required()
      ->type_name("FILE");
  sub->add_option("OUT", opt->output, "output mesh (.ply binary or .obj), written atomically")
      ->required()
      ->type_name("FILE");
  sub->add_option("--keep-share", opt->params.fragments.keep_share,
                  "also keep every component with at least this share of all faces, in [0, 1]; "
                  "0 keeps only the largest (default " +
                      fmt::format("{}", defaults.fragments.keep_share) + ")");
  sub->add_option("--iterations", opt->params.smoothing.iterations,
                  "smoothing iterations, >= 0; 0 skips smoothing (default " +
                      std::to_string(defaults.smoothing.iterations) + ")");
  sub->add_option("--sigma", opt->params.smoothing.sigma,
                  "Gauss kernel width in mesh units, >= 0; 0 uses the mean edge length (default " +
                      fmt::format("{}", defaults.smoothing.sigma) + ")");
  sub->add_option("--lambda", opt->params.smoothing.lambda,
                  "step towards the weighted centroid, in (0, 1] (default " +
                      fmt::format("{}", defaults.smoothing.lambda) + ")");
  sub->add_flag("--taubin", opt->params.smoothing.taubin,
                "after each lambda step take a mu step that counters shrinkage (default off)");
  sub->add_option("--mu", opt->params.smoothing.mu,
                  "Taubin's mu, below -lambda; used with --taubin (default " +
                      fmt::format("{}", defaults.smoothing.mu) + ")");
  sub->add_flag("--no-hold-boundary", opt->no_hold_boundary,
                "let boundary vertices move too (default: boundary vertices stay fixed)");
  sub->add_option("--report", opt->report,
                  "also write a JSON report (counts, times in ms, peak RSS in MiB) to this file")
      ->type_name("FILE.json");
  sub->callback([opt] { run_clean(*opt); });
}

}  // namespace booth::firmware

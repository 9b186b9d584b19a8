// SPDX-License-Identifier: Apache-2.0
// booth simplify: the paper's feature-preserving edge collapse on one mesh file.

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "booth/config/mask_file.hpp"
#include "booth/core/attributes.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/simplify.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"

namespace booth::firmware {
namespace {

struct SimplifyOptions {
  std::string in, out, mask, report;
  std::optional<std::size_t> faces;
  std::optional<double> rate;
  std::uint64_t seed = core::SimplifyParams{}.seed;
  std::string placement = "halfedge";
  std::string order = "batched";
  double curvature_weight = core::SimplifyParams{}.curvature_weight;
  double colour_weight = core::SimplifyParams{}.colour_weight;
  double max_normal_change = core::SimplifyParams{}.max_normal_change_deg;
  std::size_t memory_budget_mb = 0;
  bool ascii = false;
};

void run_simplify(const SimplifyOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  check_outputs({o.in, o.mask},
                {{"OUT", o.out, mesh_extensions()}, {"--report", o.report, kJsonExtension}});
  const core::AttributedMesh input = core::read_attributed_mesh(o.in);
  core::TriMesh mesh = input.mesh;
  core::SimplifyParams params;
  params.target_faces = o.faces;
  params.rate = o.rate;
  params.seed = o.seed;
  params.curvature_weight = o.curvature_weight;
  params.colours = input.colours;  // a coloured PLY's colour edges hold (--colour-weight)
  params.colour_weight = o.colour_weight;
  params.max_normal_change_deg = o.max_normal_change;
  params.placement = o.placement == "quadric"      ? core::Placement::kQuadric
                     : o.placement == "candidates" ? core::Placement::kCandidates
                                                   : core::Placement::kHalfedge;
  params.order = o.order == "greedy" ? core::Order::kGreedy : core::Order::kBatched;
  params.memory_budget_bytes = o.memory_budget_mb << 20;
  std::vector<float> preserve;
  if (!o.mask.empty()) {
    preserve = core::vertex_preserve_weights(mesh, config::load_mask_file(o.mask));
    params.preserve = preserve;
  }
  const core::SimplifyReport r = core::simplify(mesh, params);
  // A skinned or coloured input keeps them: survivors their own, moved vertices (--placement)
  // interpolated.
  warn_unkept("simplify", o.out, input,
              core::write_mesh_keeping_attributes(o.out, mesh, input, !o.ascii));
  const double total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  std::printf(
      "%s: %zu -> %zu faces (target %zu), %zu collapses in %.1f ms (%.2f M input faces/s)\n",
      o.in.c_str(), r.input_faces, r.output_faces, r.target_faces, r.collapses, r.simplify_ms,
      static_cast<double>(r.input_faces) / r.simplify_ms / 1000.0);
  if (!o.mask.empty()) {
    std::printf("preserved regions: %zu of %zu masked vertices kept\n", r.preserved_vertices_kept,
                r.preserved_vertices_in);
  }
  if (r.stopped_early) {
    spdlog::warn("{}: stopped early at {} faces: no legal collapse was left before the target {}",
                 o.in, r.output_faces, r.target_faces);
  }
  if (!o.report.empty()) {
    nlohmann::json j = {
        {"input", o.in},
        {"output", o.out},
        {"input_faces", r.input_faces},
        {"output_faces", r.output_faces},
        {"input_vertices", r.input_vertices},
        {"output_vertices", r.output_vertices},
        {"target_faces", r.target_faces},
        {"collapses", r.collapses},
        {"order", o.order},
        {"passes", r.passes},
        {"stopped_early", r.stopped_early},
        {"max_cost", r.max_cost},
        {"mean_cost_start", r.mean_cost_start},
        {"preserved_vertices_in", r.preserved_vertices_in},
        {"preserved_vertices_kept", r.preserved_vertices_kept},
        {"working_set_mb", static_cast<double>(r.working_set_bytes) / (1 << 20)},
        {"setup_ms", r.setup_ms},
        {"simplify_ms", r.simplify_ms},
        {"total_ms", total_ms},
        {"peak_rss_mb", peak_rss_mb()},
        {"seed", o.seed},
        {"placement", o.placement},
        {"curvature_weight", o.curvature_weight},
        {"colour_weight", input.colours.empty() ? 0.0 : o.colour_weight},
    };
    write_json_report(o.report, j);
  }
  // As `booth lod`: the mesh is written, but the target was not reached (exit 5).
  if (r.stopped_early) throw CLI::RuntimeError(kExitTarget);
}

}  // namespace

void add_simplify_command(CLI::App& app) {
  auto o = std::make_shared<SimplifyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simplify",
      "Simplify a mesh by feature-preserving edge collapse (the paper's 2.2 and Algorithm 1).\n"
      "The cost is Ec + Es (equations 2-5), scale-invariant; regions of a mask file keep their\n"
      "detail with cost (rand() + a) * Ebar. The input must be manifold: run `booth clean` first.");
  cmd->add_option("IN", o->in, "input mesh (.ply, .obj, .off)")->required();
  cmd->add_option("OUT", o->out, "output mesh (.ply binary by default, .obj)")->required();
  auto* faces =
      cmd->add_option("--faces", o->faces, "target face count (at least 4)")->check(kUnsigned);
  auto* rate = cmd->add_option("--rate", o->rate,
                               "share of faces to remove, in [0, 1): 0.9 keeps 10% (the paper's "
                               "simplification rate)")
                   ->check(CLI::Range(0.0, 0.999999));
  faces->excludes(rate);
  rate->excludes(faces);
  cmd->add_option("--mask", o->mask, "preserved regions, TOML (see config/masks/)");
  cmd->add_option("--seed", o->seed, "seed of Algorithm 1's rand(); same seed, same file")
      ->capture_default_str()
      ->check(kUnsigned);
  cmd->add_option("--placement", o->placement,
                  "halfedge: the kept vertex stays (the paper); quadric: it then moves to the "
                  "quadric-optimal point; candidates: the paper's cost also weighs moving both "
                  "ends to that point, and takes the cheapest")
      ->check(CLI::IsMember({"halfedge", "quadric", "candidates"}))
      ->capture_default_str();
  cmd->add_option("--order", o->order,
                  "batched: passes of collapses in cost order, every stale edge re-costed after "
                  "each pass (lower error); greedy: one collapse at a time from a heap, stale "
                  "edges re-costed when they reach the top (faster)")
      ->check(CLI::IsMember({"batched", "greedy"}))
      ->capture_default_str();
  cmd->add_option("--colour-weight", o->colour_weight,
                  "weight of a coloured PLY's colour term (simplify.hpp; dimensionless, >= 0)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--curvature-weight", o->curvature_weight,
                  "weight of Ec against the area term Es/A0 (dimensionless, >= 0)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--max-normal-change", o->max_normal_change,
                  "refuse collapses that turn a face normal by more than this, degrees (0, 180]")
      ->check(CLI::Range(0.001, 180.0))
      ->capture_default_str();
  cmd->add_option("--memory-budget-mb", o->memory_budget_mb,
                  "refuse, up front, an input whose working set exceeds this (MiB; 0: no limit)")
      ->capture_default_str()
      ->check(kUnsigned);
  cmd->add_flag("--ascii", o->ascii, "write ASCII PLY instead of binary");
  cmd->add_option("--report", o->report, "write a JSON report here");
  cmd->callback([o, faces, rate] {
    if (faces->count() == 0 && rate->count() == 0) {
      throw CLI::RequiredError("booth simplify: give --faces N or --rate R");
    }
    run_simplify(*o);
  });
}

}  // namespace booth::firmware

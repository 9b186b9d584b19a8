// SPDX-License-Identifier: Apache-2.0
// booth crowd: the crowd viewer and benchmark (ui/crowd.hpp): agents made from LOD sets walk out
// of a teaching building, drawn with LOD and all fine on the same scene and camera path; prints
// frames per second for both and whether each level switch shows (SSIM at the switch distance).

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "booth/core/lod_library.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/ui/contact_sheet.hpp"
#include "booth/ui/crowd.hpp"
#include "booth/ui/renderer.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"

namespace booth::firmware {
namespace {

struct CrowdCommandOptions {
  std::vector<std::string> sets;
  std::size_t agents = 1000;
  std::size_t frames = 120;
  std::string lod = "both";
  std::string out, report;
  int width = 960, height = 540;
  double fov = 60.0;
  double ssim_threshold = 0.97;
  double camera_height = 18.0, camera_offset = 40.0;
  std::uint64_t seed = 1;
};

// The report and the frames' folders, checked before any set is read: never inside a set.
void check_crowd_outputs(const CrowdCommandOptions& o) {
  const std::vector<OutputFile> report{{"--report", o.report, kJsonExtension}};
  check_outputs({}, report);
  const std::vector<std::filesystem::path> inputs(o.sets.begin(), o.sets.end());
  for (const std::string& dir : o.sets) {
    check_outside(dir, "SET", "which the command reads", report);
    check_outside(dir, "SET", "which the command reads", {{"--out", o.out, {}}});
  }
  if (o.out.empty()) return;
  check_output_folder({}, "--out", o.out);
  // The frames go into DIR/lod/ and DIR/fine/: a set there would be written over.
  for (const char* run : {"lod", "fine"}) {
    check_output_folder(inputs, "--out", std::filesystem::path(o.out) / run);
  }
}

int run_crowd_command(const CrowdCommandOptions& o) {
  check_crowd_outputs(o);
  std::vector<ui::CrowdSet> sets;
  for (const std::string& dir : o.sets) sets.push_back(ui::crowd_set(ui::load_set(dir)));
  ui::Renderer renderer;
  const ui::FloorPlan plan = ui::teaching_building();
  std::printf("crowd: %zu agents from %zu set%s, %zu frames of %dx%d, %s\n", o.agents, sets.size(),
              sets.size() == 1 ? "" : "s", o.frames, o.width, o.height,
              renderer.description().c_str());
  std::printf("  %-5s %8s %9s %9s %12s %9s  %s\n", "lod", "fps", "ms/frame", "cpu ms", "triangles",
              "drawn", "agents per level (mean per frame)");
  nlohmann::json runs = nlohmann::json::array();
  std::vector<double> fps, cpu;
  for (const ui::LodMode mode : {ui::LodMode::kAuto, ui::LodMode::kFine}) {
    const bool is_auto = mode == ui::LodMode::kAuto;
    if (o.lod != "both" && (o.lod == "auto") != is_auto) continue;
    ui::CrowdRunOptions ro;
    ro.agents = o.agents;
    ro.frames = o.frames;
    ro.width = o.width;
    ro.height = o.height;
    ro.fov_y_deg = o.fov;
    ro.seed = o.seed;
    ro.mode = mode;
    ro.camera_height_m = o.camera_height;
    ro.camera_offset_m = o.camera_offset;
    if (!o.out.empty()) ro.out_dir = std::filesystem::path(o.out) / (is_auto ? "lod" : "fine");
    const ui::CrowdRunReport r = ui::run_crowd(renderer, sets, plan, ro);
    std::string levels;
    for (std::size_t l = 0; l < r.mean_agents_per_level.size(); ++l) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%sLOD%zu %.0f", l ? ", " : "", l, r.mean_agents_per_level[l]);
      levels += buf;
    }
    const double cpu_ms =
        1000.0 * r.render_cpu_seconds / double(std::max<std::size_t>(1, r.frames));
    std::printf("  %-5s %8.2f %9.1f %9.1f %12.0f %9.0f  %s\n", is_auto ? "auto" : "fine", r.fps,
                1000.0 / std::max(r.fps, 1e-9), cpu_ms, r.mean_triangles, r.mean_drawn_agents,
                levels.c_str());
    fps.push_back(r.fps);
    cpu.push_back(cpu_ms);
    runs.push_back({{"lod", is_auto ? "auto" : "fine"},
                    {"frames", r.frames},
                    {"fps", r.fps},
                    {"render_seconds", r.render_seconds},
                    {"render_cpu_seconds", r.render_cpu_seconds},
                    {"simulate_ms_per_frame", r.simulate_ms_per_frame},
                    {"mean_triangles", r.mean_triangles},
                    {"mean_drawn_agents", r.mean_drawn_agents},
                    {"mean_agents_per_level", r.mean_agents_per_level},
                    {"exited", r.exited}});
  }
  if (fps.size() == 2 && fps[1] > 0) {
    std::printf(
        "  LOD / all fine: %.2f times the frame rate (the paper: 22 / 7.5 = 2.9), %.2f times "
        "less CPU time a frame\n",
        fps[0] / fps[1], cpu[0] > 0 ? cpu[1] / cpu[0] : 0.0);
  }
  // The switches: an agent at each switch distance with either adjacent level.
  const std::vector<ui::SwitchCheck> checks =
      ui::check_switches(renderer, sets, o.width, o.height, o.fov);
  nlohmann::json switches = nlohmann::json::array();
  bool invisible = true;
  for (const ui::SwitchCheck& c : checks) {
    // An agent that covers no pixel at its switch distance cannot show that the switch is
    // invisible: the gate fails rather than pass on an SSIM of two empty pictures.
    const bool seen = c.agent_pixels_high > 0;
    const bool ok = seen && c.ssim >= o.ssim_threshold;
    invisible = invisible && ok;
    if (!seen) {
      std::printf(
          "  switch %s LOD%zu->LOD%zu at %.0f m: agent not on screen (0 px): the switch "
          "cannot be judged at %dx%d\n",
          sets[c.set].name.c_str(), c.level - 1, c.level, c.distance_m, o.width, o.height);
    } else {
      std::printf("  switch %s LOD%zu->LOD%zu at %.0f m: agent %d px high, SSIM %.4f (%s %.2f)\n",
                  sets[c.set].name.c_str(), c.level - 1, c.level, c.distance_m, c.agent_pixels_high,
                  c.ssim, ok ? ">=" : "<", o.ssim_threshold);
    }
    switches.push_back({{"set", sets[c.set].name},
                        {"level", c.level},
                        {"distance_m", c.distance_m},
                        {"agent_pixels_high", c.agent_pixels_high},
                        {"ssim", c.ssim}});
  }
  if (!o.report.empty()) {
    write_json_report(
        o.report,
        {{"agents", o.agents},
         {"frames", o.frames},
         {"width", o.width},
         {"height", o.height},
         {"fov_y_deg", o.fov},
         {"camera_height_m", o.camera_height},
         {"camera_offset_m", o.camera_offset},
         {"renderer", renderer.description()},
         {"runs", runs},
         {"lod_over_fine", fps.size() == 2 && fps[1] > 0 ? nlohmann::json(fps[0] / fps[1])
                                                         : nlohmann::json(nullptr)},
         {"lod_over_fine_cpu", cpu.size() == 2 && cpu[0] > 0 ? nlohmann::json(cpu[1] / cpu[0])
                                                             : nlohmann::json(nullptr)},
         {"switches", switches},
         {"ssim_threshold", o.ssim_threshold}});
  }
  return invisible ? kExitOk : kExitTarget;
}

}  // namespace

void add_crowd_command(CLI::App& app) {
  auto o = std::make_shared<CrowdCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "crowd",
      "The paper's crowd experiment: agents made from LOD sets walk to the exits of a teaching\n"
      "building (rooms on a 150 m corridor), seen by a camera flying along it; drawn instanced,\n"
      "each agent's level chosen per frame from its distance and its set's switch distances.\n"
      "Prints frames per second with LOD and all fine on the same scene and path, and the SSIM\n"
      "of each level switch at its distance. Exit 5 when a switch is below --ssim.");
  cmd->add_option("SET", o->sets, "LOD set folders (booth lod)")->required();
  cmd->add_option("--agents", o->agents, "agents")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000}))
      ->capture_default_str();
  cmd->add_option("--frames", o->frames, "frames per run (1/30 s of walking each)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000}))
      ->capture_default_str();
  cmd->add_option("--lod", o->lod, "auto (LOD), fine (every agent at LOD0) or both")
      ->check(CLI::IsMember({"auto", "fine", "both"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "write every frame as PNG into DIR/lod/ and DIR/fine/");
  cmd->add_option("--width", o->width, "frame width, pixels")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  cmd->add_option("--height", o->height, "frame height, pixels")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  cmd->add_option("--fov", o->fov, "vertical field of view, degrees")
      ->check(CLI::Range(5.0, 150.0))
      ->capture_default_str();
  cmd->add_option("--ssim", o->ssim_threshold, "the SSIM a level switch must reach")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--camera-height", o->camera_height, "the camera path's height, metres")
      ->check(CLI::Range(0.5, 500.0))
      ->capture_default_str();
  cmd->add_option("--camera-offset", o->camera_offset,
                  "the camera path's distance south of the corridor, metres")
      ->check(CLI::Range(-500.0, 500.0))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of the agents' placement and speeds")
      ->capture_default_str()
      ->check(kUnsigned);
  cmd->add_option("--report", o->report, "write a JSON report here");
  cmd->callback([o] {
    const int rc = run_crowd_command(*o);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
}

}  // namespace booth::firmware

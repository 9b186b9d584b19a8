// SPDX-License-Identifier: Apache-2.0
// `booth masks HEAD OUT.toml`: the head frame of a reconstructed head (core/head_frame.hpp) and a
// preset's feature masks placed on its vertices, written as the mask file `booth simplify --mask`
// takes (one "vertices" region per preset region), so that the result can be checked and edited.

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "booth/config/mask_file.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/storage/file_io.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"
#include "vector_options.hpp"

namespace booth::firmware {
namespace {

struct MasksOptions {
  std::filesystem::path head, out, preset, report;
  std::string up, viewpoint = "0,0,0";
  bool no_symmetry = false;
  double neck_below_chin = core::HeadFrameParams{}.neck_below_chin;
  double max_yaw = core::HeadFrameParams{}.max_yaw_deg;
};

void run_masks(const MasksOptions& o) {
  using Clock = std::chrono::steady_clock;
  check_outputs({o.head, o.preset},
                {{"OUT", o.out, kTomlExtension}, {"--report", o.report, kJsonExtension}});
  core::HeadFrameParams params;
  if (!o.up.empty()) {
    params.up_hint = parse_vec3(o.up);
    if (!params.up_hint) throw CLI::ValidationError("--up", "\"" + o.up + "\": expected x,y,z");
  }
  const std::optional<core::Vec3d> view = parse_vec3(o.viewpoint);
  if (!view) throw CLI::ValidationError("--viewpoint", "\"" + o.viewpoint + "\": expected x,y,z");
  params.viewpoint = *view;
  params.use_symmetry = !o.no_symmetry;
  params.neck_below_chin = o.neck_below_chin;
  params.max_yaw_deg = o.max_yaw;
  // Everything is read and validated before any work.
  const config::MaskFile preset =
      o.preset.empty() ? config::default_face_preset() : config::load_mask_file(o.preset);
  if (preset.frame != config::MaskFrame::kHead) {
    throw config::ConfigError(o.preset.string() +
                              ": not a preset: a preset says frame = \"head\" (its regions are "
                              "in head-normalised coordinates); this is a mesh's mask file");
  }
  const core::TriMesh head = core::read_mesh(o.head);
  const auto t1 = Clock::now();
  const core::HeadFrameReport hf = core::head_frame(head, params);
  const core::MaskMapReport mapped = core::map_mask_preset(head, hf.frame, preset);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
  const core::HeadFrame& f = hf.frame;

  const std::string preset_name = o.preset.empty() ? "(default face preset)" : o.preset.string();
  const std::string header = fmt::format(
      "Feature masks of {} from the preset {}, written by booth masks.\n"
      "Head frame (mesh coordinates): up ({:.4f}, {:.4f}, {:.4f}), front ({:.4f}, {:.4f}, "
      "{:.4f}), height {:.4g}.\n"
      "Vertex indices refer to {}; {} of {} vertices are masked.",
      o.head.string(), preset_name, f.up.x(), f.up.y(), f.up.z(), f.front.x(), f.front.y(),
      f.front.z(), f.height, o.head.filename().string(), mapped.masked_vertices,
      head.vertex_count());
  storage::write_file_atomically(o.out, config::format_mask(mapped.mask, header));

  fmt::print("{} -> {}\n", o.head.string(), o.out.string());
  fmt::print("  up     ({:.4f}, {:.4f}, {:.4f}) from {}, changed {:.2f} deg\n", f.up.x(), f.up.y(),
             f.up.z(), hf.up_source, hf.up_change_deg);
  fmt::print("  front  ({:.4f}, {:.4f}, {:.4f}), {:.2f} deg from the viewpoint's direction\n",
             f.front.x(), f.front.y(), f.front.z(), hf.front_change_deg);
  fmt::print("  height {:.4g} (chin to crown), symmetry RMS {:.3g} ({:.2f}% of the height)\n",
             f.height, hf.symmetry_rms, 100.0 * hf.symmetry_rms_rel);
  fmt::print("  neck   plane {:.4g} below the chin{}; {} of {} vertices above it\n",
             (f.chin - f.neck.point).dot(f.up), hf.neck_clamped ? " (clamped: the mesh ends)" : "",
             hf.head_vertices, hf.vertices);
  for (const core::MappedRegion& r : mapped.regions) {
    fmt::print("  region {:<12} {} vertices{}\n", r.name, r.vertices,
               r.vertices == 0 ? " (none: left out)" : "");
  }
  fmt::print("  masked {} of {} vertices in {:.0f} ms\n", mapped.masked_vertices,
             head.vertex_count(), ms);
  for (const core::MappedRegion& r : mapped.regions) {
    if (r.vertices == 0) spdlog::warn("masks: region '{}' holds no vertex of the head", r.name);
  }

  if (!o.report.empty()) {
    nlohmann::json regions = nlohmann::json::array();
    for (const core::MappedRegion& r : mapped.regions) {
      regions.push_back({{"name", r.name}, {"vertices", r.vertices}});
    }
    const nlohmann::json j = {
        {"head", o.head.string()},
        {"output", o.out.string()},
        {"preset", preset_name},
        {"up", vec_json(f.up)},
        {"front", vec_json(f.front)},
        {"left", vec_json(f.left)},
        {"origin", vec_json(f.origin)},
        {"crown", vec_json(f.crown)},
        {"chin", vec_json(f.chin)},
        {"nose_tip", vec_json(f.nose_tip)},
        {"height", f.height},
        {"neck_plane", {{"point", vec_json(f.neck.point)}, {"normal", vec_json(f.neck.normal)}}},
        {"neck_clamped", hf.neck_clamped},
        {"up_source", hf.up_source},
        {"up_change_deg", hf.up_change_deg},
        {"front_change_deg", hf.front_change_deg},
        {"symmetry_rms", hf.symmetry_rms},
        {"symmetry_rms_rel", hf.symmetry_rms_rel},
        {"vertices", hf.vertices},
        {"head_vertices", hf.head_vertices},
        {"masked_vertices", mapped.masked_vertices},
        {"regions", regions},
        {"ms", ms},
        {"peak_rss_mb", peak_rss_mb()},
    };
    write_json_report(o.report, j);
  }
}

}  // namespace

void add_masks_command(CLI::App& app) {
  auto o = std::make_shared<MasksOptions>();
  CLI::App* cmd = app.add_subcommand(
      "masks",
      "Find the head frame of a reconstructed head (up, front, crown, chin, neck plane, height;\n"
      "in the first camera frame: x right, y down, z forward, metres, the person facing the\n"
      "camera) and place a preset's feature masks (head-normalised ellipsoids) on its vertices.\n"
      "OUT is the mask file booth simplify --mask takes: one \"vertices\" region per feature.");
  cmd->add_option("HEAD", o->head, "head mesh (.ply, .obj or .off)")->required()->type_name("FILE");
  cmd->add_option("OUT", o->out, "mask file to write (.toml)")->required()->type_name("FILE");
  cmd->add_option("--preset", o->preset,
                  "preset, TOML with frame = \"head\" (default: config/masks/presets/"
                  "default-face.toml, built in)")
      ->type_name("FILE");
  cmd->add_option("--up", o->up,
                  "up hint x,y,z in HEAD's frame, any length (an accelerometer's; default "
                  "0,-1,0: camera -y)")
      ->type_name("X,Y,Z");
  cmd->add_option("--viewpoint", o->viewpoint,
                  "the camera centre the person faced, HEAD's frame (default 0,0,0)")
      ->type_name("X,Y,Z");
  cmd->add_flag("--no-symmetry", o->no_symmetry,
                "front and up from the viewpoint and hint alone (no symmetry-plane fit)");
  cmd->add_option("--neck-below-chin", o->neck_below_chin,
                  "neck plane below the chin, in head heights")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--max-yaw", o->max_yaw,
                  "how far the face may be turned from the viewpoint, degrees")
      ->check(CLI::Range(1.0, 90.0))
      ->capture_default_str();
  cmd->add_option("--report", o->report, "write a JSON report here")->type_name("FILE");
  cmd->callback([o] { run_masks(*o); });
}

}  // namespace booth::firmware

// SPDX-License-Identifier: Apache-2.0
// booth reconstruct: a .oni recording of a subject turning on the turntable into one mesh
// (core/recon.hpp), with a JSON report and, given the true poses, the trajectory error. The
// settings are boothd's [recon] section (daemon/settings.hpp: the code's defaults, then --config,
// then --set), so a recording reconstructs here as the booth would; --voxel-mm, --resolution and
// --threads override them last.

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "booth/config/booth_config.hpp"
#include "booth/config/config_error.hpp"
#include "booth/config/errors.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/recon.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/surface_distance.hpp"
#include "booth/device/depth_source.hpp"
#include "commands.hpp"
#include "daemon/pipeline.hpp"
#include "daemon/settings.hpp"
#include "outputs.hpp"
#include "report.hpp"

namespace booth::firmware {
namespace {

struct ReconstructOptions {
  std::string in, out, report, gt_poses, gt_mesh;
  std::string config_file;             // empty: the code's defaults (not /etc/booth/booth.toml)
  std::vector<std::string> overrides;  // --set, [recon] keys only
  // 0: from the settings.
  int threads = 0;
  double voxel_mm = 0.0;
  int resolution = 0;
  bool no_turntable = false;
  bool no_colour = false;
  std::string colour_fusion = "weighted";
  double axis_estimation_deg = core::ReconSettings{}.axis_estimation_deg;
  double turn_sigma_deg = core::ReconSettings{}.prior_sigma_turn_deg;
};

std::vector<Eigen::Isometry3d> poses_of(const nlohmann::json& list, const std::string& path) {
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& p : list) {
    const auto& m = p.at("camera_to_reference");
    if (!m.is_array() || m.size() != 16) {
      throw booth::InputError(path + ": camera_to_reference must hold 16 numbers");
    }
    Eigen::Matrix4d t;
    for (int i = 0; i < 16; ++i) t(i / 4, i % 4) = m[static_cast<std::size_t>(i)].get<double>();
    Eigen::Isometry3d iso;
    iso.matrix() = t;
    poses.push_back(iso);
  }
  return poses;
}

// The camera_to_reference poses of a `booth synth --ground-truth` poses file.
std::vector<Eigen::Isometry3d> read_poses(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw booth::InputError(path + ": cannot open the ground-truth poses");
  }
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw booth::InputError(path + ": not JSON: " + e.what());
  }
  if (!j.contains("poses") || !j["poses"].is_array()) {
    throw booth::InputError(path + ": no \"poses\" array");
  }
  try {
    return poses_of(j["poses"], path);
  } catch (const nlohmann::json::exception& e) {  // a missing key, a value not a number
    throw booth::InputError(path + ": " + e.what());
  }
}

// The recording is this command's input: a depth source's failure here is the recording's
// (exit 3), not a device's.
std::unique_ptr<device::DepthSource> open_recording(const std::string& path) {
  device::DepthSourceOptions so;
  so.uri = path;
  so.min_frames = 2;
  try {
    return device::open_depth_source("oni", so);
  } catch (const device::DepthSourceError& e) {
    throw booth::InputError(e.what());
  }
}

device::FrameStatus next_recorded_frame(device::DepthSource& source, device::DepthFrame& frame) {
  try {
    return source.next_frame(frame, std::chrono::milliseconds(1000));
  } catch (const device::DepthSourceError& e) {
    throw booth::InputError(e.what());
  }
}

// Accuracy of the reconstruction: from 100,000 area-weighted samples of `mesh` to the surface of
// `truth` (one-sided: the truth holds parts the camera never saw, under the chin, on the crown).
nlohmann::json surface_error_json(const core::TriMesh& mesh, const core::TriMesh& truth) {
  const core::TriangleBvh bvh(truth);
  std::vector<double> d;
  for (const auto& p : core::sample_surface(mesh, 100000, 0x5eed)) {
    d.push_back(std::sqrt(bvh.closest(p).distance_squared));
  }
  const core::DistanceSummary e = core::summarize_distances(std::move(d));
  return {{"samples", e.count},
          {"mean_mm", e.mean * 1e3},
          {"rms_mm", e.rms * 1e3},
          {"p90_mm", e.p90 * 1e3},
          {"max_mm", e.max * 1e3}};
}

nlohmann::json vec_json(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

// The settings boothd would reconstruct with. Only [recon] keys may be --set (the others do
// nothing here); a --config file may hold a whole booth.toml. Throws config::ConfigError naming
// the key.
core::ReconSettings load_recon_settings(const ReconstructOptions& o) {
  const std::vector<std::string> keys = config::booth_config_keys();
  std::vector<std::string> recon;
  std::string accepted;
  for (const std::string& k : keys) {
    if (!k.starts_with("recon.")) continue;
    recon.push_back(k);
    accepted += (accepted.empty() ? "" : ", ") + k;
  }
  for (const std::string& a : o.overrides) {
    const std::string key = a.substr(0, a.find('='));
    if (std::find(recon.begin(), recon.end(), key) != recon.end()) continue;
    const bool known = std::find(keys.begin(), keys.end(), key) != keys.end();
    throw config::ConfigError(
        "--set " + a + ": " +
        (known ? "\"" + key + "\" is not a [recon] key" : "unknown key \"" + key + "\"") +
        " (booth reconstruct takes " + accepted + ")");
  }
  const config::BoothConfig cfg = load_settings(o.config_file, o.overrides);
  core::ReconSettings rs;
  apply_recon_config(cfg.recon, rs);
  rs.memory_budget_bytes = static_cast<std::size_t>(cfg.memory.budget_mb) << 20;  // as boothd's
  if (o.voxel_mm > 0.0) rs.voxel_size_m = o.voxel_mm * 1e-3;
  if (o.resolution > 0) rs.volume_resolution = o.resolution;
  if (o.threads > 0) rs.threads = o.threads;
  return rs;
}

std::string crop_text(const core::ReconSettings& s) {
  return fmt::format(
      "{} of radius {:.3g} m about the vertical through x = {:.3g}, z = {:.3g} m, {:.3g} m "
      "above and below y = {:.3g} m; depth {:.3g} to {:.3g} m",
      s.crop_shape == core::CropShape::kCylinder ? "cylinder" : "box", s.crop_radius_m,
      s.crop_center_m.x(), s.crop_center_m.z(), s.crop_half_height_m, s.crop_center_m.y(),
      s.min_depth_m, s.max_depth_m);
}

nlohmann::json crop_json(const core::ReconSettings& s) {
  return {{"shape", s.crop_shape == core::CropShape::kCylinder ? "cylinder" : "box"},
          {"radius_m", s.crop_radius_m},
          {"center_m", vec_json(s.crop_center_m)},
          {"half_height_m", s.crop_half_height_m},
          {"near_m", s.min_depth_m},
          {"far_m", s.max_depth_m}};
}

// How the recording's frames came with colour (device::ColourStatus), for the report.
struct ColourFrameCounts {
  std::int64_t paired = 0, missing = 0, corrupt = 0;
  std::string first_problem;
  void add(const device::DepthFrame& f) {
    switch (f.colour_status) {
      case device::ColourStatus::kNoStream:
        return;
      case device::ColourStatus::kPaired:
        ++paired;
        return;
      case device::ColourStatus::kMissing:
        ++missing;
        return;
      case device::ColourStatus::kCorrupt:
        if (corrupt++ == 0) first_problem = f.colour_problem;
        return;
    }
  }
};

// Writes the mesh with its colours when it has them and OUT is a PLY; true when it did.
bool write_reconstruction(const std::string& out, const core::TriMesh& mesh,
                          const core::VertexColours& colours) {
  if (colours.empty()) {
    core::write_mesh(out, mesh);
    return false;
  }
  if (std::filesystem::path(out).extension() != ".ply") {
    spdlog::warn("{}: only a .ply keeps the reconstruction's colours; written without them", out);
    core::write_mesh(out, mesh);
    return false;
  }
  core::write_coloured_mesh(out, mesh, colours);
  return true;
}

// One line on the colour: fused from how many frames, or why the mesh is grey.
std::string colour_summary(const core::ReconSettings& rs, bool has_stream, bool no_colour,
                           const ColourFrameCounts& c, const core::ReconReport& rep,
                           bool coloured) {
  if (!has_stream) return "none: the recording has no colour stream (the mesh is grey)";
  if (no_colour) return "not fused (--no-colour)";
  std::string text = fmt::format(
      "fused from {} frames ({}); left out: {} of the recording's frames without a "
      "colour frame near them in time, {} with a corrupt one, {} blurred; {} colour bricks "
      "({:.1f} MiB){}",
      rep.colour_frames,
      rs.colour_fusion == core::ColourFusion::kPlain ? "plain averaging"
                                                     : "weighted, exposure matched",
      c.missing, c.corrupt, rep.colour_blurred_frames, rep.colour_bricks,
      static_cast<double>(rep.colour_bytes) / (1 << 20),
      rep.colour_bricks_dropped > 0
          ? fmt::format(", {} bricks found no room (colour_max_bricks)", rep.colour_bricks_dropped)
          : "");
  if (!c.first_problem.empty()) text += "; first corrupt: " + c.first_problem;
  if (!coloured) text += "; not written (OUT is not a .ply, or nothing was fused)";
  return text;
}

nlohmann::json colour_json(const core::ReconSettings& rs, const ColourFrameCounts& c,
                           const core::ReconReport& rep, bool coloured, const std::string& text) {
  return {{"fused", rs.fuse_colour},
          {"written", coloured},
          {"summary", text},
          {"frames_fused", rep.colour_frames},
          {"frames_paired", c.paired},
          {"frames_missing", c.missing},
          {"frames_corrupt", c.corrupt},
          {"frames_blurred", rep.colour_blurred_frames},
          {"bricks", rep.colour_bricks},
          {"bricks_dropped", rep.colour_bricks_dropped},
          {"bytes", rep.colour_bytes}};
}

void run_reconstruct(const ReconstructOptions& o) {
  check_outputs({o.in, o.gt_poses, o.gt_mesh, o.config_file},
                {{"OUT", o.out, mesh_extensions()}, {"--report", o.report, kJsonExtension}});
  core::ReconSettings rs;
  try {
    rs = load_recon_settings(o);
  } catch (const config::ConfigError& e) {
    throw booth::InputError(std::string("bad settings: ") + e.what());
  }
  std::vector<Eigen::Isometry3d> truth;
  if (!o.gt_poses.empty()) truth = read_poses(o.gt_poses);
  const auto source = open_recording(o.in);
  rs.turntable = !o.no_turntable;
  rs.axis_estimation_deg = o.axis_estimation_deg;
  rs.prior_sigma_turn_deg = o.turn_sigma_deg;
  const std::optional<device::ColourCamera>& colour_camera = source->info().colour;
  rs.fuse_colour = colour_camera.has_value() && !o.no_colour;
  rs.colour_fusion =
      o.colour_fusion == "plain" ? core::ColourFusion::kPlain : core::ColourFusion::kWeighted;
  core::Reconstructor recon(rs);

  device::DepthFrame frame;
  core::DepthImage image;
  std::int64_t losses_in_row = 0, max_losses_in_row = 0;
  ColourFrameCounts colour_counts;
  while (next_recorded_frame(*source, frame) == device::FrameStatus::kFrame) {
    colour_counts.add(frame);
    to_depth_image(frame, image, rs.fuse_colour ? &*colour_camera : nullptr);
    const core::FrameResult r = recon.add_frame(image);
    losses_in_row = r.tracked ? 0 : losses_in_row + 1;
    max_losses_in_row = std::max(max_losses_in_row, losses_in_row);
    spdlog::debug("frame {}: tracked {} turn {:.2f} deg, {} inliers, rms {:.2f} mm", frame.index,
                  r.tracked, r.turn_deg, r.inliers, r.icp_rms_m * 1e3);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const core::TriMesh mesh = recon.extract_mesh();
  const double extract_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (mesh.empty()) {
    spdlog::error(
        "{}: reconstruct: no surface in the volume: is the subject inside the crop? ({}: "
        "recon.crop_radius_m, crop_near_m, crop_far_m)",
        o.in, crop_text(rs));
    throw CLI::RuntimeError(kExitTarget);
  }
  const core::VertexColours colours = recon.extract_colours(mesh);
  const bool coloured = write_reconstruction(o.out, mesh, colours);
  const core::ReconReport rep = recon.report();
  std::printf(
      "%s: %lld frames, %lld tracked (%lld losses), %.1f fps, turn %.1f deg, volume %.1f MiB; "
      "%s: %zu vertices, %zu faces\n",
      o.in.c_str(), static_cast<long long>(rep.frames), static_cast<long long>(rep.tracked_frames),
      static_cast<long long>(rep.tracking_losses), rep.fps, rep.turn_deg,
      static_cast<double>(rep.volume_bytes) / (1 << 20), o.out.c_str(), mesh.vertex_count(),
      mesh.face_count());
  std::printf("crop: %s\n", crop_text(rs).c_str());
  const std::string colour_text =
      colour_summary(rs, colour_camera.has_value(), o.no_colour, colour_counts, rep, coloured);
  std::printf("colour: %s\n", colour_text.c_str());
  nlohmann::json j = {
      {"input", o.in},
      {"output", o.out},
      {"frames", rep.frames},
      {"tracked_frames", rep.tracked_frames},
      {"tracking_losses", rep.tracking_losses},
      {"longest_loss_run", max_losses_in_row},
      {"fps", rep.fps},
      {"threads", rs.threads},
      {"crop", crop_json(rs)},
      {"track_seconds", rep.track_seconds},
      {"integrate_seconds", rep.integrate_seconds},
      {"extract_seconds", extract_s},
      {"volume_bytes", rep.volume_bytes},
      {"volume_mib", static_cast<double>(rep.volume_bytes) / (1 << 20)},
      {"memory_bytes", rep.memory_bytes},
      {"volume_resolution", rep.volume_resolution},
      {"voxel_size_m", rep.voxel_size_m},
      {"turn_deg", rep.turn_deg},
      {"axis_estimated", rep.axis_estimated},
      {"axis_point_m", vec_json(rep.axis_point_m)},
      {"axis_direction", vec_json(rep.axis_direction)},
      {"loop_closed", rep.loop_closed},
      {"loop_drift_deg", rep.loop_drift_deg},
      {"note", rep.note},
      {"vertices", mesh.vertex_count()},
      {"faces", mesh.face_count()},
      {"peak_rss_mb", peak_rss_mb()},
      {"colour", colour_json(rs, colour_counts, rep, coloured, colour_text)},
  };
  if (!truth.empty()) {
    const core::TrajectoryError e = core::trajectory_error(recon.poses(), truth);
    j["trajectory_error"] = {{"frames", e.frames},
                             {"rms_mm", e.rms_m * 1e3},
                             {"max_mm", e.max_m * 1e3},
                             {"max_rot_deg", e.max_rot_deg}};
    nlohmann::json per_frame = nlohmann::json::array();
    for (std::size_t i = 0; i < e.frames; ++i) {
      per_frame.push_back((recon.poses()[i].translation() - truth[i].translation()).norm() * 1e3);
    }
    j["trajectory_error"]["per_frame_mm"] = std::move(per_frame);
    std::printf("trajectory error over %zu frames: rms %.2f mm, max %.2f mm, max %.3f deg\n",
                e.frames, e.rms_m * 1e3, e.max_m * 1e3, e.max_rot_deg);
  }
  nlohmann::json poses = nlohmann::json::array();
  for (const auto& p : recon.poses()) {
    nlohmann::json m = nlohmann::json::array();
    for (int i = 0; i < 16; ++i) m.push_back(p.matrix()(i / 4, i % 4));
    poses.push_back(std::move(m));
  }
  j["camera_to_reference"] = std::move(poses);
  if (!o.gt_mesh.empty()) {
    const core::ColouredMesh gt = core::read_coloured_mesh(o.gt_mesh);
    j["surface_error"] = surface_error_json(mesh, gt.mesh);
    std::printf("surface error (reconstruction to ground truth): %s\n",
                j["surface_error"].dump().c_str());
    if (!colours.empty() && !gt.colours.empty()) {
      const core::ColourError e = core::colour_error(mesh, colours, gt.mesh, gt.colours);
      j["colour_error"] = {{"vertices", e.vertices},
                           {"median_de76", e.median},
                           {"p90_de76", e.p90},
                           {"mean_de76", e.mean}};
      std::printf(
          "colour error (CIELAB dE76 at each vertex, against the ground truth's colour at "
          "the closest point): median %.2f, 90th percentile %.2f, mean %.2f\n",
          e.median, e.p90, e.mean);
    }
  }
  if (!o.report.empty()) write_json_report(o.report, j);
}

}  // namespace

void add_reconstruct_command(CLI::App& app) {
  auto o = std::make_shared<ReconstructOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reconstruct",
      "Reconstruct a subject turning on the turntable from a .oni depth recording: crop, ICP\n"
      "tracking with the turntable prior, TSDF fusion, marching cubes. OUT is in the first camera\n"
      "frame, metres (the frame of `booth synth --ground-truth`). Settings: boothd's [recon]\n"
      "section (--config, --set), then the flags.");
  cmd->add_option("IN", o->in, "depth recording (.oni)")->required();
  cmd->add_option("OUT", o->out, "mesh to write (.ply, .obj)")->required();
  cmd->add_option("--report", o->report, "write a JSON report here");
  cmd->add_flag("--no-colour", o->no_colour,
                "do not fuse the recording's colour stream (the mesh is grey)");
  cmd->add_option("--colour-fusion", o->colour_fusion,
                  "weighted (views by their angle to the surface, each frame's exposure and white "
                  "balance matched) or plain (every view alike: the benchmark's reference)")
      ->check(CLI::IsMember({"weighted", "plain"}))
      ->capture_default_str();
  cmd->add_option("--ground-truth-poses", o->gt_poses,
                  "true camera poses (GT.poses.json from booth synth): adds the trajectory error");
  cmd->add_option("--ground-truth-mesh", o->gt_mesh,
                  "the true surface (GT.ply from booth synth): adds the surface error");
  cmd->add_option("--config", o->config_file,
                  "booth settings file (booth.toml): its [recon] section, as boothd reads it "
                  "(default: the code's defaults, not /etc/booth/booth.toml)")
      ->type_name("FILE");
  cmd->add_option("--set", o->overrides,
                  "override one [recon] setting, KEY=VALUE (repeatable), e.g. --set "
                  "recon.crop_far_m=1.2; keys: recon.voxel_mm, volume_m, crop_radius_m, "
                  "crop_near_m, crop_far_m, threads")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  cmd->add_option("--threads", o->threads,
                  "worker threads inside each frame (default recon.threads: 2)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--voxel-mm", o->voxel_mm,
                  "voxel size, millimetres (default recon.voxel_mm: 1.25)")
      ->check(CLI::Range(0.25, 20.0));
  cmd->add_option("--resolution", o->resolution,
                  "voxels per side of the cubic volume (default recon.volume_m / recon.voxel_mm: "
                  "240)")
      ->check(CLI::Range(8, 2048));
  cmd->add_option("--axis-estimation-deg", o->axis_estimation_deg,
                  "turn after which the turntable axis is estimated from the tracked pose")
      ->check(CLI::Range(1.0, 360.0))
      ->capture_default_str();
  cmd->add_option("--turn-sigma-deg", o->turn_sigma_deg,
                  "prior on the turn per frame's change, degrees (0: free)")
      ->check(CLI::Range(0.0, 30.0))
      ->capture_default_str();
  cmd->add_flag("--no-turntable", o->no_turntable,
                "plain ICP: no turntable prior, no loop closure");
  cmd->callback([o] { run_reconstruct(*o); });
}

}  // namespace booth::firmware

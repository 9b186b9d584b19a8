// SPDX-License-Identifier: Apache-2.0
#include "pipeline.hpp"

#include <fcntl.h>
#include <malloc.h>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <system_error>

#include "booth/config/body_template.hpp"
#include "booth/config/errors.hpp"
#include "booth/config/lod_ladder.hpp"
#include "booth/config/mask_file.hpp"
#include "booth/core/attributes.hpp"
#include "booth/core/avatar.hpp"
#include "booth/core/clean.hpp"
#include "booth/core/cut.hpp"
#include "booth/core/fusion.hpp"
#include "booth/core/head.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/recon.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/skin.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/ui/contact_sheet.hpp"
#include "booth/ui/crowd.hpp"
#include "live_recon.hpp"
#include "workers.hpp"

namespace booth::firmware {
namespace {

namespace fs = std::filesystem;

constexpr double kProgressRecon = 0.60;  // of a job's processing, the share each step ends at
constexpr double kProgressClean = 0.65;
constexpr double kProgressFuse = 0.75;
constexpr double kProgressMasks = 0.78;
constexpr double kProgressBuilt = 1.0;

std::size_t budget_bytes(const config::BoothConfig& c) {
  return static_cast<std::size_t>(c.memory.budget_mb) << 20;
}

// The reconstruction's settings from the booth's: the volume is a cube around the turntable axis
// (which the booth's geometry puts 0.7 m in front of the camera, config camera distance).
core::ReconSettings recon_settings(const config::BoothConfig& c) {
  core::ReconSettings s;
  apply_recon_config(c.recon, s);
  s.memory_budget_bytes = budget_bytes(c);
  s.fuse_colour = c.recon.colour;
  // The process's workers, started once (workers.hpp says why).
  static Workers workers;
  s.run_parallel = [](int n, const std::function<void(int)>& job) { workers.run(n, job); };
  return s;
}

// The head frame as stored in frame.json (every vector and point, metres in the booth's frame).
nlohmann::json frame_json(const core::HeadFrame& f) {
  auto v = [](const core::Vec3d& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); };
  return {{"up", v(f.up)},
          {"front", v(f.front)},
          {"left", v(f.left)},
          {"origin", v(f.origin)},
          {"crown", v(f.crown)},
          {"chin", v(f.chin)},
          {"nose_tip", v(f.nose_tip)},
          {"neck_point", v(f.neck.point)},
          {"neck_normal", v(f.neck.normal)},
          {"height", f.height}};
}

// The avatar's skeleton as stored in rig.json beside a rigged avatar.ply (metres, booth's frame).
nlohmann::json rig_json(const core::AvatarRig& rig) {
  nlohmann::json joints = nlohmann::json::array();
  for (const core::Joint& j : rig.skeleton.joints) {
    joints.push_back({{"name", j.name},
                      {"parent", j.parent},
                      {"position", {j.position.x(), j.position.y(), j.position.z()}}});
  }
  return {{"name", rig.name}, {"joints", joints}};
}

struct StoredRig {
  std::string name;
  core::Skeleton skeleton;
};

StoredRig parse_rig_json(const fs::path& path) try {
  const nlohmann::json j = nlohmann::json::parse(storage::read_whole_file(path));
  StoredRig rig;
  rig.name = j.at("name").get<std::string>();
  for (const nlohmann::json& joint : j.at("joints")) {
    const auto& p = joint.at("position");
    rig.skeleton.joints.push_back(
        {joint.at("name").get<std::string>(), joint.at("parent").get<int>(),
         core::Vec3d(p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>())});
  }
  core::check_skeleton(rig.skeleton, path.string());
  return rig;
} catch (const nlohmann::json::exception& e) {
  throw booth::InputError(path.string() + ": not a rig (" + e.what() + ")");
}

core::HeadFrame parse_frame_json(const fs::path& path) try {
  const nlohmann::json j = nlohmann::json::parse(storage::read_whole_file(path));
  auto v = [&](const char* k) {
    const auto& a = j.at(k);
    return core::Vec3d(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
  };
  core::HeadFrame f;
  f.up = v("up");
  f.front = v("front");
  f.left = v("left");
  f.origin = v("origin");
  f.crown = v("crown");
  f.chin = v("chin");
  f.nose_tip = v("nose_tip");
  f.neck.point = v("neck_point");
  f.neck.normal = v("neck_normal");
  f.height = j.at("height").get<double>();
  return f;
} catch (const nlohmann::json::exception& e) {
  // The job's own file, written by the step before: damaged means the spool was tampered with.
  throw booth::InputError(path.string() + ": not a head frame (" + e.what() + ")");
}

// fsync(2) of a file written by someone else (the Recorder). Throws PipelineError naming it.
void sync_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || ::fsync(fd) != 0) {
    const int err = errno;
    if (fd >= 0) ::close(fd);
    throw PipelineError(ui::ErrorCode::kInternal,
                        "capture: " + path.string() + ": fsync: " + std::strerror(err));
  }
  ::close(fd);
}

void write_json_atomically(const fs::path& path, const nlohmann::json& j) {
  storage::write_file_atomically(path, j.dump(2) + "\n");
}

// --- the steps -------------------------------------------------------------------------------

// The reconstruction's colour, in the job's log: fused from how many frames, or why it is grey.
void log_colour(const core::ReconReport& r, bool coloured) {
  if (coloured) {
    spdlog::info(
        "pipeline: colour fused from {} frames; left out {} without a colour frame, {} blurred",
        r.colour_frames, r.colour_missing_frames, r.colour_blurred_frames);
  } else if (r.colour_missing_frames > 0) {
    spdlog::warn(
        "pipeline: no colour: none of the {} frames came with a colour frame (the "
        "avatar is grey)",
        r.colour_missing_frames);
  } else {
    spdlog::info("pipeline: no colour: recon.colour is off (the avatar is grey)");
  }
}

std::unique_ptr<device::DepthSource> open_capture(const fs::path& dir) {
  device::DepthSourceOptions o;
  o.uri = (dir / "capture.oni").string();
  o.min_frames = 30;
  try {
    return device::open_depth_source("oni", o);
  } catch (const device::DepthSourceError& e) {
    throw PipelineError(ui::ErrorCode::kInternal, std::string("reconstruct: ") + e.what());
  }
}

void reconstruct(const fs::path& dir, const config::BoothConfig& cfg,
                 const std::atomic<bool>& cancel, const Progress& progress,
                 LiveReconstruction* live) {
  std::unique_ptr<core::Reconstructor> recon;
  bool done = false;
  if (live != nullptr) {
    auto open = open_capture(dir);
    const std::int64_t total = open->info().frame_count.value_or(0);
    LiveReconstruction::Handover h = live->finish(cancel, [&](std::int64_t n) {
      if (total > 0) {
        progress("reconstructing", kProgressRecon * static_cast<double>(std::min(n, total)) /
                                       static_cast<double>(total));
      }
    });
    if (cancel) throw Cancelled();
    if (h.recon) {
      recon = std::move(h.recon);
      done = integrate_recording(*open, *recon, &h.hashes, cancel, progress);
      if (!done) {
        spdlog::warn(
            "pipeline: reconstruction: the recording does not hold the {} frames integrated "
            "during the capture in their order; starting over from the recording",
            h.hashes.size());
        recon.reset();
      }
    } else if (!h.error.empty()) {
      spdlog::warn(
          "pipeline: reconstruction during the capture failed ({}); starting over from "
          "the recording",
          h.error);
    }
  }
  if (!done) {
    try {
      recon = std::make_unique<core::Reconstructor>(recon_settings(cfg));
    } catch (const core::MemoryBudgetError& e) {
      throw PipelineError(ui::ErrorCode::kOverBudget, std::string("reconstruct: ") + e.what());
    }
    integrate_recording(*open_capture(dir), *recon, nullptr, cancel, progress);
  }
  const core::ReconReport r = recon->report();
  const double lost =
      r.frames > 0 ? static_cast<double>(r.tracking_losses) / static_cast<double>(r.frames) : 1.0;
  if (r.integrated_frames < 10 || lost > 0.5) {
    throw PipelineError(ui::ErrorCode::kTrackingLost,
                        fmt::format("reconstruct: tracking lost on {} of {} frames; {} integrated",
                                    r.tracking_losses, r.frames, r.integrated_frames));
  }
  const core::TriMesh mesh = recon->extract_mesh();
  if (mesh.face_count() == 0) {
    throw PipelineError(ui::ErrorCode::kTrackingLost, "reconstruct: the volume holds no surface");
  }
  core::AttributedMesh head;
  head.mesh = mesh;
  head.colours = recon->extract_colours(mesh);
  core::write_attributed_mesh(dir / "head-raw.ply", head);
  write_json_atomically(dir / "recon.json", {{"frames", r.frames},
                                             {"tracked_frames", r.tracked_frames},
                                             {"tracking_losses", r.tracking_losses},
                                             {"fps", r.fps},
                                             {"volume_bytes", r.volume_bytes},
                                             {"loop_closed", r.loop_closed},
                                             {"loop_drift_deg", r.loop_drift_deg},
                                             {"faces", mesh.face_count()},
                                             {"colour_frames", r.colour_frames},
                                             {"colour_missing_frames", r.colour_missing_frames},
                                             {"colour_blurred_frames", r.colour_blurred_frames}});
  spdlog::info("pipeline: reconstructed {} frames at {:.1f} fps ({} lost): {} faces", r.frames,
               r.fps, r.tracking_losses, mesh.face_count());
  log_colour(r, !head.colours.empty());
}

void clean(const fs::path& dir, const config::BoothConfig& cfg) {
  const core::AttributedMesh raw = core::read_attributed_mesh(dir / "head-raw.ply");
  core::TriMesh mesh = raw.mesh;
  const core::CleanReport r = core::clean(mesh, core::CleanParams{});
  const auto head_faces = static_cast<std::size_t>(cfg.pipeline.head_faces);
  std::size_t simplified = mesh.face_count();
  if (mesh.face_count() > head_faces) {
    core::SimplifyParams sp;
    sp.target_faces = head_faces;
    sp.memory_budget_bytes = budget_bytes(cfg);
    simplified = core::simplify(mesh, sp).output_faces;
  }
  (void)core::write_mesh_keeping_attributes(dir / "head.ply", mesh, raw);
  spdlog::info("pipeline: cleaned: {} -> {} faces, simplified to {}", r.input_faces, r.output_faces,
               simplified);
}

// The avatar chain's parameters for a scan: the head frame's neck plane, the head turned from the
// camera's frame into the booth's by its own frame. The accelerometer's up is already "up"
// (against gravity: the backend turned the reading round) and in the camera frame; the camera
// stands still while the person turns about the vertical, so it is up in the first camera frame
// too, the frame head-raw.ply was reconstructed in.
core::AvatarParams scan_avatar_params(const config::BoothConfig& cfg,
                                      const std::optional<std::array<double, 3>>& up) {
  core::AvatarParams p;
  p.neck = core::NeckCut::kHeadFrame;
  p.orient_by_head_frame = true;
  p.head_height_m = cfg.pipeline.head_height_m;
  if (up) p.head_frame.up_hint = core::Vec3d((*up)[0], (*up)[1], (*up)[2]);
  p.fusion.variant = core::parse_fusion_variant(cfg.pipeline.fusion);
  return p;
}

void log_lines(const std::vector<std::string>& info, const std::vector<std::string>& warnings) {
  for (const std::string& line : info) spdlog::info("pipeline: {}", line);
  for (const std::string& line : warnings) spdlog::warn("pipeline: {}", line);
}

core::PreparedHead prepare_scanned_head(core::TriMesh head, const core::AvatarParams& params,
                                        const core::VertexColours& colours) {
  try {
    return core::prepare_avatar_head(std::move(head), params, colours);
  } catch (const core::HeadFrameError& e) {
    throw PipelineError(ui::ErrorCode::kTrackingLost,
                        std::string("head frame: the scan is not a usable head: ") + e.what());
  }
}

void fuse(const fs::path& dir, const config::BoothConfig& cfg,
          const std::optional<std::array<double, 3>>& up) {
  const core::AvatarParams params = scan_avatar_params(cfg, up);
  if (up) spdlog::info("pipeline: the up hint is the camera's accelerometer");
  const core::LoadedTemplate body =
      core::load_template(config::load_body_template(cfg.pipeline.body_template));
  core::AttributedMesh scanned = core::read_attributed_mesh(dir / "head.ply");
  core::PreparedHead head = prepare_scanned_head(std::move(scanned.mesh), params, scanned.colours);
  log_lines(head.report.summary(), head.report.warnings());
  const core::Vec3d camera_up = head.report.head_frame->frame.up;
  const core::Avatar avatar = core::fuse_avatar_head(std::move(head), body, params);
  log_lines(avatar.report.summary(), avatar.report.warnings());
  nlohmann::json frame_file = frame_json(*avatar.frame);
  // Where up came from, and the up found in the reconstruction's frame (the first camera frame):
  // the rest of frame.json is in the booth's frame, where up is +y whatever the hint.
  frame_file["up_source"] = up ? "accelerometer" : "camera -y";
  frame_file["camera_up"] = {camera_up.x(), camera_up.y(), camera_up.z()};
  write_json_atomically(dir / "frame.json", frame_file);
  // The rig first, then the avatar that the next steps start from: a rigged avatar.ply always has
  // its rig.json; a static one never has a stale one.
  std::error_code ec;
  core::AttributedMesh out;
  out.mesh = avatar.mesh;
  out.colours = avatar.colours;
  if (avatar.rig) {
    write_json_atomically(dir / "rig.json", rig_json(*avatar.rig));
    out.skin = avatar.rig->skin;
  } else {
    fs::remove(dir / "rig.json", ec);
  }
  core::write_attributed_mesh(dir / "avatar.ply", out);
  spdlog::info("pipeline: fused: head scale {:.3g}, {} faces", avatar.report.align.scale,
               avatar.mesh.face_count());
}

void place_masks(const fs::path& dir, const config::BoothConfig& cfg) {
  const core::TriMesh avatar = core::read_mesh(dir / "avatar.ply");
  const core::HeadFrame frame = parse_frame_json(dir / "frame.json");
  const config::MaskFile preset = config::load_mask_file(cfg.pipeline.mask_preset);
  const core::MaskMapReport m = core::map_mask_preset(avatar, frame, preset);
  storage::write_file_atomically(
      dir / "masks.toml", config::format_mask(m.mask, "masks placed by boothd from " +
                                                          cfg.pipeline.mask_preset.string()));
  spdlog::info("pipeline: masks: {} regions, {} vertices", m.mask.regions.size(),
               m.masked_vertices);
}

// What the ladder's switch check did, in the job's log: a raised level, a switch that shows, or
// that it could not run.
void log_switches(const core::LodSet& set, const config::LodLadder& ladder, bool checked) {
  if (!ladder.switch_ssim) return;
  if (!checked) {
    spdlog::warn("pipeline: LOD set: no renderer: the level switches were not checked");
    return;
  }
  for (const core::LodLevel& l : set.levels) {
    if (l.raised_from_faces == 0) continue;
    spdlog::info(
        "pipeline: LOD set: {} has {} faces, not the ladder's {}, for its switch at {} m "
        "(SSIM {:.4f})",
        l.name, l.mesh.faces.size(), l.raised_from_faces, l.switch_distance_m,
        l.switch_similarity.value_or(0.0));
  }
  if (!set.switches_hold)
    spdlog::warn("pipeline: LOD set: a switch shows: {}", set.switch_problems);
}

void build_set(const fs::path& dir, const std::string& job_id, const config::BoothConfig& cfg,
               const std::atomic<bool>& cancel, const Progress& progress, ui::Renderer* renderer) {
  std::optional<StoredRig> rig;
  const core::AttributedMesh skinned = core::read_attributed_mesh(dir / "avatar.ply");
  if (fs::exists(dir / "rig.json")) {
    rig = parse_rig_json(dir / "rig.json");
    core::check_skin(skinned.skin, skinned.mesh.vertex_count(), rig->skeleton.size(),
                     (dir / "avatar.ply").string());
  }
  const core::TriMesh& avatar = skinned.mesh;
  const config::MaskFile mask = config::load_mask_file(dir / "masks.toml");
  const std::vector<float> preserve = core::vertex_preserve_weights(avatar, mask);
  const config::LodLadder ladder = config::load_lod_ladder(cfg.pipeline.ladder);
  core::LodParams params;
  params.preserve = preserve;
  if (rig) params.skin = skinned.skin;
  params.colours = skinned.colours;
  params.max_texture_size = cfg.pipeline.texture_size;
  params.memory_budget_bytes = budget_bytes(cfg);
  if (renderer != nullptr) params.switch_similarity = ui::ladder_switch_check(*renderer, ladder);
  if (cancel) throw Cancelled();
  progress("building the LOD set", kProgressMasks + 0.05);
  core::LodSet set;
  try {
    set = core::build_lod_set(avatar, ladder, params);
  } catch (const core::MemoryBudgetError& e) {
    throw PipelineError(ui::ErrorCode::kOverBudget, std::string("LOD set: ") + e.what());
  }
  if (cancel) throw Cancelled();
  core::LodSetInfo info;
  info.set_id = job_id;
  info.created_utc = core::utc_timestamp(std::chrono::duration_cast<std::chrono::seconds>(
                                             std::chrono::system_clock::now().time_since_epoch())
                                             .count());
  info.template_name = cfg.pipeline.body_template.stem().string();
  info.mask_preset = cfg.pipeline.mask_preset.stem().string();
  info.source = "capture.oni";
  info.ladder = ladder;
  if (rig) {
    info.skeleton = &rig->skeleton;
    info.rig_name = rig->name;
  }
  core::LodFormats formats;
  formats.obj = cfg.storage.obj;
  formats.ply = cfg.storage.ply;
  // Written again from scratch when this step is run again after a crash: write_lod_set replaces
  // the files of an earlier run, manifest last, and the thumbnails rewrite the manifest after.
  core::write_lod_set(dir / "set", set, info, formats);
  spdlog::info("pipeline: LOD set: {} levels in {:.0f} ms", set.levels.size(), set.total_ms);
  log_switches(set, ladder, renderer != nullptr);
  if (renderer != nullptr) {
    progress("drawing thumbnails", 0.95);
    const auto t0 = std::chrono::steady_clock::now();
    const core::LodManifest m = ui::write_set_thumbnails(*renderer, dir / "set");
    spdlog::info(
        "pipeline: thumbnails and contact sheet in {:.0f} ms ({} files in the set)",
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
        m.files.size() + 1);
  }
}

}  // namespace

void apply_recon_config(const config::ReconSettings& recon, core::ReconSettings& s) {
  s.voxel_size_m = recon.voxel_mm / 1000.0;
  s.volume_resolution = static_cast<int>(std::lround(recon.volume_m / s.voxel_size_m));
  s.crop_radius_m = recon.crop_radius_m;
  s.min_depth_m = recon.crop_near_m;
  s.max_depth_m = recon.crop_far_m;
  s.threads = recon.threads;
}

void to_depth_image(const device::DepthFrame& f, core::DepthImage& img,
                    const device::ColourCamera* colour) {
  img.width = f.width;
  img.height = f.height;
  img.depth_mm = f.depth_mm;
  img.fx = f.intrinsics.fx;
  img.fy = f.intrinsics.fy;
  img.cx = f.intrinsics.cx;
  img.cy = f.intrinsics.cy;
  img.timestamp_us = f.timestamp_us;
  core::ColourImage& c = img.colour;
  if (colour == nullptr || f.colour_status != device::ColourStatus::kPaired) {
    c.rgb.clear();
    c.width = 0;
    c.height = 0;
    return;
  }
  c.width = f.colour.width;
  c.height = f.colour.height;
  c.rgb = f.colour.rgb;
  c.fx = colour->intrinsics.fx;
  c.fy = colour->intrinsics.fy;
  c.cx = colour->intrinsics.cx;
  c.cy = colour->intrinsics.cy;
  c.depth_to_colour = colour->depth_to_colour();
}

bool integrate_recording(device::DepthSource& source, core::Reconstructor& recon,
                         const std::vector<std::uint64_t>* live, const std::atomic<bool>& cancel,
                         const Progress& progress) {
  const std::int64_t total = source.info().frame_count.value_or(0);
  device::DepthFrame frame;
  core::DepthImage image;
  std::size_t matched = 0;  // of *live
  std::int64_t added = 0;
  for (;;) {
    if (cancel) throw Cancelled();
    device::FrameStatus st{};
    try {
      st = source.next_frame(frame, std::chrono::milliseconds(0));
    } catch (const device::DepthSourceError& e) {
      throw PipelineError(ui::ErrorCode::kInternal, std::string("reconstruct: ") + e.what());
    }
    if (st == device::FrameStatus::kEnd) break;
    if (st != device::FrameStatus::kFrame) continue;
    if (live != nullptr && matched < live->size()) {
      // Integrated live already, or a frame the capture loop missed (the recorder kept it): left
      // out, as a dropped frame is.
      if (frame_hash(frame.depth_mm) == (*live)[matched]) ++matched;
      continue;
    }
    to_depth_image(frame, image, source.info().colour ? &*source.info().colour : nullptr);
    recon.add_frame(image);
    ++added;
    if (progress && total > 0 && frame.index % 10 == 0) {
      progress("reconstructing",
               kProgressRecon * static_cast<double>(frame.index + 1) / static_cast<double>(total));
    }
  }
  if (live != nullptr) {
    if (matched < live->size()) return false;
    spdlog::info(
        "pipeline: reconstruction: {} frames integrated during the capture, {} after it from the "
        "recording",
        live->size(), added);
  }
  return true;
}

std::size_t live_queue_frames(const config::BoothConfig& cfg) {
  const std::size_t recon =
      core::Reconstructor::memory_bytes(recon_settings(cfg), cfg.camera.width, cfg.camera.height);
  const std::size_t budget = budget_bytes(cfg);
  const std::size_t room = budget > recon ? std::min(budget - recon, kLiveQueueMaxBytes) : 0;
  const std::size_t frame =
      LiveReconstruction::buffer_bytes(1, cfg.camera.width, cfg.camera.height, cfg.recon.colour);
  const auto capture_frames =
      static_cast<std::size_t>(std::max(0.0, std::ceil(cfg.camera.capture_seconds * 30.0)));
  const std::size_t n = std::min(frame > 0 ? room / frame : 0, capture_frames);
  return n >= 2 ? n : 0;
}

std::unique_ptr<LiveReconstruction> start_live_reconstruction(const config::BoothConfig& cfg) {
  const std::size_t frames = live_queue_frames(cfg);
  if (frames == 0) return nullptr;
  return std::make_unique<LiveReconstruction>(recon_settings(cfg), frames, cfg.camera.width,
                                              cfg.camera.height);
}

CaptureResult capture(const config::BoothConfig& cfg, const fs::path& replay, const fs::path& out,
                      const std::atomic<bool>& cancel, const Progress& progress,
                      const CaptureCamera& camera, LiveReconstruction* live) {
  CaptureResult result;
  const bool recording = !replay.empty() || cfg.camera.backend == "oni";
  device::DepthSourceOptions o;
  o.uri = !replay.empty() ? replay.string() : cfg.camera.uri;
  o.width = cfg.camera.width;
  o.height = cfg.camera.height;
  result.source = o.uri;
  if (!recording) {
    fs::path partial = out;
    partial.replace_filename("capture.partial.oni");
    o.record_path = partial.string();
  }
  const std::string kept = o.record_path.empty() ? "none kept: the camera is a recording"
                                                 : "frames kept in " + o.record_path;
  // A recording's failures are the file's (recording unusable), a live camera's the camera's.
  const ui::ErrorCode source_failure =
      recording ? ui::ErrorCode::kRecordingUnusable : ui::ErrorCode::kNoCamera;
  std::unique_ptr<device::DepthSource> source;
  try {
    source = device::open_depth_source(recording ? "oni" : cfg.camera.backend, o);
  } catch (const device::DepthSourceError& e) {
    throw PipelineError(source_failure, std::string("capture: ") + e.what());
  }
  const int fps = source->info().fps > 0 ? source->info().fps : 30;
  const auto wanted = static_cast<std::int64_t>(std::lround(cfg.camera.capture_seconds * fps));
  device::DepthFrame frame;
  int waits = 0;       // timeouts in a row
  bool reset = false;  // the USB reset was tried for this silence
  while (recording || result.frames < wanted) {
    if (cancel) throw Cancelled();
    if (camera.present != nullptr && !camera.present->load()) {
      throw PipelineError(ui::ErrorCode::kNoCamera,
                          fmt::format("capture: camera lost: the camera was unplugged after {} "
                                      "frames ({})",
                                      result.frames, kept));
    }
    device::FrameStatus st{};
    try {
      st = source->next_frame(frame, std::chrono::milliseconds(cfg.camera.frame_timeout_ms));
    } catch (const device::DepthSourceError& e) {
      throw PipelineError(source_failure, std::string("capture: ") + e.what());
    }
    if (st == device::FrameStatus::kEnd) break;
    if (st == device::FrameStatus::kTimeout) {
      if (waits++ < cfg.camera.restarts) {
        spdlog::warn("capture: no frame for {} ms after {} frames; waiting again",
                     cfg.camera.frame_timeout_ms, result.frames);
        continue;
      }
      // Issue 5's order: wait again, then reset the device through libusb, then give up.
      if (!reset && camera.reset) {
        reset = true;
        spdlog::warn(
            "capture: no frame for {} ms after {} frames; resetting the camera's USB device",
            cfg.camera.frame_timeout_ms, result.frames);
        const bool ok = camera.reset();
        spdlog::warn("capture: USB reset {}; waiting once more",
                     ok ? "done" : "failed (no known camera, or the reset was refused)");
        continue;
      }
      throw PipelineError(
          ui::ErrorCode::kNoCamera,
          fmt::format("capture: camera lost: no frame after {} frames in {} wait{} of {} ms{} ({})",
                      result.frames, waits, waits == 1 ? "" : "s", cfg.camera.frame_timeout_ms,
                      reset ? ", the last after a USB reset" : "", kept));
    }
    waits = 0;
    reset = false;
    ++result.frames;
    if (live != nullptr) live->offer(frame, source->info().colour);
    if (camera.preview) camera.preview(frame);
    if (result.frames % 30 == 0)
      progress("capturing",
               std::min(1.0, static_cast<double>(result.frames) / static_cast<double>(wanted)));
  }
  if (result.frames < 30) {
    throw PipelineError(source_failure,
                        fmt::format("capture: {} delivered only {} frames", o.uri, result.frames));
  }
  result.up = source->info().up;  // a live Kinect's accelerometer, read by now
  if (recording) {
    storage::copy_file_atomically(o.uri, out);
  } else {
    source.reset();  // closes the recorder: the file is complete
    // OpenNI2's Recorder does not fsync: without this a power cut after the rename and the
    // state's "captured" could leave capture.oni short or empty.
    sync_file(o.record_path);
    std::error_code ec;
    fs::rename(o.record_path, out, ec);
    if (ec) throw PipelineError(ui::ErrorCode::kInternal, "capture: " + ec.message());
    storage::sync_directory(out.parent_path());
  }
  return result;
}

MemoryNeed memory_need(const config::BoothConfig& cfg) {
  MemoryNeed need;
  const core::ReconSettings rs = recon_settings(cfg);
  need.width = cfg.camera.width;
  need.height = cfg.camera.height;
  need.volume_resolution = rs.volume_resolution;
  need.recon_bytes = core::Reconstructor::memory_bytes(rs, need.width, need.height) +
                     LiveReconstruction::buffer_bytes(live_queue_frames(cfg), need.width,
                                                      need.height, cfg.recon.colour);
  const core::LoadedTemplate body =
      core::load_template(config::load_body_template(cfg.pipeline.body_template));
  need.avatar_faces = static_cast<std::size_t>(cfg.pipeline.head_faces) + body.mesh.face_count();
  // A closed triangle mesh has about half as many vertices as faces.
  need.lod_bytes = core::working_set_bytes(need.avatar_faces / 2 + 1, need.avatar_faces);
  return need;
}

namespace {

// The settings a job runs with: the booth's, with the body the visitor chose, if any.
// Gives the memory the last step freed back to the system before the next one grows its own
// (glibc keeps freed heap, and each thread's arena, for reuse: the capture's colour frames and
// the reconstruction's buffers stayed resident through the steps after them).
void return_freed_memory() {
  (void)::malloc_trim(0);
}

config::BoothConfig job_settings(const config::BoothConfig& cfg, const JobState& state) {
  config::BoothConfig job = cfg;
  if (!state.body.empty()) {
    job.pipeline.body = state.body;
    job.pipeline.body_template = cfg.pipeline.body_library / state.body / (state.body + ".toml");
  }
  return job;
}

}  // namespace

Step run_next_step(const JobState& state, const fs::path& dir, const config::BoothConfig& booth,
                   const std::atomic<bool>& cancel, const Progress& progress,
                   ui::Renderer* renderer, LiveReconstruction* live) {
  return_freed_memory();
  const config::BoothConfig cfg = job_settings(booth, state);
  try {
    switch (state.done) {
      case Step::kCaptured:
        reconstruct(dir, cfg, cancel, progress, live);
        return Step::kReconstructed;
      case Step::kReconstructed:
        clean(dir, cfg);
        progress("cleaned", kProgressClean);
        return Step::kCleaned;
      case Step::kCleaned:
        fuse(dir, cfg, state.up);
        progress("fused", kProgressFuse);
        return Step::kFused;
      case Step::kFused:
        place_masks(dir, cfg);
        progress("masks placed", kProgressMasks);
        return Step::kMasked;
      case Step::kMasked:
        build_set(dir, state.id, cfg, cancel, progress, renderer);
        progress("LOD set built", kProgressBuilt);
        return Step::kBuilt;
      default:
        break;
    }
  } catch (const PipelineError&) {
    throw;
  } catch (const Cancelled&) {
    throw;
  } catch (const core::MemoryBudgetError& e) {
    throw PipelineError(ui::ErrorCode::kOverBudget, e.what());
  } catch (const storage::FileError& e) {
    throw PipelineError(spool_failure(e.error_number()),
                        "step after \"" + std::string(step_name(state.done)) + "\": " + e.what());
  } catch (const core::MeshIoError& e) {
    throw PipelineError(spool_failure(e.error_number()),
                        "step after \"" + std::string(step_name(state.done)) + "\": " + e.what());
  } catch (const std::exception& e) {
    throw PipelineError(ui::ErrorCode::kInternal,
                        "step after \"" + std::string(step_name(state.done)) + "\": " + e.what());
  }
  throw PipelineError(ui::ErrorCode::kInternal, "job " + state.id + ": no step follows \"" +
                                                    std::string(step_name(state.done)) + "\"");
}

ui::ErrorCode spool_failure(int err) {
  return err == ENOSPC || err == EDQUOT ? ui::ErrorCode::kSpoolFull : ui::ErrorCode::kInternal;
}

namespace {

// What a failed write on the stick means for the person at the booth. The stick's own state is
// checked first (gone from the mount table: removed); then the errno of the call that failed.
ui::ErrorCode stick_failure(int err) {
  switch (err) {
    case ENOSPC:
    case EDQUOT:
    case EFBIG:  // a file larger than the file system takes (FAT: 4 GiB)
      return ui::ErrorCode::kStickFull;
    case EROFS:   // mounted read-only, or remounted so after an error
    case EACCES:  // a folder the booth may not write
    case EPERM:
    case ELOOP:    // a symbolic link where the booth reads or writes
    case ENOTDIR:  // a file where the booth's folder goes
    case EISDIR:   // a folder where a file goes
    case EINVAL:   // a name the booth does not use
    case ENAMETOOLONG:
    case EUCLEAN:  // "structure needs cleaning": a damaged file system
      return ui::ErrorCode::kStickUnusable;
    default:  // EIO, ENOTCONN (its FUSE driver gone), ENODEV, ENXIO, ...: pulled out mid-write
      return ui::ErrorCode::kStickRemoved;
  }
}

// True when the stick is still in the mount table and its root still answers: then an I/O error
// is the file system's (damaged), not a stick pulled out.
bool stick_answers(const device::StickOptions& options) {
  try {
    const std::optional<device::StickInfo> stick = device::find_stick(options);
    if (!stick) return false;
    const int fd = ::open(stick->root.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return false;
    struct stat info {};
    const bool ok = ::fstat(fd, &info) == 0 && ::syncfs(fd) == 0;
    ::close(fd);
    return ok;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

ExportResult export_set(const fs::path& set_dir, const device::StickOptions& options,
                        const std::string& library_folder) {
  std::optional<device::StickInfo> stick;
  try {
    stick = device::find_stick(options);
  } catch (const device::StorageError& e) {
    throw PipelineError(ui::ErrorCode::kStickMissing, e.what());
  }
  if (!stick) {
    throw PipelineError(ui::ErrorCode::kStickMissing,
                        "no USB stick under " + options.media_root.string());
  }
  if (stick->read_only) {
    throw PipelineError(ui::ErrorCode::kStickUnusable,
                        stick->root.string() + ": the stick is read-only (" + stick->fs_type +
                            "); the scan stays in the spool until a writable stick is inserted");
  }
  const core::LodManifest manifest = core::read_manifest(set_dir);
  std::uint64_t bytes = 0;
  for (const core::SetFile& f : manifest.files) bytes += f.bytes;
  // Room for the set, its manifest, index.json and the file system's rounding.
  const std::uint64_t need = bytes + bytes / 20 + (std::uint64_t{1} << 20);
  if (stick->space_known && stick->free_bytes < need) {
    throw PipelineError(ui::ErrorCode::kStickFull,
                        fmt::format("{}: {} KiB free, the set needs {} KiB", stick->root.string(),
                                    stick->free_bytes >> 10, need >> 10));
  }
  ExportResult r;
  r.library = stick->root / library_folder;
  r.set = r.library / manifest.set_id;
  r.bytes = bytes;
  // Everything beneath the stick's root is the stick's, so untrusted: add_set_beneath opens the
  // library folder and all in it by descriptor, never following a link (safe_dir.hpp).
  try {
    core::add_set_beneath(stick->root, library_folder, set_dir);
  } catch (const storage::FileError& e) {
    const std::string what = std::string("export: ") + e.what();
    if (!stick_answers(options)) throw PipelineError(ui::ErrorCode::kStickRemoved, what);
    const int err = e.error_number();
    // An I/O error on a stick that still answers: its file system is damaged.
    if (err == EIO) throw PipelineError(ui::ErrorCode::kStickUnusable, what);
    throw PipelineError(stick_failure(err), what);
  } catch (const core::LodLibraryError& e) {
    // What is on the stick is not the booth's (index.json garbage or a link, a folder holding
    // another set), or the spool's set failed its check (an internal error, reported as such).
    const std::string what = std::string("export: ") + e.what();
    if (!stick_answers(options)) throw PipelineError(ui::ErrorCode::kStickRemoved, what);
    const bool spool_side = std::string_view(e.what()).starts_with(set_dir.string());
    throw PipelineError(spool_side ? ui::ErrorCode::kInternal : ui::ErrorCode::kStickUnusable,
                        what);
  }
  return r;
}

}  // namespace booth::firmware

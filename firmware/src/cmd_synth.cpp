// SPDX-License-Identifier: Apache-2.0
// booth synth: a synthetic scan. Places a mesh on the virtual Kinect's turntable and records one
// turn through OpenNI2's own Recorder, so the .oni is one that any OpenNI2 player reads.

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "booth/config/errors.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/texture.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "booth/storage/file_io.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"

namespace booth::firmware {
namespace {

struct SynthOptions {
  std::string mesh, out, ground_truth;
  std::optional<std::int64_t> frames;
  std::string resolution = "640x480";
  double height = 0.23;
  std::uint64_t seed = 1;
  std::string up = "+y", front = "+z", units = "m";
  double degrees_per_frame = 1.0;
  double distance = 0.7;
  double wall = 0.0, floor = 0.0;
  bool shoulders = false;
  bool no_noise = false;
  std::string camera_config;
  std::string colour = "auto";  // auto: a colour stream when the mesh has colours
};

// Whether to record the colour camera: --colour on, off, or auto (when the mesh has colours).
bool records_colour(const SynthOptions& o, const core::VertexColours& colours) {
  if (o.colour == "on") return true;
  if (o.colour == "off") return false;
  return !colours.empty();
}

// The mesh's texture mapping and image when it is a textured OBJ (core/texture.hpp).
std::optional<core::TexturedMesh> texture_of(const std::string& mesh) {
  std::string ext = std::filesystem::path(mesh).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext != ".obj") return std::nullopt;
  return core::read_textured_mesh(mesh);
}

// Where the placed mesh goes for the driver: PLY, or OBJ (and its .mtl) for a textured mesh.
std::filesystem::path placed_path_for(std::filesystem::path path, bool textured) {
  return path.replace_extension(textured ? ".obj" : ".ply");
}

// Writes `mesh` with its texture (an OBJ and its material library, the image where it was) or
// its colours where it has them (and the path is a PLY), else without.
void write_placed(const std::filesystem::path& path, const core::TriMesh& mesh,
                  const core::VertexColours& colours,
                  const std::optional<core::TexturedMesh>& texture = std::nullopt) {
  if (texture && path.extension() == ".obj") {
    core::TexturedMesh placed{mesh, texture->corner_uv, {}, texture->image};
    core::write_textured_obj(path, placed);
  } else if (!colours.empty() && path.extension() == ".ply") {
    core::write_coloured_mesh(path, mesh, colours);
  } else {
    core::write_mesh(path, mesh);
  }
}

// "+x", "-y", "z" (= "+z") as a unit vector; nullopt for anything else.
std::optional<Eigen::Vector3f> parse_axis(const std::string& s) {
  if (s.empty() || s.size() > 2) {
    return std::nullopt;
  }
  const float sign = s[0] == '-' ? -1.0f : 1.0f;
  const char c = s.size() == 2 ? s[1] : s[0];
  if (s.size() == 2 && s[0] != '+' && s[0] != '-') {
    return std::nullopt;
  }
  if (c == 'x') {
    return Eigen::Vector3f(sign, 0, 0);
  }
  if (c == 'y') {
    return Eigen::Vector3f(0, sign, 0);
  }
  if (c == 'z') {
    return Eigen::Vector3f(0, 0, sign);
  }
  return std::nullopt;
}

core::TriMesh place(core::TriMesh mesh, const SynthOptions& o) {
  const auto up = parse_axis(o.up);
  const auto front = parse_axis(o.front);
  if (!up) {
    throw booth::InputError("--up " + o.up + ": expected one of +x -x +y -y +z -z");
  }
  if (!front) {
    throw booth::InputError("--front " + o.front + ": expected one of +x -x +y -y +z -z");
  }
  if (std::abs(up->dot(*front)) > 0.5f) {
    throw booth::InputError("--up " + o.up + " --front " + o.front + ": must be different axes");
  }
  device::MeshConvention c;
  c.up = *up;
  c.front = *front;
  c.metres_per_unit = o.units == "mm" ? 0.001 : 1.0;
  return device::place_on_turntable(std::move(mesh), c, o.height);  // the guard names o.mesh
}

nlohmann::json matrix_json(const Eigen::Isometry3d& t) {
  nlohmann::json m = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      m.push_back(t.matrix()(i, j));
    }
  }
  return m;
}

// PATH with its extension replaced by EXT (empty for an empty PATH: an output not asked for).
std::filesystem::path beside(const std::string& path, const char* ext) {
  if (path.empty()) return {};
  std::filesystem::path p = std::filesystem::absolute(path);
  return p.replace_extension(ext);
}

void write_ground_truth(const SynthOptions& o, const device::VirtualKinectSettings& s,
                        const core::TriMesh& placed, const core::VertexColours& colours,
                        std::int64_t frames) {
  const std::filesystem::path gt = o.ground_truth;
  core::TriMesh ref = placed;
  const Eigen::Isometry3f to_ref =
      (device::world_to_camera(s) * device::subject_to_world(s, 0)).cast<float>();
  for (auto& p : ref.positions) {
    p = to_ref * p;
  }
  write_placed(gt, ref, colours);

  const std::filesystem::path poses = beside(o.ground_truth, ".poses.json");
  const device::Intrinsics k = device::virtual_kinect_intrinsics(s.width, s.height);
  nlohmann::json j = {
      {"recording", o.out},
      {"mesh", o.mesh},
      {"ground_truth", o.ground_truth},
      {"frames", frames},
      {"width", s.width},
      {"height", s.height},
      {"fps", device::kVirtualKinectFps},
      {"intrinsics", {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}}},
      {"colour", s.colour},
      {"convention",
       "camera_to_reference is 4x4, row-major: p_reference = T * p_camera. The reference frame is "
       "the first camera frame (x right, y down, z forward, metres), in which ground_truth is "
       "given; frame 0's pose is the identity."},
      {"settings",
       {{"distance_m", s.distance_m},
        {"degrees_per_frame", s.degrees_per_frame},
        {"wobble_deg", s.wobble_deg},
        {"wobble_mm", s.wobble_mm},
        {"wobble_period", s.wobble_period},
        {"noise", s.noise},
        {"seed", s.seed},
        {"wall_m", s.wall_m},
        {"floor_m", s.floor_m},
        {"shoulders_m", s.shoulders_m}}},
  };
  nlohmann::json list = nlohmann::json::array();
  for (std::int64_t f = 0; f < frames; ++f) {
    list.push_back({{"frame", f},
                    {"timestamp_us", device::virtual_kinect_timestamp_us(f)},
                    {"camera_to_reference", matrix_json(device::camera_to_reference(s, f))}});
  }
  j["poses"] = std::move(list);
  write_json_report(poses, j);
  std::printf("ground truth: %s (reference frame, metres), %s (%lld camera poses)\n", gt.c_str(),
              poses.c_str(), static_cast<long long>(frames));
}

// The most frames one recording holds: half an hour at 30 fps (at 640x480 about 20 GB).
constexpr std::int64_t kMaxSynthFrames = 54000;

// The frames to record: --frames, else one turn at `degrees_per_frame`, which must then turn.
std::int64_t recording_frames(const SynthOptions& o, double degrees_per_frame) {
  if (!o.frames && std::abs(degrees_per_frame) < 360.0 / kMaxSynthFrames) {
    throw booth::InputError(fmt::format(
        "--degrees-per-frame {}: one turn would take more than {} frames; give --frames",
        degrees_per_frame, kMaxSynthFrames));
  }
  const std::int64_t frames = o.frames.value_or(std::llround(360.0 / std::abs(degrees_per_frame)));
  if (frames < 1 || frames > kMaxSynthFrames) {
    throw booth::InputError("--frames " + std::to_string(frames) + ": must be 1 to " +
                            std::to_string(kMaxSynthFrames));
  }
  return frames;
}

void run_synth(const SynthOptions& o) {
  check_outputs({o.mesh}, {{"OUT", o.out, {".oni"}},
                           {"--ground-truth", o.ground_truth, mesh_extensions()},
                           {"--ground-truth's poses", beside(o.ground_truth, ".poses.json"), {}},
                           {"--camera-config", o.camera_config, {}},
                           {"--camera-config's mesh", beside(o.camera_config, ".ply"), {}}});
  device::VirtualKinectSettings s;
  s.width = o.resolution == "320x240" ? 320 : 640;
  s.height = o.resolution == "320x240" ? 240 : 480;
  s.seed = o.seed;
  s.degrees_per_frame = o.degrees_per_frame;
  s.distance_m = o.distance;
  s.wall_m = o.wall;
  s.floor_m = o.floor;
  s.noise = !o.no_noise;
  device::validate(s);
  const std::int64_t frames = recording_frames(o, s.degrees_per_frame);

  core::ColouredMesh read = core::read_coloured_mesh(o.mesh);
  const std::optional<core::TexturedMesh> texture = texture_of(o.mesh);
  const core::TriMesh placed = place(std::move(read.mesh), o);
  s.colour = records_colour(o, read.colours);
  // The driver reads the placed mesh from a file of its own beside OUT, removed afterwards.
  const std::filesystem::path placed_path = placed_path_for(
      std::filesystem::absolute(o.out + ".placed-" + std::to_string(::getpid()) + ".ply"),
      texture.has_value());
  // Removed afterwards, or by a signal that ends the recording (storage::TemporaryFile).
  const storage::TemporaryFile remove_placed(placed_path);
  const storage::TemporaryFile remove_material(
      std::filesystem::path(placed_path).replace_extension(".mtl"));
  write_placed(placed_path, placed, read.colours, texture);
  s.mesh = placed_path;
  if (o.shoulders) {
    // 0.43 m under a 0.23 m head, scaled with the head as placed (its extent along up).
    const core::Aabb box = core::bounding_box(placed);
    s.shoulders_m = 0.43 / 0.23 * (box.max.y() - box.min.y());
    device::validate(s);
  }

  const device::RecordingReport r = device::record_virtual_kinect(s, o.out, frames);
  std::printf(
      "%s: %lld frames of %dx%d depth%s (one turn is %.0f frames), %.1f MB in %.2f s, "
      "recorded by OpenNI2's Recorder from the virtual Kinect (%s)\n",
      o.out.c_str(), static_cast<long long>(r.frames), s.width, s.height,
      s.colour ? (read.colours.empty() ? " and colour (the mesh has none: grey)" : " and colour")
               : "",
      360.0 / std::abs(s.degrees_per_frame), static_cast<double>(r.bytes) / 1e6, r.seconds,
      r.driver_path.c_str());
  if (!o.ground_truth.empty()) {
    write_ground_truth(o, s, placed, read.colours, frames);
  }
  if (!o.camera_config.empty()) {
    // The same scene as a live camera: the driver reads this file when OpenNI2 opens
    // "booth-virtual-kinect:<file>" and delivers frames in real time, without end.
    const std::filesystem::path mesh_path =
        beside(std::filesystem::absolute(o.camera_config).string(), texture ? ".obj" : ".ply");
    write_placed(mesh_path, placed, read.colours, texture);
    device::VirtualKinectSettings live = s;
    live.mesh = mesh_path;
    live.pace = device::Pace::kRealtime;
    live.frames = 0;
    storage::write_file_atomically(o.camera_config, device::format_virtual_kinect_config(live));
    std::printf("live camera: %s (open \"%s:%s\"), scene mesh %s\n", o.camera_config.c_str(),
                std::string(device::kVirtualKinectUri).c_str(),
                std::filesystem::absolute(o.camera_config).c_str(), mesh_path.c_str());
  }
}

}  // namespace

void add_synth_command(CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Record a synthetic scan: MESH turns once on the virtual Kinect's turntable, 0.7 m in front\n"
      "of the camera, with Kinect v1 noise (seeded), recorded by OpenNI2's own Recorder into OUT\n"
      "(and its colour camera, when the mesh has colours).\n"
      "The mesh is turned into the booth's frame (metres, +Y up, facing +Z) by --up, --front and\n"
      "--units, centred on the turntable and scaled to --height along up.");
  cmd->add_option("MESH", o->mesh,
                  "mesh (.ply, .obj, .off; a PLY's vertex colours or an OBJ's texture)")
      ->required();
  cmd->add_option("OUT", o->out, "recording to write (.oni)")->required();
  cmd->add_option("--frames", o->frames, "frames to record (default: one turn)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--resolution", o->resolution, "640x480 or 320x240")
      ->check(CLI::IsMember({"640x480", "320x240"}))
      ->capture_default_str();
  cmd->add_option("--height", o->height,
                  "chin-to-crown height to scale to, metres, measured along --up; 0 keeps the "
                  "mesh's size (in --units)")
      ->check(CLI::Range(0.0, 3.0))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "noise seed: the same seed gives the same frames")
      ->capture_default_str()
      ->check(kUnsigned);
  cmd->add_option("--ground-truth", o->ground_truth,
                  "write the mesh as placed in the first camera frame (metres) here, and the true "
                  "camera poses beside it (GT.poses.json); the head alone, never the shoulders, "
                  "wall or floor");
  cmd->add_option("--up", o->up, "the mesh's up axis (+x -x +y -y +z -z)")->capture_default_str();
  cmd->add_option("--front", o->front, "the axis the mesh's face looks along")
      ->capture_default_str();
  cmd->add_option("--units", o->units, "the mesh's units")
      ->check(CLI::IsMember({"m", "mm"}))
      ->capture_default_str();
  cmd->add_option("--degrees-per-frame", o->degrees_per_frame, "turntable speed")
      ->capture_default_str();
  cmd->add_option("--distance", o->distance, "camera to turntable axis, metres")
      ->capture_default_str();
  cmd->add_option("--wall", o->wall, "a wall this far behind the axis, metres (0: none)")
      ->capture_default_str();
  cmd->add_option("--floor", o->floor, "a floor this far below the head's centre, metres (0: none)")
      ->capture_default_str();
  cmd->add_flag("--shoulders", o->shoulders,
                "shoulders under the head, turning with it: an ellipsoid 0.43 x 0.15 x 0.12 m "
                "(wide, high, deep) for a 0.23 m head, scaled with it; in the depth frames only, "
                "--ground-truth is still the head alone");
  cmd->add_flag("--no-noise", o->no_noise, "exact depth (rounded to mm), no sensor noise");
  cmd->add_option("--colour", o->colour,
                  "record the colour camera beside depth (JPEG, as OpenNI2's Recorder writes it): "
                  "auto when MESH is a PLY with red/green/blue, on (a mesh without colours is "
                  "grey), off; --ground-truth (a .ply) then carries the mesh's colours")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  cmd->add_option("--camera-config", o->camera_config,
                  "also write the scene as a live virtual Kinect: its config file here (and the "
                  "placed mesh beside it, .ply), for camera.uri = \"booth-virtual-kinect:FILE\"")
      ->type_name("FILE");
  cmd->callback([o] { run_synth(*o); });
}

}  // namespace booth::firmware

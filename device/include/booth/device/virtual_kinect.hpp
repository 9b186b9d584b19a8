// SPDX-License-Identifier: Apache-2.0
#pragma once
// The virtual Kinect: the booth's own OpenNI2 driver (libBoothVirtualKinect.so, built from
// virtual_kinect_driver.cpp) shows up as a depth camera and renders a mesh on a turntable as a
// Kinect v1 would see it. This header is its contract: the settings and their config file, the
// geometry of the scene (so that tests and `booth synth` know the true poses), and the one call
// that records it through OpenNI2's own openni::Recorder.
//
// How the driver gets its settings: it reads the config file named in the device URI
// "booth-virtual-kinect:<path>" (OpenNI2 asks every driver to try a URI it does not know), or, for
// the plain URI "booth-virtual-kinect" and for device enumeration, the file named by the
// environment variable BOOTH_VIRTUAL_KINECT_CONFIG. Without either, the driver lists no device.
// The file is "key = value" lines, '#' starts a comment; keys are the fields of
// VirtualKinectSettings below (format_virtual_kinect_config writes one). Example:
//
//   mesh = /tmp/head-placed.ply     # binary PLY, metres, world frame (below)
//   resolution = 320x240
//   degrees_per_frame = 1.0
//   seed = 7
//   pace = triggered
//
// The scene. World frame W: metres, +Y up, the turntable axis is the Y axis, and the subject at
// turn 0 faces +Z, toward the camera (the booth's convention). The camera centre is at
// (0, camera_height_m, distance_m) looking along -Z; its frame is x right (+X_W), y down (-Y_W),
// z forward (-Z_W), the frame of depth_source.hpp. The subject (the mesh, given in W at turn 0)
// moves by
//   S_k = Translate(sway_k) * Rx(tilt_x_k) * Rz(tilt_z_k) * Ry(turn_k),
//   turn_k = k * degrees_per_frame,
//   tilt_x_k = wobble_deg * sin(2 pi k / P), tilt_z_k = wobble_deg * sin(2 pi k / P + pi / 2),
//   sway_k = wobble_mm * (sin(2 pi k / P + pi / 3), 0, sin(2 pi k / P + pi)),  P = wobble_period
// (frames from 0; angles in degrees; a positive turn is counter-clockwise seen from above). The
// wall (a plane facing the camera, wall_m behind the axis) and the floor (floor_m below the world
// origin) stand still. The shoulders (when shoulders_m > 0, which needs a mesh) are part of the
// subject and move with it: a closed ellipsoid shoulders_m wide (along X), 0.15 / 0.23 of the
// mesh's height (its extent along Y) high and 0.12 / 0.23 of it deep (0.15 m and 0.12 m under a
// 0.23 m head), centred under the mesh's bounding box with its top at the mesh's lowest point.
//
// The sensor: 640x480 or 320x240 at 30 fps, PIXEL_FORMAT_DEPTH_1_MM, fx = fy = 525 at 640x480
// (262.5 at 320x240), cx = width / 2, cy = height / 2, range 0.4 m to 4.0 m. Noise, when on
// (seeded, the same frame index always gives the same image): axial Gaussian noise of
// sigma(z) = 1.2 mm + 1.9 mm * (z / 1 m - 0.4)^2 (Nguyen, Izadi and Lovell 2012), then the depth
// is quantised to 1/8 pixel of disparity (baseline 75 mm, focal length 525 px at the sensor's
// native 640x480: steps of z^2 / 315 m, 1.6 mm at 0.7 m, 3.2 mm at 1 m), then to whole millimetres;
// pixels seen at more than 78 degrees from the surface normal drop out (0); at depth edges (a jump
// of more than 20 mm to a 4-neighbour) half of the front pixels become flying pixels somewhere
// between the two surfaces, or drop out where there is nothing behind.
//
// The colour camera (when `colour` is on): a second sensor, RGB888 at the depth stream's
// resolution and rate, the camera of kinect_v1_colour_camera (depth_source.hpp): fx = fy = 520 at
// 640x480, centred, its centre 25 mm to the left of the IR camera's. It sees the subject's
// per-vertex colours (a PLY's red/green/blue; a mesh without them is light grey, the shoulders
// are a dark blue shirt), the wall and the floor in greys, evenly lit (a booth's light panels:
// no shading), perspective-correct, through a sensor model: each colour frame is exposed
// colour_offset_ms after its depth frame (the subject has turned on by that much; the colour
// frame's timestamp says so), its exposure and white balance drift slowly over the turn
// (exposure 1 + 0.04 sin(2 pi k / 200), red gain 1 + 0.03 sin(2 pi k / 150 + 1), blue gain
// 1 + 0.03 sin(2 pi k / 170 + 2)), and each channel gets Gaussian noise of colour_noise DN
// (seeded like the depth noise), then rounded and clamped to 0..255.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "booth/config/errors.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"
#include "booth/device/depth_source.hpp"

namespace booth::device {

// The URI scheme of the virtual Kinect and the environment variable the driver reads.
inline constexpr std::string_view kVirtualKinectUri = "booth-virtual-kinect";
inline constexpr std::string_view kVirtualKinectConfigEnv = "BOOTH_VIRTUAL_KINECT_CONFIG";
// Stream command (openni::VideoStream::invoke, no data) that renders and delivers the next frame
// at once; the only way frames come in `pace = triggered`.
inline constexpr int kVirtualKinectCommandNextFrame = 0x42540001;
inline constexpr int kVirtualKinectFps = 30;
inline constexpr double kKinectFocal640 = 525.0;  // px at 640x480
inline constexpr double kKinectBaseline = 0.075;  // m, emitter to IR camera
inline constexpr double kKinectMinDepth = 0.4;    // m
inline constexpr double kKinectMaxDepth = 4.0;    // m

// A config file or settings value is wrong. what() reads "<file>:<line>: <key> = <value>: <reason>"
// for a file, "<key> = <value>: <reason>" for a settings value.
class VirtualKinectConfigError : public booth::InputError {
 public:
  using booth::InputError::InputError;
};

enum class Pace {
  kRealtime,   // a frame every 1/30 s, like a camera
  kTriggered,  // a frame whenever kVirtualKinectCommandNextFrame is invoked, at once
};

struct VirtualKinectSettings {
  std::filesystem::path mesh;  // PLY/OBJ/OFF read by core::read_mesh, in W at turn 0; empty = none
  int width = 640;             // "resolution = 640x480" or "320x240" in the file
  int height = 480;
  double distance_m = 0.7;         // camera centre to the turntable axis, (0.3, 3.0]
  double camera_height_m = 0.0;    // camera centre's Y in W
  double degrees_per_frame = 1.0;  // turntable speed, [-30, 30]; 360 / this frames make one turn
  double wobble_deg = 0.5;         // tilt amplitude, [0, 10]
  double wobble_mm = 1.0;          // sway amplitude, [0, 50]
  double wobble_period = 90.0;     // frames, >= 2
  bool noise = true;               // false: exact depth, rounded to mm, range and grazing only
  std::uint64_t seed = 1;
  double wall_m = 0.0;       // wall behind the axis, 0 = none, else (0, 3.5]
  double floor_m = 0.0;      // floor below the origin, 0 = none, else (0, 2]
  double shoulders_m = 0.0;  // shoulder width under the mesh, 0 = none, else (0, 1.5]
  Pace pace = Pace::kRealtime;
  std::int64_t frames = 0;  // the stream ends (delivers nothing more) after this many; 0 = never
  bool colour = false;      // the device has a colour sensor (above)
  double colour_offset_ms = 8.0;  // colour exposure after depth, [-16, 16]
  double colour_noise = 2.0;      // DN per channel, [0, 20]; 0 with noise = false
};

// Colours the colour camera sees where the subject has none, and the static scene.
inline constexpr core::Rgb8 kVirtualKinectGrey{200, 200, 200};  // a mesh without colours
inline constexpr core::Rgb8 kVirtualKinectShirt{40, 60, 110};   // the shoulders
inline constexpr core::Rgb8 kVirtualKinectWall{150, 152, 158};
inline constexpr core::Rgb8 kVirtualKinectFloor{110, 104, 96};

// Reads a config file (format above). Unknown keys, repeated keys, bad values are errors naming
// the file and line; a relative mesh path is taken relative to the file's folder.
[[nodiscard]] VirtualKinectSettings load_virtual_kinect_config(const std::filesystem::path& path);
[[nodiscard]] VirtualKinectSettings parse_virtual_kinect_config(std::string_view text,
                                                                std::string_view file_name);
// The settings as a config file that parse_virtual_kinect_config reads back to the same values.
[[nodiscard]] std::string format_virtual_kinect_config(const VirtualKinectSettings& settings);
// Throws VirtualKinectConfigError for a value outside the ranges above.
void validate(const VirtualKinectSettings& settings);

// fx = fy = 525 * width / 640, cx = width / 2, cy = height / 2.
[[nodiscard]] Intrinsics virtual_kinect_intrinsics(int width, int height);
// The frame's timestamp: frame * 1e6 / 30 microseconds, rounded down.
[[nodiscard]] std::int64_t virtual_kinect_timestamp_us(std::int64_t frame);
// Sensor noise: sigma(z) in metres for a depth z in metres.
[[nodiscard]] double kinect_axial_sigma(double z);
// Sensor noise: the depth (m) after quantising z to 1/8 pixel of disparity.
[[nodiscard]] double kinect_quantise_depth(double z);

// S_k: subject (W at turn 0) to W at frame k.
[[nodiscard]] Eigen::Isometry3d subject_to_world(const VirtualKinectSettings& s,
                                                 std::int64_t frame);
// S at a time between frames: `frame` in frame periods, fractional (the colour exposures).
[[nodiscard]] Eigen::Isometry3d subject_to_world_at(const VirtualKinectSettings& s, double frame);
// The colour frame's timestamp: the depth frame's plus colour_offset_ms, in microseconds.
[[nodiscard]] std::int64_t virtual_kinect_colour_timestamp_us(const VirtualKinectSettings& s,
                                                              std::int64_t frame);
// C: W to the camera frame.
[[nodiscard]] Eigen::Isometry3d world_to_camera(const VirtualKinectSettings& s);
// The reference frame of a reconstruction that holds the subject still is the first camera
// frame: p_ref = C * S_0 * p. This is camera k's pose in it, C * S_0 * S_k^-1 * C^-1 (camera k to
// reference; the identity for k = 0).
[[nodiscard]] Eigen::Isometry3d camera_to_reference(const VirtualKinectSettings& s,
                                                    std::int64_t frame);

// How a mesh file is oriented and scaled, for place_on_turntable.
struct MeshConvention {
  Eigen::Vector3f up = Eigen::Vector3f::UnitY();     // the mesh's up axis, a unit vector
  Eigen::Vector3f front = Eigen::Vector3f::UnitZ();  // the axis its face looks along, unit, _|_ up
  double metres_per_unit = 1.0;
};

// The mesh in W at turn 0: rotated so that up becomes +Y and front +Z, converted to metres, scaled
// so that its extent along up is height_m (a head's chin to crown, when the mesh is a head; no
// scaling when height_m is 0), and its bounding box centred on the origin (on the turntable axis,
// at the camera's height). Throws std::invalid_argument when up and front are not perpendicular
// unit vectors or the mesh has no extent along up. O(V).
[[nodiscard]] core::TriMesh place_on_turntable(core::TriMesh mesh, const MeshConvention& convention,
                                               double height_m);

struct RecordingReport {
  std::int64_t frames = 0;         // depth frames in the file
  std::int64_t colour_frames = 0;  // colour frames in the file (settings.colour)
  std::uintmax_t bytes = 0;        // file size
  double seconds = 0.0;            // wall time of the recording
  std::string driver_path;  // the libOpenNI2 that loaded the driver (so: whose driver folder)
};

// Records `frames` frames of the virtual Kinect with these settings (their pace and frame limit
// are overridden: triggered, `frames`; so no frame is lost, and none is paced) through OpenNI2's
// openni::Recorder into out: a genuine .oni, 16zT-compressed 1 mm depth, frame k rendered at turn
// k, and with settings.colour a JPEG colour stream beside it, colour frame k exposed
// colour_offset_ms after depth frame k. The driver gets the settings in a config file beside out
// ("<out>.vk.tmp", removed after); the Recorder writes "<out>.tmp", renamed over out when the file
// holds every frame, so a failed recording leaves no file that looks whole. The Recorder is stopped
// and destroyed before the stream and the device. Throws VirtualKinectConfigError for invalid
// settings, and DepthSourceError naming the operation: OpenNI2 finds no virtual Kinect driver (the
// message says where it looked), the device does not open (an unreadable mesh: the message carries
// the mesh reader's), or the file does not hold the frames rendered.
RecordingReport record_virtual_kinect(const VirtualKinectSettings& settings,
                                      const std::filesystem::path& out, std::int64_t frames);

}  // namespace booth::device

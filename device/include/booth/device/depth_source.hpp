// SPDX-License-Identifier: Apache-2.0
#pragma once
// Depth sources: one small interface in front of every depth camera and every recording, so that
// the pipeline takes frames without knowing where they come from. Backends, chosen by name in one
// factory (open_depth_source):
//
//   "oni"      a .oni recording, read by the booth's own reader (oni_reader.cpp says why not
//              OpenNI2's OniFile driver): frame by frame, as fast as the caller asks, never paced
//              by the wall clock; deterministic; a damaged file is an error that names it. Its
//              colour stream, when it has one, paired with depth by timestamp.
//   "openni2"  a live OpenNI2 device: by URI, or the first device OpenNI2 finds when the URI is
//              empty. A .oni path given as the URI is played through OpenNI2's OniFile driver in
//              its manual-step mode (one frame per next_frame); "oni" is the backend to use for
//              recordings, this one is there to compare against OpenNI2 itself. A live device
//              with a colour sensor gives its RGB888 stream too (DepthSourceInfo::colour; each
//              depth frame paired with the newest colour frame within half a period, waiting up
//              to 24 ms for it), and records it beside depth (JPEG); a file's depth only.
//   "freenect" the Xbox Kinect v1 through libfreenect (Debian's OpenNI2 has no driver for it):
//              by index ("0", "1"; empty = the first) or camera serial; 640x480 only, 30 fps;
//              registered depth in millimetres (libfreenect's FREENECT_DEPTH_REGISTERED, nominal
//              RGB intrinsics fx = fy = 525); info().up from the accelerometer. With FAKENECT_PATH
//              set and libfreenect's replay library fakenect loaded in its place (LD_LIBRARY_PATH=
//              /usr/lib/<arch>/fakenect), it plays that fakenect recording: Debian's fakenect has
//              11-bit raw depth only, converted here to millimetres (IR intrinsics, f = 575.8), and
//              a recording is checked before fakenect sees it (fakenect exit()s on a missing file).
//              The end of the recording is kEnd; timestamps are the host's steady clock. The RGB
//              camera's stream beside depth (a live Kinect's; a recording's r-*.ppm frames),
//              paired by time as OpenNI2's, recorded beside depth (JPEG) with the device's
//              registration data; its placement: freenect_source.cpp.
//
// Frames are plain values. Pixel (u, v) is column u and row v from the top-left, its centre at
// integer coordinates; a depth z > 0 back-projects to the camera-frame point
//   X = (u - cx) z / fx,  Y = (v - cy) z / fy,  Z = z
// with the camera frame x right, y down, z along the optical axis (metres when z is). A depth of 0
// means "no measurement" (out of range, shadow, grazing surface, dropout).

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>
#include "booth/config/errors.hpp"

namespace booth::device {

// A depth camera could not be opened or a recording could not be read. what() reads
// "<uri or path>: <operation>: <reason>", for example
// "scan.oni: open: truncated at byte 163840 inside a NEW_DATA record (frame 12); 11 whole frames".
class DepthSourceError : public booth::DeviceError {
 public:
  using booth::DeviceError::DeviceError;
};

// Pinhole intrinsics of the depth image in pixels (see the back-projection above).
struct Intrinsics {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
};

// One RGB image of the colour camera beside the depth camera: rgb holds width * height * 3 bytes,
// row-major from the top-left, R, G, B per pixel (8-bit sRGB as the camera delivers it).
struct ColourImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  std::int64_t timestamp_us = 0;  // on the depth stream's clock
  std::int64_t index = 0;         // 0-based position in the colour stream
};

// Whether a depth frame came with its colour image.
enum class ColourStatus {
  kNoStream,  // the source has no colour stream: no frame of it ever has colour
  kPaired,    // DepthFrame::colour holds the colour frame nearest in time (within half a period)
  kMissing,   // the colour stream has no frame near this one (dropped, or out of step)
  kCorrupt,   // the nearest colour frame could not be decoded (colour_problem says why)
};

// The colour camera: its image size and pinhole intrinsics (pixel (u, v) of a colour image sees
// the colour-camera point (X, Y, Z) at u = fx X / Z + cx, v = fy Y / Z + cy, the convention of the
// depth camera above), and where it sits: p_colour = rotation * p_depth + translation, metres,
// rotation row-major. A source whose depth is registered to colour (the device warps depth into
// the colour camera) has the identity here and the depth intrinsics as the colour ones.
struct ColourCamera {
  int width = 0;
  int height = 0;
  Intrinsics intrinsics;
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> translation{0, 0, 0};

  // rotation and translation as one transform: p_colour = depth_to_colour() * p_depth.
  [[nodiscard]] Eigen::Isometry3d depth_to_colour() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rotation.data());
    t.translation() = Eigen::Vector3d(translation[0], translation[1], translation[2]);
    return t;
  }
};

// The Kinect v1's colour camera as the booth assumes it when a recording does not say otherwise:
// 640x480 (or the given size) RGB, fx = fy = 520 * width / 640 (OpenNI2 stores a field of view,
// 63.2 degrees wide), the principal point at the centre, no rotation, and its centre 25 mm to the
// left of the IR camera's as the camera looks (translation (+0.025, 0, 0)). The virtual Kinect's
// colour camera is exactly this.
[[nodiscard]] ColourCamera kinect_v1_colour_camera(int width = 640, int height = 480);

// One depth image. depth_mm holds width * height values, row-major from the top-left, in
// millimetres, 0 = no measurement.
struct DepthFrame {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> depth_mm;
  Intrinsics intrinsics;
  // Microseconds on the source's clock: a device's own clock, or the recording's (OpenNI2's
  // Recorder starts its files at 0). Increasing within a stream.
  std::int64_t timestamp_us = 0;
  // 0-based position of the frame in the stream since it was opened (recordings: in the file).
  std::int64_t index = 0;
  // The colour image taken with this depth frame (its buffer reused like depth_mm's), when
  // colour_status is kPaired; otherwise colour.width is 0 and the reason is colour_status.
  ColourImage colour;
  ColourStatus colour_status = ColourStatus::kNoStream;
  std::string colour_problem;  // kCorrupt: the decoder's reason

  // Depth at column u, row v. Precondition: 0 <= u < width, 0 <= v < height.
  [[nodiscard]] std::uint16_t at(int u, int v) const {
    return depth_mm[static_cast<std::size_t>(v) * static_cast<std::size_t>(width) +
                    static_cast<std::size_t>(u)];
  }
};

// What next_frame achieved. Timeouts and the end of a recording are expected outcomes.
enum class FrameStatus {
  kFrame,    // the frame was filled in
  kTimeout,  // a live source delivered nothing within the timeout; try again
  kEnd,      // a recording has no more frames (never returned by a live device)
};

struct DepthSourceInfo {
  std::string backend;      // "oni", "openni2"
  std::string uri;          // the device URI or the recording's path
  std::string device_name;  // vendor and name of the device (for a recording: the one recorded)
  int width = 0;
  int height = 0;
  int fps = 0;            // nominal frame rate; 0 when the source does not say
  Intrinsics intrinsics;  // from the stream's field of view
  bool is_recording = false;
  std::optional<std::int64_t> frame_count;  // recordings: the number of depth frames in the file
  // Unit up direction in the camera frame (x right, y down, z forward) from the device's
  // accelerometer ("freenect"); nullopt when the source has none or has not read it yet.
  std::optional<std::array<double, 3>> up;
  // The colour camera, when the source has a colour stream; nullopt: depth only (the avatar is
  // then grey, and the report says so).
  std::optional<ColourCamera> colour;
};

class DepthSource {
 public:
  virtual ~DepthSource() = default;
  DepthSource() = default;
  DepthSource(const DepthSource&) = delete;
  DepthSource& operator=(const DepthSource&) = delete;

  [[nodiscard]] virtual const DepthSourceInfo& info() const = 0;

  // Fills `frame` with the next frame, reusing its buffer (no allocation once it has the right
  // size). A recording returns every frame of the file once, in order, then kEnd; it ignores the
  // timeout (it never waits for the wall clock). A live device waits up to `timeout`. Throws
  // DepthSourceError when the device fails or the recording turns out to be damaged (the message
  // names the file, the frame and the reason); after a throw the source is at its end.
  virtual FrameStatus next_frame(DepthFrame& frame, std::chrono::milliseconds timeout) = 0;
};

struct DepthSourceOptions {
  // "oni": the recording's path. "openni2": a device URI (as OpenNI2 lists it), empty for the first
  // device found, or the path of a .oni file to play through OpenNI2's own OniFile driver.
  std::string uri;
  // Live devices only: the video mode to ask for, 0 x 0 for the device's current one.
  int width = 0;
  int height = 0;
  // Recordings only: a recording with fewer depth frames is an error (too short to use).
  std::int64_t min_frames = 1;
  // Live devices, "openni2" and "freenect": record the depth stream into this .oni file while the
  // source is open; the file is whole (frame count, seek table, END record) once the source is
  // destroyed, and the "oni" backend reads it back. "openni2" records through OpenNI2's own
  // openni::Recorder: opening waits until the Recorder takes frames, and it takes every frame the
  // device delivers, read or not. "freenect" records through the booth's own writer (16zT, as the
  // Recorder): every frame next_frame returns, with its timestamp; a failed write (a full disk)
  // is a DepthSourceError from next_frame naming the file; the intrinsics come back whole ("oni"
  // reads cx, cy from a property of the booth's own; OpenNI2 takes the centre). "oni" ignores it.
  std::string record_path{};
};

// The backend names open_depth_source accepts, in a fixed order: {"oni", "openni2", "freenect"}.
[[nodiscard]] std::vector<std::string> depth_source_names();

// Opens a depth source by backend name. Throws std::invalid_argument for an unknown name (the
// message lists depth_source_names()), DepthSourceError when the device or file cannot be opened
// or is not a depth recording (no depth stream, a pixel format other than 1 mm depth, fewer than
// options.min_frames frames).
[[nodiscard]] std::unique_ptr<DepthSource> open_depth_source(std::string_view name,
                                                             const DepthSourceOptions& options);

}  // namespace booth::device

// SPDX-License-Identifier: Apache-2.0
// The "freenect" backend: the Xbox Kinect v1 through libfreenect, and its replay library fakenect.
// The one source file that includes <libfreenect.h>.
//
// Depth. A real libfreenect offers FREENECT_DEPTH_REGISTERED (millimetres, registered to the RGB
// camera: libfreenect applies the device's own calibration), which the backend takes. Debian 12's
// fakenect (0.5.3) offers only FREENECT_DEPTH_11BIT: freenect_find_depth_mode asserts on any other
// format, freenect_get_depth_mode_count is 1 and frames are the recorded raw disparities, copied.
// So the backend enumerates the modes (never find_depth_mode) and, without a registered mode,
// takes 11-bit raw depth and converts it to millimetres itself with Magnenat's fit from the
// OpenKinect wiki, z = 0.1236 m * tan(raw / 2842.5 + 1.1863) (raw 2047 = no measurement).
//
// fakenect also calls exit(1) for a missing INDEX.txt or a file the index lists, and for an unset
// FAKENECT_PATH; the backend checks the recording first (check_fakenect_recording), so that a bad
// recording is a DepthSourceError, not the end of the process.
//
// Colour. The RGB camera's FREENECT_VIDEO_RGB stream (640x480 at 30 Hz) beside depth, on a live
// Kinect always, from a fakenect recording when it holds RGB frames (r-*.ppm: "P6 640 480 255\n"
// and 640 x 480 x 3 bytes). Each depth frame is paired with the colour frame nearest in time
// among the last few (on the device's own 60 MHz frame clock, which stamps both streams and which
// fakenect replays from the file names, so that a replay pairs as the capture did whatever the
// host's load; within half a frame period, waiting up to 2 x 12 ms for it), as the OpenNI2
// backend pairs; the colour frame's timestamp_us is the depth frame's plus the two stamps'
// difference. Where the colour camera sits: registered depth is in the colour
// camera's image already (the identity, the registered intrinsics). 11-bit depth (fakenect) is in
// the IR camera's, registered offline by the booth's reconstruction through a pinhole calibration:
// from the recording's device.json when it has one (the device's registration data, which newer
// libfreenect's fakenect-record saves beside INDEX.txt: the IR focal length from the zero plane,
// f = reference distance / (2 x reference pixel size), and the IR-to-RGB baseline,
// dcmos_rcmos_distance), else the Kinect v1's nominal one (kinect_v1_colour_camera). Debian's
// fakenect 0.5.3 exports no registration function, and its per-device lens polynomials (reg_info)
// are not used here: docs/decisions.md, "Kinect colour through libfreenect".
//
// libfreenect has no recorder in OpenNI's format: with a record_path, every frame next_frame
// delivers goes through the booth's own .oni writer (oni_writer.hpp), with each paired colour
// frame once, finished when the source is destroyed, so that the pipeline keeps the capture as it
// does OpenNI2's.

#include <dlfcn.h>
#include <libfreenect.h>
#include <libfreenect_registration.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "backends.hpp"
#include "oni_writer.hpp"

namespace booth::device {
namespace freenect {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kWidth = 640;
constexpr int kHeight = 480;
// Registered depth is in the RGB camera's image: the Kinect v1's nominal RGB intrinsics (the
// values OpenNI and most Kinect v1 datasets use). 11-bit depth is in the IR camera's image:
// libfreenect's own camera_to_world uses f = reference distance / (2 * reference pixel size) =
// 120 mm / (2 * 0.1042 mm) = 575.8 px.
constexpr Intrinsics kRegisteredIntrinsics{525.0, 525.0, 319.5, 239.5};
constexpr Intrinsics kIrIntrinsics{575.8, 575.8, 319.5, 239.5};

constexpr std::size_t kColourBytes = static_cast<std::size_t>(kWidth) * kHeight * 3;
// How long a depth frame waits for its colour frame, at most (twice), and how many of the colour
// stream's last frames are kept to pick the nearest in time from (as the OpenNI2 backend).
constexpr int kColourWaitMs = 12;
constexpr std::size_t kKeptColourFrames = 4;
// The Kinect v1 stamps both streams' frames on one 60 MHz clock (32 bits, wrapping; fakenect
// gives the recorded stamps): frames are paired on it, within half a frame period.
constexpr std::int64_t kTicksPerUs = 60;
constexpr std::int64_t kHalfPeriodTicks = 60000000 / 60;

std::uint16_t raw_to_mm(std::uint16_t raw) {
  if (raw >= FREENECT_DEPTH_RAW_NO_VALUE) return 0;
  const double z = 0.1236 * std::tan(static_cast<double>(raw) / 2842.5 + 1.1863);
  if (!(z > 0.0) || z > 10.0) return 0;
  return static_cast<std::uint16_t>(std::lround(z * 1000.0));
}

}  // namespace

namespace {

// One r-*.ppm file: "P6 640 480 255\n" and the pixels, as fakenect's record writes them.
void check_rgb_frame(const fs::path& file, const std::string& at, std::uintmax_t size) {
  std::ifstream f(file, std::ios::binary);
  std::string header;
  std::getline(f, header);
  int w = 0, h = 0, maxval = 0;
  if (std::sscanf(header.c_str(), "P6 %d %d %d", &w, &h, &maxval) != 3 || w != kWidth ||
      h != kHeight || maxval != 255) {
    throw DepthSourceError(at + ": not a 640x480 8-bit PPM colour image (header \"" +
                           header.substr(0, 40) + "\")");
  }
  const auto want = header.size() + 1 + static_cast<std::uintmax_t>(kColourBytes);
  if (size < want) {
    throw DepthSourceError(at + ": truncated: " + std::to_string(size) + " bytes of " +
                           std::to_string(want));
  }
}

}  // namespace

std::int64_t check_fakenect_recording(const fs::path& dir, std::int64_t* rgb_frames) {
  const std::string name = dir.string();
  std::ifstream index(dir / "INDEX.txt");
  if (!index) {
    throw DepthSourceError(name + ": open: no INDEX.txt (not a fakenect recording)");
  }
  std::int64_t depth = 0;
  std::int64_t rgb = 0;
  std::string line;
  int line_no = 0;
  while (std::getline(index, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::string at = name + "/INDEX.txt:" + std::to_string(line_no) + ": ";
    char type = 0;
    double t = 0.0;
    unsigned ts = 0;
    if (std::sscanf(line.c_str(), "%c-%lf-%u", &type, &t, &ts) != 3 ||
        (type != 'd' && type != 'r' && type != 'a')) {
      throw DepthSourceError(at + "\"" + line +
                             "\": not a fakenect file name (d-|r-|a-TIME-STAMP.ext)");
    }
    std::error_code ec;
    const auto size = fs::file_size(dir / line, ec);
    if (ec) throw DepthSourceError(at + line + ": missing: " + ec.message());
    if (type == 'd') {
      // "P5 640 480 65535\n" then 640 x 480 native uint16 values, as fakenect's record writes.
      std::ifstream f(dir / line, std::ios::binary);
      std::string header;
      std::getline(f, header);
      int w = 0, h = 0, maxval = 0;
      if (std::sscanf(header.c_str(), "P5 %d %d %d", &w, &h, &maxval) != 3 || w != kWidth ||
          h != kHeight) {
        throw DepthSourceError(at + line + ": not a 640x480 16-bit PGM depth image (header \"" +
                               header.substr(0, 40) + "\")");
      }
      const auto want = header.size() + 1 + static_cast<std::uintmax_t>(kWidth * kHeight * 2);
      if (size < want) {
        throw DepthSourceError(at + line + ": truncated: " + std::to_string(size) + " bytes of " +
                               std::to_string(want));
      }
      ++depth;
    } else if (type == 'r') {
      check_rgb_frame(dir / line, at + line, size);
      ++rgb;
    }
  }
  if (rgb_frames != nullptr) *rgb_frames = rgb;
  return depth;
}

namespace {

// A fakenect recording's device.json (the device's registration data, as newer libfreenect's
// record saves them), read once: its text, kept in the booth's recording as it came, and the
// pinhole calibration taken from its zero plane (the top of this file).
struct DeviceJson {
  std::string text;
  Intrinsics ir;            // f = reference distance / (2 x reference pixel size)
  double baseline_m = 0.0;  // dcmos_rcmos_distance: the IR camera to the RGB camera
};

// The recording's device.json, nullopt when it has none; DepthSourceError naming the file for
// one that is not the registration or holds no Kinect's values.
std::optional<DeviceJson> read_device_json(const fs::path& dir) {
  const fs::path file = dir / "device.json";
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  const std::string name = file.string();
  DeviceJson out;
  {
    std::ifstream in(file, std::ios::binary);
    out.text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  try {
    const nlohmann::json j = nlohmann::json::parse(out.text);
    const nlohmann::json& zero = j.at("reg_info").at("zero_plane_info");
    const double baseline_cm = zero.at("dcmos_rcmos_distance").get<double>();
    if (!(baseline_cm > 0.5 && baseline_cm < 10.0)) {
      throw DepthSourceError(name + ": dcmos_rcmos_distance " + std::to_string(baseline_cm) +
                             " cm is not a Kinect's IR-to-RGB baseline (0.5 to 10 cm)");
    }
    out.baseline_m = baseline_cm / 100.0;
    const double distance = zero.at("reference_distance").get<double>();
    const double pixel = zero.at("reference_pixel_size").get<double>();
    const double f = distance / (2.0 * pixel);
    if (!(pixel > 0.0 && f > 200.0 && f < 2000.0)) {
      throw DepthSourceError(name + ": reference_distance " + std::to_string(distance) +
                             " mm and reference_pixel_size " + std::to_string(pixel) +
                             " mm give no IR focal length (200 to 2000 px)");
    }
    out.ir = Intrinsics{f, f, kIrIntrinsics.cx, kIrIntrinsics.cy};
  } catch (const nlohmann::json::exception& e) {
    throw DepthSourceError(
        name + ": not the device's registration (reg_info.zero_plane_info): " + e.what());
  }
  return out;
}

// The device's registration data in device.json's layout (fakenect/fakenect.c reads it so).
std::string registration_json(const freenect_registration& r) {
  const freenect_reg_info& i = r.reg_info;
  nlohmann::json reg = {{"dx_center", i.dx_center},
                        {"ax", i.ax},
                        {"bx", i.bx},
                        {"cx", i.cx},
                        {"dx", i.dx},
                        {"dx_start", i.dx_start},
                        {"ay", i.ay},
                        {"by", i.by},
                        {"cy", i.cy},
                        {"dy", i.dy},
                        {"dy_start", i.dy_start},
                        {"dx_beta_start", i.dx_beta_start},
                        {"dy_beta_start", i.dy_beta_start},
                        {"rollout_blank", i.rollout_blank},
                        {"rollout_size", i.rollout_size},
                        {"dx_beta_inc", i.dx_beta_inc},
                        {"dy_beta_inc", i.dy_beta_inc},
                        {"dxdx_start", i.dxdx_start},
                        {"dxdy_start", i.dxdy_start},
                        {"dydx_start", i.dydx_start},
                        {"dydy_start", i.dydy_start},
                        {"dxdxdx_start", i.dxdxdx_start},
                        {"dydxdx_start", i.dydxdx_start},
                        {"dxdxdy_start", i.dxdxdy_start},
                        {"dydxdy_start", i.dydxdy_start},
                        {"back_comp1", i.back_comp1},
                        {"dydydx_start", i.dydydx_start},
                        {"back_comp2", i.back_comp2},
                        {"dydydy_start", i.dydydy_start}};
  reg["pad_info"] = {{"start_lines", r.reg_pad_info.start_lines},
                     {"end_lines", r.reg_pad_info.end_lines},
                     {"cropping_lines", r.reg_pad_info.cropping_lines}};
  const freenect_zero_plane_info& z = r.zero_plane_info;
  reg["zero_plane_info"] = {{"dcmos_emitter_distance", z.dcmos_emitter_dist},
                            {"dcmos_rcmos_distance", z.dcmos_rcmos_dist},
                            {"reference_distance", z.reference_distance},
                            {"reference_pixel_size", z.reference_pixel_size}};
  return nlohmann::json{{"reg_info", reg}, {"const_shift", r.const_shift}}.dump();
}

// A live Kinect's registration data, looked up at run time: the real libfreenect exports
// freenect_copy_registration, fakenect does not (a direct call would not load under it). Empty
// when there is none.
std::string live_registration(freenect_device* dev) {
  using Copy = freenect_registration (*)(freenect_device*);
  using Destroy = int (*)(freenect_registration*);
  auto* copy = reinterpret_cast<Copy>(dlsym(RTLD_DEFAULT, "freenect_copy_registration"));
  auto* destroy = reinterpret_cast<Destroy>(dlsym(RTLD_DEFAULT, "freenect_destroy_registration"));
  if (copy == nullptr || destroy == nullptr) return "";
  freenect_registration r = copy(dev);
  std::string json = registration_json(r);
  (void)destroy(&r);
  return json;
}

class FreenectSource final : public DepthSource {
 public:
  explicit FreenectSource(const DepthSourceOptions& o) {
    try {
      open(o);
    } catch (...) {
      close();
      throw;
    }
  }

  ~FreenectSource() override { close(); }

  FreenectSource(const FreenectSource&) = delete;
  FreenectSource& operator=(const FreenectSource&) = delete;

  [[nodiscard]] const DepthSourceInfo& info() const override { return info_; }

  FrameStatus next_frame(DepthFrame& frame, std::chrono::milliseconds timeout) override;

 private:
  void open(const DepthSourceOptions& o) {
    const char* fake = std::getenv("FAKENECT_PATH");
    // With FAKENECT_PATH set, the library in use may be fakenect: check the recording so that
    // fakenect never meets a file it would exit(1) on. (Real libfreenect ignores the variable.)
    std::optional<std::int64_t> recorded;
    std::int64_t rgb_recorded = 0;
    std::optional<DeviceJson> device;
    if (fake != nullptr) {
      recorded = check_fakenect_recording(fake, &rgb_recorded);
      device = read_device_json(fake);
      if (*recorded < o.min_frames) {
        throw DepthSourceError(std::string(fake) + ": open: " + std::to_string(*recorded) +
                               " depth frames, fewer than the " + std::to_string(o.min_frames) +
                               " required");
      }
    }
    info_.backend = "freenect";
    info_.uri = fake != nullptr ? std::string(fake) : o.uri;
    if ((o.width != 0 || o.height != 0) && (o.width != kWidth || o.height != kHeight)) {
      throw DepthSourceError(info_.uri + ": open: " + std::to_string(o.width) + "x" +
                             std::to_string(o.height) + ": the Kinect's depth is 640x480 only");
    }
    if (freenect_init(&ctx_, nullptr) < 0 || ctx_ == nullptr) {
      throw DepthSourceError(info_.uri + ": open: freenect_init failed (libusb)");
    }
    freenect_set_log_level(ctx_, FREENECT_LOG_ERROR);
    freenect_select_subdevices(
        ctx_, static_cast<freenect_device_flags>(FREENECT_DEVICE_MOTOR | FREENECT_DEVICE_CAMERA));
    const int n = freenect_num_devices(ctx_);
    if (n <= 0) {
      throw DepthSourceError(
          (o.uri.empty() ? std::string("kinect") : o.uri) +
          ": open: no Kinect v1 found (freenect_num_devices = " + std::to_string(n) + ")");
    }
    int rc = 0;
    if (o.uri.empty() || o.uri.find_first_not_of("0123456789") == std::string::npos) {
      const int index = o.uri.empty() ? 0 : std::stoi(o.uri);
      if (index >= n) {
        throw DepthSourceError(o.uri + ": open: device index out of range: " + std::to_string(n) +
                               " Kinect(s) attached");
      }
      rc = freenect_open_device(ctx_, &dev_, index);
    } else {
      rc = freenect_open_device_by_camera_serial(ctx_, &dev_, o.uri.c_str());
    }
    if (rc < 0 || dev_ == nullptr) {
      dev_ = nullptr;
      throw DepthSourceError(info_.uri + ": open: freenect_open_device failed (" +
                             std::to_string(rc) + ")");
    }
    // The modes by enumeration: fakenect asserts in find_depth_mode for formats it lacks.
    std::optional<freenect_frame_mode> registered, raw11;
    for (int i = 0; i < freenect_get_depth_mode_count(); ++i) {
      const freenect_frame_mode m = freenect_get_depth_mode(i);
      if (m.is_valid == 0 || m.resolution != FREENECT_RESOLUTION_MEDIUM) continue;
      if (m.depth_format == FREENECT_DEPTH_REGISTERED) registered = m;
      if (m.depth_format == FREENECT_DEPTH_11BIT) raw11 = m;
    }
    if (!registered && !raw11) {
      throw DepthSourceError(info_.uri + ": open: no 640x480 registered or 11-bit depth mode");
    }
    mode_ = registered ? *registered : *raw11;
    millimetres_ = registered.has_value();
    if (freenect_set_depth_mode(dev_, mode_) < 0) {
      throw DepthSourceError(info_.uri + ": open: freenect_set_depth_mode failed");
    }
    buffer_.resize(static_cast<std::size_t>(kWidth * kHeight));
    freenect_set_depth_buffer(dev_, buffer_.data());
    freenect_set_user(dev_, this);
    freenect_set_depth_callback(dev_, &FreenectSource::on_depth);
    if (freenect_start_depth(dev_) < 0) {
      throw DepthSourceError(info_.uri + ": open: freenect_start_depth failed");
    }
    depth_started_ = true;

    info_.device_name =
        fake != nullptr ? "Microsoft Kinect v1 (fakenect recording)" : "Microsoft Kinect v1";
    info_.width = kWidth;
    info_.height = kHeight;
    info_.fps = 30;
    info_.intrinsics = millimetres_ ? kRegisteredIntrinsics : kIrIntrinsics;
    if (!millimetres_ && device) info_.intrinsics = device->ir;
    info_.is_recording = fake != nullptr;
    info_.frame_count = recorded;
    // A live Kinect always has its RGB camera; a recording, when it holds RGB frames.
    if (fake == nullptr || rgb_recorded > 0) start_colour(device);
    read_accelerometer();
    if (!o.record_path.empty()) {
      // The device's registration data go into the recording, as they came: a live Kinect's
      // from libfreenect, a fakenect recording's device.json.
      const std::string registration =
          fake == nullptr ? live_registration(dev_) : (device ? device->text : std::string());
      recorder_.open(o.record_path, kWidth, kHeight, info_.fps, info_.intrinsics, info_.device_name,
                     info_.colour, registration);
    }
  }

  // The RGB stream (640x480 RGB888, found by enumeration as the depth modes) and where its
  // camera sits (the top of this file).
  void start_colour(const std::optional<DeviceJson>& device) {
    std::optional<freenect_frame_mode> rgb;
    for (int i = 0; i < freenect_get_video_mode_count(); ++i) {
      const freenect_frame_mode m = freenect_get_video_mode(i);
      if (m.is_valid != 0 && m.resolution == FREENECT_RESOLUTION_MEDIUM &&
          m.video_format == FREENECT_VIDEO_RGB && m.width == kWidth && m.height == kHeight) {
        rgb = m;
      }
    }
    if (!rgb) {
      spdlog::warn("{}: no 640x480 RGB video mode: depth only", info_.uri);
      return;
    }
    if (freenect_set_video_mode(dev_, *rgb) < 0) {
      throw DepthSourceError(info_.uri + ": open: freenect_set_video_mode failed");
    }
    freenect_set_video_callback(dev_, &FreenectSource::on_video);
    if (freenect_start_video(dev_) < 0) {
      throw DepthSourceError(info_.uri + ": open: freenect_start_video failed");
    }
    video_started_ = true;
    if (millimetres_) {
      info_.colour = ColourCamera{kWidth, kHeight, kRegisteredIntrinsics};
    } else {
      // 11-bit depth in the IR camera's image: the nominal Kinect v1's colour camera, at the
      // device's own baseline when the recording gives it.
      info_.colour = kinect_v1_colour_camera(kWidth, kHeight);
      if (device) info_.colour->translation = {device->baseline_m, 0.0, 0.0};
    }
  }

  void close() {
    if (dev_ != nullptr) {
      if (depth_started_) freenect_stop_depth(dev_);
      if (video_started_) freenect_stop_video(dev_);
      freenect_close_device(dev_);
      dev_ = nullptr;
    }
    if (ctx_ != nullptr) freenect_shutdown(ctx_);
    ctx_ = nullptr;
    try {
      recorder_.close();
    } catch (const std::exception& e) {
      // An unfinished file stays as it is: the reader reports what it holds.
      spdlog::error("freenect: recording: {}", e.what());
    }
  }

 public:
  FrameStatus next_frame_impl(DepthFrame& frame, std::chrono::milliseconds timeout) {
    // (A depth frame that came while the last one waited for its colour is this one.)
    if (ended_ && !fresh_) return FrameStatus::kEnd;
    const auto deadline = Clock::now() + timeout;
    while (!fresh_) {
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(
          std::max(deadline - Clock::now(), Clock::duration::zero()));
      timeval tv{};
      tv.tv_usec = static_cast<suseconds_t>(std::min<std::int64_t>(left.count(), 100000));
      if (freenect_process_events_timeout(ctx_, &tv) < 0) {
        ended_ = true;
        if (info_.is_recording) return FrameStatus::kEnd;  // fakenect: the index is read through
        throw DepthSourceError(info_.uri + ": next_frame: freenect_process_events failed");
      }
      if (!fresh_ && Clock::now() >= deadline) return FrameStatus::kTimeout;
    }
    frame.width = kWidth;
    frame.height = kHeight;
    frame.intrinsics = info_.intrinsics;
    frame.depth_mm.resize(buffer_.size());
    if (millimetres_) {
      std::copy(buffer_.begin(), buffer_.end(), frame.depth_mm.begin());
    } else {
      std::transform(buffer_.begin(), buffer_.end(), frame.depth_mm.begin(), raw_to_mm);
    }
    fresh_ = false;
    frame.timestamp_us = stamp_us_;
    frame.index = frames_++;
    pair_colour(frame, depth_ticks_);
    if (recorder_.is_open()) {
      try {
        recorder_.write(frame);
        if (frame.colour_status == ColourStatus::kPaired &&
            frame.colour.index != recorded_colour_) {
          recorder_.write_colour(frame.colour);
          recorded_colour_ = frame.colour.index;
        }
      } catch (const DepthSourceError&) {
        ended_ = true;  // a failed write leaves the recorder closed and the source at its end
        throw;
      }
    }
    if (!info_.up) read_accelerometer();  // fakenect replays the accelerometer between frames
    return FrameStatus::kFrame;
  }

 private:
  // A colour frame with its stamp on the device's clock.
  struct KeptColour {
    ColourImage image;
    std::uint32_t ticks = 0;
  };

  // Depth frames are stamped on the host's steady clock (relative to the first one; fakenect
  // paces replay to the recording's times); the device's own 60 MHz stamps pair the two streams
  // (pair_colour).
  std::int64_t stamp_now() {
    const auto now = Clock::now();
    if (!first_) first_ = now;
    return std::chrono::duration_cast<std::chrono::microseconds>(now - *first_).count();
  }

  static void on_depth(freenect_device* dev, void* /*depth*/, std::uint32_t timestamp) {
    auto* self = static_cast<FreenectSource*>(freenect_get_user(dev));
    self->stamp_us_ = self->stamp_now();
    self->depth_ticks_ = timestamp;
    self->fresh_ = true;
  }

  // A colour frame: kept among the last kKeptColourFrames (the oldest one's buffer reused).
  static void on_video(freenect_device* dev, void* rgb, std::uint32_t timestamp) {
    auto* self = static_cast<FreenectSource*>(freenect_get_user(dev));
    KeptColour kept;
    if (self->recent_colour_.size() >= kKeptColourFrames) {
      kept = std::move(self->recent_colour_.front());
      self->recent_colour_.pop_front();
    }
    const auto* p = static_cast<const std::uint8_t*>(rgb);
    kept.image.rgb.assign(p, p + kColourBytes);
    kept.image.width = kWidth;
    kept.image.height = kHeight;
    kept.image.index = self->colour_frames_++;
    kept.ticks = timestamp;
    self->recent_colour_.push_back(std::move(kept));
  }

  // b - a on the device's wrapping 32-bit clock, in ticks.
  static std::int64_t ticks_between(std::uint32_t a, std::uint32_t b) {
    return static_cast<std::int32_t>(b - a);
  }

  // The kept colour frame nearest in time to the depth frame stamped depth_ticks, within half a
  // period; while none is and a newer one may still come, the events are processed for up to
  // kColourWaitMs, twice.
  const KeptColour* nearest_colour(std::uint32_t depth_ticks) {
    for (int attempt = 0;; ++attempt) {
      const KeptColour* best = nullptr;
      for (const KeptColour& c : recent_colour_) {
        const std::int64_t d = std::abs(ticks_between(depth_ticks, c.ticks));
        if (d <= kHalfPeriodTicks &&
            (best == nullptr || d < std::abs(ticks_between(depth_ticks, best->ticks)))) {
          best = &c;
        }
      }
      const bool newer_may_come =
          recent_colour_.empty() || ticks_between(depth_ticks, recent_colour_.back().ticks) < 0;
      if ((best != nullptr && !newer_may_come) || attempt == 2 || ended_) return best;
      timeval tv{};
      tv.tv_usec = kColourWaitMs * 1000;
      if (freenect_process_events_timeout(ctx_, &tv) < 0) ended_ = true;
    }
  }

  void pair_colour(DepthFrame& frame, std::uint32_t frame_ticks) {
    frame.colour.width = 0;
    frame.colour_problem.clear();
    if (!video_started_) {
      frame.colour_status = ColourStatus::kNoStream;
      return;
    }
    const KeptColour* found = nearest_colour(frame_ticks);
    if (found == nullptr) {
      frame.colour_status = ColourStatus::kMissing;
      return;
    }
    frame.colour.rgb.assign(found->image.rgb.begin(), found->image.rgb.end());
    frame.colour.width = found->image.width;
    frame.colour.height = found->image.height;
    frame.colour.timestamp_us =
        frame.timestamp_us + ticks_between(frame_ticks, found->ticks) / kTicksPerUs;
    frame.colour.index = found->image.index;
    frame.colour_status = ColourStatus::kPaired;
  }

  // The accelerometer as up: at rest it reads the reaction to gravity; this backend takes the
  // Kinect's accelerometer axes as the camera frame's (x right, y down, z forward) with a level
  // Kinect reading +1 g along +y (down), so up = -reading. Not checked on hardware here (no
  // Kinect attached): the hardware test prints the reading.
  void read_accelerometer() {
    if (freenect_update_tilt_state(dev_) < 0) return;
    freenect_raw_tilt_state* state = freenect_get_tilt_state(dev_);
    if (state == nullptr) return;
    double x = 0.0, y = 0.0, z = 0.0;
    freenect_get_mks_accel(state, &x, &y, &z);
    const double n = std::sqrt(x * x + y * y + z * z);
    if (!(n > 0.5 * 9.80665 && n < 1.5 * 9.80665)) return;  // no reading, or moving
    info_.up = std::array<double, 3>{-x / n, -y / n, -z / n};
  }

  DepthSourceInfo info_;
  freenect_context* ctx_ = nullptr;
  freenect_device* dev_ = nullptr;
  freenect_frame_mode mode_{};
  bool millimetres_ = false;
  bool depth_started_ = false;
  bool video_started_ = false;
  bool fresh_ = false;
  bool ended_ = false;
  std::vector<std::uint16_t> buffer_;
  std::optional<Clock::time_point> first_;
  std::int64_t stamp_us_ = 0;
  std::int64_t frames_ = 0;
  std::uint32_t depth_ticks_ = 0;  // the last depth frame's stamp on the device's clock
  std::deque<KeptColour> recent_colour_;
  std::int64_t colour_frames_ = 0;
  std::int64_t recorded_colour_ = -1;  // the last colour frame written to the recording
  oni::OniWriter recorder_;
};

FrameStatus FreenectSource::next_frame(DepthFrame& frame, std::chrono::milliseconds timeout) {
  return next_frame_impl(frame, timeout);
}

}  // namespace

std::unique_ptr<DepthSource> open_source(const DepthSourceOptions& options) {
  return std::make_unique<FreenectSource>(options);
}

}  // namespace freenect
}  // namespace booth::device

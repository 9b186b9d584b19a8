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
// libfreenect has no recorder in OpenNI's format: with a record_path, every frame next_frame
// delivers goes through the booth's own .oni writer (oni_writer.hpp), finished when the source is
// destroyed, so that the pipeline keeps the capture as it does OpenNI2's.

#include <libfreenect.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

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

std::uint16_t raw_to_mm(std::uint16_t raw) {
  if (raw >= FREENECT_DEPTH_RAW_NO_VALUE) return 0;
  const double z = 0.1236 * std::tan(static_cast<double>(raw) / 2842.5 + 1.1863);
  if (!(z > 0.0) || z > 10.0) return 0;
  return static_cast<std::uint16_t>(std::lround(z * 1000.0));
}

}  // namespace

std::int64_t check_fakenect_recording(const fs::path& dir) {
  const std::string name = dir.string();
  std::ifstream index(dir / "INDEX.txt");
  if (!index) {
    throw DepthSourceError(name + ": open: no INDEX.txt (not a fakenect recording)");
  }
  std::int64_t depth = 0;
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
    }
  }
  return depth;
}

namespace {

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
    if (fake != nullptr) {
      recorded = check_fakenect_recording(fake);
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
    info_.is_recording = fake != nullptr;
    info_.frame_count = recorded;
    read_accelerometer();
    if (!o.record_path.empty()) {
      recorder_.open(o.record_path, kWidth, kHeight, info_.fps, info_.intrinsics,
                     info_.device_name);
    }
  }

  void close() {
    if (dev_ != nullptr) {
      if (depth_started_) freenect_stop_depth(dev_);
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
    if (ended_) return FrameStatus::kEnd;
    const auto deadline = Clock::now() + timeout;
    fresh_ = false;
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
    frame.timestamp_us = stamp_us_;
    frame.index = frames_++;
    if (recorder_.is_open()) {
      try {
        recorder_.write(frame);
      } catch (const DepthSourceError&) {
        ended_ = true;  // a failed write leaves the recorder closed and the source at its end
        throw;
      }
    }
    if (!info_.up) read_accelerometer();  // fakenect replays the accelerometer between frames
    return FrameStatus::kFrame;
  }

 private:
  static void on_depth(freenect_device* dev, void* /*depth*/, std::uint32_t /*timestamp*/) {
    auto* self = static_cast<FreenectSource*>(freenect_get_user(dev));
    // The device's 32-bit timestamp has no documented unit; the host's steady clock (relative to
    // the first frame) is used instead: fakenect paces replay to the recording's times.
    const auto now = Clock::now();
    if (!self->first_) self->first_ = now;
    self->stamp_us_ =
        std::chrono::duration_cast<std::chrono::microseconds>(now - *self->first_).count();
    self->fresh_ = true;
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
  bool fresh_ = false;
  bool ended_ = false;
  std::vector<std::uint16_t> buffer_;
  std::optional<Clock::time_point> first_;
  std::int64_t stamp_us_ = 0;
  std::int64_t frames_ = 0;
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

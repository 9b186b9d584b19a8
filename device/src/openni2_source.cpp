// SPDX-License-Identifier: Apache-2.0
// The OpenNI2 backend: live devices through libOpenNI2, and recording the virtual Kinect through
// OpenNI2's own openni::Recorder. The only file that includes <OpenNI.h>.
//
// OpenNI2 loads its drivers from OpenNI2/Drivers/ beside the libOpenNI2.so.0 the process loaded
// (device/CMakeLists.txt: the build tree has its own such folder), and changes the process's
// working directory while it does (OniContext::loadLibraries): paths are made absolute before
// OpenNI::initialize is called, and initialize/shutdown are serialised here.

#include <OpenNI.h>
#include <dlfcn.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "backends.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "booth/storage/file_io.hpp"
#include "oni_reader.hpp"

namespace booth::device {
namespace openni2 {
namespace {

std::string extended_error() {
  const char* e = openni::OpenNI::getExtendedError();
  std::string s = e != nullptr ? e : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) {
    s.pop_back();
  }
  return s.empty() ? "no detail from OpenNI2" : s;
}

std::mutex& runtime_mutex() {
  static std::mutex m;
  return m;
}

// The folder of the libOpenNI2 this process loaded: its drivers are in OpenNI2/Drivers below it.
std::string openni2_library() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&oniInitialize), &info) != 0 && info.dli_fname != nullptr) {
    return info.dli_fname;
  }
  return "libOpenNI2.so.0";
}

std::string where_drivers_are() {
  return "OpenNI2 (" + openni2_library() + ") loads its drivers from " +
         (std::filesystem::path(openni2_library()).parent_path() / "OpenNI2" / "Drivers").string();
}

// One OpenNI::initialize for the object's lifetime; OpenNI2 counts them and shuts down at the last.
class Runtime {
 public:
  Runtime() {
    std::lock_guard lock(runtime_mutex());
    if (openni::OpenNI::initialize() != openni::STATUS_OK) {
      throw DepthSourceError("openni2: initialize: " + extended_error() + " (" +
                             where_drivers_are() + ")");
    }
  }
  ~Runtime() {
    std::lock_guard lock(runtime_mutex());
    openni::OpenNI::shutdown();
  }
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;
};

Intrinsics intrinsics_from_fov(int width, int height, double hfov, double vfov) {
  return Intrinsics{width / (2.0 * std::tan(hfov / 2.0)), height / (2.0 * std::tan(vfov / 2.0)),
                    width / 2.0, height / 2.0};
}

// How long a depth frame waits for its colour frame to arrive, at most (twice), and how many of
// the colour stream's last frames are kept to pick the nearest in time from.
constexpr int kColourWaitMs = 12;
constexpr std::size_t kKeptColourFrames = 4;

class Source final : public DepthSource {
 public:
  explicit Source(const DepthSourceOptions& options) {
    std::string uri = options.uri;
    const bool path_like = !uri.empty() && std::filesystem::path(uri).extension() == ".oni";
    if (path_like) {
      uri = std::filesystem::absolute(uri).string();
      // A file that is not there is our message, not OpenNI2's refused open (which leaks 8 bytes
      // inside libOpenNI2: tests/sanitizers/README, "Found" 5).
      if (std::error_code ec; !std::filesystem::is_regular_file(uri, ec)) {
        throw DepthSourceError(
            uri + ": open: " + (std::filesystem::exists(uri, ec) ? "not a file" : "no such file"));
      }
    }
    const std::string name = uri.empty() ? "openni2" : uri;
    auto fail = [&](const std::string& op, const std::string& reason) {
      return DepthSourceError(name + ": " + op + ": " + reason);
    };
    if (uri.empty()) {
      openni::Array<openni::DeviceInfo> list;
      openni::OpenNI::enumerateDevices(&list);
      if (list.getSize() == 0) {
        throw fail("open", "no OpenNI2 device found; " + where_drivers_are());
      }
      uri = list[0].getUri();
    }
    if (device_.open(uri.c_str()) != openni::STATUS_OK) {
      throw fail("open", extended_error() + "; " + where_drivers_are());
    }
    info_.backend = "openni2";
    info_.uri = uri;
    const openni::DeviceInfo& di = device_.getDeviceInfo();
    info_.device_name = std::string(di.getVendor()) + " " + di.getName();
    if (device_.isFile()) {
      // Manual stepping: the player hands over one frame per waitForAnyStream (oni_reader.cpp, 4);
      // next_frame stops at the file's frame count. Repeat stays on: with it off, OniFile's player
      // thread spins at the end of the file over its stream list, unlocked, while destroyStream
      // removes and deletes the stream, also unlocked (PlayerDevice::MainLoop, destroyStream):
      // we saw it crash there in 2 of 36 runs under load. With repeat on it rewinds and waits for
      // the next manual trigger, which never comes.
      openni::PlaybackControl* playback = device_.getPlaybackControl();
      if (playback == nullptr || playback->setRepeatEnabled(true) != openni::STATUS_OK ||
          playback->setSpeed(-1.0f) != openni::STATUS_OK) {
        throw fail("open", "cannot step the recording's playback: " + extended_error());
      }
      info_.is_recording = true;
    }
    if (!device_.hasSensor(openni::SENSOR_DEPTH)) {
      throw fail("open", "the device has no depth stream");
    }
    if (stream_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
      throw fail("create depth stream", extended_error());
    }
    if (options.width > 0 || options.height > 0) {
      select_mode(options, fail);
    }
    const openni::VideoMode mode = stream_.getVideoMode();
    if (mode.getPixelFormat() != openni::PIXEL_FORMAT_DEPTH_1_MM) {
      throw fail("open", "pixel format " + std::to_string(static_cast<int>(mode.getPixelFormat())) +
                             ", not 1 mm depth (PIXEL_FORMAT_DEPTH_1_MM = 100)");
    }
    info_.width = mode.getResolutionX();
    info_.height = mode.getResolutionY();
    info_.fps = mode.getFps();
    const double hfov = stream_.getHorizontalFieldOfView();
    const double vfov = stream_.getVerticalFieldOfView();
    if (!(hfov > 0.0 && vfov > 0.0)) {
      throw fail("open", "the depth stream reports no field of view, so no intrinsics");
    }
    info_.intrinsics = intrinsics_from_fov(info_.width, info_.height, hfov, vfov);
    if (info_.is_recording) {
      const int n = device_.getPlaybackControl()->getNumberOfFrames(stream_);
      if (n <= 0 || n < options.min_frames) {
        throw fail("open", "too few frames: " + std::to_string(n) + ", fewer than the " +
                               std::to_string(std::max<std::int64_t>(options.min_frames, 1)) +
                               " required");
      }
      info_.frame_count = n;
    }
    if (stream_.start() != openni::STATUS_OK) {
      throw fail("start depth stream", extended_error());
    }
    // A live device's colour camera beside it (a file played through OniFile gives its depth
    // only: the "oni" backend reads its colour).
    if (!info_.is_recording && device_.hasSensor(openni::SENSOR_COLOR)) start_colour(fail);
    if (!options.record_path.empty()) start_recorder(options.record_path, fail);
  }

  ~Source() override {
    frame_.release();
    recent_colour_.clear();
    if (colour_started_) colour_.stop();
    // The stream stops first: a live frame arriving on the camera's thread while the Recorder
    // stops and detaches would take OpenNI2's two recorder locks in the order opposite to the
    // detach's (tests/sanitizers/README, "Found (tsan)" 2). A stopped stream delivers nothing.
    stream_.stop();
    if (recording_) {
      // The Recorder writes the frame count and the seek table when it is destroyed; it goes
      // before the stream. Then the zeros XnLib leaves after the END record are cut off.
      recorder_.stop();
      recorder_.destroy();
      try {
        const oni::Recording rec = oni::scan(record_path_);
        std::error_code ec;
        if (rec.finalised && std::filesystem::file_size(record_path_, ec) > rec.end_offset && !ec) {
          std::filesystem::resize_file(record_path_, rec.end_offset, ec);
        }
      } catch (const std::exception&) {
        // An unfinished file stays as it is: the reader reports what it holds.
      }
    }
    stream_.destroy();
    colour_.destroy();
    device_.close();
  }

  [[nodiscard]] const DepthSourceInfo& info() const override { return info_; }

  FrameStatus next_frame(DepthFrame& frame, std::chrono::milliseconds timeout) override {
    if (info_.frame_count && delivered_ >= *info_.frame_count) {
      return FrameStatus::kEnd;
    }
    openni::VideoStream* streams[] = {&stream_};
    int ready = -1;
    const auto ms =
        static_cast<int>(std::min<std::chrono::milliseconds::rep>(timeout.count(), 1 << 30));
    const openni::Status rc = openni::OpenNI::waitForAnyStream(streams, 1, &ready, ms);
    if (rc == openni::STATUS_TIME_OUT) {
      return FrameStatus::kTimeout;
    }
    if (rc != openni::STATUS_OK) {
      throw DepthSourceError(info_.uri + ": wait for a frame: " + extended_error());
    }
    if (stream_.readFrame(&frame_) != openni::STATUS_OK || !frame_.isValid()) {
      throw DepthSourceError(info_.uri + ": read frame: " + extended_error());
    }
    const int w = frame_.getWidth();
    const int h = frame_.getHeight();
    const int stride = frame_.getStrideInBytes();
    if (w <= 0 || h <= 0 || stride < 2 * w || frame_.getDataSize() < stride * (h - 1) + 2 * w) {
      throw DepthSourceError(info_.uri + ": read frame: a " + std::to_string(w) + "x" +
                             std::to_string(h) + " frame of " +
                             std::to_string(frame_.getDataSize()) + " bytes");
    }
    frame.width = w;
    frame.height = h;
    frame.depth_mm.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    const auto* src = static_cast<const std::uint8_t*>(frame_.getData());
    for (int y = 0; y < h; ++y) {
      std::memcpy(frame.depth_mm.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w),
                  src + static_cast<std::ptrdiff_t>(y) * stride, static_cast<std::size_t>(w) * 2u);
    }
    frame.intrinsics = w == info_.width && h == info_.height
                           ? info_.intrinsics
                           : intrinsics_from_fov(w, h, stream_.getHorizontalFieldOfView(),
                                                 stream_.getVerticalFieldOfView());
    frame.timestamp_us = static_cast<std::int64_t>(frame_.getTimestamp());
    frame.index = delivered_++;
    pair_colour(frame);
    return FrameStatus::kFrame;
  }

 private:
  // The colour stream: an RGB888 mode of the depth stream's size where the camera has one, else
  // its current mode; its camera the Kinect v1's, with the intrinsics of its field of view.
  template <typename Fail>
  void start_colour(Fail& fail) {
    if (colour_.create(device_, openni::SENSOR_COLOR) != openni::STATUS_OK) {
      throw fail("create colour stream", extended_error());
    }
    const openni::Array<openni::VideoMode>& modes =
        colour_.getSensorInfo().getSupportedVideoModes();
    for (int i = 0; i < modes.getSize(); ++i) {
      const openni::VideoMode& m = modes[i];
      if (m.getPixelFormat() == openni::PIXEL_FORMAT_RGB888 && m.getResolutionX() == info_.width &&
          m.getResolutionY() == info_.height) {
        (void)colour_.setVideoMode(m);
        break;
      }
    }
    const openni::VideoMode mode = colour_.getVideoMode();
    if (mode.getPixelFormat() != openni::PIXEL_FORMAT_RGB888) {
      spdlog::warn("{}: the colour stream is not RGB888 (pixel format {}): depth only", info_.uri,
                   static_cast<int>(mode.getPixelFormat()));
      colour_.destroy();
      return;
    }
    ColourCamera camera = kinect_v1_colour_camera(mode.getResolutionX(), mode.getResolutionY());
    const double hfov = colour_.getHorizontalFieldOfView();
    const double vfov = colour_.getVerticalFieldOfView();
    if (hfov > 0.0 && vfov > 0.0) {
      camera.intrinsics = intrinsics_from_fov(camera.width, camera.height, hfov, vfov);
    }
    if (colour_.start() != openni::STATUS_OK) {
      throw fail("start colour stream", extended_error());
    }
    colour_started_ = true;
    info_.colour = camera;
  }

  // Takes every colour frame that has come into the last few kept (the two cameras' frames
  // arrive on their own threads, either first).
  void take_colour_frames() {
    openni::VideoStream* streams[] = {&colour_};
    int ready = -1;
    while (openni::OpenNI::waitForAnyStream(streams, 1, &ready, 0) == openni::STATUS_OK) {
      openni::VideoFrameRef f;
      if (colour_.readFrame(&f) != openni::STATUS_OK || !f.isValid()) break;
      recent_colour_.push_back(f);
      if (recent_colour_.size() > kKeptColourFrames) recent_colour_.pop_front();
    }
  }

  // The kept colour frame nearest in time to depth_us within half_period_us; while none is and
  // the newest is older than the depth frame, waits for the next one, twice at most. Null: none.
  const openni::VideoFrameRef* nearest_colour(std::int64_t depth_us, std::int64_t half_period_us) {
    const openni::VideoFrameRef* best = nullptr;
    for (int attempt = 0; attempt < 3; ++attempt) {
      take_colour_frames();
      best = nullptr;
      std::int64_t best_dt = half_period_us + 1;
      for (const openni::VideoFrameRef& f : recent_colour_) {
        const std::int64_t dt = std::abs(static_cast<std::int64_t>(f.getTimestamp()) - depth_us);
        if (dt < best_dt) {
          best = &f;
          best_dt = dt;
        }
      }
      const bool newer_may_come =
          recent_colour_.empty() ||
          static_cast<std::int64_t>(recent_colour_.back().getTimestamp()) < depth_us;
      if (best != nullptr || !newer_may_come || attempt == 2) break;
      openni::VideoStream* streams[] = {&colour_};
      int ready = -1;
      (void)openni::OpenNI::waitForAnyStream(streams, 1, &ready, kColourWaitMs);
    }
    return best;
  }

  void pair_colour(DepthFrame& frame) {
    frame.colour.width = 0;
    frame.colour_problem.clear();
    if (!colour_started_) {
      frame.colour_status = ColourStatus::kNoStream;
      return;
    }
    const std::int64_t half = 500000 / std::max(1, info_.fps);
    const openni::VideoFrameRef* found = nearest_colour(frame.timestamp_us, half);
    if (found == nullptr) {
      frame.colour_status = ColourStatus::kMissing;
      return;
    }
    const openni::VideoFrameRef& c = *found;
    const int w = c.getWidth();
    const int h = c.getHeight();
    const int stride = c.getStrideInBytes();
    if (w != info_.colour->width || h != info_.colour->height || stride < 3 * w ||
        c.getDataSize() < stride * (h - 1) + 3 * w) {
      frame.colour_status = ColourStatus::kCorrupt;
      frame.colour_problem = "a " + std::to_string(w) + "x" + std::to_string(h) +
                             " colour frame of " + std::to_string(c.getDataSize()) + " bytes";
      return;
    }
    frame.colour.rgb.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3u);
    const auto* src = static_cast<const std::uint8_t*>(c.getData());
    for (int y = 0; y < h; ++y) {
      std::memcpy(frame.colour.rgb.data() + static_cast<std::size_t>(y) * w * 3u,
                  src + static_cast<std::ptrdiff_t>(y) * stride, static_cast<std::size_t>(w) * 3u);
    }
    frame.colour.width = w;
    frame.colour.height = h;
    frame.colour.timestamp_us = static_cast<std::int64_t>(c.getTimestamp());
    frame.colour.index = c.getFrameIndex() - 1;  // OpenNI2 counts from 1
    frame.colour_status = ColourStatus::kPaired;
  }

  template <typename Fail>
  void start_recorder(const std::string& path, Fail& fail) {
    record_path_ = path;
    // The colour stream as JPEG (lossy allowed), as record_virtual_kinect records it.
    if (recorder_.create(path.c_str()) != openni::STATUS_OK ||
        recorder_.attach(stream_, false) != openni::STATUS_OK ||
        (colour_started_ && recorder_.attach(colour_, true) != openni::STATUS_OK) ||
        recorder_.start() != openni::STATUS_OK) {
      throw fail("start the recorder into " + path, extended_error());
    }
    recording_ = true;
    // The Recorder starts on its own thread and drops frames until it has written the
    // NODE_DATA_BEGIN record: wait for it, so the capture's frames are in the file.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!oni::data_begun(path)) {
      if (std::chrono::steady_clock::now() > deadline) {
        throw fail("record into " + path, "the recorder did not start within 10 s");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  template <typename Fail>
  void select_mode(const DepthSourceOptions& options, Fail& fail) {
    const openni::Array<openni::VideoMode>& modes =
        stream_.getSensorInfo().getSupportedVideoModes();
    std::string listed;
    for (int i = 0; i < modes.getSize(); ++i) {
      const openni::VideoMode& m = modes[i];
      listed += (listed.empty() ? "" : ", ") + std::to_string(m.getResolutionX()) + "x" +
                std::to_string(m.getResolutionY()) + "@" + std::to_string(m.getFps());
      if (m.getResolutionX() == options.width && m.getResolutionY() == options.height &&
          m.getPixelFormat() == openni::PIXEL_FORMAT_DEPTH_1_MM) {
        if (stream_.setVideoMode(m) != openni::STATUS_OK) {
          throw fail("set video mode", extended_error());
        }
        return;
      }
    }
    throw fail("open", "no 1 mm depth mode of " + std::to_string(options.width) + "x" +
                           std::to_string(options.height) + " (modes: " + listed + ")");
  }

  Runtime runtime_;  // first in, last out
  openni::Device device_;
  openni::VideoStream stream_;
  openni::VideoFrameRef frame_;
  openni::VideoStream colour_;  // a live device's colour camera, when colour_started_
  std::deque<openni::VideoFrameRef> recent_colour_;  // the last kKeptColourFrames
  bool colour_started_ = false;
  openni::Recorder recorder_;
  bool recording_ = false;
  std::string record_path_;
  DepthSourceInfo info_;
  std::int64_t delivered_ = 0;
};

}  // namespace

std::unique_ptr<DepthSource> open_source(const DepthSourceOptions& options) {
  return std::make_unique<Source>(options);
}

}  // namespace openni2

RecordingReport record_virtual_kinect(const VirtualKinectSettings& settings,
                                      const std::filesystem::path& out, std::int64_t frames) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const std::filesystem::path final_path = std::filesystem::absolute(out);
  // The Recorder writes "<out>.tmp", renamed over out once the file is checked: a recording that
  // fails half-way never looks whole.
  std::filesystem::path target = final_path;
  target += ".tmp";
  const std::string name = out.string();
  auto fail = [&](const std::string& op, const std::string& reason) {
    return DepthSourceError(name + ": " + op + ": " + reason);
  };
  if (frames <= 0) {
    throw fail("record", "the number of frames must be at least 1");
  }

  // The driver reads its settings from the file named in the URI: a copy that steps on command.
  VirtualKinectSettings s = settings;
  s.pace = Pace::kTriggered;
  s.frames = frames;
  if (!s.mesh.empty()) {
    s.mesh = std::filesystem::absolute(s.mesh);
    // Checked here, not left to the driver: the message is ours, and a refused Device::open
    // leaks 8 bytes inside libOpenNI2 (tests/sanitizers/README, "Found" 5).
    std::error_code ec;
    if (!std::filesystem::exists(s.mesh, ec)) {
      throw fail("open the virtual Kinect", s.mesh.string() + ": no such mesh file");
    }
    if (!std::filesystem::is_regular_file(s.mesh, ec) || !std::ifstream(s.mesh, std::ios::binary)) {
      throw fail("open the virtual Kinect", s.mesh.string() + ": not a readable file");
    }
  }
  validate(s);
  std::filesystem::path config = final_path;
  config += ".vk.tmp";
  // Gone whichever way the recording ends (storage::TemporaryFile), the recording kept once
  // renamed.
  const storage::TemporaryFile remove_config(config);
  storage::TemporaryFile remove_partial(target);
  {
    std::ofstream c(config, std::ios::trunc);
    c << format_virtual_kinect_config(s);
    if (!c) {
      throw fail("record", "cannot write the driver's settings to " + config.string());
    }
  }

  RecordingReport report;
  {
    openni2::Runtime runtime;
    report.driver_path = openni2::openni2_library();
    openni::Device device;
    const std::string uri = std::string(kVirtualKinectUri) + ":" + config.string();
    if (device.open(uri.c_str()) != openni::STATUS_OK) {
      throw fail("open the virtual Kinect", openni2::extended_error() + "; " +
                                                openni2::where_drivers_are() +
                                                ", which must hold libBoothVirtualKinect.so.0");
    }
    openni::VideoStream stream;
    if (stream.create(device, openni::SENSOR_DEPTH) != openni::STATUS_OK ||
        stream.start() != openni::STATUS_OK) {
      throw fail("start the virtual Kinect", openni2::extended_error());
    }
    // The colour stream, recorded as the Recorder records one with lossy compression allowed:
    // JPEG (a 640x480 frame is 0.9 MB uncompressed, some 40 KB as JPEG).
    openni::VideoStream colour;
    if (s.colour && (colour.create(device, openni::SENSOR_COLOR) != openni::STATUS_OK ||
                     colour.start() != openni::STATUS_OK)) {
      throw fail("start the virtual Kinect's colour camera", openni2::extended_error());
    }
    openni::Recorder recorder;
    // The Recorder creates target twice: a probe here, then again on its own thread. A signal
    // between the two would remove the probe and leave the second: it waits until the thread has
    // begun writing (at most the 10 s below).
    std::optional<storage::DeferredTermination> hold_signals(std::in_place);
    if (recorder.create(target.c_str()) != openni::STATUS_OK ||
        recorder.attach(stream, false) != openni::STATUS_OK ||
        (s.colour && recorder.attach(colour, true) != openni::STATUS_OK) ||
        recorder.start() != openni::STATUS_OK) {
      throw fail("start the recorder", openni2::extended_error());
    }
    // The Recorder starts on its own thread and drops frames until it has: wait until it has
    // written the NODE_DATA_BEGIN record it writes right before it takes frames.
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    while (!oni::data_begun(target)) {
      if (Clock::now() > deadline) {
        throw fail("record", "the recorder did not start within 10 s");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    hold_signals.reset();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    for (std::int64_t k = 0; k < frames; ++k) {
      if (stream.invoke(kVirtualKinectCommandNextFrame, nullptr, 0) != openni::STATUS_OK) {
        throw fail("record", "the virtual Kinect did not deliver frame " + std::to_string(k) +
                                 ": " + openni2::extended_error());
      }
      if (s.colour &&
          colour.invoke(kVirtualKinectCommandNextFrame, nullptr, 0) != openni::STATUS_OK) {
        throw fail("record", "the virtual Kinect did not deliver colour frame " +
                                 std::to_string(k) + ": " + openni2::extended_error());
      }
    }
    // The Recorder writes the queued frames, the frame count and the seek table when it is
    // destroyed; it goes before the stream and the device.
    recorder.stop();
    recorder.destroy();
    if (s.colour) {
      colour.stop();
      colour.destroy();
    }
    stream.stop();
    stream.destroy();
    device.close();
  }
  const oni::Recording rec = oni::scan(target);
  if (static_cast<std::int64_t>(rec.frames.size()) != frames || !rec.finalised) {
    throw fail("record", "the recording holds " + std::to_string(rec.frames.size()) + " frames, " +
                             std::to_string(frames) + " were rendered" +
                             (rec.finalised ? "" : ", and has no END record"));
  }
  const auto colour_frames = static_cast<std::int64_t>(rec.colour ? rec.colour->frames.size() : 0);
  if (s.colour && colour_frames != frames) {
    throw fail("record", "the recording holds " + std::to_string(colour_frames) +
                             " colour frames, " + std::to_string(frames) + " were rendered");
  }
  report.colour_frames = colour_frames;
  // The zeros XnLib leaves after the END record (oni_reader.cpp, 5) are not part of the file.
  std::error_code ec;
  if (std::filesystem::file_size(target, ec) > rec.end_offset && !ec) {
    std::filesystem::resize_file(target, rec.end_offset, ec);
    if (ec) {
      throw fail("record", "cannot cut the file to its END record: " + ec.message());
    }
  }
  std::filesystem::rename(target, final_path, ec);
  if (ec) {
    throw fail("record", "cannot rename " + target.string() + " to the recording: " + ec.message());
  }
  remove_partial.keep();
  report.frames = frames;
  report.bytes = std::filesystem::file_size(final_path);
  report.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return report;
}

}  // namespace booth::device

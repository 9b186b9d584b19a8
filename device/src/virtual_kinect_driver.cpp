// SPDX-License-Identifier: Apache-2.0
// libBoothVirtualKinect.so: an OpenNI2 driver that shows up as a Kinect v1 depth camera (and its
// colour camera, with `colour = true`) and renders a mesh on a turntable (virtual_kinect.hpp is
// its contract). The only file that includes <Driver/OniDriverAPI.h>; written from that API, with
// OpenNI2's DummyDevice as a model of the calls, and with three things DummyDevice gets wrong done
// differently, each a cause of what we saw when we first recorded DummyDevice (see oni_reader.cpp
// for the whole investigation):
//
//  - The stream answers ONI_STREAM_PROPERTY_CROPPING (disabled). OpenNI2's Recorder writes the
//    "xnCropping" property into a file only when the recorded stream answers it, and the OniFile
//    player drops every frame of a file without it (PlayerStream::OnNewDataCallback returns when
//    the cropping property is missing): DummyDevice's recordings play back no frame at all.
//  - The stream answers the fields of view, so that the file carries "xnFOV" and a player can
//    compute the intrinsics (DummyDevice's recordings have none: fx would be infinite).
//  - stop() joins the frame thread, and the destructor stops. DummyDevice only clears a flag, so
//    its thread renders into a destroyed stream, or returns into the unloaded driver after
//    OpenNI::shutdown: the crash we saw in shutdown.

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "booth/device/virtual_kinect.hpp"
#include "virtual_kinect_scene.hpp"

// ONI_EXPORT_DRIVER creates the driver with XnLib's allocation macros, which Debian's headers do
// not ship.
#define XN_NEW(type, arg) new (std::nothrow) type(arg)
#define XN_DELETE(p) delete (p)
#include <Driver/OniDriverAPI.h>

namespace {

using booth::device::kVirtualKinectCommandNextFrame;
using booth::device::kVirtualKinectFps;
using booth::device::Pace;
using booth::device::VirtualKinectScene;
using booth::device::VirtualKinectSettings;

constexpr int kMaxDepthMm = 10000;  // what a PS1080 reports; the codec's table size, not our range

OniVideoMode video_mode(int width, int height, OniSensorType sensor = ONI_SENSOR_DEPTH) {
  OniVideoMode m{};
  m.pixelFormat =
      sensor == ONI_SENSOR_COLOR ? ONI_PIXEL_FORMAT_RGB888 : ONI_PIXEL_FORMAT_DEPTH_1_MM;
  m.resolutionX = width;
  m.resolutionY = height;
  m.fps = kVirtualKinectFps;
  return m;
}

bool supported(const OniVideoMode& m, OniSensorType sensor) {
  return m.pixelFormat == video_mode(640, 480, sensor).pixelFormat && m.fps == kVirtualKinectFps &&
         ((m.resolutionX == 640 && m.resolutionY == 480) ||
          (m.resolutionX == 320 && m.resolutionY == 240));
}

// Copies a property value out after checking its size, the way OpenNI2 passes them.
template <typename T>
OniStatus put(void* data, int* size, const T& value) {
  if (*size != static_cast<int>(sizeof(T))) {
    return ONI_STATUS_BAD_PARAMETER;
  }
  std::memcpy(data, &value, sizeof(T));
  return ONI_STATUS_OK;
}

template <typename T>
bool get(const void* data, int size, T& value) {
  if (size != static_cast<int>(sizeof(T))) {
    return false;
  }
  std::memcpy(&value, data, sizeof(T));
  return true;
}

// One sensor's stream, depth (1 mm) or colour (RGB888): each renders its own copy of the scene.
class SensorStream final : public oni::driver::StreamBase {
 public:
  // `epoch` is the device's: its streams' frame k is due at epoch + k / 30 s (colour frames
  // colour_offset_ms later), whenever each was started, as a camera's streams share its clock.
  SensorStream(const VirtualKinectScene& scene, OniSensorType sensor,
               std::chrono::steady_clock::time_point epoch)
      : scene_(scene), sensor_(sensor), epoch_(epoch) {}
  ~SensorStream() override { stop(); }
  SensorStream(const SensorStream&) = delete;
  SensorStream& operator=(const SensorStream&) = delete;

  OniStatus start() override {
    std::lock_guard lock(control_);
    if (started_) {
      return ONI_STATUS_OK;
    }
    started_ = true;
    stopping_ = false;
    if (scene_.settings().pace == Pace::kRealtime) {
      // Frames from the device clock's next one on: a stream started later joins in step.
      const auto since = std::chrono::steady_clock::now() - epoch_;
      first_ = std::chrono::duration_cast<std::chrono::microseconds>(since).count() *
                   kVirtualKinectFps / 1000000 +
               1;
      thread_ = std::thread([this] { run(); });
    }
    return ONI_STATUS_OK;
  }

  void stop() override {
    std::lock_guard lock(control_);
    if (!started_) {
      return;
    }
    {
      std::lock_guard wake(wake_mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) {
      thread_.join();
    }
    started_ = false;
  }

  OniStatus getProperty(int id, void* data, int* size) override {
    const int w = scene_.settings().width;
    const int h = scene_.settings().height;
    const booth::device::Intrinsics k =
        sensor_ == ONI_SENSOR_COLOR ? booth::device::kinect_v1_colour_camera(w, h).intrinsics
                                    : booth::device::virtual_kinect_intrinsics(w, h);
    switch (id) {
      case ONI_STREAM_PROPERTY_VIDEO_MODE:
        return put(data, size, video_mode(w, h, sensor_));
      case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
        return put(data, size, static_cast<float>(2.0 * std::atan(w / (2.0 * k.fx))));
      case ONI_STREAM_PROPERTY_VERTICAL_FOV:
        return put(data, size, static_cast<float>(2.0 * std::atan(h / (2.0 * k.fy))));
      case ONI_STREAM_PROPERTY_MAX_VALUE:
        return put(data, size, sensor_ == ONI_SENSOR_COLOR ? 255 : kMaxDepthMm);
      case ONI_STREAM_PROPERTY_MIN_VALUE:
        return put(data, size, 0);
      case ONI_STREAM_PROPERTY_STRIDE:
        return put(data, size, w * bytes_per_pixel());
      case ONI_STREAM_PROPERTY_MIRRORING:
        return put(data, size, OniBool{FALSE});
      case ONI_STREAM_PROPERTY_CROPPING: {
        OniCropping c{};
        c.enabled = FALSE;
        c.width = w;
        c.height = h;
        return put(data, size, c);
      }
      default:
        return ONI_STATUS_NOT_SUPPORTED;
    }
  }

  OniStatus setProperty(int id, const void* data, int size) override {
    switch (id) {
      case ONI_STREAM_PROPERTY_VIDEO_MODE: {
        OniVideoMode m{};
        if (!get(data, size, m)) {
          return ONI_STATUS_BAD_PARAMETER;
        }
        if (!supported(m, sensor_)) {
          return ONI_STATUS_NOT_SUPPORTED;
        }
        std::lock_guard lock(control_);
        if (started_) {
          return ONI_STATUS_OUT_OF_FLOW;
        }
        scene_.set_resolution(m.resolutionX, m.resolutionY);
        return ONI_STATUS_OK;
      }
      case ONI_STREAM_PROPERTY_MIRRORING: {
        OniBool on = FALSE;
        if (!get(data, size, on)) {
          return ONI_STATUS_BAD_PARAMETER;
        }
        return on ? ONI_STATUS_NOT_SUPPORTED : ONI_STATUS_OK;
      }
      case ONI_STREAM_PROPERTY_CROPPING: {
        OniCropping c{};
        if (!get(data, size, c)) {
          return ONI_STATUS_BAD_PARAMETER;
        }
        return c.enabled ? ONI_STATUS_NOT_SUPPORTED : ONI_STATUS_OK;
      }
      default:
        return ONI_STATUS_NOT_SUPPORTED;
    }
  }

  OniBool isPropertySupported(int id) override {
    switch (id) {
      case ONI_STREAM_PROPERTY_VIDEO_MODE:
      case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
      case ONI_STREAM_PROPERTY_VERTICAL_FOV:
      case ONI_STREAM_PROPERTY_MAX_VALUE:
      case ONI_STREAM_PROPERTY_MIN_VALUE:
      case ONI_STREAM_PROPERTY_STRIDE:
      case ONI_STREAM_PROPERTY_MIRRORING:
      case ONI_STREAM_PROPERTY_CROPPING:
        return TRUE;
      default:
        return FALSE;
    }
  }

  OniStatus invoke(int command, void* /*data*/, int /*size*/) override {
    if (command != kVirtualKinectCommandNextFrame) {
      return ONI_STATUS_NOT_SUPPORTED;
    }
    std::lock_guard lock(control_);
    if (!started_ || scene_.settings().pace != Pace::kTriggered) {
      return ONI_STATUS_OUT_OF_FLOW;
    }
    return emit() ? ONI_STATUS_OK : ONI_STATUS_ERROR;
  }

  OniBool isCommandSupported(int command) override {
    return command == kVirtualKinectCommandNextFrame ? TRUE : FALSE;
  }

 private:
  // Renders frame k (on the device's clock) into `data` (the stream's size), and returns its
  // timestamp.
  std::uint64_t render(std::int64_t k, void* data) {
    const int w = scene_.settings().width;
    const int h = scene_.settings().height;
    const auto pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    if (sensor_ == ONI_SENSOR_COLOR) {
      scene_.render_colour(k, std::span(static_cast<std::uint8_t*>(data), pixel_bytes()));
      return static_cast<std::uint64_t>(
          booth::device::virtual_kinect_colour_timestamp_us(scene_.settings(), k));
    }
    scene_.render(k, std::span(static_cast<std::uint16_t*>(data), pixels));
    return static_cast<std::uint64_t>(booth::device::virtual_kinect_timestamp_us(k));
  }

  [[nodiscard]] std::size_t pixel_bytes() const {
    return static_cast<std::size_t>(scene_.settings().width) *
           static_cast<std::size_t>(scene_.settings().height) *
           static_cast<std::size_t>(bytes_per_pixel());
  }

  // Hands the next frame on in a frame from OpenNI2's pool: the one rendered ahead into `ready`
  // (with its timestamp), else rendered now. False at the end (settings.frames reached) or when
  // the pool has no frame.
  bool emit(const std::vector<std::uint8_t>* ready = nullptr, std::uint64_t ready_timestamp = 0) {
    const std::int64_t limit = scene_.settings().frames;
    if (limit > 0 && next_ >= limit) {
      return false;
    }
    OniFrame* frame = getServices().acquireFrame();
    if (frame == nullptr) {
      return false;
    }
    const int w = scene_.settings().width;
    const int h = scene_.settings().height;
    const std::size_t bytes = pixel_bytes();
    if (frame->dataSize < static_cast<int>(bytes)) {
      getServices().releaseFrame(frame);
      return false;
    }
    if (ready != nullptr && ready->size() == bytes) {
      std::memcpy(frame->data, ready->data(), bytes);
      frame->timestamp = ready_timestamp;
    } else {
      frame->timestamp = render(first_ + next_, frame->data);
    }
    frame->dataSize = static_cast<int>(bytes);
    frame->sensorType = sensor_;
    frame->frameIndex = static_cast<int>(next_ + 1);  // OpenNI2 counts frames from 1
    frame->videoMode = video_mode(w, h, sensor_);
    frame->width = w;
    frame->height = h;
    frame->croppingEnabled = FALSE;
    frame->cropOriginX = 0;
    frame->cropOriginY = 0;
    frame->stride = w * bytes_per_pixel();
    ++next_;
    raiseNewFrame(frame);
    getServices().releaseFrame(frame);
    return true;
  }

  // Realtime pace: a frame every 1/30 s on the device's clock until stopped or at the end, each
  // rendered before it is due and handed on when it is, as a camera's readout comes at its time.
  void run() {
    const std::int64_t offset_us =
        sensor_ == ONI_SENSOR_COLOR
            ? booth::device::virtual_kinect_colour_timestamp_us(scene_.settings(), 0)
            : 0;
    std::vector<std::uint8_t> ready(pixel_bytes());
    for (;;) {
      const std::int64_t k = first_ + next_;
      const std::uint64_t timestamp = render(k, ready.data());
      const auto due = epoch_ + std::chrono::microseconds(
                                    booth::device::virtual_kinect_timestamp_us(k) + offset_us);
      std::unique_lock lock(wake_mutex_);
      if (wake_.wait_until(lock, due, [this] { return stopping_; })) {
        return;
      }
      lock.unlock();
      if (!emit(&ready, timestamp)) {
        if (scene_.settings().frames > 0 && next_ >= scene_.settings().frames) {
          return;
        }
        ++first_;  // no frame in the pool: this one is dropped, as a camera drops it
      }
    }
  }

  [[nodiscard]] int bytes_per_pixel() const { return sensor_ == ONI_SENSOR_COLOR ? 3 : 2; }

  VirtualKinectScene scene_;
  OniSensorType sensor_;
  std::chrono::steady_clock::time_point epoch_;
  std::int64_t first_ = 0;  // realtime: the device clock's frame this stream started at
  std::int64_t next_ = 0;
  std::mutex control_;  // start, stop, mode changes and triggered frames
  bool started_ = false;
  std::thread thread_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
};

class Device final : public oni::driver::DeviceBase {
 public:
  Device(const VirtualKinectScene& scene, oni::driver::DriverServices& services)
      : scene_(scene), services_(services) {
    const VirtualKinectSettings& s = scene_.settings();
    const OniSensorType types[2] = {ONI_SENSOR_DEPTH, ONI_SENSOR_COLOR};
    for (int i = 0; i < 2; ++i) {
      modes_[i][0] = video_mode(s.width, s.height, types[i]);
      modes_[i][1] =
          s.width == 640 ? video_mode(320, 240, types[i]) : video_mode(640, 480, types[i]);
      sensors_[i].sensorType = types[i];
      sensors_[i].numSupportedVideoModes = 2;
      sensors_[i].pSupportedVideoModes = modes_[i];
    }
  }

  OniStatus getSensorInfoList(OniSensorInfo** sensors, int* count) override {
    *sensors = sensors_;
    *count = scene_.settings().colour ? 2 : 1;
    return ONI_STATUS_OK;
  }

  oni::driver::StreamBase* createStream(OniSensorType type) override {
    const bool colour = scene_.settings().colour;
    if (type != ONI_SENSOR_DEPTH && !(colour && type == ONI_SENSOR_COLOR)) {
      services_.errorLoggerAppend("booth virtual Kinect: no sensor of type %d (%s)",
                                  static_cast<int>(type),
                                  colour ? "depth and colour" : "depth only");
      return nullptr;
    }
    try {
      return new SensorStream(scene_, type, epoch_);
    } catch (const std::exception& e) {
      services_.errorLoggerAppend("booth virtual Kinect: create stream: %s", e.what());
      return nullptr;
    }
  }

  void destroyStream(oni::driver::StreamBase* stream) override { delete stream; }

  OniStatus getProperty(int id, void* data, int* size) override {
    switch (id) {
      case ONI_DEVICE_PROPERTY_DRIVER_VERSION: {
        OniVersion v{};
        v.major = 0;
        v.minor = 1;
        return put(data, size, v);
      }
      case ONI_DEVICE_PROPERTY_SERIAL_NUMBER: {
        const std::string serial = "booth-vk-" + std::to_string(scene_.settings().seed);
        if (*size < static_cast<int>(serial.size() + 1)) {
          return ONI_STATUS_BAD_PARAMETER;
        }
        std::memcpy(data, serial.c_str(), serial.size() + 1);
        *size = static_cast<int>(serial.size() + 1);
        return ONI_STATUS_OK;
      }
      default:
        return ONI_STATUS_NOT_SUPPORTED;
    }
  }

  OniBool isPropertySupported(int id) override {
    return id == ONI_DEVICE_PROPERTY_DRIVER_VERSION || id == ONI_DEVICE_PROPERTY_SERIAL_NUMBER
               ? TRUE
               : FALSE;
  }

 private:
  VirtualKinectScene scene_;  // the prototype every stream copies (the mesh is read once)
  std::chrono::steady_clock::time_point epoch_ = std::chrono::steady_clock::now();  // its clock
  oni::driver::DriverServices& services_;
  OniVideoMode modes_[2][2]{};
  OniSensorInfo sensors_[2]{};
};

class Driver final : public oni::driver::DriverBase {
 public:
  explicit Driver(OniDriverServices* services) : DriverBase(services) {}

  OniStatus initialize(oni::driver::DeviceConnectedCallback connected,
                       oni::driver::DeviceDisconnectedCallback disconnected,
                       oni::driver::DeviceStateChangedCallback changed, void* cookie) override {
    const OniStatus rc = DriverBase::initialize(connected, disconnected, changed, cookie);
    if (rc != ONI_STATUS_OK) {
      return rc;
    }
    // Listed only when configured, so that an installed driver never shows a camera that is not
    // there to a booth looking for "the first device".
    if (const char* config = std::getenv(booth::device::kVirtualKinectConfigEnv.data());
        config != nullptr && *config != '\0') {
      announce(std::string(booth::device::kVirtualKinectUri));
    }
    return ONI_STATUS_OK;
  }

  OniStatus tryDevice(const char* uri) override {
    const std::string u(uri);
    const std::string scheme(booth::device::kVirtualKinectUri);
    if (u.rfind(scheme, 0) != 0) {
      return ONI_STATUS_ERROR;
    }
    if (u.size() > scheme.size() && u[scheme.size()] != ':') {
      return ONI_STATUS_ERROR;
    }
    announce(u);
    return ONI_STATUS_OK;
  }

  oni::driver::DeviceBase* deviceOpen(const char* uri, const char* /*mode*/) override {
    const std::string u(uri);
    if (infos_.find(u) == infos_.end()) {
      getServices().errorLoggerAppend("booth virtual Kinect: no device '%s'", uri);
      return nullptr;
    }
    if (auto it = devices_.find(u); it != devices_.end()) {
      return it->second.get();
    }
    std::string config = config_path(u);
    if (config.empty()) {
      getServices().errorLoggerAppend(
          "booth virtual Kinect: %s: no config file: give it in the URI (%s:<path>) or in %s", uri,
          booth::device::kVirtualKinectUri.data(), booth::device::kVirtualKinectConfigEnv.data());
      return nullptr;
    }
    try {
      VirtualKinectScene scene(booth::device::load_virtual_kinect_config(config));
      auto device = std::make_unique<Device>(scene, getServices());
      Device* raw = device.get();
      devices_[u] = std::move(device);
      return raw;
    } catch (const std::exception& e) {
      getServices().errorLoggerAppend("booth virtual Kinect: %s", e.what());
      return nullptr;
    }
  }

  void deviceClose(oni::driver::DeviceBase* device) override {
    for (auto it = devices_.begin(); it != devices_.end(); ++it) {
      if (it->second.get() == device) {
        devices_.erase(it);
        return;
      }
    }
  }

  void shutdown() override { devices_.clear(); }

 private:
  static std::string config_path(const std::string& uri) {
    const std::size_t n = booth::device::kVirtualKinectUri.size();
    if (uri.size() > n + 1) {
      return uri.substr(n + 1);
    }
    const char* env = std::getenv(booth::device::kVirtualKinectConfigEnv.data());
    return env != nullptr ? std::string(env) : std::string();
  }

  void announce(const std::string& uri) {
    if (uri.size() >= ONI_MAX_STR) {
      return;  // OpenNI2 URIs are fixed-size strings
    }
    auto [it, inserted] = infos_.try_emplace(uri);
    if (!inserted) {
      return;
    }
    OniDeviceInfo& info = it->second;
    std::memset(&info, 0, sizeof(info));
    std::strncpy(info.uri, uri.c_str(), ONI_MAX_STR - 1);
    std::strncpy(info.vendor, "booth", ONI_MAX_STR - 1);
    std::strncpy(info.name, "Virtual Kinect v1", ONI_MAX_STR - 1);
    deviceConnected(&info);
  }

  std::map<std::string, OniDeviceInfo> infos_;  // stable addresses: OpenNI2 keeps the pointers
  std::map<std::string, std::unique_ptr<Device>> devices_;
};

}  // namespace

ONI_EXPORT_DRIVER(Driver)

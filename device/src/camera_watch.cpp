// SPDX-License-Identifier: Apache-2.0
// Which depth cameras are plugged in, through libusb: the one <libusb.h> user. Hotplug callbacks
// where the platform has them (Linux: udev or netlink), else a poll of the device list once a
// second; either way on the watch's own thread.

#include "booth/device/camera_watch.hpp"

#include <libusb.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>
#include <type_traits>

namespace booth::device {

const std::vector<UsbId>& known_depth_cameras() {
  static const std::vector<UsbId> ids = {
      {0x045e, 0x02ae},  // Microsoft Kinect v1 (Xbox NUI Camera)
      {0x1d27, 0x0600},  // PrimeSense PS1080 / Asus Xtion
      {0x1d27, 0x0601},  // PrimeSense Carmine / Asus Xtion Pro Live
      {0x1d27, 0x0609},  // PrimeSense / Asus Xtion 2
      {0x2bc5, 0xffff},  // Orbbec (Astra, Persee, ...): every product
  };
  return ids;
}

namespace {

bool is_known(std::uint16_t vendor, std::uint16_t product) {
  for (const auto& id : known_depth_cameras()) {
    if (id.vendor == vendor && (id.product == 0xffff || id.product == product)) return true;
  }
  return false;
}

const char* model(std::uint16_t vendor) {
  switch (vendor) {
    case 0x045e:
      return "Kinect v1";
    case 0x1d27:
      return "PrimeSense/Asus";
    case 0x2bc5:
      return "Orbbec";
    default:
      return "depth camera";
  }
}

std::string describe(std::uint16_t vendor, std::uint16_t product, int bus, int address) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04x:%04x bus %d device %d (%s)", vendor, product, bus, address,
                model(vendor));
  return buf;
}

class LibusbWatch final : public CameraWatch {
 public:
  LibusbWatch() {
    const int rc = libusb_init(&ctx_);
    if (rc != 0) {
      throw CameraWatchError(std::string("libusb camera watch: init: ") + libusb_strerror(rc));
    }
    hotplug_ = libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0;
    if (hotplug_) {
      // ENUMERATE: the callback also runs, here and now, for the devices already plugged in.
      const int r = libusb_hotplug_register_callback(
          ctx_,
          static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED |
                                            LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT),
          LIBUSB_HOTPLUG_ENUMERATE, LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY,
          LIBUSB_HOTPLUG_MATCH_ANY, &LibusbWatch::hotplug, this, &handle_);
      if (r != 0) {
        spdlog::warn("camera watch: libusb hotplug registration failed ({}); polling instead",
                     libusb_strerror(r));
        hotplug_ = false;
      }
    }
    if (!hotplug_) poll_devices();
    changed_ = false;  // the initial state is not a change
    thread_ = std::thread([this] { run(); });
  }

  ~LibusbWatch() override {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    // Deregistering wakes a libusb_handle_events call blocked in the event thread.
    if (hotplug_) libusb_hotplug_deregister_callback(ctx_, handle_);
    thread_.join();
    for (auto& c : present_) libusb_unref_device(c.device);
    for (auto* d : unref_) libusb_unref_device(d);
    libusb_exit(ctx_);
  }

  CameraPresence presence() const override {
    const std::lock_guard lock(mutex_);
    return current();
  }

  void on_change(std::function<void(const CameraPresence&)> callback) override {
    const std::lock_guard lock(callback_mutex_);
    callback_ = std::move(callback);
  }

  bool reset() override {
    libusb_device* device = nullptr;
    std::string what;
    {
      const std::lock_guard lock(mutex_);
      if (present_.empty()) {
        spdlog::warn("camera watch: reset: no known camera is plugged in");
        return false;
      }
      device = libusb_ref_device(present_.front().device);
      what = present_.front().description;
    }
    libusb_device_handle* handle = nullptr;
    int rc = libusb_open(device, &handle);
    if (rc == 0) {
      rc = libusb_reset_device(handle);
      libusb_close(handle);
    }
    libusb_unref_device(device);
    // NOT_FOUND: the reset made the device re-enumerate; it comes back as a new device.
    if (rc == 0 || rc == LIBUSB_ERROR_NOT_FOUND) {
      spdlog::info("camera watch: reset {}", what);
      return true;
    }
    spdlog::warn("camera watch: reset {}: {}", what, libusb_strerror(rc));
    return false;
  }

 private:
  struct Camera {
    libusb_device* device = nullptr;  // one reference held
    std::string description;
  };

  CameraPresence current() const {
    if (present_.empty()) return {};
    return {true, present_.front().description};
  }

  static int LIBUSB_CALL hotplug(libusb_context*, libusb_device* device, libusb_hotplug_event event,
                                 void* self) {
    static_cast<LibusbWatch*>(self)->on_hotplug(device, event);
    return 0;  // stay registered
  }

  // In libusb's event handling: only bookkeeping here; callbacks run after libusb returns.
  void on_hotplug(libusb_device* device, libusb_hotplug_event event) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(device, &d) != 0 || !is_known(d.idVendor, d.idProduct)) return;
    const std::lock_guard lock(mutex_);
    if (event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED) {
      present_.push_back({libusb_ref_device(device),
                          describe(d.idVendor, d.idProduct, libusb_get_bus_number(device),
                                   libusb_get_device_address(device))});
      changed_ = true;
    } else {
      for (auto it = present_.begin(); it != present_.end(); ++it) {
        if (it->device == device) {
          unref_.push_back(it->device);
          present_.erase(it);
          changed_ = true;
          break;
        }
      }
    }
  }

  // Without hotplug: the known cameras in the device list now.
  void poll_devices() {
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx_, &list);
    std::vector<Camera> found;
    for (ssize_t i = 0; i < n; ++i) {
      libusb_device_descriptor d{};
      if (libusb_get_device_descriptor(list[i], &d) != 0 || !is_known(d.idVendor, d.idProduct)) {
        continue;
      }
      found.push_back({libusb_ref_device(list[i]),
                       describe(d.idVendor, d.idProduct, libusb_get_bus_number(list[i]),
                                libusb_get_device_address(list[i]))});
    }
    if (n >= 0) libusb_free_device_list(list, 1);
    const std::lock_guard lock(mutex_);
    bool same = found.size() == present_.size();
    for (std::size_t i = 0; same && i < found.size(); ++i) {
      same = found[i].description == present_[i].description;
    }
    for (auto& c : present_) unref_.push_back(c.device);
    present_ = std::move(found);
    if (!same) changed_ = true;
  }

  void run() {
    while (true) {
      if (hotplug_) {
        timeval tv{1, 0};
        libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
      } else {
        std::unique_lock lock(mutex_);
        wake_.wait_for(lock, std::chrono::seconds(1), [this] { return stop_; });
        if (stop_) return;
        lock.unlock();
        poll_devices();
      }
      std::vector<libusb_device*> unref;
      CameraPresence now;
      bool changed = false;
      {
        const std::lock_guard lock(mutex_);
        if (stop_) break;
        unref.swap(unref_);
        changed = changed_;
        changed_ = false;
        now = current();
      }
      for (auto* d : unref) libusb_unref_device(d);
      if (changed) {
        const std::lock_guard lock(callback_mutex_);
        if (callback_) callback_(now);
      }
    }
  }

  libusb_context* ctx_ = nullptr;
  bool hotplug_ = false;
  libusb_hotplug_callback_handle handle_{};
  mutable std::mutex mutex_;  // present_, unref_, changed_, stop_
  std::condition_variable wake_;
  std::vector<Camera> present_;
  std::vector<libusb_device*> unref_;
  bool changed_ = false;
  bool stop_ = false;
  std::mutex callback_mutex_;
  std::function<void(const CameraPresence&)> callback_;
  std::thread thread_;
};

class SimWatch final : public CameraWatch {
 public:
  explicit SimWatch(bool present) : present_(present) {}

  CameraPresence presence() const override {
    const std::lock_guard lock(mutex_);
    return current();
  }
  void on_change(std::function<void(const CameraPresence&)> callback) override {
    const std::lock_guard lock(mutex_);
    callback_ = std::move(callback);
  }
  bool reset() override {
    const std::lock_guard lock(mutex_);
    ++resets_;
    return present_;
  }

  void set_present(bool present) {
    std::function<void(const CameraPresence&)> callback;
    CameraPresence now;
    {
      const std::lock_guard lock(mutex_);
      if (present_ == present) return;
      present_ = present;
      callback = callback_;
      now = current();
    }
    if (callback) callback(now);
  }
  int resets() const {
    const std::lock_guard lock(mutex_);
    return resets_;
  }

 private:
  CameraPresence current() const {
    if (!present_) return {};
    return {true, "045e:02ae bus 0 device 0 (sim)"};
  }

  mutable std::mutex mutex_;
  bool present_;
  int resets_ = 0;
  std::function<void(const CameraPresence&)> callback_;
};

template <typename Watch>
auto& as_sim(Watch& watch, const char* what) {
  auto* sim =
      dynamic_cast<std::conditional_t<std::is_const_v<Watch>, const SimWatch, SimWatch>*>(&watch);
  if (sim == nullptr) {
    throw std::invalid_argument(std::string(what) + ": the camera watch is not the \"sim\" one");
  }
  return *sim;
}

}  // namespace

std::vector<std::string> camera_watch_names() {
  return {"libusb", "sim"};
}

std::unique_ptr<CameraWatch> open_camera_watch(std::string_view backend, bool sim_present) {
  if (backend == "libusb") return std::make_unique<LibusbWatch>();
  if (backend == "sim") return std::make_unique<SimWatch>(sim_present);
  std::string names;
  for (const auto& n : camera_watch_names()) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument("camera watch '" + std::string(backend) +
                              "': unknown backend (available: " + names + ")");
}

void sim_set_present(CameraWatch& watch, bool present) {
  as_sim(watch, "sim_set_present").set_present(present);
}

int sim_reset_count(const CameraWatch& watch) {
  return as_sim(watch, "sim_reset_count").resets();
}

std::vector<CameraScriptEvent> parse_camera_script(std::string_view script) {
  std::vector<CameraScriptEvent> events;
  if (script.find_first_not_of(' ') == std::string_view::npos) return events;
  std::size_t n = 0;
  for (std::size_t pos = 0; pos <= script.size();) {
    const std::size_t comma = std::min(script.find(',', pos), script.size());
    std::string_view event = script.substr(pos, comma - pos);
    pos = comma + 1;
    while (!event.empty() && event.front() == ' ') event.remove_prefix(1);
    while (!event.empty() && event.back() == ' ') event.remove_suffix(1);
    ++n;
    auto fail = [&](const std::string& reason) {
      return CameraWatchError("camera-sim script \"" + std::string(script) + "\": event " +
                              std::to_string(n) + " \"" + std::string(event) + "\": " + reason);
    };
    if (event.empty()) throw fail("empty event");
    const std::size_t at = event.find('@');
    if (at == std::string_view::npos) throw fail("no time (expected ACTION@TIME, e.g. absent@0s)");
    const std::string_view action = event.substr(0, at);
    std::string_view time = event.substr(at + 1);
    CameraScriptEvent e;
    if (action == "present" || action == "plug") {
      e.present = true;
    } else if (action == "absent" || action == "unplug") {
      e.present = false;
    } else {
      throw fail("unknown action (present, plug, absent, unplug)");
    }
    double scale = 0.0;
    if (time.size() > 2 && time.substr(time.size() - 2) == "ms") {
      scale = 1.0;
      time.remove_suffix(2);
    } else if (time.size() > 1 && time.back() == 's') {
      scale = 1000.0;
      time.remove_suffix(1);
    } else {
      throw fail("the time needs a unit (ms or s)");
    }
    const std::string number(time);
    std::size_t used = 0;
    double value = -1.0;
    try {
      value = std::stod(number, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != number.size() || number.empty() || !(value >= 0.0) || value > 1e9) {
      throw fail("bad time \"" + number + "\"");
    }
    e.at = std::chrono::milliseconds(static_cast<std::int64_t>(value * scale + 0.5));
    if (!events.empty() && e.at < events.back().at) throw fail("events out of time order");
    events.push_back(e);
  }
  return events;
}

}  // namespace booth::device

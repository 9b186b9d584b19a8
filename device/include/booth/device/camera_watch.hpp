// SPDX-License-Identifier: Apache-2.0
#pragma once
// Which depth cameras are plugged in: a libusb hotplug watch (camera_watch.cpp is the one
// <libusb.h> user) of the known USB ids, and a USB port reset for a camera whose stream stopped.
// A "sim" twin is driven by the tests (plug / unplug).

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>
#include "booth/config/errors.hpp"

namespace booth::device {

class CameraWatchError : public booth::DeviceError {
 public:
  using booth::DeviceError::DeviceError;
};

struct UsbId {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;  // 0xffff: any product of the vendor
};

// Kinect v1 045e:02ae; PrimeSense / Asus 1d27:0600, 0601, 0609; Orbbec 2bc5:*.
[[nodiscard]] const std::vector<UsbId>& known_depth_cameras();

struct CameraPresence {
  bool present = false;
  std::string description;  // "045e:02ae bus 1 device 7 (Kinect v1)" or "" when absent
};

class CameraWatch {
 public:
  virtual ~CameraWatch() = default;
  CameraWatch() = default;
  CameraWatch(const CameraWatch&) = delete;
  CameraWatch& operator=(const CameraWatch&) = delete;

  // What is plugged in now.
  [[nodiscard]] virtual CameraPresence presence() const = 0;
  // Called from the watch's own thread on every arrival or departure of a known camera (not for
  // what was plugged in when the watch opened: read presence()). The callback may call presence()
  // and reset(), not on_change(); it should only post an event (it delays the watch).
  virtual void on_change(std::function<void(const CameraPresence&)> callback) = 0;
  // Resets the first known camera's USB device (libusb_reset_device). False when none is present
  // or the reset failed (the reason is logged).
  virtual bool reset() = 0;
};

// {"libusb", "sim"}. "sim" starts with `sim_present` and changes only through sim_set_present.
[[nodiscard]] std::vector<std::string> camera_watch_names();
[[nodiscard]] std::unique_ptr<CameraWatch> open_camera_watch(std::string_view backend,
                                                             bool sim_present = true);
// "sim" only (std::invalid_argument for another backend): plug or unplug the simulated camera.
// A real change calls on_change's callback on the calling thread, before returning; setting the
// state it already has does nothing. The sim camera's description is "045e:02ae bus 0 device 0
// (sim)".
void sim_set_present(CameraWatch& watch, bool present);
// "sim" only: how many times reset() was called (reset() returns whether the camera is present).
[[nodiscard]] int sim_reset_count(const CameraWatch& watch);

// One change of a scripted sim camera: at `at` after the start, the camera is plugged in
// (present) or unplugged.
struct CameraScriptEvent {
  std::chrono::milliseconds at{0};
  bool present = true;
};

// A script for the sim camera (boothd --camera-sim), comma-separated events on the time since
// boothd started: "absent@0s" (or "unplug@0s"): no camera from the start; "present@3s" (or
// "plug@3s"): plugged in at 3 s. Times take the suffixes ms and s; events must be in time order.
// The camera is present before the first event. Throws CameraWatchError
// "camera-sim script \"SCRIPT\": event N \"EVENT\": REASON". An empty script has no events.
[[nodiscard]] std::vector<CameraScriptEvent> parse_camera_script(std::string_view script);

}  // namespace booth::device

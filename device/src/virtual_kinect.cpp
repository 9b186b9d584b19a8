// SPDX-License-Identifier: Apache-2.0
// The virtual Kinect's settings, config file and scene geometry (virtual_kinect.hpp). Plain C++:
// shared by the driver (which renders) and by booth synth and the tests (which need the poses).

#include "booth/device/virtual_kinect.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <vector>

namespace booth::device {
namespace {

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) {
    return {};
  }
  const auto e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}

[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& value,
                       const std::string& reason) {
  throw VirtualKinectConfigError(where + key + " = " + value + ": " + reason);
}

double parse_double(const std::string& where, const std::string& key, const std::string& value) {
  double v = 0.0;
  const char* end = value.data() + value.size();
  auto [ptr, ec] = std::from_chars(value.data(), end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) {
    fail(where, key, value, "not a number");
  }
  return v;
}

std::int64_t parse_int(const std::string& where, const std::string& key, const std::string& value) {
  std::int64_t v = 0;
  const char* end = value.data() + value.size();
  auto [ptr, ec] = std::from_chars(value.data(), end, v);
  if (ec != std::errc() || ptr != end) {
    fail(where, key, value, "not an integer");
  }
  return v;
}

bool parse_bool(const std::string& where, const std::string& key, const std::string& value) {
  if (value == "true" || value == "1" || value == "on") {
    return true;
  }
  if (value == "false" || value == "0" || value == "off") {
    return false;
  }
  fail(where, key, value, "expected true or false");
}

std::string format_double(double v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), v);  // shortest text that reads back as v
  return ec == std::errc() ? std::string(buf, end) : std::to_string(v);
}

void check_range(const std::string& key, double v, double lo, double hi, bool lo_open,
                 const std::string& range) {
  const bool ok = (lo_open ? v > lo : v >= lo) && v <= hi;
  if (!ok) {
    fail("", key, format_double(v), "must be in " + range);
  }
}

Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double degrees) {
  return Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, axis).toRotationMatrix();
}

}  // namespace

void validate(const VirtualKinectSettings& s) {
  if (!((s.width == 640 && s.height == 480) || (s.width == 320 && s.height == 240))) {
    fail("", "resolution", std::to_string(s.width) + "x" + std::to_string(s.height),
         "must be 640x480 or 320x240");
  }
  check_range("distance_m", s.distance_m, 0.3, 3.0, true, "(0.3, 3.0]");
  check_range("camera_height_m", s.camera_height_m, -2.0, 2.0, false, "[-2, 2]");
  check_range("degrees_per_frame", s.degrees_per_frame, -30.0, 30.0, false, "[-30, 30]");
  check_range("wobble_deg", s.wobble_deg, 0.0, 10.0, false, "[0, 10]");
  check_range("wobble_mm", s.wobble_mm, 0.0, 50.0, false, "[0, 50]");
  check_range("wobble_period", s.wobble_period, 2.0, 1e9, false, "[2, 1e9]");
  if (s.wall_m != 0.0) {
    check_range("wall_m", s.wall_m, 0.0, 3.5, true, "(0, 3.5] or 0 for none");
  }
  if (s.floor_m != 0.0) {
    check_range("floor_m", s.floor_m, 0.0, 2.0, true, "(0, 2] or 0 for none");
  }
  if (s.shoulders_m != 0.0) {
    check_range("shoulders_m", s.shoulders_m, 0.0, 1.5, true, "(0, 1.5] or 0 for none");
  }
  if (s.frames < 0) {
    fail("", "frames", std::to_string(s.frames), "must be >= 0 (0 = endless)");
  }
  check_range("colour_offset_ms", s.colour_offset_ms, -16.0, 16.0, false, "[-16, 16]");
  check_range("colour_noise", s.colour_noise, 0.0, 20.0, false, "[0, 20]");
}

VirtualKinectSettings parse_virtual_kinect_config(std::string_view text,
                                                  std::string_view file_name) {
  VirtualKinectSettings s;
  std::set<std::string> seen;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t nl = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    const std::string content = trim(line);
    if (content.empty()) {
      continue;
    }
    const std::string where = std::string(file_name) + ":" + std::to_string(line_no) + ": ";
    const auto eq = content.find('=');
    if (eq == std::string::npos) {
      throw VirtualKinectConfigError(where + "'" + content + "': expected key = value");
    }
    const std::string key = trim(std::string_view(content).substr(0, eq));
    const std::string value = trim(std::string_view(content).substr(eq + 1));
    if (!seen.insert(key).second) {
      fail(where, key, value, "repeated key");
    }
    if (key == "mesh") {
      s.mesh = value;
    } else if (key == "resolution") {
      if (value == "640x480") {
        s.width = 640, s.height = 480;
      } else if (value == "320x240") {
        s.width = 320, s.height = 240;
      } else {
        fail(where, key, value, "must be 640x480 or 320x240");
      }
    } else if (key == "distance_m") {
      s.distance_m = parse_double(where, key, value);
    } else if (key == "camera_height_m") {
      s.camera_height_m = parse_double(where, key, value);
    } else if (key == "degrees_per_frame") {
      s.degrees_per_frame = parse_double(where, key, value);
    } else if (key == "wobble_deg") {
      s.wobble_deg = parse_double(where, key, value);
    } else if (key == "wobble_mm") {
      s.wobble_mm = parse_double(where, key, value);
    } else if (key == "wobble_period") {
      s.wobble_period = parse_double(where, key, value);
    } else if (key == "noise") {
      s.noise = parse_bool(where, key, value);
    } else if (key == "seed") {
      const std::int64_t v = parse_int(where, key, value);
      if (v < 0) {
        fail(where, key, value, "must be >= 0");
      }
      s.seed = static_cast<std::uint64_t>(v);
    } else if (key == "wall_m") {
      s.wall_m = parse_double(where, key, value);
    } else if (key == "floor_m") {
      s.floor_m = parse_double(where, key, value);
    } else if (key == "shoulders_m") {
      s.shoulders_m = parse_double(where, key, value);
    } else if (key == "pace") {
      if (value == "realtime") {
        s.pace = Pace::kRealtime;
      } else if (value == "triggered") {
        s.pace = Pace::kTriggered;
      } else {
        fail(where, key, value, "must be realtime or triggered");
      }
    } else if (key == "frames") {
      s.frames = parse_int(where, key, value);
    } else if (key == "colour") {
      s.colour = parse_bool(where, key, value);
    } else if (key == "colour_offset_ms") {
      s.colour_offset_ms = parse_double(where, key, value);
    } else if (key == "colour_noise") {
      s.colour_noise = parse_double(where, key, value);
    } else {
      fail(where, key, value,
           "unknown key (known: mesh, resolution, distance_m, camera_height_m, degrees_per_frame, "
           "wobble_deg, wobble_mm, wobble_period, noise, seed, wall_m, floor_m, shoulders_m, pace, "
           "frames, colour, colour_offset_ms, colour_noise)");
    }
  }
  try {
    validate(s);
  } catch (const VirtualKinectConfigError& e) {
    throw VirtualKinectConfigError(std::string(file_name) + ": " + e.what());
  }
  return s;
}

VirtualKinectSettings load_virtual_kinect_config(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw VirtualKinectConfigError(path.string() + ": cannot open the virtual Kinect config");
  }
  std::ostringstream text;
  text << in.rdbuf();
  VirtualKinectSettings s = parse_virtual_kinect_config(text.str(), path.string());
  if (!s.mesh.empty() && s.mesh.is_relative()) {
    s.mesh = path.parent_path() / s.mesh;
  }
  return s;
}

std::string format_virtual_kinect_config(const VirtualKinectSettings& s) {
  std::ostringstream out;
  out << "# booth virtual Kinect (device/include/booth/device/virtual_kinect.hpp)\n";
  if (!s.mesh.empty()) {
    out << "mesh = " << s.mesh.string() << "\n";
  }
  out << "resolution = " << s.width << "x" << s.height << "\n"
      << "distance_m = " << format_double(s.distance_m) << "\n"
      << "camera_height_m = " << format_double(s.camera_height_m) << "\n"
      << "degrees_per_frame = " << format_double(s.degrees_per_frame) << "\n"
      << "wobble_deg = " << format_double(s.wobble_deg) << "\n"
      << "wobble_mm = " << format_double(s.wobble_mm) << "\n"
      << "wobble_period = " << format_double(s.wobble_period) << "\n"
      << "noise = " << (s.noise ? "true" : "false") << "\n"
      << "seed = " << s.seed << "\n"
      << "wall_m = " << format_double(s.wall_m) << "\n"
      << "floor_m = " << format_double(s.floor_m) << "\n"
      << "shoulders_m = " << format_double(s.shoulders_m) << "\n"
      << "pace = " << (s.pace == Pace::kRealtime ? "realtime" : "triggered") << "\n"
      << "frames = " << s.frames << "\n"
      << "colour = " << (s.colour ? "true" : "false") << "\n"
      << "colour_offset_ms = " << format_double(s.colour_offset_ms) << "\n"
      << "colour_noise = " << format_double(s.colour_noise) << "\n";
  return out.str();
}

ColourCamera kinect_v1_colour_camera(int width, int height) {
  ColourCamera c;
  c.width = width;
  c.height = height;
  const double f = 520.0 * width / 640.0;
  c.intrinsics = Intrinsics{f, f, width / 2.0, height / 2.0};
  c.translation = {0.025, 0.0, 0.0};
  return c;
}

Intrinsics virtual_kinect_intrinsics(int width, int height) {
  const double scale = static_cast<double>(width) / 640.0;
  return Intrinsics{kKinectFocal640 * scale, kKinectFocal640 * scale, width / 2.0, height / 2.0};
}

std::int64_t virtual_kinect_timestamp_us(std::int64_t frame) {
  return frame * 1000000 / kVirtualKinectFps;
}

double kinect_axial_sigma(double z) {
  return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
}

double kinect_quantise_depth(double z) {
  // Disparity in 1/8 pixel at the native 640x480 focal length: the sensor's own sub-pixel step.
  const double bf = kKinectBaseline * kKinectFocal640;
  const double eighths = std::round(8.0 * bf / z);
  return eighths > 0.0 ? 8.0 * bf / eighths : 0.0;
}

core::TriMesh place_on_turntable(core::TriMesh mesh, const MeshConvention& c, double height_m) {
  const Eigen::Vector3f up = c.up;
  const Eigen::Vector3f front = c.front;
  if (std::abs(up.norm() - 1.0f) > 1e-4f || std::abs(front.norm() - 1.0f) > 1e-4f ||
      std::abs(up.dot(front)) > 1e-4f) {
    throw std::invalid_argument(
        "mesh placement: the up and front axes must be perpendicular unit vectors");
  }
  if (!(c.metres_per_unit > 0.0) || !(height_m >= 0.0)) {
    throw std::invalid_argument("mesh placement: units and height must be positive");
  }
  Eigen::Matrix3f r;
  r.row(0) = up.cross(front);  // X = Y x Z
  r.row(1) = up;
  r.row(2) = front;
  const auto units = static_cast<float>(c.metres_per_unit);
  for (auto& p : mesh.positions) {
    p = units * (r * p);
  }
  const core::Aabb box = core::bounding_box(mesh);
  const float extent = box.max.y() - box.min.y();
  if (!(extent > 0.0f)) {
    throw std::invalid_argument("mesh placement: the mesh has no extent along up");
  }
  const float scale = height_m > 0.0 ? static_cast<float>(height_m) / extent : 1.0f;
  const core::Vec3f centre = 0.5f * (box.min + box.max);
  for (auto& p : mesh.positions) {
    p = scale * (p - centre);
  }
  return mesh;
}

std::int64_t virtual_kinect_colour_timestamp_us(const VirtualKinectSettings& s,
                                                std::int64_t frame) {
  return virtual_kinect_timestamp_us(frame) + std::llround(s.colour_offset_ms * 1000.0);
}

Eigen::Isometry3d subject_to_world(const VirtualKinectSettings& s, std::int64_t frame) {
  return subject_to_world_at(s, static_cast<double>(frame));
}

Eigen::Isometry3d subject_to_world_at(const VirtualKinectSettings& s, double k) {
  const double phase = 2.0 * std::numbers::pi * k / s.wobble_period;
  const double tilt_x = s.wobble_deg * std::sin(phase);
  const double tilt_z = s.wobble_deg * std::sin(phase + std::numbers::pi / 2.0);
  const Eigen::Vector3d sway = 0.001 * s.wobble_mm *
                               Eigen::Vector3d(std::sin(phase + std::numbers::pi / 3.0), 0.0,
                                               std::sin(phase + std::numbers::pi));
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rot(Eigen::Vector3d::UnitX(), tilt_x) * rot(Eigen::Vector3d::UnitZ(), tilt_z) *
               rot(Eigen::Vector3d::UnitY(), k * s.degrees_per_frame);
  t.translation() = sway;
  return t;
}

Eigen::Isometry3d world_to_camera(const VirtualKinectSettings& s) {
  // Camera axes in W: x = +X, y = -Y, z = -Z; centre (0, h, d). p_c = R^T (p_w - centre).
  Eigen::Isometry3d camera_to_world = Eigen::Isometry3d::Identity();
  camera_to_world.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  camera_to_world.translation() = Eigen::Vector3d(0.0, s.camera_height_m, s.distance_m);
  return camera_to_world.inverse();
}

Eigen::Isometry3d camera_to_reference(const VirtualKinectSettings& s, std::int64_t frame) {
  const Eigen::Isometry3d c = world_to_camera(s);
  return c * subject_to_world(s, 0) * subject_to_world(s, frame).inverse() * c.inverse();
}

}  // namespace booth::device

// SPDX-License-Identifier: Apache-2.0
// Depth sources and the virtual Kinect, end to end: recordings that OpenNI2's own Recorder makes
// from the booth's virtual Kinect driver (libBoothVirtualKinect.so, loaded by OpenNI2 from the
// build tree's openni2-runtime folder), read back by the booth's .oni reader and by OpenNI2's
// OniFile player. Recordings are short (320x240, a few frames) so the whole file runs in seconds.

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <unordered_map>

#include "booth/core/mesh_io.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "oni_reader.hpp"
#include "oni_writer.hpp"
#include "test_support.hpp"

namespace booth::device {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

// A folder of this test process's files, removed when the process ends.
struct TempDir {
  fs::path path = fs::path(testing::TempDir()) / ("booth-depth-" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};
const fs::path& temp_dir() {
  static TempDir dir;
  return dir.path;
}

// The bundled head, placed as booth synth places it: 0.23 m along +y, centred on the axis.
const fs::path& placed_head() {
  static const fs::path path = [] {
    fs::path p = temp_dir() / "head-placed.ply";
    core::write_mesh(
        p, place_on_turntable(core::read_mesh(test::data_path("igea-head.ply")), {}, 0.23));
    return p;
  }();
  return path;
}

VirtualKinectSettings head_settings(std::uint64_t seed) {
  VirtualKinectSettings s;
  s.mesh = placed_head();
  s.width = 320;
  s.height = 240;
  s.seed = seed;
  return s;
}

fs::path record(const std::string& name, const VirtualKinectSettings& s, std::int64_t frames) {
  fs::path out = temp_dir() / name;
  const RecordingReport r = record_virtual_kinect(s, out, frames);
  EXPECT_EQ(r.frames, frames);
  return out;
}

std::vector<DepthFrame> read_all(const std::string& backend, const fs::path& path) {
  auto source = open_depth_source(backend, DepthSourceOptions{path.string()});
  std::vector<DepthFrame> frames;
  DepthFrame f;
  for (int guard = 0; guard < 10000; ++guard) {
    const FrameStatus st = source->next_frame(f, milliseconds(5000));
    if (st != FrameStatus::kFrame) {
      EXPECT_EQ(st, FrameStatus::kEnd)
          << backend << " stalled after " << frames.size() << " frames";
      break;
    }
    frames.push_back(f);
  }
  return frames;
}

std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_bytes(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// The records of a .oni file, by a walk independent of the reader's: start offset, type, fields
// size (header included), payload size.
struct Rec {
  std::size_t start, type, fields, payload;
};
std::vector<Rec> records(const std::vector<std::uint8_t>& b) {
  std::vector<Rec> out;
  std::size_t pos = 24;
  while (pos + 28 <= b.size()) {
    std::uint32_t h[5];
    std::memcpy(h, b.data() + pos, sizeof(h));
    out.push_back({pos, h[1], h[3], h[4]});
    if (h[1] == 0x0B) {
      break;  // END
    }
    pos += h[3] + h[4];
  }
  return out;
}

// Offset of a property record's value, found by its name.
std::size_t property_value_offset(const std::vector<std::uint8_t>& b, const std::string& name) {
  for (const Rec& r : records(b)) {
    if (r.type < 3 || r.type > 6) {
      continue;
    }
    std::uint32_t len = 0;
    std::memcpy(&len, b.data() + r.start + 28, 4);
    if (std::string(reinterpret_cast<const char*>(b.data() + r.start + 32)) == name) {
      return r.start + 28 + 4 + len + 4;
    }
  }
  ADD_FAILURE() << "no property " << name;
  return 0;
}

// The 16z and 16zT codes as OpenNI2's writer makes them: the booth's .oni writer's encoder
// (oni_writer.cpp says where its rules come from), which the test below first checks against the
// Recorder's own 16zT payloads byte for byte. `used` counts the branches taken, so that a test can
// show that its frames take every one.
using oni::Code16zBranches;
using oni::encode_16zt;
std::vector<std::uint8_t> encode_16z(const std::vector<std::uint16_t>& values,
                                     Code16zBranches& used) {
  std::vector<std::uint8_t> out;
  oni::encode_16z(values, out, &used);
  return out;
}

// A Recorder-written file with its depth frames replaced by `frames` in another codec ("NONE" or
// "16zP", four characters): the NODE_ADDED records name the codec, each NEW_DATA record gets its
// new payload and size, every other record is copied. (The seek table's offsets go stale: the
// booth's reader does not use them.)
std::vector<std::uint8_t> recode(const std::vector<std::uint8_t>& bytes, const char codec[4],
                                 const std::vector<std::vector<std::uint8_t>>& frames) {
  std::vector<std::uint8_t> out(bytes.begin(), bytes.begin() + 24);
  std::size_t frame = 0;
  for (const Rec& r : records(bytes)) {
    const auto begin = bytes.begin() + static_cast<std::ptrdiff_t>(r.start);
    const std::size_t at = out.size();
    if (r.type == 0x0A) {
      out.insert(out.end(), begin, begin + static_cast<std::ptrdiff_t>(r.fields));
      const auto size = static_cast<std::uint32_t>(frames.at(frame).size());
      std::memcpy(out.data() + at + 16, &size, 4);
      out.insert(out.end(), frames[frame].begin(), frames[frame].end());
      ++frame;
      continue;
    }
    out.insert(out.end(), begin, begin + static_cast<std::ptrdiff_t>(r.fields + r.payload));
    if (r.type == 0x0D) {
      std::uint32_t name_len = 0;
      std::memcpy(&name_len, out.data() + at + 28, 4);
      std::memcpy(out.data() + at + 28 + 4 + name_len + 4, codec, 4);
    }
  }
  EXPECT_EQ(frame, frames.size());
  return out;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const DepthSourceError& e) {
    return e.what();
  }
  return "(no DepthSourceError)";
}

TEST(DepthSource, FactoryListsItsBackendsInItsError) {
  EXPECT_EQ(depth_source_names(), (std::vector<std::string>{"oni", "openni2", "freenect"}));
  try {
    (void)open_depth_source("kinect2", {});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'kinect2'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("available: oni, openni2"), std::string::npos) << e.what();
  }
}

TEST(VirtualKinect, ConfigRoundTripsAndNamesTheBadLine) {
  VirtualKinectSettings s;
  s.mesh = "/m/head.ply";
  s.width = 320;
  s.height = 240;
  s.degrees_per_frame = -2.5;
  s.seed = 42;
  s.noise = false;
  s.wall_m = 0.45;
  s.shoulders_m = 0.43;
  s.pace = Pace::kTriggered;
  s.frames = 17;
  s.colour = true;
  s.colour_offset_ms = -3.5;
  s.colour_noise = 0.5;
  const VirtualKinectSettings t = parse_virtual_kinect_config(format_virtual_kinect_config(s), "x");
  EXPECT_EQ(t.mesh, s.mesh);
  EXPECT_EQ(t.width, 320);
  EXPECT_EQ(t.degrees_per_frame, -2.5);
  EXPECT_EQ(t.seed, 42u);
  EXPECT_FALSE(t.noise);
  EXPECT_EQ(t.wall_m, 0.45);
  EXPECT_EQ(t.shoulders_m, 0.43);
  EXPECT_EQ(t.pace, Pace::kTriggered);
  EXPECT_EQ(t.frames, 17);
  EXPECT_TRUE(t.colour);
  EXPECT_EQ(t.colour_offset_ms, -3.5);
  EXPECT_EQ(t.colour_noise, 0.5);

  auto message = [](std::string_view text) {
    try {
      (void)parse_virtual_kinect_config(text, "vk.conf");
    } catch (const VirtualKinectConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(message("# comment\nresolution = 800x600\n"),
            "vk.conf:2: resolution = 800x600: must be 640x480 or 320x240");
  EXPECT_NE(message("flavour = red").find("vk.conf:1: flavour = red: unknown key"),
            std::string::npos);
  EXPECT_EQ(message("colour = red"), "vk.conf:1: colour = red: expected true or false");
  EXPECT_EQ(message("colour_offset_ms = 20"),
            "vk.conf: colour_offset_ms = 20: must be in [-16, 16]");
  EXPECT_EQ(message("seed = 1\nseed = 2"), "vk.conf:2: seed = 2: repeated key");
  EXPECT_EQ(message("distance_m = 9"), "vk.conf: distance_m = 9: must be in (0.3, 3.0]");
}

TEST(VirtualKinect, SensorModelNumbers) {
  // Nguyen et al. 2012: 1.2 mm at 0.4 m, 1.2 + 1.9 = 3.1 mm at 1.4 m.
  EXPECT_DOUBLE_EQ(kinect_axial_sigma(0.4), 0.0012);
  EXPECT_NEAR(kinect_axial_sigma(1.4), 0.0031, 1e-12);
  // 1/8 pixel of disparity at bf = 0.075 m * 525 px: the step is z^2 / 315, 3.17 mm at 1 m, and
  // quantised depths are fixed points of the quantiser.
  const double q = kinect_quantise_depth(1.0);
  EXPECT_LE(std::abs(q - 1.0), 0.5 * 1.0 / 315.0 + 1e-12);
  EXPECT_DOUBLE_EQ(kinect_quantise_depth(q), q);
  EXPECT_NEAR(kinect_quantise_depth(1.0 + 1.0 / 315.0) - q, 1.0 / 315.0, 2e-5);
  const Intrinsics k = virtual_kinect_intrinsics(320, 240);
  EXPECT_EQ(k.fx, 262.5);
  EXPECT_EQ(k.cx, 160.0);
  EXPECT_EQ(k.cy, 120.0);
  EXPECT_EQ(virtual_kinect_timestamp_us(3), 100000);
  // A quarter turn at 1 degree per frame moves the camera a quarter turn around the subject, on a
  // circle of 0.7 m about the axis, which is 0.7 m in front of camera 0. The subject turns
  // counter-clockwise seen from above (its face towards camera 0's +x), so camera 90 sees its right
  // side, from camera 0's -x.
  VirtualKinectSettings s;
  s.wobble_deg = 0.0;
  s.wobble_mm = 0.0;
  const Eigen::Vector3d c90 = camera_to_reference(s, 90).translation();
  EXPECT_NEAR(c90.x(), -0.7, 1e-12);
  EXPECT_NEAR(c90.y(), 0.0, 1e-12);
  EXPECT_NEAR(c90.z(), 0.7, 1e-12);
  EXPECT_TRUE(camera_to_reference(s, 0).isApprox(Eigen::Isometry3d::Identity()));
}

TEST(OniRecording, HeadTurnPlaysBackFrameByFrame) {
  const fs::path path = record("head.oni", head_settings(7), 30);
  auto source = open_depth_source("oni", {path.string()});
  const DepthSourceInfo& info = source->info();
  EXPECT_EQ(info.backend, "oni");
  EXPECT_TRUE(info.is_recording);
  EXPECT_EQ(info.frame_count, 30);
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 240);
  EXPECT_EQ(info.fps, 30);
  // The file stores the field of view as float radians: fx comes back to within 1e-3 px.
  EXPECT_NEAR(info.intrinsics.fx, 262.5, 1e-3);
  EXPECT_NEAR(info.intrinsics.fy, 262.5, 1e-3);
  EXPECT_EQ(info.intrinsics.cx, 160.0);
  EXPECT_EQ(info.intrinsics.cy, 120.0);

  // Never paced: every frame is there at once, with a timeout of 0 (a paced player, at the
  // recorded 30 fps, would time out on the frames not yet due). No wall clock: timing is for the
  // benchmarks.
  DepthFrame f;
  for (std::int64_t k = 0; k < 30; ++k) {
    ASSERT_EQ(source->next_frame(f, milliseconds(0)), FrameStatus::kFrame) << k;
    EXPECT_EQ(f.index, k);
    EXPECT_EQ(f.timestamp_us, virtual_kinect_timestamp_us(k));
    ASSERT_EQ(f.width, 320);
    ASSERT_EQ(f.depth_mm.size(), 320u * 240u);
    std::vector<std::uint16_t> valid;
    for (std::uint16_t d : f.depth_mm) {
      if (d != 0) {
        valid.push_back(d);
      }
    }
    // The head (0.16 x 0.23 x 0.23 m at 0.7 m) covers about 4,000 pixels at 320x240; its front is
    // 0.7 - 0.115 = 0.585 m away, nothing of it is beyond 0.85 m.
    EXPECT_GT(valid.size(), 3000u) << k;
    EXPECT_LT(valid.size(), 6000u) << k;
    EXPECT_GE(*std::min_element(valid.begin(), valid.end()), 560) << k;
    EXPECT_LE(*std::max_element(valid.begin(), valid.end()), 850) << k;
    std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
    EXPECT_GT(valid[valid.size() / 2], 600) << k;
    EXPECT_LT(valid[valid.size() / 2], 720) << k;
  }
  EXPECT_EQ(source->next_frame(f, milliseconds(0)), FrameStatus::kEnd);
  EXPECT_EQ(source->next_frame(f, milliseconds(0)), FrameStatus::kEnd);
}

TEST(OniRecording, SameSeedSameFramesOtherSeedOtherNoise) {
  const auto a = read_all("oni", record("seed7a.oni", head_settings(7), 6));
  const auto b = read_all("oni", record("seed7b.oni", head_settings(7), 6));
  const auto c = read_all("oni", record("seed8.oni", head_settings(8), 6));
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(b.size(), 6u);
  ASSERT_EQ(c.size(), 6u);
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].depth_mm, b[k].depth_mm) << "frame " << k;
    std::size_t valid = 0, differ = 0;
    for (std::size_t i = 0; i < a[k].depth_mm.size(); ++i) {
      valid += a[k].depth_mm[i] != 0;
      differ += a[k].depth_mm[i] != c[k].depth_mm[i];
    }
    // Noise of 1.4 mm on 1.6 mm steps: a new seed moves most head pixels.
    EXPECT_GT(differ, valid / 2) << "frame " << k;
  }
}

TEST(OniRecording, OpenNI2sOwnPlayerAgreesWithOurReader) {
  const fs::path path = record("agree.oni", head_settings(3), 8);
  const auto ours = read_all("oni", path);
  const auto theirs = read_all("openni2", path);
  ASSERT_EQ(ours.size(), 8u);
  ASSERT_EQ(theirs.size(), 8u);
  for (std::size_t k = 0; k < ours.size(); ++k) {
    EXPECT_EQ(ours[k].depth_mm, theirs[k].depth_mm) << "frame " << k;
    EXPECT_EQ(ours[k].timestamp_us, theirs[k].timestamp_us) << "frame " << k;
    EXPECT_NEAR(ours[k].intrinsics.fx, theirs[k].intrinsics.fx, 1e-9);
  }
}

TEST(OniRecording, DepthLiesOnTheGroundTruthThroughTheTruePoses) {
  VirtualKinectSettings s = head_settings(1);
  s.noise = false;
  s.degrees_per_frame = 15.0;
  const auto frames = read_all("oni", record("exact.oni", s, 3));
  ASSERT_EQ(frames.size(), 3u);
  // The ground truth as booth synth writes it: the placed mesh in the first camera frame.
  core::TriMesh gt = core::read_mesh(placed_head());
  const Eigen::Isometry3f to_ref = (world_to_camera(s) * subject_to_world(s, 0)).cast<float>();
  for (auto& p : gt.positions) {
    p = to_ref * p;
  }
  // Nearest ground-truth vertex through a 4 mm grid (the mesh's vertices are about 1 mm apart).
  const float cell = 0.004f;
  auto key = [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3i c = (p / cell).array().floor().cast<int>();
    return (static_cast<std::int64_t>(c.x()) * 73856093) ^
           (static_cast<std::int64_t>(c.y()) * 19349663) ^
           (static_cast<std::int64_t>(c.z()) * 83492791);
  };
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  for (std::uint32_t i = 0; i < gt.positions.size(); ++i) {
    grid[key(gt.positions[i])].push_back(i);
  }
  for (const DepthFrame& f : frames) {
    const Eigen::Isometry3f pose = camera_to_reference(s, f.index).cast<float>();
    std::vector<float> dist;
    for (int v = 0; v < f.height; ++v) {
      for (int u = 0; u < f.width; ++u) {
        const float z = 0.001f * static_cast<float>(f.at(u, v));
        if (z == 0.0f) {
          continue;
        }
        const Eigen::Vector3f pc((static_cast<float>(u) - 160.0f) * z / 262.5f,
                                 (static_cast<float>(v) - 120.0f) * z / 262.5f, z);
        const Eigen::Vector3f p = pose * pc;
        float best = 1.0f;
        for (int dx = -1; dx <= 1; ++dx) {
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dz = -1; dz <= 1; ++dz) {
              auto it = grid.find(
                  key(p + cell * Eigen::Vector3f(static_cast<float>(dx), static_cast<float>(dy),
                                                 static_cast<float>(dz))));
              if (it == grid.end()) {
                continue;
              }
              for (std::uint32_t i : it->second) {
                best = std::min(best, (gt.positions[i] - p).norm());
              }
            }
          }
        }
        dist.push_back(best);
      }
    }
    ASSERT_GT(dist.size(), 3000u);
    std::sort(dist.begin(), dist.end());
    // Exact depth, rounded to 1 mm, against vertices about 1 mm apart: within a millimetre or so.
    EXPECT_LT(dist[dist.size() / 2], 0.0008f) << "frame " << f.index;
    EXPECT_LT(dist[dist.size() * 95 / 100], 0.0015f) << "frame " << f.index;
  }
}

TEST(VirtualKinect, WallNoiseFollowsTheKinectModel) {
  // A wall facing the camera 0.3 m behind the axis: every pixel's true depth is exactly 1.0 m.
  VirtualKinectSettings s;
  s.width = 320;
  s.height = 240;
  s.wall_m = 0.3;
  s.seed = 11;
  const auto frames = read_all("oni", record("wall.oni", s, 4));
  ASSERT_EQ(frames.size(), 4u);
  double sum = 0.0, sum2 = 0.0;
  std::size_t n = 0, off_grid = 0;
  const double bf8 = 8.0 * kKinectBaseline * kKinectFocal640 * 1000.0;  // 1/8 px of disparity, mm
  for (const DepthFrame& f : frames) {
    for (std::uint16_t d : f.depth_mm) {
      ASSERT_NE(d, 0);  // no edges, no grazing: no dropouts
      const double e = d - 1000.0;
      sum += e;
      sum2 += e * e;
      ++n;
      // On the 1/8-pixel disparity grid, up to the 0.5 mm rounding (0.16 of a step at 1 m).
      const double eighths = bf8 / d;
      off_grid += std::abs(eighths - std::round(eighths)) > 0.2;
    }
  }
  const double mean = sum / static_cast<double>(n);
  const double sd = std::sqrt(sum2 / static_cast<double>(n) - mean * mean);
  // The model: sigma(1 m) = 1.2 + 1.9 * 0.36 = 1.884 mm, plus the quantisation step of 3.17 mm
  // and the 1 mm rounding as uniform errors: sqrt(1.884^2 + 3.17^2 / 12 + 1 / 12) = 2.11 mm.
  const double step = 1000.0 / 315.0;
  const double model = std::sqrt(1.884 * 1.884 + step * step / 12.0 + 1.0 / 12.0);
  EXPECT_NEAR(mean, 0.0, 0.15);
  EXPECT_NEAR(sd, model, 0.07 * model) << "measured " << sd << " mm, model " << model << " mm";
  EXPECT_EQ(off_grid, 0u);
}

TEST(VirtualKinect, ShouldersTurnUnderTheHead) {
  // The head (0.23 m, centred on the axis) ends 0.115 m below the optical axis: no point of it is
  // seen below image row 120 + 262.5 * 0.115 / 0.585 = 171.6 at 320x240. The shoulders (0.43 m
  // wide, 0.15 high, 0.12 deep) fill rows 163 to 219 from 0.64 m away. Every pixel from row 180
  // down is checked against the true ellipsoid through the true pose of its frame, at 30 degrees
  // a frame with the default wobble and noise: they turn with the head.
  VirtualKinectSettings s = head_settings(9);
  s.degrees_per_frame = 30.0;
  s.shoulders_m = 0.43;
  const auto with = read_all("oni", record("shoulders.oni", s, 3));
  s.shoulders_m = 0.0;
  const auto without = read_all("oni", record("no-shoulders.oni", s, 3));
  ASSERT_EQ(with.size(), 3u);
  ASSERT_EQ(without.size(), 3u);
  const Eigen::Vector3d axes(0.215, 0.075, 0.06);
  const Eigen::Vector3d centre(0.0, -0.115 - 0.075, 0.0);  // under the placed head's box
  for (std::size_t k = 0; k < with.size(); ++k) {
    const DepthFrame& f = with[k];
    const Eigen::Isometry3d to_subject =
        (world_to_camera(s) * subject_to_world(s, f.index)).inverse();
    std::vector<double> err;
    std::size_t inside = 0, dropped = 0, stray = 0;
    for (int v = 180; v < f.height; ++v) {
      for (int u = 0; u < f.width; ++u) {
        EXPECT_EQ(without[k].at(u, v), 0) << "frame " << k << " at " << u << "," << v;
        // The ray through the pixel, in the subject's frame scaled to a unit sphere; depth = t.
        const Eigen::Vector3d ray((u - 160.0) / 262.5, (v - 120.0) / 262.5, 1.0);
        const Eigen::Vector3d o = (to_subject.translation() - centre).cwiseQuotient(axes);
        const Eigen::Vector3d d = (to_subject.linear() * ray).cwiseQuotient(axes);
        const double a = d.squaredNorm(), b = o.dot(d), c = o.squaredNorm() - 1.0;
        const double disc = b * b - a * c;
        const std::uint16_t depth = f.at(u, v);
        if (disc < 0.0) {
          stray += depth != 0;
          continue;
        }
        const double t = (-b - std::sqrt(disc)) / a;
        // Away from the silhouette (where the facets and flying pixels may differ from the
        // ellipsoid): the normal within 60 degrees of the ray.
        const Eigen::Vector3d n = (o + t * d).cwiseQuotient(axes).normalized();
        const Eigen::Vector3d r = (to_subject.linear() * ray).normalized();
        if (std::abs(n.dot(r)) < 0.5) {
          continue;
        }
        ++inside;
        if (depth == 0) {
          ++dropped;
          continue;
        }
        err.push_back(std::abs(depth - 1000.0 * t));
      }
    }
    // 0.43 m (turned 60 degrees: 0.24 m) by 0.1 m of shoulder at 0.64 m below row 180: thousands
    // of pixels, nearly none dropped.
    EXPECT_GT(inside, 2000u) << "frame " << k;
    EXPECT_LT(dropped, inside / 100) << "frame " << k;
    EXPECT_EQ(stray, 0u) << "frame " << k;
    ASSERT_FALSE(err.empty());
    std::sort(err.begin(), err.end());
    // Noise sigma(0.64 m) = 1.31 mm, disparity steps of 1.3 mm, 0.3 mm facets.
    EXPECT_LT(err[err.size() / 2], 1.5) << "frame " << k;
    EXPECT_LT(err[err.size() * 99 / 100], 6.0) << "frame " << k;
  }
}

TEST(VirtualKinect, FloorDropsOutBeyond78DegreesFromItsNormal) {
  VirtualKinectSettings s;
  s.width = 320;
  s.height = 240;
  s.floor_m = 0.5;
  s.noise = false;
  const auto frames = read_all("oni", record("floor.oni", s, 1));
  ASSERT_EQ(frames.size(), 1u);
  const DepthFrame& f = frames[0];
  std::size_t checked_valid = 0, checked_dropped = 0;
  for (int v = 0; v < f.height; ++v) {
    for (int u = 0; u < f.width; ++u) {
      const Eigen::Vector3d r((u - 160.0) / 262.5, (v - 120.0) / 262.5, 1.0);
      if (r.y() <= 0.0) {
        EXPECT_EQ(f.at(u, v), 0) << u << "," << v;  // at or above the horizon: nothing
        continue;
      }
      const double z = 0.5 / r.y();  // the floor is 0.5 m below the optical axis
      const double angle = std::acos(r.y() / r.norm()) * 180.0 / std::numbers::pi;
      if (z < 0.45 || z > 3.9 || std::abs(z * r.x()) > 3.9) {
        continue;  // near the range or floor's end
      }
      if (angle > 78.5) {
        EXPECT_EQ(f.at(u, v), 0) << u << "," << v << " at " << angle << " degrees";
        ++checked_dropped;
      } else if (angle < 77.5) {
        EXPECT_NEAR(f.at(u, v), 1000.0 * z, 1.0) << u << "," << v;
        ++checked_valid;
      }
    }
  }
  EXPECT_GT(checked_valid, 10000u);
  EXPECT_GT(checked_dropped, 500u);
}

TEST(OpenNI2Source, LiveVirtualKinectStreamsInRealTime) {
  VirtualKinectSettings s = head_settings(5);  // 320x240 in the file; ask for 640x480
  const fs::path conf = temp_dir() / "live.conf";
  std::ofstream(conf) << format_virtual_kinect_config(s);
  DepthSourceOptions o;
  o.uri = std::string(kVirtualKinectUri) + ":" + conf.string();
  o.width = 640;
  o.height = 480;
  auto source = open_depth_source("openni2", o);
  const DepthSourceInfo& info = source->info();
  EXPECT_EQ(info.backend, "openni2");
  EXPECT_FALSE(info.is_recording);
  EXPECT_FALSE(info.frame_count.has_value());
  EXPECT_EQ(info.width, 640);
  EXPECT_EQ(info.height, 480);
  EXPECT_NEAR(info.intrinsics.fx, 525.0, 1e-3);
  EXPECT_NE(info.device_name.find("Virtual Kinect"), std::string::npos) << info.device_name;
  DepthFrame f;
  std::int64_t last = -1;
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(source->next_frame(f, milliseconds(3000)), FrameStatus::kFrame) << k;
    EXPECT_EQ(f.width, 640);
    EXPECT_EQ(f.index, k);
    EXPECT_GT(f.timestamp_us, last);
    last = f.timestamp_us;
    EXPECT_GT(std::count_if(f.depth_mm.begin(), f.depth_mm.end(), [](auto d) { return d != 0; }),
              12000);
  }
}

TEST(OpenNI2Source, RecordingErrorsNameTheirCause) {
  VirtualKinectSettings s = head_settings(1);
  s.mesh = temp_dir() / "no-such-mesh.ply";
  const std::string missing_mesh = error_of([&] { (void)record("x.oni", s, 2); });
  EXPECT_NE(missing_mesh.find("no-such-mesh.ply"), std::string::npos) << missing_mesh;
  s = head_settings(1);
  s.width = 100;
  EXPECT_THROW((void)record("x.oni", s, 2), VirtualKinectConfigError);
  const std::string no_file =
      error_of([&] { (void)open_depth_source("openni2", {(temp_dir() / "absent.oni").string()}); });
  EXPECT_NE(no_file.find("absent.oni"), std::string::npos) << no_file;
}

TEST(OniRecording, DamagedFilesAreErrorsThatNameThem) {
  const fs::path good = record("good.oni", head_settings(2), 5);
  const std::vector<std::uint8_t> bytes = read_bytes(good);
  const std::vector<Rec> recs = records(bytes);
  std::vector<Rec> frames;
  for (const Rec& r : recs) {
    if (r.type == 0x0A) {
      frames.push_back(r);
    }
  }
  ASSERT_EQ(frames.size(), 5u);

  auto open_error = [&](const std::string& name, const std::vector<std::uint8_t>& b) {
    const fs::path p = temp_dir() / name;
    write_bytes(p, b);
    std::string e = error_of([&] { (void)open_depth_source("oni", {p.string()}); });
    EXPECT_NE(e.find(p.string() + ": open: "), std::string::npos) << e;
    return e;
  };
  auto has = [](const std::string& e, const std::string& part) {
    return e.find(part) != std::string::npos;
  };

  const fs::path absent = temp_dir() / "absent.oni";
  const std::string e_absent = error_of([&] { (void)open_depth_source("oni", {absent.string()}); });
  EXPECT_EQ(e_absent, absent.string() + ": open: no such file");

  std::vector<std::uint8_t> garbage(4096);
  for (std::size_t i = 0; i < garbage.size(); ++i) {
    garbage[i] = static_cast<std::uint8_t>(i * 7 + 3);
  }
  EXPECT_PRED2(has, open_error("garbage.oni", garbage), "does not start with \"NI10\"");

  const std::vector<std::uint8_t> header_only(bytes.begin(), bytes.begin() + 24);
  EXPECT_PRED2(has, open_error("header.oni", header_only), "no depth stream");

  const std::vector<std::uint8_t> half(
      bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2));
  const std::string e_half = open_error("half.oni", half);
  EXPECT_PRED2(has, e_half, "truncated at byte " + std::to_string(half.size()));

  // Cut cleanly before frame 3: every record is whole, but the file says it has 5 frames.
  const std::vector<std::uint8_t> three(
      bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(frames[3].start));
  EXPECT_PRED2(has, open_error("three.oni", three), "the file says 5 frames, it holds 3");

  std::vector<std::uint8_t> bad_magic = bytes;
  bad_magic[frames[2].start] ^= 0xFF;
  EXPECT_PRED2(has, open_error("magic.oni", bad_magic),
               "no record at byte " + std::to_string(frames[2].start) +
                   " (bad record magic; 2 whole frames");

  std::vector<std::uint8_t> not_depth =
      bytes;  // the first record adds the stream: make it an image
  std::uint32_t name_len = 0;
  std::memcpy(&name_len, not_depth.data() + 24 + 28, 4);
  not_depth[24 + 28 + 4 + name_len] = 3;
  EXPECT_PRED2(has, open_error("image.oni", not_depth), "no depth stream in the recording");

  std::vector<std::uint8_t> rgb = bytes;
  rgb[property_value_offset(rgb, "oniPixelFormat")] = 200;  // ONI_PIXEL_FORMAT_RGB888
  EXPECT_PRED2(has, open_error("rgb.oni", rgb), "pixel format 200, not 1 mm depth");

  DepthSourceOptions ten{good.string()};
  ten.min_frames = 10;
  EXPECT_EQ(error_of([&] { (void)open_depth_source("oni", ten); }),
            good.string() + ": open: too few frames: 5, fewer than the 10 required");

  // A damaged payload opens (payloads are read when asked for) and fails at its frame.
  std::vector<std::uint8_t> bad_frame = bytes;
  const std::size_t payload = frames[2].start + frames[2].fields;
  std::fill_n(bad_frame.begin() + static_cast<std::ptrdiff_t>(payload), 64, 0xFF);
  const fs::path p = temp_dir() / "payload.oni";
  write_bytes(p, bad_frame);
  auto source = open_depth_source("oni", {p.string()});
  DepthFrame f;
  ASSERT_EQ(source->next_frame(f, milliseconds(0)), FrameStatus::kFrame);
  ASSERT_EQ(source->next_frame(f, milliseconds(0)), FrameStatus::kFrame);
  const std::string e_frame = error_of([&] { (void)source->next_frame(f, milliseconds(0)); });
  EXPECT_PRED2(
      has, e_frame,
      p.string() + ": frame 2 (byte " + std::to_string(payload) + "): decode: corrupt 16zT data");
  EXPECT_EQ(source->next_frame(f, milliseconds(0)), FrameStatus::kEnd);
}

// The codecs the Recorder does not write here, known answers: a Recorder-written 16zT file (whose
// frames OpenNI2sOwnPlayerAgreesWithOurReader proves against OpenNI2's player) rewritten with its
// frames uncompressed and in 16z by the encoder above, which first reproduces the Recorder's own
// 16zT payloads byte for byte. Frame 0 is replaced by a seeded frame that takes every branch of the
// 16z code (its first value 4321); the others are the head as the Recorder stored it.
TEST(OniRecording, UncompressedAnd16zFramesDecodePixelForPixel) {
  const fs::path path = record("codecs.oni", head_settings(6), 3);
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  std::vector<DepthFrame> frames = read_all("oni", path);
  ASSERT_EQ(frames.size(), 3u);
  std::size_t k = 0;
  for (const Rec& r : records(bytes)) {
    if (r.type == 0x0A) {
      const auto payload = bytes.begin() + static_cast<std::ptrdiff_t>(r.start + r.fields);
      EXPECT_TRUE(
          encode_16zt(frames[k].depth_mm) ==
          std::vector<std::uint8_t>(payload, payload + static_cast<std::ptrdiff_t>(r.payload)))
          << "frame " << k << ": the encoder does not write what the Recorder wrote";
      ++k;
    }
  }
  ASSERT_EQ(k, 3u);

  std::vector<std::uint16_t>& mixed = frames[0].depth_mm;
  std::uint64_t x = 99;
  auto next = [&](std::uint64_t n) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    return (x >> 33) % n;
  };
  int value = 4321;
  mixed[0] = static_cast<std::uint16_t>(value);
  for (std::size_t i = 1; i < mixed.size();) {
    const std::uint64_t kind = next(10);
    if (kind < 5) {  // a small step
      value += static_cast<int>(next(13)) - 6;
    } else if (kind < 7) {  // a step of 7 to 63 either way
      value += (next(2) != 0 ? 1 : -1) * static_cast<int>(7 + next(57));
    } else if (kind < 8) {  // a jump anywhere in the Kinect's range
      value = static_cast<int>(next(4001));
    } else {  // a run of 2 to 80 equal values
      for (std::uint64_t n = 1 + next(79); n > 0 && i + 1 < mixed.size(); --n) {
        mixed[i++] = static_cast<std::uint16_t>(value);
      }
    }
    value = std::clamp(value, 0, 10000);
    mixed[i++] = static_cast<std::uint16_t>(value);
  }
  std::fill(mixed.end() - 64, mixed.end(), 0);  // it ends in equal values, as frames do

  Code16zBranches used;
  std::vector<std::vector<std::uint8_t>> z, raw;
  for (const DepthFrame& f : frames) {
    z.push_back(encode_16z(f.depth_mm, used));
    raw.emplace_back(f.depth_mm.size() * 2);
    std::memcpy(raw.back().data(), f.depth_mm.data(), raw.back().size());
  }
  for (std::size_t n :
       {used.pairs, used.padded_half, used.short_runs, used.runs_of_15, used.delta_escape,
        used.delta_escape_after_half, used.full_value, used.full_value_after_half}) {
    EXPECT_GT(n, 0u);
  }
  for (const auto& [codec, payloads] : {std::pair{"NONE", raw}, std::pair{"16zP", z}}) {
    const fs::path p = temp_dir() / (std::string(codec) + ".oni");
    write_bytes(p, recode(bytes, codec, payloads));
    const auto decoded = read_all("oni", p);
    ASSERT_EQ(decoded.size(), frames.size()) << codec;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      EXPECT_TRUE(decoded[i].depth_mm == frames[i].depth_mm) << codec << " frame " << i;
      EXPECT_EQ(decoded[i].timestamp_us, frames[i].timestamp_us) << codec << " frame " << i;
    }
  }
}

// The booth's own writer (the freenect backend's recorder), read back by the booth's reader and by
// OpenNI2's OniFile player: frames of zeros, a seeded noisy frame that takes every branch of the
// 16z code, a plane with a hole, the extremes; irregular timestamps.
std::vector<DepthFrame> writer_frames(int w, int h) {
  std::vector<DepthFrame> frames(4);
  const std::int64_t stamps[4] = {0, 33333, 66667, 1000000};
  std::uint64_t x = 2026;
  auto next = [&](std::uint64_t n) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    return (x >> 33) % n;
  };
  for (std::size_t k = 0; k < frames.size(); ++k) {
    DepthFrame& f = frames[k];
    f.width = w;
    f.height = h;
    f.timestamp_us = stamps[k];
    f.depth_mm.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
  }
  int value = 800;
  for (std::uint16_t& d : frames[1].depth_mm) {
    const std::uint64_t kind = next(10);
    if (kind < 5) {
      value += static_cast<int>(next(13)) - 6;
    } else if (kind < 7) {
      value += (next(2) != 0 ? 1 : -1) * static_cast<int>(7 + next(57));
    } else if (kind < 8) {
      value = static_cast<int>(next(4001));
    } else if (kind < 9) {
      d = 0;  // a dropout
      continue;
    }
    value = std::clamp(value, 0, 10000);
    d = static_cast<std::uint16_t>(value);
  }
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const bool hole = u < w / 4 && v < h / 4;
      frames[2].depth_mm[static_cast<std::size_t>(v * w + u)] =
          hole ? 0 : static_cast<std::uint16_t>(700 + u + 2 * v);
    }
  }
  const std::uint16_t extremes[] = {0, 1, 10000, 9999, 2, 10000, 0};
  for (std::size_t i = 0; i < frames[3].depth_mm.size(); ++i) {
    frames[3].depth_mm[i] = extremes[i % std::size(extremes)];
  }
  // The end OpenNI2's encoder gets wrong (oni_writer.cpp): after a full value (an escape), seven
  // equal values (three pairs of zero deltas, counted) and one a small step away (a half byte).
  const std::uint16_t tail[] = {9000, 500, 500, 500, 500, 500, 500, 500, 497};
  std::copy(std::begin(tail), std::end(tail), frames[3].depth_mm.end() - std::ssize(tail));
  return frames;
}

TEST(OniWriter, FramesReadBackPixelForPixelWithTheirIntrinsicsAndTimestamps) {
  const int w = 160, h = 120;
  const std::vector<DepthFrame> frames = writer_frames(w, h);
  Code16zBranches used;
  (void)encode_16z(frames[1].depth_mm, used);
  for (std::size_t n :
       {used.pairs, used.padded_half, used.short_runs, used.delta_escape,
        used.delta_escape_after_half, used.full_value, used.full_value_after_half}) {
    EXPECT_GT(n, 0u) << "the noisy frame does not take every branch of the 16z code";
  }
  const fs::path path = temp_dir() / "written.oni";
  {
    oni::OniWriter writer;
    writer.open(path, w, h, 30, Intrinsics{575.8, 570.25, 79.5, 59.5}, "Test Kinect");
    for (const DepthFrame& f : frames) writer.write(f);
    EXPECT_EQ(writer.frames(), 4);
    writer.close();
    EXPECT_FALSE(writer.is_open());
  }
  const oni::Recording rec = oni::scan(path);
  EXPECT_TRUE(rec.finalised);
  EXPECT_EQ(rec.version, "1.0.1.0");
  EXPECT_EQ(rec.codec_name, "16zT");
  EXPECT_EQ(rec.node_name, "Depth");
  EXPECT_EQ(rec.end_offset, fs::file_size(path)) << "nothing after the END record";
  ASSERT_EQ(rec.frames.size(), 4u);
  for (std::uint32_t k = 0; k < 4; ++k) EXPECT_EQ(rec.frames[k].frame_id, k + 1);

  auto source = open_depth_source("oni", {path.string()});
  const DepthSourceInfo& info = source->info();
  EXPECT_EQ(info.width, w);
  EXPECT_EQ(info.height, h);
  EXPECT_EQ(info.fps, 30);
  EXPECT_EQ(info.frame_count, 4);
  EXPECT_EQ(info.device_name, "Test Kinect");
  // The field of view is stored as doubles: fx, fy come back to rounding; the principal point, in
  // the booth's own property, exactly.
  EXPECT_NEAR(info.intrinsics.fx, 575.8, 1e-9);
  EXPECT_NEAR(info.intrinsics.fy, 570.25, 1e-9);
  EXPECT_EQ(info.intrinsics.cx, 79.5);
  EXPECT_EQ(info.intrinsics.cy, 59.5);
  const auto ours = read_all("oni", path);
  ASSERT_EQ(ours.size(), frames.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_TRUE(ours[k].depth_mm == frames[k].depth_mm) << "frame " << k;
    EXPECT_EQ(ours[k].timestamp_us, frames[k].timestamp_us) << "frame " << k;
  }

  // The records, as the Recorder writes them: NODE_ADDED, the properties, STATE_READY,
  // DATA_BEGIN, the frames, NODE_REMOVED, the seek table (an empty entry, then each frame's
  // timestamp and record position), END.
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const std::vector<Rec> recs = records(bytes);
  ASSERT_GE(recs.size(), 8u);
  EXPECT_EQ(recs.front().type, 0x0Du);
  std::vector<std::size_t> tail;
  std::vector<std::size_t> frame_starts;
  for (const Rec& r : recs) {
    if (r.type >= 7) tail.push_back(r.type);
    if (r.type == 0x0A) frame_starts.push_back(r.start);
  }
  EXPECT_EQ(tail, (std::vector<std::size_t>{0x0D, 9, 8, 0x0A, 0x0A, 0x0A, 0x0A, 7, 0x0E, 0x0B}));
  const Rec& seek = recs[recs.size() - 2];
  ASSERT_EQ(seek.type, 0x0Eu);
  ASSERT_EQ(seek.payload, 5u * 20u);
  for (std::size_t k = 0; k < 4; ++k) {
    std::uint64_t ts = 0, pos = 0;
    std::memcpy(&ts, bytes.data() + seek.start + seek.fields + 20 * (k + 1), 8);
    std::memcpy(&pos, bytes.data() + seek.start + seek.fields + 20 * (k + 1) + 12, 8);
    EXPECT_EQ(ts, static_cast<std::uint64_t>(frames[k].timestamp_us)) << k;
    EXPECT_EQ(pos, frame_starts[k]) << k;
  }

  // OpenNI2's own player reads the same frames (it needs xnCropping, oni_reader.cpp point 2).
  const auto theirs = read_all("openni2", path);
  ASSERT_EQ(theirs.size(), frames.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_TRUE(theirs[k].depth_mm == frames[k].depth_mm) << "frame " << k;
    EXPECT_EQ(theirs[k].timestamp_us, frames[k].timestamp_us) << "frame " << k;
    EXPECT_NEAR(theirs[k].intrinsics.fx, 575.8, 1e-3);
    EXPECT_EQ(theirs[k].intrinsics.cx, 80.0);  // OpenNI2 knows only the field of view
  }
}

TEST(OniWriter, FailedWritesAreErrorsThatNameTheFile) {
  const int w = 64, h = 48;
  const std::vector<DepthFrame> frames = writer_frames(w, h);
  const Intrinsics k{57.58, 57.58, 31.5, 23.5};
  oni::OniWriter writer;
  const fs::path nowhere = temp_dir() / "no-such-dir" / "x.oni";
  EXPECT_EQ(error_of([&] { writer.open(nowhere, w, h, 30, k); }),
            nowhere.string() + ": open: " + std::strerror(ENOENT));
  EXPECT_FALSE(writer.is_open());
  // /dev/full opens and refuses every write: the file header is the first.
  EXPECT_EQ(error_of([&] { writer.open("/dev/full", w, h, 30, k); }),
            std::string("/dev/full: write: ") + std::strerror(ENOSPC));
  EXPECT_FALSE(writer.is_open());
  EXPECT_THROW(writer.open(temp_dir() / "bad.oni", 0, h, 30, k), std::invalid_argument);
  EXPECT_THROW(writer.open(temp_dir() / "bad.oni", w, h, 30, {57.58, 57.58, -1.0, 23.5}),
               std::invalid_argument);

  // A disk that fills in the middle of a capture: the file size limit (SIGXFSZ ignored, so the
  // write fails with EFBIG) cuts the third frame.
  const fs::path p = temp_dir() / "full.oni";
  writer.open(p, w, h, 30, k);
  DepthFrame wrong = frames[0];
  wrong.width = 32;
  EXPECT_THROW(writer.write(wrong), std::invalid_argument);
  writer.write(frames[0]);
  writer.write(frames[1]);
  const auto size = static_cast<rlim_t>(fs::file_size(p));
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* const old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = size + 100;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const std::string e = error_of([&] { writer.write(frames[2]); });
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(e, p.string() + ": write: " + std::strerror(EFBIG));
  EXPECT_FALSE(writer.is_open()) << "a failed write closes the writer";
  EXPECT_THROW(writer.write(frames[3]), std::logic_error);
  EXPECT_NO_THROW(writer.close());
  // What was written before the failure is still whole frames, as the reader reports them.
  const std::string cut = error_of([&] { (void)oni::scan(p); });
  EXPECT_NE(cut.find(p.string() + ": open: truncated at byte"), std::string::npos) << cut;
  EXPECT_NE(cut.find("2 whole frames before it"), std::string::npos) << cut;
}

// Every damage, not only the hand-picked ones above: an empty file, the file cut at 64 places
// spread over it, and 64 copies each with 16 bytes flipped (seeded) anywhere. Each either fails
// to open with a DepthSourceError naming the file, or opens and then gives whole 640x480 frames
// until kEnd or a DepthSourceError: never another exception, never a crash.
TEST(OniRecording, AnyTruncationOrCorruptionIsAnErrorOrWholeFrames) {
  const fs::path good = record("sweep.oni", head_settings(3), 4);
  const std::vector<std::uint8_t> bytes = read_bytes(good);
  const fs::path p = temp_dir() / "damaged.oni";
  int opened = 0, refused = 0, failed_later = 0;
  auto play = [&](const std::vector<std::uint8_t>& b) {
    write_bytes(p, b);
    std::unique_ptr<DepthSource> src;
    try {
      src = open_depth_source("oni", {p.string()});
    } catch (const DepthSourceError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(p.string() + ": ", 0), 0u) << e.what();
      ++refused;
      return;
    }
    ++opened;
    DepthFrame f;
    try {
      for (int k = 0; k < 10; ++k) {
        if (src->next_frame(f, milliseconds(0)) != FrameStatus::kFrame) return;
        ASSERT_EQ(f.depth_mm.size(), static_cast<std::size_t>(f.width * f.height));
      }
    } catch (const DepthSourceError&) {
      ++failed_later;
    }
  };
  play({});
  EXPECT_EQ(refused, 1) << "an empty file opened";
  for (int i = 1; i <= 64; ++i) {
    const auto cut = static_cast<std::ptrdiff_t>(bytes.size() * static_cast<std::size_t>(i) / 65);
    play(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + cut));
  }
  std::uint64_t x = 12345;
  for (int i = 0; i < 64; ++i) {
    std::vector<std::uint8_t> b = bytes;
    for (int j = 0; j < 16; ++j) {
      x = x * 6364136223846793005ull + 1442695040888963407ull;
      b[(x >> 17) % b.size()] ^= static_cast<std::uint8_t>(1u + ((x >> 7) % 255u));
    }
    play(b);
  }
  std::printf("damaged copies: %d refused at open, %d opened (%d of them failed at a frame)\n",
              refused, opened, failed_later);
  EXPECT_EQ(refused + opened, 129);
}

}  // namespace
}  // namespace booth::device

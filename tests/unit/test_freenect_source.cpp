// SPDX-License-Identifier: Apache-2.0
// The "freenect" depth source played through libfreenect's replay library fakenect, with
// recordings the tests write in fakenect's own format (fakenect/record.c and fakenect.c in
// OpenKinect/libfreenect): a folder with INDEX.txt, one file name a line, "d-TIME-STAMP.pgm" for
// depth ("P5 640 480 65535\n" + 640 x 480 native uint16 11-bit raw disparities) and
// "a-TIME-STAMP.dump" for the accelerometer (the bytes of freenect_raw_tilt_state: int16 x, y, z,
// int8 tilt angle, one pad byte, int32 tilt status: 12 bytes), "r-TIME-STAMP.ppm" for colour
// ("P6 640 480 255\n" + 640 x 480 RGB888), TIME in seconds; and beside them device.json, the
// device's registration as newer libfreenect's record saves it.
//
// ctest runs this program with LD_LIBRARY_PATH=<libdir>/fakenect (tests/CMakeLists.txt), so the
// dynamic loader takes fakenect's libfreenect.so.0.5 for the real one; run by hand without it,
// the tests skip (and say why). fakenect keeps its index open in static state across
// freenect_shutdown, so only one test here plays a recording through to its end per process
// (ctest runs each test in a process of its own); the others fail before fakenect is started.
// Run by hand, run one test at a time (--gtest_filter). FreenectCapture runs boothd's capture step
// (firmware/src/daemon/pipeline.hpp) on the backend.

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "booth/config/booth_config.hpp"
#include "booth/device/depth_source.hpp"
#include "daemon/pipeline.hpp"
#include "oni_reader.hpp"

namespace booth {
namespace {

namespace fs = std::filesystem;
using device::DepthFrame;
using device::DepthSourceError;
using device::DepthSourceOptions;
using device::FrameStatus;

constexpr int kW = 640;
constexpr int kH = 480;

bool fakenect_loaded() {
  std::ifstream maps("/proc/self/maps");
  const std::string all{std::istreambuf_iterator<char>(maps), std::istreambuf_iterator<char>()};
  return all.find("/fakenect/libfreenect.so") != std::string::npos;
}

#define REQUIRE_FAKENECT()                                                                 \
  if (!fakenect_loaded())                                                                  \
  GTEST_SKIP() << "fakenect is not the loaded libfreenect: run through ctest, which sets " \
                  "LD_LIBRARY_PATH to libfreenect's fakenect/ folder"

// The inverse of the backend's raw-to-millimetre conversion (Magnenat's fit): the raw 11-bit
// disparity a Kinect gives for z millimetres.
std::uint16_t mm_to_raw(double mm) {
  return static_cast<std::uint16_t>(std::lround((std::atan(mm / 123.6) - 1.1863) * 2842.5));
}
double raw_to_mm(std::uint16_t raw) {
  return 123.6 * std::tan(raw / 2842.5 + 1.1863);
}

// The scene of frame k: a plane 800 mm away tilted along x, a bump in the middle, 20 mm nearer
// per frame, a hole (no measurement) in the top-left corner.
double scene_mm(int u, int v, int k) {
  if (u < 40 && v < 30) return 0.0;
  const double du = (u - 320) / 100.0, dv = (v - 240) / 100.0;
  return 800.0 + 0.25 * (u - 320) - 150.0 * std::exp(-(du * du + dv * dv)) - 20.0 * k;
}

struct Recording {
  fs::path dir;
  std::ofstream index;

  explicit Recording(const std::string& name)
      // The process id in the name: two build trees' tests on one machine never share a folder.
      : dir(fs::path(testing::TempDir()) /
            ("fakenect-" + name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    index.open(dir / "INDEX.txt");
  }
  ~Recording() {
    index.close();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

  std::string file(char type, int k, const char* ext) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%c-%f-%u.%s", type, 1000.0 + k / 30.0,
                  static_cast<unsigned>(1000 + 2000000 * k), ext);
    index << buf << "\n";
    index.flush();
    return buf;
  }

  // Frame k (its time in the recording) showing the scene of frame `scene` (-1: k).
  void depth(int k, std::size_t keep_bytes = SIZE_MAX, int scene = -1) {
    std::string bytes = "P5 640 480 65535\n";
    std::vector<std::uint16_t> raw(static_cast<std::size_t>(kW * kH));
    for (int v = 0; v < kH; ++v) {
      for (int u = 0; u < kW; ++u) {
        const double z = scene_mm(u, v, scene < 0 ? k : scene);
        raw[static_cast<std::size_t>(v * kW + u)] = z > 0.0 ? mm_to_raw(z) : 2047;
      }
    }
    bytes.append(reinterpret_cast<const char*>(raw.data()), raw.size() * 2);
    std::ofstream(dir / file('d', k, "pgm"), std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(std::min(keep_bytes, bytes.size())));
  }

  // Colour frame k: a pattern that changes with k (pixel (u, v) is rgb_at(u, v, k)).
  void rgb(int k, std::size_t keep_bytes = SIZE_MAX) {
    std::string bytes = "P6 640 480 255\n";
    for (int v = 0; v < kH; ++v) {
      for (int u = 0; u < kW; ++u) {
        const std::array<std::uint8_t, 3> c = rgb_at(u, v, k);
        bytes.append(reinterpret_cast<const char*>(c.data()), 3);
      }
    }
    std::ofstream(dir / file('r', k, "ppm"), std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(std::min(keep_bytes, bytes.size())));
  }

  static std::array<std::uint8_t, 3> rgb_at(int u, int v, int k) {
    return {static_cast<std::uint8_t>(u / 4 + 10 * k), static_cast<std::uint8_t>(v / 2),
            static_cast<std::uint8_t>(200 - (u + v) / 8)};
  }

  // The registration data of one Kinect (zero plane: IR-to-RGB 2.4 cm, reference distance 120 mm,
  // pixel 0.1042 mm), in device.json's layout.
  void device_json(double baseline_cm = 2.4) {
    std::ofstream(dir / "device.json")
        << R"({"reg_info": {"ax": 0, "pad_info": {"start_lines": 0, "end_lines": 0,
             "cropping_lines": 0}, "zero_plane_info": {"dcmos_emitter_distance": 7.5,
             "dcmos_rcmos_distance": )"
        << baseline_cm << R"(, "reference_distance": 120.0, "reference_pixel_size": 0.1042}},
             "const_shift": 200})";
  }

  void accel(int k, std::int16_t x, std::int16_t y, std::int16_t z) {
    std::array<char, 12> b{};
    std::memcpy(&b[0], &x, 2);
    std::memcpy(&b[2], &y, 2);
    std::memcpy(&b[4], &z, 2);
    std::ofstream(dir / file('a', k, "dump"), std::ios::binary).write(b.data(), 12);
  }
};

std::string open_error(const fs::path& dir, std::int64_t min_frames = 1) {
  ::setenv("FAKENECT_PATH", dir.c_str(), 1);
  DepthSourceOptions o;
  o.min_frames = min_frames;
  try {
    (void)device::open_depth_source("freenect", o);
  } catch (const DepthSourceError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FreenectSource, PlaysAFakenectRecordingFrameByFrameInMillimetres) {
  REQUIRE_FAKENECT();
  Recording rec("play");
  // The Kinect pitched 20 degrees down: gravity (+y when level, see freenect_source.cpp) turns
  // toward +z... the reading is (0, 819 cos 20, 819 sin 20) counts (819 per g).
  const double pitch = 20.0 * 3.14159265358979 / 180.0;
  const auto ay = static_cast<std::int16_t>(std::lround(819 * std::cos(pitch)));
  const auto az = static_cast<std::int16_t>(std::lround(819 * std::sin(pitch)));
  constexpr int kFrames = 4;
  for (int k = 0; k < kFrames; ++k) {
    rec.accel(k, 0, ay, az);
    rec.depth(k);
  }
  ::setenv("FAKENECT_PATH", rec.dir.c_str(), 1);
  const auto src = device::open_depth_source("freenect", {});
  const device::DepthSourceInfo& info = src->info();
  EXPECT_EQ(info.backend, "freenect");
  EXPECT_EQ(info.uri, rec.dir.string());
  EXPECT_TRUE(info.is_recording);
  ASSERT_TRUE(info.frame_count.has_value());
  EXPECT_EQ(*info.frame_count, kFrames);
  EXPECT_EQ(info.width, kW);
  EXPECT_EQ(info.height, kH);
  EXPECT_EQ(info.fps, 30);
  // fakenect has no registered mode: 11-bit depth in the IR camera's image, f = 575.8 px.
  EXPECT_DOUBLE_EQ(info.intrinsics.fx, 575.8);
  EXPECT_DOUBLE_EQ(info.intrinsics.cx, 319.5);

  DepthFrame f;
  std::int64_t last_stamp = -1;
  for (int k = 0; k < kFrames; ++k) {
    ASSERT_EQ(src->next_frame(f, std::chrono::milliseconds(2000)), FrameStatus::kFrame) << k;
    EXPECT_EQ(f.index, k);
    ASSERT_EQ(f.width, kW);
    ASSERT_EQ(f.height, kH);
    ASSERT_EQ(f.depth_mm.size(), static_cast<std::size_t>(kW * kH));
    EXPECT_GT(f.timestamp_us, last_stamp);
    last_stamp = f.timestamp_us;
    EXPECT_EQ(f.at(10, 10), 0) << "the hole is no measurement";
    // Every pixel is within the raw step there (1.2-1.9 mm at 0.6-0.9 m) plus the mm rounding.
    double worst = 0.0;
    for (int v = 0; v < kH; v += 7) {
      for (int u = 0; u < kW; u += 7) {
        const double z = scene_mm(u, v, k);
        if (z <= 0.0) continue;
        const std::uint16_t raw = mm_to_raw(z);
        const double step = raw_to_mm(static_cast<std::uint16_t>(raw + 1)) - raw_to_mm(raw);
        const double err = std::abs(f.at(u, v) - z);
        worst = std::max(worst, err / (0.5 * step + 0.5));
      }
    }
    EXPECT_LE(worst, 1.0) << "frame " << k;
    // A sample value, worked by hand: frame k, pixel (320, 240): 800 - 150 - 20k mm.
    EXPECT_NEAR(f.at(320, 240), 650.0 - 20.0 * k, 1.5);
  }
  ASSERT_TRUE(info.up.has_value());
  const std::array<double, 3> up = *info.up;
  EXPECT_NEAR(up[0], 0.0, 1e-3);
  EXPECT_NEAR(up[1], -std::cos(pitch), 2e-3);
  EXPECT_NEAR(up[2], -std::sin(pitch), 2e-3);
  EXPECT_EQ(src->next_frame(f, std::chrono::milliseconds(100)), FrameStatus::kEnd);
  EXPECT_EQ(src->next_frame(f, std::chrono::milliseconds(100)), FrameStatus::kEnd);
}

TEST(FreenectSource, BadRecordingsAreErrorsNotExits) {
  REQUIRE_FAKENECT();
  {
    Recording rec("no-index");
    rec.index.close();
    fs::remove(rec.dir / "INDEX.txt");
    EXPECT_EQ(open_error(rec.dir),
              rec.dir.string() + ": open: no INDEX.txt (not a fakenect recording)");
  }
  {
    Recording rec("missing-file");
    rec.depth(0);
    rec.index << "d-1000.100000-77.pgm\n";
    rec.index.flush();
    const std::string msg = open_error(rec.dir);
    EXPECT_NE(msg.find("INDEX.txt:2: d-1000.100000-77.pgm: missing"), std::string::npos) << msg;
  }
  {
    Recording rec("truncated");
    rec.depth(0);
    rec.depth(1, 1000);
    const std::string msg = open_error(rec.dir);
    EXPECT_NE(msg.find("INDEX.txt:2: "), std::string::npos) << msg;
    EXPECT_NE(msg.find(": truncated: 1000 bytes of 614417"), std::string::npos) << msg;
  }
  {
    Recording rec("not-depth");
    const std::string name = rec.file('d', 0, "pgm");
    std::ofstream(rec.dir / name) << "P6 640 480 255\n" << std::string(640 * 480 * 3, 'x');
    const std::string msg = open_error(rec.dir);
    EXPECT_NE(msg.find("not a 640x480 16-bit PGM depth image (header \"P6 640 480 255\")"),
              std::string::npos)
        << msg;
  }
  {
    Recording rec("garbage-line");
    rec.index << "hello.txt\n";
    rec.index.flush();
    const std::string msg = open_error(rec.dir);
    EXPECT_NE(msg.find("INDEX.txt:1: \"hello.txt\": not a fakenect file name"), std::string::npos)
        << msg;
  }
  {
    Recording rec("too-short");
    rec.accel(0, 0, 819, 0);
    rec.depth(0);
    rec.depth(1);
    EXPECT_EQ(open_error(rec.dir, 3),
              rec.dir.string() + ": open: 2 depth frames, fewer than the 3 required");
  }
  {
    Recording rec("wrong-size");
    ::setenv("FAKENECT_PATH", rec.dir.c_str(), 1);
    rec.depth(0);
    DepthSourceOptions o;
    o.width = 320;
    o.height = 240;
    try {
      (void)device::open_depth_source("freenect", o);
      ADD_FAILURE() << "320x240 opened";
    } catch (const DepthSourceError& e) {
      EXPECT_EQ(std::string(e.what()),
                rec.dir.string() + ": open: 320x240: the Kinect's depth is 640x480 only");
    }
  }
}

// With a record_path the backend writes what it delivers into a .oni file (the booth's own writer:
// libfreenect has no recorder), which the "oni" backend reads back frame for frame: the pixels,
// the timestamps, the device and the intrinsics (fx from the field of view, cx and cy from the
// booth writer's own property).
TEST(FreenectSource, RecordsEveryFrameItDeliversIntoAnOniFile) {
  REQUIRE_FAKENECT();
  Recording rec("record");
  constexpr int kFrames = 4;
  for (int k = 0; k < kFrames; ++k) {
    rec.accel(k, 0, 819, 0);
    rec.depth(k);
  }
  const fs::path oni = rec.dir / "kinect.oni";
  ::setenv("FAKENECT_PATH", rec.dir.c_str(), 1);
  DepthSourceOptions o;
  o.record_path = oni.string();
  auto src = device::open_depth_source("freenect", o);
  std::vector<DepthFrame> delivered;
  DepthFrame f;
  for (int guard = 0; guard < 100; ++guard) {
    const FrameStatus st = src->next_frame(f, std::chrono::milliseconds(2000));
    if (st == FrameStatus::kEnd) break;
    ASSERT_EQ(st, FrameStatus::kFrame);
    delivered.push_back(f);
  }
  ASSERT_EQ(delivered.size(), static_cast<std::size_t>(kFrames));
  const std::string device_name = src->info().device_name;
  src.reset();  // finishes the recording

  auto replay = device::open_depth_source("oni", DepthSourceOptions{oni.string()});
  const device::DepthSourceInfo& info = replay->info();
  EXPECT_EQ(info.frame_count, kFrames);
  EXPECT_EQ(info.width, kW);
  EXPECT_EQ(info.height, kH);
  EXPECT_EQ(info.fps, 30);
  EXPECT_EQ(info.device_name, device_name);
  EXPECT_NEAR(info.intrinsics.fx, 575.8, 1e-9);
  EXPECT_NEAR(info.intrinsics.fy, 575.8, 1e-9);
  EXPECT_EQ(info.intrinsics.cx, 319.5);
  EXPECT_EQ(info.intrinsics.cy, 239.5);
  for (int k = 0; k < kFrames; ++k) {
    ASSERT_EQ(replay->next_frame(f, std::chrono::milliseconds(0)), FrameStatus::kFrame) << k;
    EXPECT_EQ(f.index, k);
    EXPECT_TRUE(f.depth_mm == delivered[static_cast<std::size_t>(k)].depth_mm) << "frame " << k;
    EXPECT_EQ(f.timestamp_us, delivered[static_cast<std::size_t>(k)].timestamp_us) << k;
    EXPECT_NEAR(f.at(320, 240), 650.0 - 20.0 * k, 1.5);
    EXPECT_EQ(f.at(10, 10), 0);
  }
  EXPECT_EQ(replay->next_frame(f, std::chrono::milliseconds(0)), FrameStatus::kEnd);
}

// A fakenect recording with RGB frames and the device's registration: each depth frame comes with
// its colour frame, the colour camera sits where device.json says, and the booth's recording of
// the capture keeps the colour (JPEG) beside depth, read back paired.
TEST(FreenectSource, PlaysAndRecordsTheKinectsColourRegisteredFromTheDevicesData) {
  REQUIRE_FAKENECT();
  Recording rec("colour");
  constexpr int kFrames = 4;
  for (int k = 0; k < kFrames; ++k) {
    rec.depth(k);
    rec.rgb(k);
  }
  rec.device_json(2.4);
  const fs::path oni = rec.dir / "kinect-colour.oni";
  ::setenv("FAKENECT_PATH", rec.dir.c_str(), 1);
  DepthSourceOptions o;
  o.record_path = oni.string();
  auto src = device::open_depth_source("freenect", o);
  const device::DepthSourceInfo info = src->info();  // a copy: the source goes before the replay
  ASSERT_TRUE(info.colour.has_value());
  EXPECT_EQ(info.colour->width, kW);
  EXPECT_DOUBLE_EQ(info.colour->translation[0], 0.024);           // device.json's 2.4 cm
  EXPECT_NEAR(info.intrinsics.fx, 120.0 / (2.0 * 0.1042), 1e-9);  // the zero plane's focal
  DepthFrame f;
  for (int k = 0; k < kFrames; ++k) {
    ASSERT_EQ(src->next_frame(f, std::chrono::milliseconds(2000)), FrameStatus::kFrame) << k;
    ASSERT_EQ(f.colour_status, device::ColourStatus::kPaired) << "frame " << k;
    EXPECT_EQ(f.colour.index, k);
    ASSERT_EQ(f.colour.rgb.size(), static_cast<std::size_t>(kW * kH * 3));
    for (const auto& [u, v] : {std::pair{0, 0}, std::pair{321, 17}, std::pair{639, 479}}) {
      const std::size_t at = 3 * (static_cast<std::size_t>(v) * kW + static_cast<std::size_t>(u));
      const std::array<std::uint8_t, 3> want = Recording::rgb_at(u, v, k);
      EXPECT_EQ(f.colour.rgb[at], want[0]) << k << " " << u << "," << v;
      EXPECT_EQ(f.colour.rgb[at + 1], want[1]);
      EXPECT_EQ(f.colour.rgb[at + 2], want[2]);
    }
  }
  EXPECT_EQ(src->next_frame(f, std::chrono::milliseconds(200)), FrameStatus::kEnd);
  src.reset();  // finishes the recording

  // The device's registration data went into the recording as they came.
  {
    std::ifstream in(rec.dir / "device.json");
    const std::string json{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    EXPECT_EQ(device::oni::scan(oni).device_registration, json);
  }
  auto replay = device::open_depth_source("oni", DepthSourceOptions{oni.string()});
  ASSERT_TRUE(replay->info().colour.has_value());
  EXPECT_DOUBLE_EQ(replay->info().colour->translation[0], 0.024);
  EXPECT_NEAR(replay->info().colour->intrinsics.fx, info.colour->intrinsics.fx, 1e-9);
  for (int k = 0; k < kFrames; ++k) {
    ASSERT_EQ(replay->next_frame(f, std::chrono::milliseconds(0)), FrameStatus::kFrame) << k;
    ASSERT_EQ(f.colour_status, device::ColourStatus::kPaired) << "frame " << k;
    EXPECT_EQ(f.colour.index, k);
    const std::size_t at = 3 * (200 * kW + 300);
    const std::array<std::uint8_t, 3> want = Recording::rgb_at(300, 200, k);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(f.colour.rgb[at + c], want[c], 6) << k;  // JPEG
  }
}

TEST(FreenectSource, BadColourInARecordingIsAnErrorThatNamesTheFile) {
  REQUIRE_FAKENECT();
  {
    Recording rec("rgb-short");
    rec.depth(0);
    rec.rgb(0, 5000);
    const std::string msg = open_error(rec.dir);
    EXPECT_NE(msg.find("INDEX.txt:2: r-"), std::string::npos) << msg;
    EXPECT_NE(msg.find(": truncated: 5000 bytes of"), std::string::npos) << msg;
  }
  {
    Recording rec("rgb-baseline");
    rec.depth(0);
    rec.rgb(0);
    rec.device_json(40.0);
    const std::string msg = open_error(rec.dir);
    EXPECT_NE(msg.find("device.json: dcmos_rcmos_distance 40"), std::string::npos) << msg;
  }
  {
    Recording rec("rgb-json");
    rec.depth(0);
    rec.rgb(0);
    std::ofstream(rec.dir / "device.json") << "{\"reg_info\": 3}";
    const std::string msg = open_error(rec.dir);
    EXPECT_NE(msg.find("device.json: not the device's registration"), std::string::npos) << msg;
  }
}

TEST(FreenectSource, ARecordPathThatCannotBeWrittenIsAnOpenError) {
  REQUIRE_FAKENECT();
  Recording rec("record-nowhere");
  rec.depth(0);
  ::setenv("FAKENECT_PATH", rec.dir.c_str(), 1);
  DepthSourceOptions o;
  o.record_path = (rec.dir / "no-such-dir" / "capture.oni").string();
  try {
    (void)device::open_depth_source("freenect", o);
    ADD_FAILURE() << "opened";
  } catch (const DepthSourceError& e) {
    EXPECT_EQ(std::string(e.what()), o.record_path + ": open: " + std::strerror(ENOENT));
  }
}

// boothd's capture step with camera.backend = "freenect" (issue: it ended with "fsync: No such
// file" because nothing wrote the capture): 30 frames (1 s at 30 fps) from a 40-frame fakenect
// recording end as the job's capture.oni, the frames the camera gave, and no partial file.
TEST(FreenectCapture, BoothdCapturesFromAKinectIntoTheJob) {
  REQUIRE_FAKENECT();
  Recording rec("capture");
  for (int k = 0; k < 40; ++k) {
    rec.accel(k, 0, 819, 0);
    rec.depth(k, SIZE_MAX, k % 8);
  }
  ::setenv("FAKENECT_PATH", rec.dir.c_str(), 1);
  config::BoothConfig cfg;
  cfg.camera.backend = "freenect";
  cfg.camera.capture_seconds = 1.0;
  const fs::path job = rec.dir / "job";
  fs::create_directories(job);
  const fs::path out = job / "capture.oni";
  std::atomic<bool> cancel{false};
  const firmware::CaptureResult r =
      firmware::capture(cfg, {}, out, cancel, [](std::string_view, double) {});
  EXPECT_EQ(r.frames, 30);
  EXPECT_TRUE(r.up.has_value());
  ASSERT_TRUE(fs::exists(out));
  EXPECT_FALSE(fs::exists(job / "capture.partial.oni"));
  auto replay = device::open_depth_source("oni", DepthSourceOptions{out.string()});
  EXPECT_EQ(replay->info().frame_count, 30);
  DepthFrame f;
  std::int64_t last = -1;
  for (int k = 0; k < 30; ++k) {
    ASSERT_EQ(replay->next_frame(f, std::chrono::milliseconds(0)), FrameStatus::kFrame) << k;
    EXPECT_NEAR(f.at(320, 240), 650.0 - 20.0 * (k % 8), 1.5) << k;
    EXPECT_GT(f.timestamp_us, last);
    last = f.timestamp_us;
  }
  EXPECT_EQ(replay->next_frame(f, std::chrono::milliseconds(0)), FrameStatus::kEnd);
}

}  // namespace
}  // namespace booth

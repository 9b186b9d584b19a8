// SPDX-License-Identifier: Apache-2.0
// The colour camera end to end (issue 17, capture): the virtual Kinect's colour camera recorded by
// OpenNI2's own Recorder beside depth (JPEG), and by the booth's own writer (the freenect
// backend's recorder), read back by the booth's .oni reader and OpenNI2's player, paired with
// depth by timestamp, and registered: a painted head's vertices, seen in a depth frame and carried
// into the colour camera by the recording's calibration, land on their own colour.

#include <OpenNI.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <span>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/jpeg.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/paint.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/texture.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "oni_reader.hpp"
#include "oni_writer.hpp"
#include "test_support.hpp"

namespace booth::device {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

const fs::path& temp_dir() {
  static const test::ScratchDir dir("booth-colour-");
  return dir.path;
}

// The bundled head painted (light palette) and placed on the turntable as booth synth places it.
struct PaintedHead {
  core::TriMesh mesh;  // W at turn 0
  core::VertexColours colours;
  std::vector<core::PaintRegion> regions;
  fs::path path;
};

const PaintedHead& painted_head() {
  static const PaintedHead head = [] {
    PaintedHead h;
    core::TriMesh mesh = core::read_mesh(test::data_path("igea-head.ply"));
    core::HeadFrameParams params;
    params.up_hint = core::Vec3d::UnitY();
    params.viewpoint = core::Vec3d(0.0, 0.0, 10.0);
    const core::HeadFrame frame = core::head_frame(mesh, params).frame;
    core::PaintedHead painted = core::paint_head(mesh, frame, core::head_palette("light"));
    h.colours = std::move(painted.colours);
    h.regions = std::move(painted.regions);
    h.mesh = place_on_turntable(std::move(mesh), {}, 0.23);
    h.path = temp_dir() / "painted-placed.ply";
    core::write_coloured_mesh(h.path, h.mesh, h.colours);
    return h;
  }();
  return head;
}

VirtualKinectSettings colour_settings() {
  VirtualKinectSettings s;
  s.mesh = painted_head().path;
  s.width = 320;
  s.height = 240;
  s.degrees_per_frame = 6.0;
  s.colour = true;
  return s;
}

std::vector<DepthFrame> read_all(const fs::path& path) {
  auto source = open_depth_source("oni", DepthSourceOptions{path.string()});
  std::vector<DepthFrame> frames;
  DepthFrame f;
  while (source->next_frame(f, milliseconds(0)) == FrameStatus::kFrame) {
    frames.push_back(f);
  }
  return frames;
}

TEST(ColourCapture, TheRecorderKeepsAColourStreamBesideDepthPairedByTime) {
  const VirtualKinectSettings s = colour_settings();
  const fs::path path = temp_dir() / "paired.oni";
  const RecordingReport r = record_virtual_kinect(s, path, 6);
  EXPECT_EQ(r.colour_frames, 6);
  const oni::Recording rec = oni::scan(path);
  ASSERT_TRUE(rec.colour.has_value());
  EXPECT_EQ(rec.colour->codec_name, "JPEG");
  EXPECT_EQ(rec.colour->camera.width, 320);
  EXPECT_NEAR(rec.colour->camera.intrinsics.fx, 260.0, 1e-3);  // 520 at 640x480, from the FOV
  EXPECT_DOUBLE_EQ(rec.colour->camera.translation[0], 0.025);

  const auto source = open_depth_source("oni", DepthSourceOptions{path.string()});
  ASSERT_TRUE(source->info().colour.has_value());
  const std::vector<DepthFrame> frames = read_all(path);
  ASSERT_EQ(frames.size(), 6u);
  for (const DepthFrame& f : frames) {
    EXPECT_EQ(f.colour_status, ColourStatus::kPaired) << "frame " << f.index;
    EXPECT_EQ(f.colour.index, f.index);
    // OpenNI2's Recorder starts every stream's timestamps at 0: the 8 ms the colour exposure
    // comes after depth (colour_offset_ms) is in the images, not in the file.
    EXPECT_EQ(f.colour.timestamp_us, f.timestamp_us);
    EXPECT_EQ(f.colour.rgb.size(), 320u * 240u * 3u);
  }
}

// The median dE76 between the true colours of the mesh's vertices (`mesh` as placed, W at turn 0)
// that depth frame f sees (within 4 mm of its depth map) and the colour image where `to_colour`
// carries them, over the vertices `use` marks.
double median_seen_error(const VirtualKinectSettings& s, const DepthFrame& f,
                         const ColourCamera& cam, const Eigen::Isometry3d& to_colour,
                         const core::TriMesh& mesh, const core::VertexColours& truth,
                         const std::vector<bool>& use) {
  const Eigen::Isometry3d m = world_to_camera(s) * subject_to_world(s, f.index);
  const Intrinsics& k = f.intrinsics;
  const Intrinsics& kc = cam.intrinsics;
  std::vector<double> errors;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!use[i]) continue;
    const Eigen::Vector3d p = m * mesh.positions[i].cast<double>();
    const auto u = static_cast<int>(std::lround(k.fx * p.x() / p.z() + k.cx));
    const auto v = static_cast<int>(std::lround(k.fy * p.y() / p.z() + k.cy));
    if (u < 0 || v < 0 || u >= f.width || v >= f.height) continue;
    const double d = f.at(u, v) * 1e-3;
    if (d == 0.0 || std::abs(d - p.z()) > 0.004) continue;
    const Eigen::Vector3d q = to_colour * p;
    const auto x = static_cast<int>(std::lround(kc.fx * q.x() / q.z() + kc.cx));
    const auto y = static_cast<int>(std::lround(kc.fy * q.y() / q.z() + kc.cy));
    if (x < 0 || y < 0 || x >= cam.width || y >= cam.height) continue;
    const std::size_t at = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(cam.width) +
                                static_cast<std::size_t>(x));
    const core::Rgb8 seen{f.colour.rgb[at], f.colour.rgb[at + 1], f.colour.rgb[at + 2]};
    errors.push_back(core::delta_e76(seen, truth[i]));
  }
  EXPECT_GT(errors.size(), 300u) << "frame " << f.index;
  if (errors.empty()) return 1e9;
  std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2),
                   errors.end());
  return errors[errors.size() / 2];
}

// median_seen_error over the painted head's features only (hair, brows, lips, eyes: where a
// misregistration shows).
double median_feature_error(const VirtualKinectSettings& s, const DepthFrame& f,
                            const ColourCamera& cam, const Eigen::Isometry3d& to_colour) {
  const PaintedHead& head = painted_head();
  std::vector<bool> features(head.mesh.positions.size());
  for (std::size_t i = 0; i < features.size(); ++i) {
    features[i] = head.regions[i] != core::PaintRegion::kSkin;
  }
  return median_seen_error(s, f, cam, to_colour, head.mesh, head.colours, features);
}

TEST(ColourCapture, AHeadsFeaturesLandOnTheirOwnColourThroughTheCalibration) {
  const VirtualKinectSettings s = colour_settings();
  const fs::path path = temp_dir() / "registered.oni";
  (void)record_virtual_kinect(s, path, 4);
  const std::vector<DepthFrame> frames = read_all(path);
  ASSERT_EQ(frames.size(), 4u);
  const auto source = open_depth_source("oni", DepthSourceOptions{path.string()});
  const ColourCamera cam = *source->info().colour;
  const Eigen::Isometry3d right = cam.depth_to_colour();
  Eigen::Isometry3d mirrored = right;  // the colour camera on the other side of the IR camera
  mirrored.translation() = -right.translation();
  for (const DepthFrame& f : frames) {
    const double registered = median_feature_error(s, f, cam, right);
    // Noise, JPEG, the drift of exposure and white balance, the 8 ms the head turns on by.
    EXPECT_LT(registered, 8.0) << "frame " << f.index;
    EXPECT_GT(median_feature_error(s, f, cam, mirrored), 2.0 * registered) << "frame " << f.index;
  }
}

TEST(ColourCapture, ADepthOnlyRecordingSaysSo) {
  VirtualKinectSettings s = colour_settings();
  s.colour = false;
  const fs::path path = temp_dir() / "depth-only.oni";
  const RecordingReport r = record_virtual_kinect(s, path, 2);
  EXPECT_EQ(r.colour_frames, 0);
  const auto source = open_depth_source("oni", DepthSourceOptions{path.string()});
  EXPECT_FALSE(source->info().colour.has_value());
  for (const DepthFrame& f : read_all(path)) {
    EXPECT_EQ(f.colour_status, ColourStatus::kNoStream);
    EXPECT_EQ(f.colour.width, 0);
  }
}

TEST(ColourCapture, ACorruptColourFrameIsLeftOutAndItsDepthKept) {
  const VirtualKinectSettings s = colour_settings();
  const fs::path path = temp_dir() / "corrupt-frame.oni";
  (void)record_virtual_kinect(s, path, 4);
  const std::vector<DepthFrame> clean = read_all(path);
  const oni::Recording rec = oni::scan(path);
  ASSERT_TRUE(rec.colour.has_value());
  const oni::FrameRecord& bad = rec.colour->frames[2];
  {
    std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(static_cast<std::streamoff>(bad.payload_offset));
    const std::vector<char> junk(bad.payload_size / 2, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  const std::vector<DepthFrame> frames = read_all(path);
  ASSERT_EQ(frames.size(), 4u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].depth_mm, clean[k].depth_mm) << "frame " << k;
    if (k == 2) {
      EXPECT_EQ(frames[k].colour_status, ColourStatus::kCorrupt);
      EXPECT_NE(frames[k].colour_problem.find("colour frame 2"), std::string::npos)
          << frames[k].colour_problem;
      EXPECT_EQ(frames[k].colour.width, 0);
    } else {
      EXPECT_EQ(frames[k].colour_status, ColourStatus::kPaired) << "frame " << k;
      EXPECT_EQ(frames[k].colour.rgb, clean[k].colour.rgb) << "frame " << k;
    }
  }
}

// Sets the timestamp of the NEW_DATA record whose payload starts at `payload_offset` (its fields
// begin with the u64 timestamp, right after the 28-byte record header).
void set_timestamp(const fs::path& path, std::uint64_t payload_offset, std::uint64_t timestamp) {
  std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
  std::vector<char> before(64);
  f.seekg(static_cast<std::streamoff>(payload_offset - before.size()));
  f.read(before.data(), static_cast<std::streamsize>(before.size()));
  const std::string text(before.begin(), before.end());
  const std::size_t magic = text.rfind(std::string("NIR\0", 4));
  ASSERT_NE(magic, std::string::npos);
  f.seekp(static_cast<std::streamoff>(payload_offset - before.size() + magic + 28));
  f.write(reinterpret_cast<const char*>(&timestamp), sizeof(timestamp));
}

TEST(ColourCapture, ColourFramesOutOfStepArePairedByTimeOrLeftOut) {
  const VirtualKinectSettings s = colour_settings();
  const fs::path path = temp_dir() / "out-of-step.oni";
  (void)record_virtual_kinect(s, path, 4);
  const oni::Recording rec = oni::scan(path);
  ASSERT_TRUE(rec.colour.has_value());
  // Colour frames 2 and 3 taken 40 ms late: 0, 33, 107, 140 ms against depth at 0, 33, 67, 100.
  for (std::size_t k = 2; k < 4; ++k) {
    set_timestamp(path, rec.colour->frames[k].payload_offset,
                  rec.colour->frames[k].timestamp_us + 40000);
  }
  const std::vector<DepthFrame> frames = read_all(path);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0].colour.index, 0);
  EXPECT_EQ(frames[1].colour.index, 1);
  EXPECT_EQ(frames[2].colour_status, ColourStatus::kMissing);  // 33 ms from either neighbour
  EXPECT_EQ(frames[3].colour_status, ColourStatus::kPaired);
  EXPECT_EQ(frames[3].colour.index, 2);  // 7 ms away
}

// The live virtual Kinect through OpenNI2 (the booth as it runs): its colour camera beside depth,
// each depth frame paired with the colour frame taken with it, and both streams recorded.
// The painted head simplified to 20,000 faces: a scene the live camera renders in a few
// milliseconds a frame, so that it keeps its 30 frames a second on a loaded machine.
const fs::path& light_painted_head() {
  static const fs::path path = [] {
    const PaintedHead& head = painted_head();
    core::TriMesh mesh = head.mesh;
    core::SimplifyParams params;
    params.target_faces = 20000;
    (void)core::simplify(mesh, params);
    const fs::path p = temp_dir() / "painted-20k.ply";
    core::write_coloured_mesh(p, mesh, core::transfer_colours(head.mesh, head.colours, mesh));
    return p;
  }();
  return path;
}

TEST(ColourCapture, ALiveCameraGivesItsColourPairedAndRecordsIt) {
  VirtualKinectSettings s = colour_settings();
  s.mesh = light_painted_head();
  s.pace = Pace::kRealtime;
  const fs::path conf = temp_dir() / "live-colour.conf";
  std::ofstream(conf) << format_virtual_kinect_config(s);
  const fs::path recorded = temp_dir() / "live-colour.oni";
  DepthSourceOptions o;
  o.uri = std::string(kVirtualKinectUri) + ":" + conf.string();
  o.record_path = recorded.string();
  int paired = 0;
  constexpr int kFrames = 20;
  {
    auto source = open_depth_source("openni2", o);
    ASSERT_TRUE(source->info().colour.has_value());
    EXPECT_EQ(source->info().colour->width, 320);
    EXPECT_NEAR(source->info().colour->intrinsics.fx, 260.0, 1e-3);
    DepthFrame f;
    for (int k = 0; k < kFrames; ++k) {
      ASSERT_EQ(source->next_frame(f, milliseconds(3000)), FrameStatus::kFrame) << k;
      if (f.colour_status == ColourStatus::kPaired) {
        ++paired;
        EXPECT_EQ(f.colour.rgb.size(), 320u * 240u * 3u);
        // Colour frame k is exposed colour_offset_ms after depth frame k, on the device's clock.
        EXPECT_EQ(f.colour.timestamp_us - f.timestamp_us, 8000) << "frame " << k;
      } else {
        EXPECT_EQ(f.colour_status, ColourStatus::kMissing) << "frame " << k;
      }
    }
  }
  // How many pair is the machine's speed, not the code's (a colour frame that comes later than
  // the depth frame waits for it, 24 ms, is left out: 20 of 20 paired on an idle machine, 10 under
  // two other test programs and a build, none under AddressSanitizer beside a loaded machine or
  // under qemu-user, whose virtual Kinect renders each colour frame too late): every pair must
  // be right (above), and natively, outside a sanitizer, some must pair.
  std::printf("%d of %d depth frames paired with their colour frame\n", paired, kFrames);
  if (std::getenv("BOOTH_SANITIZER") == nullptr && std::getenv("BOOTH_EMULATOR") == nullptr) {
    EXPECT_GE(paired, 1);
  }
  const oni::Recording rec = oni::scan(recorded);
  ASSERT_TRUE(rec.colour.has_value());
  EXPECT_EQ(rec.colour->codec_name, "JPEG");
  // The Recorder takes the frames each stream delivers while it records: as many as the depth
  // frames read on an idle machine, fewer colour frames under load (a stream whose frame pool
  // is empty drops the frame, as a camera does).
  EXPECT_GE(rec.frames.size(), static_cast<std::size_t>(kFrames));
  EXPECT_GT(rec.colour->frames.size(), 0u);
}

// A smooth colour image that changes from frame to frame (JPEG keeps such an image to a few DN).
ColourImage gradient_image(int w, int h, int k) {
  ColourImage c;
  c.width = w;
  c.height = h;
  c.index = k;
  c.rgb.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = c.rgb.data() + 3 * (static_cast<std::size_t>(y) * w + x);
      p[0] = static_cast<std::uint8_t>(40 + x + 10 * k);
      p[1] = static_cast<std::uint8_t>(60 + y);
      p[2] = static_cast<std::uint8_t>(200 - (x + y) / 2);
    }
  }
  return c;
}

double mean_abs_difference(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
  EXPECT_EQ(a.size(), b.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) sum += std::abs(a[i] - b[i]);
  return a.empty() ? 1e9 : sum / static_cast<double>(a.size());
}

// The colour frames of a .oni as OpenNI2's own player (OniFile) reads them, stepped one by one.
std::vector<std::vector<std::uint8_t>> openni2_colour_frames(const fs::path& path, int n) {
  std::vector<std::vector<std::uint8_t>> out;
  EXPECT_EQ(openni::OpenNI::initialize(), openni::STATUS_OK);
  {
    openni::Device device;
    EXPECT_EQ(device.open(path.c_str()), openni::STATUS_OK) << openni::OpenNI::getExtendedError();
    EXPECT_TRUE(device.hasSensor(openni::SENSOR_COLOR));
    EXPECT_EQ(device.getPlaybackControl()->setSpeed(-1.0f), openni::STATUS_OK);
    openni::VideoStream colour;
    EXPECT_EQ(colour.create(device, openni::SENSOR_COLOR), openni::STATUS_OK);
    EXPECT_EQ(colour.getVideoMode().getPixelFormat(), openni::PIXEL_FORMAT_RGB888);
    EXPECT_EQ(device.getPlaybackControl()->getNumberOfFrames(colour), n);
    EXPECT_EQ(colour.start(), openni::STATUS_OK);
    openni::VideoFrameRef f;
    for (int k = 0; k < n && colour.readFrame(&f) == openni::STATUS_OK && f.isValid(); ++k) {
      const auto* p = static_cast<const std::uint8_t*>(f.getData());
      out.emplace_back(p, p + f.getDataSize());
    }
    colour.stop();
    colour.destroy();
    device.close();
  }
  openni::OpenNI::shutdown();
  return out;
}

TEST(ColourCapture, TheBoothsWriterKeepsAColourStreamThatBothPlayersRead) {
  const int w = 160, h = 120, n = 5;
  ColourCamera camera{w, h, Intrinsics{150.0, 151.0, 78.5, 60.5}};
  camera.rotation = {0.9998, 0.0, 0.02, 0.0, 1.0, 0.0, -0.02, 0.0, 0.9998};
  camera.translation = {0.025, 0.001, -0.002};
  const fs::path path = temp_dir() / "booth-written-colour.oni";
  std::vector<ColourImage> images;
  {
    oni::OniWriter writer;
    writer.open(path, w, h, 30, Intrinsics{180.0, 180.0, 79.5, 59.5}, "Test Kinect", camera);
    EXPECT_TRUE(writer.has_colour());
    for (int k = 0; k < n; ++k) {
      DepthFrame d;
      d.width = w;
      d.height = h;
      d.depth_mm.assign(static_cast<std::size_t>(w) * h, static_cast<std::uint16_t>(700 + k));
      d.timestamp_us = 33333 * k;
      writer.write(d);
      images.push_back(gradient_image(w, h, k));
      images.back().timestamp_us = 33333 * k + 8000;  // exposed 8 ms after depth, as a Kinect's
      writer.write_colour(images.back());
    }
    EXPECT_EQ(writer.colour_frames(), n);
    writer.close();
  }
  // The Recorder's records: both NODE_ADDED records and their properties, then each node's
  // STATE_READY and DATA_BEGIN, the frames in the order written, each node's NODE_REMOVED and
  // seek table, END.
  const oni::Recording rec = oni::scan(path);
  EXPECT_TRUE(rec.finalised);
  ASSERT_EQ(rec.frames.size(), static_cast<std::size_t>(n));
  ASSERT_TRUE(rec.colour.has_value());
  EXPECT_EQ(rec.colour->codec_name, "JPEG");
  EXPECT_EQ(rec.colour->frames.size(), static_cast<std::size_t>(n));
  const ColourCamera& got = rec.colour->camera;
  EXPECT_EQ(got.width, w);
  EXPECT_NEAR(got.intrinsics.fx, 150.0, 1e-9);
  EXPECT_NEAR(got.intrinsics.fy, 151.0, 1e-9);
  EXPECT_EQ(got.intrinsics.cx, 78.5);
  EXPECT_EQ(got.intrinsics.cy, 60.5);
  EXPECT_EQ(got.rotation, camera.rotation);
  EXPECT_EQ(got.translation, camera.translation);

  const std::vector<DepthFrame> frames = read_all(path);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(n));
  for (const DepthFrame& f : frames) {
    ASSERT_EQ(f.colour_status, ColourStatus::kPaired) << "frame " << f.index;
    EXPECT_EQ(f.colour.index, f.index);
    EXPECT_EQ(f.colour.timestamp_us, f.timestamp_us + 8000);
    EXPECT_LT(mean_abs_difference(f.colour.rgb, images[static_cast<std::size_t>(f.index)].rgb), 2.0)
        << "frame " << f.index;
  }
  const auto theirs = openni2_colour_frames(path, n);
  ASSERT_EQ(theirs.size(), static_cast<std::size_t>(n));
  for (std::size_t k = 0; k < theirs.size(); ++k) {
    EXPECT_LT(mean_abs_difference(theirs[k], images[k].rgb), 2.0) << "frame " << k;
  }
}

TEST(ColourCapture, TheBoothsWriterRefusesColourItCannotKeep) {
  const fs::path path = temp_dir() / "booth-written-refused.oni";
  oni::OniWriter writer;
  ColourCamera bad{0, 480, Intrinsics{520.0, 520.0, 320.0, 240.0}};
  EXPECT_THROW(writer.open(path, 64, 48, 30, Intrinsics{60, 60, 32, 24}, "", bad),
               std::invalid_argument);
  EXPECT_FALSE(writer.is_open());
  writer.open(path, 64, 48, 30, Intrinsics{60, 60, 32, 24});
  EXPECT_THROW(writer.write_colour(gradient_image(64, 48, 0)), std::logic_error);
  writer.close();
  writer.open(path, 64, 48, 30, Intrinsics{60, 60, 32, 24}, "",
              ColourCamera{64, 48, Intrinsics{60, 60, 32, 24}});
  EXPECT_THROW(writer.write_colour(gradient_image(32, 24, 0)), std::invalid_argument);
  ColourImage late = gradient_image(64, 48, 0);
  late.timestamp_us = -1;
  EXPECT_THROW(writer.write_colour(late), std::invalid_argument);
  writer.close();
}

// The bundled head as a textured OBJ, placed as booth synth places it: a cylindrical mapping
// around its vertical axis (u the angle, v the height) onto a JPEG of eight stripes of colour.
struct TexturedHead {
  core::TexturedMesh textured;
  std::vector<core::Vec2f> vertex_uv;  // each vertex's (u, v); the seam's faces go past u = 1
  fs::path path;
};

constexpr int kStripes = 8;
const core::Rgb8 kStripeColours[kStripes] = {{200, 40, 40},  {40, 160, 60},  {40, 70, 200},
                                             {220, 200, 40}, {200, 60, 200}, {40, 190, 200},
                                             {240, 140, 40}, {120, 120, 120}};

const TexturedHead& textured_head() {
  static const TexturedHead head = [] {
    TexturedHead h;
    core::TriMesh mesh =
        place_on_turntable(core::read_mesh(test::data_path("igea-head.ply")), {}, 0.23);
    const core::Aabb box = core::bounding_box(mesh);
    for (const core::Vec3f& p : mesh.positions) {
      const float u = std::atan2(p.x(), p.z()) / (2.0f * std::numbers::pi_v<float>)+0.5f;
      h.vertex_uv.emplace_back(u, (p.y() - box.min.y()) / (box.max.y() - box.min.y()));
    }
    for (const core::Face& f : mesh.faces) {
      std::array<core::Vec2f, 3> uv{h.vertex_uv[f[0]], h.vertex_uv[f[1]], h.vertex_uv[f[2]]};
      const float hi = std::max({uv[0].x(), uv[1].x(), uv[2].x()});
      for (core::Vec2f& c : uv) {
        if (hi - c.x() > 0.5f) c.x() += 1.0f;  // across the seam: the texture repeats
      }
      h.textured.corner_uv.push_back(uv);
    }
    ColourImage image = gradient_image(256, 64, 0);
    for (int y = 0; y < image.height; ++y) {
      for (int x = 0; x < image.width; ++x) {
        const core::Rgb8 c = kStripeColours[x * kStripes / image.width];
        std::uint8_t* p = image.rgb.data() + 3 * (static_cast<std::size_t>(y) * image.width + x);
        p[0] = c.r;
        p[1] = c.g;
        p[2] = c.b;
      }
    }
    const std::vector<std::uint8_t> jpeg = core::encode_jpeg(image.rgb, image.width, image.height);
    h.textured.image = temp_dir() / "stripes.jpg";
    std::ofstream(h.textured.image, std::ios::binary)
        .write(reinterpret_cast<const char*>(jpeg.data()),
               static_cast<std::streamsize>(jpeg.size()));
    h.textured.mesh = std::move(mesh);
    h.path = temp_dir() / "textured-head.obj";
    core::write_textured_obj(h.path, h.textured);
    return h;
  }();
  return head;
}

TEST(ColourCapture, ATexturedMeshIsSeenInItsTexture) {
  const TexturedHead& head = textured_head();
  // Read back as written: the mapping and the image.
  const std::optional<core::TexturedMesh> back = core::read_textured_mesh(head.path);
  ASSERT_TRUE(back.has_value());
  ASSERT_EQ(back->corner_uv.size(), head.textured.mesh.faces.size());
  EXPECT_EQ(back->texture.width, 256);
  EXPECT_NEAR(back->corner_uv[7][1].x(), head.textured.corner_uv[7][1].x(), 1e-6);
  // The truth a vertex should show: its stripe's colour; only the vertices well inside a stripe
  // (JPEG and the pixel footprint blur the stripes' edges).
  core::VertexColours truth;
  std::vector<bool> inside;
  for (const core::Vec2f& uv : head.vertex_uv) {
    const float x = uv.x() * kStripes;
    const int stripe = std::clamp(static_cast<int>(x), 0, kStripes - 1);
    truth.push_back(kStripeColours[stripe]);
    inside.push_back(std::abs(x - std::floor(x) - 0.5f) < 0.3f);
  }
  // booth's colour error sees the stripes too: read_coloured_mesh gives each vertex the mean of
  // its corners' texture colours.
  const core::ColouredMesh coloured = core::read_coloured_mesh(head.path);
  ASSERT_EQ(coloured.colours.size(), truth.size());
  std::size_t agree = 0, counted = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (!inside[i]) continue;
    ++counted;
    agree += core::delta_e76(coloured.colours[i], truth[i]) < 6.0 ? 1 : 0;
  }
  EXPECT_GT(agree, counted * 95 / 100);

  VirtualKinectSettings s = colour_settings();
  s.mesh = head.path;
  const fs::path path = temp_dir() / "textured.oni";
  (void)record_virtual_kinect(s, path, 3);
  const std::vector<DepthFrame> frames = read_all(path);
  ASSERT_EQ(frames.size(), 3u);
  const ColourCamera cam = kinect_v1_colour_camera(320, 240);
  for (const DepthFrame& f : frames) {
    // Noise, JPEG twice, the drift of exposure and white balance.
    EXPECT_LT(
        median_seen_error(s, f, cam, cam.depth_to_colour(), head.textured.mesh, truth, inside), 8.0)
        << "frame " << f.index;
  }
}

TEST(ColourCapture, ABrokenTextureIsAnErrorThatNamesTheFile) {
  const fs::path dir = temp_dir() / "broken-texture";
  fs::create_directories(dir);
  const auto write = [&](const char* name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const std::string obj =
      "mtllib m.mtl\nusemtl skin\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
  const auto error = [](const fs::path& p) -> std::string {
    try {
      (void)core::read_textured_mesh(p);
    } catch (const core::MeshIoError& e) {
      return e.what();
    }
    return "(no error)";
  };
  const fs::path no_library = write("a.obj", obj);
  EXPECT_NE(error(no_library).find("m.mtl: read: no such file"), std::string::npos)
      << error(no_library);
  write("m.mtl", "newmtl other\nmap_Kd x.png\n");
  EXPECT_NE(error(no_library).find("m.mtl: read: no material 'skin'"), std::string::npos)
      << error(no_library);
  write("m.mtl", "newmtl skin\nmap_Kd -s 1 1 1 missing.png\n");
  EXPECT_NE(error(no_library).find("missing.png: read: no such file"), std::string::npos)
      << error(no_library);
  write("m.mtl", "newmtl skin\nmap_Kd notes.txt\n");
  write("notes.txt", "hello");
  EXPECT_NE(error(no_library).find("notes.txt: read: not a PNG or JPEG image"), std::string::npos)
      << error(no_library);
  const fs::path far = write("b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/5\n");
  EXPECT_NE(error(far).find("b.obj: read: line 5: texture coordinate 5, but the file has 1"),
            std::string::npos)
      << error(far);
  const fs::path two = write("c.obj", obj + "usemtl hair\nf 1/1 2/2 3/3\n");
  EXPECT_NE(error(two).find("a second material 'hair' after 'skin'"), std::string::npos)
      << error(two);
  // No texture coordinates, no material: a mesh without a texture, not an error.
  EXPECT_FALSE(core::read_textured_mesh(write("d.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")));
}

}  // namespace
}  // namespace booth::device

// SPDX-License-Identifier: Apache-2.0
// The head frame and preset masks (core/head_frame.hpp) on the bundled head scan placed as the
// virtual Kinect sees it at frame 0 (the same placement as `booth synth --ground-truth`: the mesh
// on the turntable, then C * S_0 into the first camera frame), where the true up and front are
// the images of the mesh's own +y and +z.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/mask_file.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using core::HeadFrameError;
using core::Vec3d;

constexpr double kDeg = std::numbers::pi / 180.0;

double angle_deg(const Vec3d& a, const Vec3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

std::string source_dir() {
  return std::filesystem::path(BOOTH_TEST_DATA_DIR).parent_path().parent_path().string();
}

struct Placed {
  core::TriMesh mesh;
  Eigen::Isometry3d to_camera;  // igea's own frame (after placement) to the first camera frame
  Vec3d up, front;              // the truth, camera frame
};

// igea as `booth synth` places it (default convention +y up, +z front, metres, 0.23 m tall),
// then moved by `extra` (about the head's centre, in the world frame) before the camera sees it.
Placed placed_igea(const Eigen::Matrix3d& extra = Eigen::Matrix3d::Identity()) {
  static const core::TriMesh raw = core::read_mesh(test::data_path("igea-head.ply"));
  Placed out;
  out.mesh = device::place_on_turntable(raw, device::MeshConvention{}, 0.23);
  device::VirtualKinectSettings s;  // the defaults of booth synth: 0.7 m, wobble 0.5 deg, 1 mm
  Eigen::Isometry3d e = Eigen::Isometry3d::Identity();
  e.linear() = extra;
  out.to_camera = device::world_to_camera(s) * device::subject_to_world(s, 0) * e;
  for (auto& p : out.mesh.positions) p = (out.to_camera * p.cast<double>()).cast<float>();
  out.up = out.to_camera.linear() * Vec3d::UnitY();
  out.front = out.to_camera.linear() * Vec3d::UnitZ();
  return out;
}

std::set<std::uint32_t> masked(const std::vector<float>& w) {
  std::set<std::uint32_t> s;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i] >= 0.0f) s.insert(static_cast<std::uint32_t>(i));
  }
  return s;
}

// The igea-face.toml vertices (in igea's own coordinates) and the default preset's, placed.
struct Coverage {
  std::size_t reference = 0, mapped = 0, both = 0;
};
Coverage face_coverage(const Placed& igea, const core::HeadFrame& frame) {
  static const core::TriMesh raw = core::read_mesh(test::data_path("igea-head.ply"));
  const std::set<std::uint32_t> ref = masked(core::vertex_preserve_weights(
      raw, config::load_mask_file(source_dir() + "/config/masks/igea-face.toml")));
  config::MaskFile preset = config::default_face_preset();
  std::erase_if(preset.regions,
                [](const config::MaskRegion& r) { return r.name.ends_with("ear"); });
  const core::MaskMapReport mapped = core::map_mask_preset(igea.mesh, frame, preset);
  const std::set<std::uint32_t> got = masked(core::vertex_preserve_weights(igea.mesh, mapped.mask));
  Coverage c{ref.size(), got.size(), 0};
  for (std::uint32_t v : got) c.both += ref.count(v);
  return c;
}

// The placed igea: up and front against the truth (the images of igea's +y and +z). Measured
// (2026-12, this build): up 1.50 deg, front 2.24 deg; the rest is the sculpture's own asymmetry
// (its face is not exactly mirror-symmetric about igea's x = 0 plane) against the 0.5 degree
// wobble of frame 0. Height: the bust is 0.23 m tall, of which 0.021 m is neck below the chin.
TEST(HeadFrame, PlacedIgeaUpFrontWithinAFewDegrees) {
  const Placed igea = placed_igea();
  const core::HeadFrameReport r = core::head_frame(igea.mesh);
  const core::HeadFrame& f = r.frame;
  std::printf(
      "igea at frame 0: up %.2f deg, front %.2f deg off; height %.4f m; symmetry RMS "
      "%.2f mm\n",
      angle_deg(f.up, igea.up), angle_deg(f.front, igea.front), f.height, 1000.0 * r.symmetry_rms);
  EXPECT_LT(angle_deg(f.up, igea.up), 3.0);
  EXPECT_LT(angle_deg(f.front, igea.front), 4.0);
  EXPECT_NEAR(f.up.dot(f.front), 0.0, 1e-12);
  EXPECT_NEAR((f.up.cross(f.front) - f.left).norm(), 0.0, 1e-12);
  EXPECT_NEAR(f.height, 0.21, 0.01);
  EXPECT_EQ(r.up_source, "camera -y (no hint)");
  // Landmarks in head coordinates: the chin is the origin's height, the crown 1, the nose tip
  // between (igea: 0.32), all near the symmetry plane.
  const Vec3d crown = core::to_head_coordinates(f, f.crown);
  const Vec3d nose = core::to_head_coordinates(f, f.nose_tip);
  EXPECT_NEAR(crown.y(), 1.0, 1e-9);
  EXPECT_NEAR(nose.y(), 0.32, 0.03);
  EXPECT_NEAR(nose.x(), 0.0, 0.02);
  EXPECT_NEAR(nose.z(), 0.0, 1e-9);
  // igea's neck is broken off 0.021 m below the chin: the plane is clamped to its end.
  EXPECT_TRUE(r.neck_clamped);
  EXPECT_NEAR(f.neck.normal.dot(f.up), -1.0, 1e-12);
  const Vec3d p = core::from_head_coordinates(f, Vec3d(0.1, 0.2, -0.3));
  EXPECT_NEAR((core::to_head_coordinates(f, p) - Vec3d(0.1, 0.2, -0.3)).norm(), 0.0, 1e-12);
}

// A face turned 15 degrees and tilted 6 degrees sideways: the symmetry plane finds it; the nod
// comes from the hint (here the true up, as an accelerometer on a level camera would not give:
// the accelerometer gives gravity, the person's tilt is the symmetry's to find).
TEST(HeadFrame, TurnedAndTiltedFaceIsFoundBySymmetry) {
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(15.0 * kDeg, Vec3d::UnitY()) *
                                Eigen::AngleAxisd(6.0 * kDeg, Vec3d::UnitZ()))
                                   .toRotationMatrix();
  const Placed igea = placed_igea(turn);
  const core::HeadFrameReport r = core::head_frame(igea.mesh);
  std::printf(
      "turned 15, tilted 6 deg: up %.2f deg, front %.2f deg off (front moved %.2f deg "
      "from the camera direction)\n",
      angle_deg(r.frame.up, igea.up), angle_deg(r.frame.front, igea.front), r.front_change_deg);
  EXPECT_LT(angle_deg(r.frame.up, igea.up), 3.0);
  EXPECT_LT(angle_deg(r.frame.front, igea.front), 4.0);
  // Without the symmetry the frame is the camera's: 15 degrees off in front.
  core::HeadFrameParams plain;
  plain.use_symmetry = false;
  EXPECT_GT(angle_deg(core::head_frame(igea.mesh, plain).frame.front, igea.front), 12.0);
}

// Shoulders: an ellipsoid 0.44 x 0.14 x 0.26 m under the bust (wider and deeper than the head)
// must not move the frame or the chin.
TEST(HeadFrame, ShouldersDoNotMoveTheFrame) {
  Placed igea = placed_igea();
  const core::HeadFrameReport alone = core::head_frame(igea.mesh);
  core::TriMesh torso = test::icosphere(4);
  const Vec3d centre = alone.frame.chin - 0.12 * alone.frame.up - 0.07 * alone.frame.front;
  const auto base = static_cast<std::uint32_t>(igea.mesh.positions.size());
  for (const auto& q : torso.positions) {
    const Vec3d p = centre + 0.22 * q.x() * alone.frame.left + 0.07 * q.y() * alone.frame.up +
                    0.13 * q.z() * alone.frame.front;
    igea.mesh.positions.push_back(p.cast<float>());
  }
  for (const auto& f : torso.faces)
    igea.mesh.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  const core::HeadFrameReport r = core::head_frame(igea.mesh);
  std::printf("with shoulders: up %.2f deg, front %.2f deg off, chin moved %.2f mm\n",
              angle_deg(r.frame.up, igea.up), angle_deg(r.frame.front, igea.front),
              1000.0 * (r.frame.chin - alone.frame.chin).norm());
  EXPECT_LT(angle_deg(r.frame.up, igea.up), 3.0);
  EXPECT_LT(angle_deg(r.frame.front, igea.front), 4.0);
  EXPECT_LT((r.frame.chin - alone.frame.chin).norm(), 0.005);
  EXPECT_FALSE(r.neck_clamped);  // the neck plane now lies on the neck, above the torso
  EXPECT_NEAR((r.frame.chin - r.frame.neck.point).dot(r.frame.up), 0.18 * r.frame.height, 1e-9);
}

// A real reconstruction of the bundled head (tests/data/igea-recon-30k.ply, how it was made is in
// tests/data/README.md): a 180-frame 320x240 synthetic scan reconstructed, cleaned (Gaussian
// Laplace smoothing) and simplified to 30,000 faces, in the same first camera frame as
// placed_igea(). Its smoothed chin has no one-slice step to the throat (the sculpture has a
// 12.6 mm one; the full-resolution reconstruction spreads it over four slices of at most 7.5 mm),
// and its 3-4 mm edges leave slices with no face vertex near the symmetry plane. Measured: up
// 1.75 deg, front 2.76 deg off the truth; height 0.2087 m against 0.2090 m on the mesh itself;
// the chin 4.8 mm and the nose tip 2.9 mm from the
// mesh's (the symmetry planes differ by 3 mm there). (The full 690k-face reconstruction: up 2.25,
// front 2.73 deg, height 0.2089 m.)
TEST(HeadFrame, ReconstructedHeadGivesTheMeshFrame) {
  const Placed igea = placed_igea();
  const core::HeadFrameReport truth = core::head_frame(igea.mesh);
  const core::TriMesh recon = core::read_mesh(test::data_path("igea-recon-30k.ply"));
  const core::HeadFrameReport r = core::head_frame(recon);
  const core::HeadFrame& f = r.frame;
  std::printf(
      "reconstruction: up %.2f deg, front %.2f deg off; height %.4f m (mesh %.4f); chin %.2f "
      "mm, nose tip %.2f mm from the mesh's\n",
      angle_deg(f.up, igea.up), angle_deg(f.front, igea.front), f.height, truth.frame.height,
      1000.0 * (f.chin - truth.frame.chin).norm(),
      1000.0 * (f.nose_tip - truth.frame.nose_tip).norm());
  EXPECT_LT(angle_deg(f.up, igea.up), 3.0);
  EXPECT_LT(angle_deg(f.front, igea.front), 4.0);
  EXPECT_NEAR(f.height, truth.frame.height, 0.005);
  EXPECT_LT((f.chin - truth.frame.chin).norm(), 0.006);
  EXPECT_LT((f.nose_tip - truth.frame.nose_tip).norm(), 0.006);
}

// The default preset's face regions against igea-face.toml's vertex sets. Measured: the
// preset's nose, eyes and mouth hold 7,684 vertices, 7,627 of them in igea-face.toml's 8,613
// (recall 0.886, precision 0.993; 0.905 and 0.996 with the chin of the first version, the top of
// the largest one-slice step, 2.3 mm lower): the preset was measured on this scan, so this checks
// the mapping, not how well it fits other faces.
TEST(HeadFrame, DefaultPresetCoversIgeaFaceMask) {
  const Placed igea = placed_igea();
  const Coverage c = face_coverage(igea, core::head_frame(igea.mesh).frame);
  const double recall = static_cast<double>(c.both) / static_cast<double>(c.reference);
  const double precision = static_cast<double>(c.both) / static_cast<double>(c.mapped);
  std::printf("igea-face.toml %zu vertices, preset %zu, both %zu: recall %.3f precision %.3f\n",
              c.reference, c.mapped, c.both, recall, precision);
  EXPECT_EQ(c.reference, 8613u);
  EXPECT_GE(recall, 0.80);
  EXPECT_GE(precision, 0.70);
}

TEST(HeadFrame, PresetMapsToVerticesRegionsTheSimplifierTakes) {
  const Placed igea = placed_igea();
  const core::HeadFrame f = core::head_frame(igea.mesh).frame;
  const core::MaskMapReport m = core::map_mask_preset(igea.mesh, f, config::default_face_preset());
  ASSERT_EQ(m.regions.size(), 6u);
  EXPECT_EQ(m.mask.frame, config::MaskFrame::kMesh);
  for (const core::MappedRegion& r : m.regions) EXPECT_GT(r.vertices, 100u) << r.name;
  // The mask file round-trips through its text form.
  const config::MaskFile back = config::parse_mask(config::format_mask(m.mask, "a\nb"), "m.toml");
  ASSERT_EQ(back.regions.size(), m.mask.regions.size());
  for (std::size_t i = 0; i < back.regions.size(); ++i) {
    EXPECT_EQ(back.regions[i].name, m.mask.regions[i].name);
    EXPECT_EQ(back.regions[i].vertices, m.mask.regions[i].vertices);
    EXPECT_EQ(back.regions[i].a, m.mask.regions[i].a);
  }
  const std::vector<float> w = core::vertex_preserve_weights(igea.mesh, back);
  EXPECT_EQ(masked(w).size(), m.masked_vertices);
  // A preset cannot be given to the simplifier as it is, nor a mesh's mask mapped as a preset.
  EXPECT_THROW((void)core::vertex_preserve_weights(igea.mesh, config::default_face_preset()),
               config::ConfigError);
  EXPECT_THROW((void)core::map_mask_preset(igea.mesh, f, m.mask), config::ConfigError);
}

TEST(HeadFrame, BuiltInPresetIsTheConfigFile) {
  const config::MaskFile file =
      config::load_mask_file(source_dir() + "/config/masks/presets/default-face.toml");
  const config::MaskFile built = config::default_face_preset();
  EXPECT_EQ(file.frame, config::MaskFrame::kHead);
  ASSERT_EQ(file.regions.size(), built.regions.size());
  for (std::size_t i = 0; i < file.regions.size(); ++i) {
    EXPECT_EQ(file.regions[i].name, built.regions[i].name);
    EXPECT_EQ(file.regions[i].center, built.regions[i].center);
    EXPECT_EQ(file.regions[i].radii, built.regions[i].radii);
    EXPECT_EQ(file.regions[i].a, built.regions[i].a);
  }
}

TEST(HeadFrame, PresetFilesRefuseVerticesAndBadFrames) {
  auto error_of = [](std::string_view text) {
    try {
      (void)config::parse_mask(text, "p.toml");
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error_of("frame = \"head\"\n[[region]]\nname = \"x\"\nshape = \"vertices\"\n"
                     "vertices = [1]\n"),
            "p.toml:4:9: region[0].shape = \"vertices\": a preset in head coordinates (frame = "
            "\"head\") cannot list mesh vertices");
  EXPECT_EQ(error_of("frame = \"skull\"\n"),
            "p.toml:1:9: frame = \"skull\": must be \"mesh\" or \"head\"");
}

TEST(HeadFrame, BadInputsAreClearErrors) {
  auto error_of = [](const core::TriMesh& m, const core::HeadFrameParams& p = {}) {
    try {
      (void)core::head_frame(m, p);
    } catch (const HeadFrameError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error_of(core::TriMesh{}), "head frame: the mesh has no faces");
  EXPECT_EQ(error_of(test::tetrahedron()),
            "head frame: the mesh has 4 referenced vertices: a head needs at least 100");
  const Placed igea = placed_igea();
  core::HeadFrameParams zero;
  zero.up_hint = Vec3d::Zero();
  EXPECT_EQ(error_of(igea.mesh, zero),
            "head frame: up hint (0, 0, 0): must be finite and not zero");
  core::HeadFrameParams above;
  Vec3d centroid = Vec3d::Zero();
  for (const auto& p : igea.mesh.positions) centroid += p.cast<double>();
  centroid /= static_cast<double>(igea.mesh.positions.size());
  above.viewpoint = centroid + Vec3d(0.0, -2.0, 0.0);  // straight above the centroid: no front
  EXPECT_NE(error_of(igea.mesh, above).find("no front to face"), std::string::npos);
  // A sphere has no chin.
  core::TriMesh ball = test::icosphere(4);
  for (auto& p : ball.positions) p = 0.1f * p + Eigen::Vector3f(0.0f, 0.0f, 0.7f);
  const std::string e = error_of(ball);
  EXPECT_NE(e.find("head frame: no chin: below the nose tip at"), std::string::npos) << e;
  // Upside down: the profile steps back under the forehead-like crown, not a chin? It finds no
  // chin step below its "nose" (the lowest front point) either.
  core::HeadFrameParams flipped;
  flipped.up_hint = Vec3d(0.0, 1.0, 0.0);
  flipped.use_symmetry = false;
  EXPECT_NE(error_of(igea.mesh, flipped).find("no chin"), std::string::npos);
  core::HeadFrameParams yaw;
  yaw.max_yaw_deg = 0.0;
  EXPECT_EQ(error_of(igea.mesh, yaw), "head frame: max_yaw_deg = 0: must be in (0, 90]");
}

}  // namespace
}  // namespace booth

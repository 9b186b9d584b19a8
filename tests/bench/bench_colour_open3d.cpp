// SPDX-License-Identifier: Apache-2.0
// bench_colour_open3d: the colour benchmark's peer (tests/bench/bench_colour.sh): one recording
// reconstructed with colour by the booth (core::Reconstructor with boothd's [recon] settings, as
// `booth reconstruct` runs it) and by Open3D's coloured TSDF (t::geometry::VoxelBlockGrid with
// tsdf, weight and color, on the CPU) fed with the booth's poses and the booth's voxel size and
// truncation, each frame's colour registered into its depth image first (Open3D's RGB-D
// integration takes colour and depth from one viewpoint; the Kinect's colour camera sits 25 mm
// beside the IR camera: each depth pixel's point carried into the colour image through the
// recording's calibration, its colour taken from the nearest pixel). Open3D's vertex colours are
// its per-voxel running average, unweighted: what "plain averaging" is in a widely used library.
// Prints one line per method: the colour error (CIELAB dE76 at each vertex of the method's mesh
// against the truth's colour at its closest point; median and 90th percentile) and the seconds
// of integration.
// With EVERY and ITERATIONS, also Zhou and Koltun's colour map optimisation (rigid and non-rigid)
// on the booth's mesh from every EVERY-th frame (see open3d_colour_map).
// Usage: bench_colour_open3d RECORDING.oni TRUTH.ply [EVERY ITERATIONS]

#include <omp.h>

#include <open3d/camera/PinholeCameraTrajectory.h>
#include <open3d/core/Tensor.h>
#include <open3d/core/hashmap/HashMap.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/color_map/NonRigidOptimizer.h>
#include <open3d/pipelines/color_map/RigidOptimizer.h>
#include <open3d/t/geometry/Image.h>
#include <open3d/t/geometry/TriangleMesh.h>
#include <open3d/t/geometry/VoxelBlockGrid.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "booth/config/booth_config.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/recon.hpp"
#include "booth/device/depth_source.hpp"
#include "daemon/pipeline.hpp"
#include "open3d_frames.hpp"

namespace {

using namespace booth;  // NOLINT(google-build-using-namespace): a benchmark's main file
namespace o3c = open3d::core;
namespace o3g = open3d::t::geometry;
using Clock = std::chrono::steady_clock;

struct Method {
  std::string name;
  core::TriMesh mesh;
  core::VertexColours colours;
  double seconds = 0.0;
};

// The frame's colour at each of its depth pixels (black where there is no depth or the point
// falls outside the colour image): the colour image registered into the depth camera.
std::vector<std::uint8_t> registered_colour(const core::DepthImage& f) {
  const core::ColourImage& c = f.colour;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(f.width) * f.height * 3, 0);
  for (int v = 0; v < f.height; ++v) {
    for (int u = 0; u < f.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * f.width + u;
      const double z = f.depth_mm[i] * 1e-3;
      if (z <= 0.0) continue;
      const Eigen::Vector3d p((u - f.cx) * z / f.fx, (v - f.cy) * z / f.fy, z);
      const Eigen::Vector3d q = c.depth_to_colour * p;
      if (q.z() <= 0.0) continue;
      const auto x = static_cast<int>(std::lround(c.fx * q.x() / q.z() + c.cx));
      const auto y = static_cast<int>(std::lround(c.fy * q.y() / q.z() + c.cy));
      if (x < 0 || y < 0 || x >= c.width || y >= c.height) continue;
      const std::size_t at = 3 * (static_cast<std::size_t>(y) * c.width + x);
      for (int k = 0; k < 3; ++k) out[3 * i + k] = c.rgb[at + k];
    }
  }
  return out;
}

Method open3d_coloured(const std::vector<core::DepthImage>& frames,
                       const std::vector<Eigen::Isometry3d>& poses, const core::ReconSettings& s) {
  Method m;
  m.name = "Open3D VBG colour, booth poses";
  omp_set_num_threads(s.threads > 0 ? s.threads : 2);
  const o3c::Device cpu("CPU:0");
  o3g::VoxelBlockGrid vbg({"tsdf", "weight", "color"}, {o3c::Float32, o3c::Float32, o3c::Float32},
                          {{1}, {1}, {3}}, static_cast<float>(s.voxel_size_m), 16, 2000, cpu);
  const auto trunc = static_cast<float>(s.truncation_m / s.voxel_size_m);
  const auto depth_max = static_cast<float>(s.max_depth_m);
  for (std::size_t k = 0; k < std::min(frames.size(), poses.size()); ++k) {
    const core::DepthImage& f = frames[k];
    if (f.colour.width == 0) continue;
    const auto t0 = Clock::now();
    const o3g::Image depth = bench::open3d_frames::depth_image(f, cpu);
    const o3g::Image colour(
        o3c::Tensor(registered_colour(f), {f.height, f.width, 3}, o3c::UInt8, cpu));
    const o3c::Tensor intrinsic = bench::open3d_frames::intrinsic(f, cpu);
    const o3c::Tensor extrinsic = bench::open3d_frames::extrinsic(poses[k], cpu);
    const o3c::Tensor blocks =
        vbg.GetUniqueBlockCoordinates(depth, intrinsic, extrinsic, 1000.0f, depth_max, trunc);
    vbg.Integrate(blocks, depth, colour, intrinsic, extrinsic, 1000.0f, depth_max, trunc);
    m.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  const o3g::TriangleMesh mesh = vbg.ExtractTriangleMesh(3.0f);
  const o3c::Tensor vp = mesh.GetVertexPositions().To(o3c::Float32).Contiguous();
  const o3c::Tensor ti = mesh.GetTriangleIndices().To(o3c::Int64).Contiguous();
  const o3c::Tensor vc = mesh.GetVertexColors().To(o3c::Float32).Contiguous();
  const auto* pv = vp.GetDataPtr<float>();
  const auto* pt = ti.GetDataPtr<std::int64_t>();
  const auto* pc = vc.GetDataPtr<float>();
  // Open3D keeps colour in the values it was given (0..255 here) or scaled to 0..1: take either.
  float top = 0.0f;
  for (std::int64_t i = 0; i < 3 * vc.GetLength(); ++i) top = std::max(top, pc[i]);
  const float scale = top <= 1.0f ? 255.0f : 1.0f;
  const auto channel = [&](float x) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(x * scale), 0L, 255L));
  };
  for (std::int64_t i = 0; i < vp.GetLength(); ++i) {
    m.mesh.positions.emplace_back(pv[3 * i], pv[3 * i + 1], pv[3 * i + 2]);
    m.colours.push_back({channel(pc[3 * i]), channel(pc[3 * i + 1]), channel(pc[3 * i + 2])});
  }
  for (std::int64_t i = 0; i < ti.GetLength(); ++i) {
    m.mesh.faces.push_back({static_cast<std::uint32_t>(pt[3 * i]),
                            static_cast<std::uint32_t>(pt[3 * i + 1]),
                            static_cast<std::uint32_t>(pt[3 * i + 2])});
  }
  return m;
}

// Zhou and Koltun's colour map optimisation (2014; Open3D's implementation of the paper) on the
// booth's own mesh: every `every`-th frame (its colour registered into its depth image) from the
// booth's poses, the poses (rigid) or also each image's warping field (non-rigid) optimised for
// photo-consistency, then each vertex coloured from the images that see it. The sharpening the
// issue names, as a peer: what it would buy over the booth's per-voxel colour.
Method open3d_colour_map(const Method& booth_method, const std::vector<core::DepthImage>& frames,
                         const std::vector<Eigen::Isometry3d>& poses, const core::ReconSettings& s,
                         bool non_rigid, int every, int iterations) {
  namespace color_map = open3d::pipelines::color_map;
  Method m;
  m.name = std::string("Zhou-Koltun ") + (non_rigid ? "non-rigid" : "rigid") + ", booth mesh";
  omp_set_num_threads(s.threads > 0 ? s.threads : 2);
  open3d::geometry::TriangleMesh mesh;
  for (const core::Vec3f& p : booth_method.mesh.positions)
    mesh.vertices_.push_back(p.cast<double>());
  for (const core::Face& f : booth_method.mesh.faces) {
    mesh.triangles_.emplace_back(static_cast<int>(f[0]), static_cast<int>(f[1]),
                                 static_cast<int>(f[2]));
  }
  std::vector<open3d::geometry::RGBDImage> images;
  open3d::camera::PinholeCameraTrajectory trajectory;
  for (std::size_t k = 0; k < std::min(frames.size(), poses.size()); k += every) {
    const core::DepthImage& f = frames[k];
    if (f.colour.width == 0) continue;
    open3d::geometry::Image colour, depth;
    colour.Prepare(f.width, f.height, 3, 1);
    const std::vector<std::uint8_t> rgb = registered_colour(f);
    std::copy(rgb.begin(), rgb.end(), colour.data_.begin());
    depth.Prepare(f.width, f.height, 1, 2);
    std::memcpy(depth.data_.data(), f.depth_mm.data(), depth.data_.size());
    images.push_back(*open3d::geometry::RGBDImage::CreateFromColorAndDepth(colour, depth, 1000.0,
                                                                           s.max_depth_m, false));
    open3d::camera::PinholeCameraParameters camera;
    camera.intrinsic_.SetIntrinsics(f.width, f.height, f.fx, f.fy, f.cx, f.cy);
    camera.extrinsic_ = poses[k].inverse().matrix();
    trajectory.parameters_.push_back(camera);
  }
  const auto t0 = Clock::now();
  open3d::geometry::TriangleMesh out;
  if (non_rigid) {
    color_map::NonRigidOptimizerOption option;
    option.maximum_iteration_ = iterations;
    option.maximum_allowable_depth_ = s.max_depth_m;
    out = color_map::RunNonRigidOptimizer(mesh, images, trajectory, option).first;
  } else {
    color_map::RigidOptimizerOption option;
    option.maximum_iteration_ = iterations;
    option.maximum_allowable_depth_ = s.max_depth_m;
    out = color_map::RunRigidOptimizer(mesh, images, trajectory, option).first;
  }
  m.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  m.mesh = booth_method.mesh;
  for (const Eigen::Vector3d& c : out.vertex_colors_) {
    const auto channel = [](double x) {
      return static_cast<std::uint8_t>(std::clamp(std::lround(x * 255.0), 0L, 255L));
    };
    m.colours.push_back({channel(c.x()), channel(c.y()), channel(c.z())});
  }
  return m;
}

int run(const std::string& recording, const std::string& truth_path, int colour_map_every,
        int colour_map_iterations) {
  const core::ColouredMesh truth = core::read_coloured_mesh(truth_path);
  if (truth.colours.empty()) {
    std::fprintf(stderr, "bench_colour_open3d: %s has no colours\n", truth_path.c_str());
    return 2;
  }
  // boothd's defaults, as `booth reconstruct` takes them (its memory budget too).
  const config::BoothConfig defaults;
  core::ReconSettings s;
  firmware::apply_recon_config(defaults.recon, s);
  s.memory_budget_bytes = static_cast<std::size_t>(defaults.memory.budget_mb) << 20;
  s.fuse_colour = true;
  auto source = device::open_depth_source("oni", {recording});
  if (!source->info().colour) {
    std::fprintf(stderr, "bench_colour_open3d: %s has no colour stream\n", recording.c_str());
    return 2;
  }
  const device::ColourCamera camera = *source->info().colour;
  std::vector<core::DepthImage> frames;
  device::DepthFrame f;
  while (source->next_frame(f, std::chrono::milliseconds(0)) == device::FrameStatus::kFrame) {
    frames.emplace_back();
    firmware::to_depth_image(f, frames.back(), &camera);
  }
  Method booth_method;
  booth_method.name = "booth (weighted, exposure matched)";
  core::Reconstructor recon(s);
  const auto t0 = Clock::now();
  for (const core::DepthImage& image : frames) (void)recon.add_frame(image);
  booth_method.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  booth_method.mesh = recon.extract_mesh();
  booth_method.colours = recon.extract_colours(booth_method.mesh);
  const Method peer = open3d_coloured(frames, recon.poses(), s);
  std::vector<const Method*> methods = {&booth_method, &peer};
  Method rigid, non_rigid;
  if (colour_map_every > 0) {
    rigid = open3d_colour_map(booth_method, frames, recon.poses(), s, false, colour_map_every,
                              colour_map_iterations);
    non_rigid = open3d_colour_map(booth_method, frames, recon.poses(), s, true, colour_map_every,
                                  colour_map_iterations);
    methods.push_back(&rigid);
    methods.push_back(&non_rigid);
  }
  for (const Method* m : methods) {
    const core::ColourError e = core::colour_error(m->mesh, m->colours, truth.mesh, truth.colours);
    std::printf("%-34s %8.2f %8.2f %8zu %8.1f\n", m->name.c_str(), e.median, e.p90,
                m->mesh.positions.size(), m->seconds);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 5) {
    std::fprintf(
        stderr,
        "usage: bench_colour_open3d RECORDING.oni TRUTH.ply [EVERY ITERATIONS]\n"
        "  EVERY > 0: also Zhou-Koltun's colour map optimisation on every EVERY-th frame\n");
    return 2;
  }
  try {
    return run(argv[1], argv[2], argc == 5 ? std::stoi(argv[3]) : 0,
               argc == 5 ? std::stoi(argv[4]) : 0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_colour_open3d: %s\n", e.what());
    return 1;
  }
}

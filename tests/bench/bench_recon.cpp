// SPDX-License-Identifier: Apache-2.0
// bench_recon: the booth's reconstruction (core/recon.hpp) on synthetic turns of the bundled head
// (the virtual Kinect through OpenNI2's Recorder, read back from the .oni), at 320x240 and
// 640x480, with Kinect v1 noise, beside its peers on the same frames in the same run: OpenCV's rgbd
// module (FastICPOdometry tracking, a cv::kinfu TSDF volume) and Open3D's VoxelBlockGrid fed with
// the booth's poses, where the build found them (recon_peers.hpp).
//
// Columns: fps (tracking + integration; Open3D integration only), the volume's memory, peak memory
// (each method runs in a forked child: its peak resident set above the set at the fork, which
// holds the run's frames for every method alike), the trajectory
// error over the turn against the true camera poses (camera-centre distance, RMS and max over all
// frames), and the surface error against the true head (distances from 100,000 area samples of
// the method's mesh, or from OpenCV's surface points, to the true surface: mean, RMS, 90th
// percentile).
//
// Usage: bench_recon [--degrees D] [--threads N] [--sizes 320,640] [--markdown] [--trace]
//                    [--lengths 600,1800] [--booth-only] [--seed N]
//   --trace    per frame, the booth's camera-centre error split along, away from and around the
//              estimated axis, and its rotation error, on stderr
//   --lengths  instead of the table: the booth at 320x240 on recordings of these many frames,
//              streamed from the file (not held), and its peak memory for each
//   --booth-only  the booth's rows alone, without the peers
//   --seed     the virtual Kinect's noise seed (default 1)

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "booth/core/mesh_io.hpp"
#include "booth/core/recon.hpp"
#include "booth/core/surface_distance.hpp"
#include "booth/device/depth_source.hpp"
#include "booth/device/virtual_kinect.hpp"
#include "child_process.hpp"
#include "recon_peers.hpp"

namespace {

namespace fs = std::filesystem;
using namespace booth;

struct Row {
  std::string method, resolution;
  double fps = 0, volume_mib = 0, peak_mib = 0, traj_rms_mm = 0, traj_max_mm = 0;
  double mean_mm = 0, rms_mm = 0, p90_mm = 0;
  std::string note;
};

// A row and a trajectory as text, from a child process to the parent.
std::string serialise(const Row& r, const std::vector<Eigen::Isometry3d>& poses) {
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %zu\n", r.fps,
                r.volume_mib, r.peak_mib, r.traj_rms_mm, r.traj_max_mm, r.mean_mm, r.rms_mm,
                r.p90_mm, poses.size());
  out += buf;
  out += r.method + "\n" + r.note + "\n";
  for (const auto& p : poses) {
    const Eigen::Matrix4d m = p.matrix();
    for (int k = 0; k < 12; ++k) {
      std::snprintf(buf, sizeof buf, "%.17g ", m(k / 4, k % 4));
      out += buf;
    }
    out += "\n";
  }
  return out;
}

Row deserialise(const std::string& text, std::vector<Eigen::Isometry3d>& poses) {
  std::istringstream in(text);
  Row r;
  std::size_t n = 0;
  in >> r.fps >> r.volume_mib >> r.peak_mib >> r.traj_rms_mm >> r.traj_max_mm >> r.mean_mm >>
      r.rms_mm >> r.p90_mm >> n;
  in.ignore();
  std::getline(in, r.method);
  std::getline(in, r.note);
  poses.assign(n, Eigen::Isometry3d::Identity());
  for (auto& p : poses) {
    for (int k = 0; k < 12; ++k) in >> p.matrix()(k / 4, k % 4);
  }
  return r;
}

// Runs one method in a forked child (its peak memory is its own: the resident set at the fork,
// which holds the run's frames, is subtracted) and returns its row and poses.
// The method calls the function it is given when its own work is done (before the evaluation).
using PeakNow = std::function<double()>;
Row in_child(const std::function<Row(std::vector<Eigen::Isometry3d>&, const PeakNow&)>& method,
             std::vector<Eigen::Isometry3d>& poses) {
  const bench::ChildOutcome c = bench::run_in_child([&] {
    const std::size_t before = bench::resident_bytes().value_or(0);
    const bool reset = bench::reset_peak_resident();
    const PeakNow peak_now = [&] {
      const std::size_t peak = bench::peak_resident_bytes().value_or(0);
      return reset && peak >= before ? static_cast<double>(peak - before) / (1 << 20) : -1.0;
    };
    std::vector<Eigen::Isometry3d> p;
    const Row r = method(p, peak_now);
    return serialise(r, p);
  });
  if (!c.ok) throw std::runtime_error("a bench_recon method failed: " + c.error);
  return deserialise(c.data, poses);
}

// The noise seed of the recordings (--seed).
std::uint64_t noise_seed = 1;

device::VirtualKinectSettings scene(const fs::path& dir, int width, double degrees) {
  device::VirtualKinectSettings vk;
  vk.mesh = dir / "placed.ply";
  vk.width = width;
  vk.height = width * 3 / 4;
  vk.degrees_per_frame = degrees;
  vk.seed = noise_seed;
  return vk;
}

core::DepthImage to_image(const device::DepthFrame& f) {
  return {f.width,         f.height,        f.depth_mm,
          f.intrinsics.fx, f.intrinsics.fy, f.intrinsics.cx,
          f.intrinsics.cy, f.timestamp_us,  {}};
}

// Surface error of a mesh (area samples) or, without faces, of its points.
void surface_error(const core::TriMesh& surface, const core::TriangleBvh& truth, Row& r) {
  std::vector<double> d;
  if (surface.faces.empty()) {
    const std::size_t stride = std::max<std::size_t>(1, surface.positions.size() / 100000);
    for (std::size_t i = 0; i < surface.positions.size(); i += stride) {
      d.push_back(std::sqrt(truth.closest(surface.positions[i].cast<double>()).distance_squared));
    }
  } else {
    for (const auto& p : core::sample_surface(surface, 100000, 0x5eed)) {
      d.push_back(std::sqrt(truth.closest(p).distance_squared));
    }
  }
  if (d.empty()) {
    r.note = "no surface";
    return;
  }
  const core::DistanceSummary e = core::summarize_distances(std::move(d));
  r.mean_mm = e.mean * 1e3;
  r.rms_mm = e.rms * 1e3;
  r.p90_mm = e.p90 * 1e3;
}

void trace_errors(const core::ReconReport& rep, const device::VirtualKinectSettings& vk,
                  const std::vector<Eigen::Isometry3d>& est,
                  const std::vector<Eigen::Isometry3d>& truth) {
  const Eigen::Vector3d a = rep.axis_direction.normalized(), c = rep.axis_point_m;
  const Eigen::Isometry3d ref = device::world_to_camera(vk) * device::subject_to_world(vk, 0);
  const Eigen::Vector3d ta = ref.linear() * Eigen::Vector3d::UnitY(), tc = ref.translation();
  std::fprintf(stderr,
               "%dx%d: axis %s (%.4f %.4f %.4f) through (%.4f %.4f %.4f); true (%.4f %.4f %.4f) "
               "through (%.4f %.4f %.4f); loop drift %.3f deg %s\n",
               vk.width, vk.height, rep.axis_estimated ? "estimated" : "configured", a.x(), a.y(),
               a.z(), c.x(), c.y(), c.z(), ta.x(), ta.y(), ta.z(), tc.x(), tc.y(), tc.z(),
               rep.loop_drift_deg, rep.note.c_str());
  std::fprintf(stderr, "frame err_mm along_mm radial_mm around_mm yaw_deg rot_deg\n");
  for (std::size_t k = 0; k < std::min(est.size(), truth.size()); ++k) {
    const Eigen::Vector3d pt = truth[k].translation();
    const Eigen::Vector3d e = est[k].translation() - pt;
    const Eigen::Vector3d radial = ((pt - c) - a.dot(pt - c) * a).normalized();
    const Eigen::AngleAxisd aa(est[k].linear() * truth[k].linear().transpose());
    std::fprintf(stderr, "%zu %.3f %.3f %.3f %.3f %.4f %.4f\n", k, e.norm() * 1e3, a.dot(e) * 1e3,
                 radial.dot(e) * 1e3, a.cross(radial).dot(e) * 1e3,
                 aa.angle() * aa.axis().dot(a) * 180 / std::numbers::pi,
                 aa.angle() * 180 / std::numbers::pi);
  }
}

std::vector<Row> run(const fs::path& dir, const core::TriMesh& placed, int width, double degrees,
                     int threads, bool trace, bool peers) {
  const device::VirtualKinectSettings vk = scene(dir, width, degrees);
  const auto frames = static_cast<std::int64_t>(std::llround(360.0 / degrees));
  const fs::path oni = dir / ("head-" + std::to_string(width) + ".oni");
  device::record_virtual_kinect(vk, oni, frames);

  auto source = device::open_depth_source("oni", {oni.string()});
  std::vector<core::DepthImage> images;
  device::DepthFrame f;
  while (source->next_frame(f, std::chrono::milliseconds(1000)) == device::FrameStatus::kFrame) {
    images.push_back(to_image(f));
  }
  std::vector<Eigen::Isometry3d> truth;
  for (std::size_t k = 0; k < images.size(); ++k) {
    truth.push_back(device::camera_to_reference(vk, static_cast<std::int64_t>(k)));
  }
  core::TriMesh gt = placed;
  const Eigen::Isometry3f to_ref =
      (device::world_to_camera(vk) * device::subject_to_world(vk, 0)).cast<float>();
  for (auto& p : gt.positions) p = to_ref * p;
  const core::TriangleBvh bvh(gt);
  const std::string size = std::to_string(vk.width) + "x" + std::to_string(vk.height);

  std::vector<Row> rows;
  core::ReconSettings s;
  s.threads = threads;
  std::vector<Eigen::Isometry3d> booth_poses;
  rows.push_back(in_child(
      [&](std::vector<Eigen::Isometry3d>& poses, const PeakNow& peak_now) {
        Row r;
        core::Reconstructor recon(s);
        for (const auto& image : images) recon.add_frame(image);
        const core::ReconReport rep = recon.report();
        poses = recon.poses();
        const core::TriMesh mesh = recon.extract_mesh();
        r.peak_mib = peak_now();
        const core::TrajectoryError te = core::trajectory_error(poses, truth);
        if (trace) trace_errors(rep, vk, poses, truth);
        r.method = "booth";
        r.fps = rep.fps;
        r.volume_mib = static_cast<double>(rep.volume_bytes) / (1 << 20);
        r.traj_rms_mm = te.rms_m * 1e3;
        r.traj_max_mm = te.max_m * 1e3;
        surface_error(mesh, bvh, r);
        return r;
      },
      booth_poses));
  auto peer_row = [&](const bench::PeerResult& p, std::vector<Eigen::Isometry3d>& poses,
                      const PeakNow& peak_now) {
    Row r;
    r.peak_mib = peak_now();
    r.method = p.method;
    r.fps = p.fps;
    r.volume_mib = static_cast<double>(p.volume_bytes) / (1 << 20);
    const core::TrajectoryError te = core::trajectory_error(p.poses, truth);
    r.traj_rms_mm = te.rms_m * 1e3;
    r.traj_max_mm = te.max_m * 1e3;
    surface_error(p.surface, bvh, r);
    poses = p.poses;
    return r;
  };
  std::vector<Eigen::Isometry3d> ignored;
#ifdef BOOTH_BENCH_OPENCV_RGBD
  if (peers) {
    rows.push_back(in_child(
        [&](std::vector<Eigen::Isometry3d>& poses, const PeakNow& peak_now) {
          return peer_row(bench::run_opencv_rgbd(images, s, threads), poses, peak_now);
        },
        ignored));
  }
#endif
#ifdef BOOTH_BENCH_OPEN3D
  if (peers) {
    rows.push_back(in_child(
        [&](std::vector<Eigen::Isometry3d>& poses, const PeakNow& peak_now) {
          return peer_row(bench::run_open3d_vbg(images, booth_poses, s, threads), poses, peak_now);
        },
        ignored));
  }
#endif
  (void)peer_row;
  (void)peers;
  for (Row& r : rows) r.resolution = size;
  return rows;
}

// The booth on recordings of each length at 320x240, frames streamed from the file.
int length_check(const fs::path& dir, const std::vector<int>& lengths, double degrees,
                 int threads) {
  std::printf("the booth's peak memory by recording length (320x240, %.1f deg/frame, %d threads)\n",
              degrees, threads);
  std::printf("%8s  %10s  %8s  %8s\n", "frames", "peak MiB", "fps", "turn deg");
  for (int frames : lengths) {
    const device::VirtualKinectSettings vk = scene(dir, 320, degrees);
    const fs::path oni = dir / ("length-" + std::to_string(frames) + ".oni");
    device::record_virtual_kinect(vk, oni, frames);
    std::vector<Eigen::Isometry3d> ignored;
    const Row r = in_child(
        [&](std::vector<Eigen::Isometry3d>&, const PeakNow& peak_now) {
          auto source = device::open_depth_source("oni", {oni.string()});
          core::ReconSettings s;
          s.threads = threads;
          core::Reconstructor recon(s);
          device::DepthFrame f;
          while (source->next_frame(f, std::chrono::milliseconds(1000)) ==
                 device::FrameStatus::kFrame) {
            recon.add_frame(to_image(f));
          }
          const core::TriMesh mesh = recon.extract_mesh();
          Row row;
          row.peak_mib = peak_now();
          row.fps = recon.report().fps;
          row.traj_rms_mm = recon.report().turn_deg;  // the turn, in this table
          return row;
        },
        ignored);
    std::printf("%8d  %10.1f  %8.1f  %8.0f\n", frames, r.peak_mib, r.fps, r.traj_rms_mm);
    fs::remove(oni);
  }
  return 0;
}

std::vector<int> parse_ints(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  double degrees = 3.0;
  int threads = 2;
  bool markdown = false, trace = false, peers = true;
  std::vector<int> sizes = {320, 640}, lengths;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--degrees" && i + 1 < argc) {
      degrees = std::atof(argv[++i]);
    } else if (a == "--threads" && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (a == "--sizes" && i + 1 < argc) {
      sizes = parse_ints(argv[++i]);
    } else if (a == "--lengths" && i + 1 < argc) {
      lengths = parse_ints(argv[++i]);
    } else if (a == "--markdown") {
      markdown = true;
    } else if (a == "--trace") {
      trace = true;
    } else if (a == "--seed" && i + 1 < argc) {
      noise_seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--booth-only") {
      peers = false;
    } else {
      std::fprintf(stderr,
                   "usage: bench_recon [--degrees D] [--threads N] [--sizes 320,640] [--markdown] "
                   "[--trace] [--lengths 600,1800] [--booth-only] [--seed N]\n");
      return 2;
    }
  }
  const bool sizes_ok = !sizes.empty() && std::all_of(sizes.begin(), sizes.end(),
                                                      [](int w) { return w == 320 || w == 640; });
  const bool lengths_ok =
      std::all_of(lengths.begin(), lengths.end(), [](int n) { return n >= 2 && n <= 100000; });
  if (!(degrees > 0.1 && degrees <= 30) || threads < 1 || !sizes_ok || !lengths_ok) {
    std::fprintf(stderr,
                 "bench_recon: --degrees in (0.1, 30], --threads >= 1, --sizes of 320 and 640, "
                 "--lengths in [2, 100000]\n");
    return 2;
  }
  const fs::path dir = fs::temp_directory_path() / ("bench-recon-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const core::TriMesh placed = device::place_on_turntable(
      core::read_mesh(fs::path(BOOTH_SOURCE_DIR) / "tests/data/igea-head.ply"), {}, 0.23);
  core::write_mesh(dir / "placed.ply", placed);
  std::vector<Row> rows;
  try {
    if (!lengths.empty()) {
      const int rc = length_check(dir, lengths, degrees, threads);
      fs::remove_all(dir);
      return rc;
    }
    for (int width : sizes) {
      for (Row& r : run(dir, placed, width, degrees, threads, trace, peers)) rows.push_back(r);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_recon: %s\n", e.what());
    fs::remove_all(dir);
    return 1;
  }
  fs::remove_all(dir);
  std::printf(
      "one turn of the Igea head at %.1f deg/frame, 0.7 m, Kinect v1 noise (seed %llu), %d "
      "threads\n",
      degrees, static_cast<unsigned long long>(noise_seed), threads);
  const char* sep = markdown ? " | " : "  ";
  std::printf("%s%-24s%s%-8s%s%6s%s%8s%s%8s%s%9s%s%9s%s%8s%s%8s%s%8s%s\n", markdown ? "| " : "",
              "method", sep, "size", sep, "fps", sep, "vol MiB", sep, "peak MiB", sep, "traj rms",
              sep, "traj max", sep, "mean mm", sep, "rms mm", sep, "p90 mm", markdown ? " |" : "");
  if (markdown) std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    std::printf("%s%-24s%s%-8s%s%6.1f%s%8.1f%s%8.1f%s%9.2f%s%9.2f%s%8.3f%s%8.3f%s%8.3f%s%s\n",
                markdown ? "| " : "", r.method.c_str(), sep, r.resolution.c_str(), sep, r.fps, sep,
                r.volume_mib, sep, r.peak_mib, sep, r.traj_rms_mm, sep, r.traj_max_mm, sep,
                r.mean_mm, sep, r.rms_mm, sep, r.p90_mm, markdown ? " |" : "", r.note.c_str());
  }
#if !defined(BOOTH_BENCH_OPENCV_RGBD)
  std::printf("OpenCV rgbd: not in this build (CMake did not find it)\n");
#endif
#if !defined(BOOTH_BENCH_OPEN3D)
  std::printf("Open3D: not in this build (CMake did not find it or OpenMP)\n");
#endif
  return 0;
}

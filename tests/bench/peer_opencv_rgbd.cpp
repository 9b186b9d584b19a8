// SPDX-License-Identifier: Apache-2.0
// The OpenCV rgbd peer of bench_recon (recon_peers.hpp): the one source that includes OpenCV.
//
// Tracking is cv::rgbd::FastICPOdometry frame to frame (the odometry this module offers on the
// CPU; KinFu's own frame-to-model pipeline is disabled in Debian's build), with its defaults
// (bilateral pre-filter, 3-level pyramid, 7 cm depth gate, 30 degree normal gate). Fusion is the
// dense cv::kinfu TSDF volume from cv::kinfu::makeVolume on the booth's grid. Its CPU volume
// extracts no mesh, so the surface is its zero-crossing points (fetchPointsNormals).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/rgbd.hpp>
#include <stdexcept>
#include <string>

#include "recon_peers.hpp"

namespace booth::bench {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

PeerResult run_opencv_rgbd(const std::vector<core::DepthImage>& frames,
                           const core::ReconSettings& volume, int threads) {
  PeerResult out;
  out.method = "OpenCV rgbd";
  if (frames.empty()) return out;
  cv::setNumThreads(threads);
  const core::DepthImage& f0 = frames.front();
  cv::Mat camera =
      (cv::Mat_<float>(3, 3) << static_cast<float>(f0.fx), 0.0f, static_cast<float>(f0.cx), 0.0f,
       static_cast<float>(f0.fy), static_cast<float>(f0.cy), 0.0f, 0.0f, 1.0f);
  const cv::Ptr<cv::rgbd::FastICPOdometry> odometry = cv::rgbd::FastICPOdometry::create(camera);
  const cv::kinfu::Intr intr(static_cast<float>(f0.fx), static_cast<float>(f0.fy),
                             static_cast<float>(f0.cx), static_cast<float>(f0.cy));

  // The volume's pose is its corner voxel's: the booth's grid, centred on volume_center_m.
  const int n = volume.volume_resolution;
  const Eigen::Vector3d corner =
      volume.volume_center_m - Eigen::Vector3d::Constant(0.5 * n * volume.voxel_size_m);
  cv::Matx44f vpose = cv::Matx44f::eye();
  for (int a = 0; a < 3; ++a) vpose(a, 3) = static_cast<float>(corner[a]);
  const cv::Ptr<cv::kinfu::Volume> tsdf = cv::kinfu::makeVolume(
      cv::kinfu::VolumeType::TSDF, static_cast<float>(volume.voxel_size_m), vpose, 0.25f,
      static_cast<float>(volume.truncation_m), volume.max_weight,
      static_cast<float>(volume.max_depth_m), cv::Vec3i(n, n, n));
  // n^3 voxels of an int8 TSDF and a uint8 weight (TsdfVoxel in OpenCV 4.6's rgbd/src/tsdf.hpp).
  out.volume_bytes = static_cast<std::size_t>(n) * n * n * 2;

  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  cv::Ptr<cv::rgbd::OdometryFrame> prev;
  double seconds = 0.0;
  cv::Mat depth_mm(f0.height, f0.width, CV_32FC1), depth_m(f0.height, f0.width, CV_32FC1);
  for (const core::DepthImage& f : frames) {
    const auto t0 = Clock::now();
    for (int v = 0; v < f.height; ++v) {
      auto* mm = depth_mm.ptr<float>(v);
      auto* m = depth_m.ptr<float>(v);
      for (int u = 0; u < f.width; ++u) {
        const float d = f.depth_mm[static_cast<std::size_t>(v) * f.width + u];
        mm[u] = d;
        m[u] = d * 1e-3f;  // 0 = no measurement, as KinFu's own frames give it
      }
    }
    cv::Ptr<cv::rgbd::OdometryFrame> cur =
        cv::rgbd::OdometryFrame::create(cv::Mat(), depth_m.clone());
    if (prev) {
      // Rt maps the source's (this frame's) points into the destination's (the previous frame).
      cv::Mat rt;
      if (odometry->compute(cur, prev, rt)) {
        Eigen::Matrix4d m;
        for (int r = 0; r < 4; ++r) {
          for (int c = 0; c < 4; ++c) m(r, c) = rt.at<double>(r, c);
        }
        pose = pose * Eigen::Isometry3d(m);
      }
    } else {
      odometry->prepareFrameCache(cur, cv::rgbd::OdometryFrame::CACHE_ALL);
    }
    cv::Matx44f cam;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) cam(r, c) = static_cast<float>(pose.matrix()(r, c));
    }
    tsdf->integrate(depth_mm, 1000.0f, cam, intr);
    seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    out.poses.push_back(pose);
    prev = cur;
  }
  out.fps = seconds > 0 ? static_cast<double>(frames.size()) / seconds : 0.0;

  cv::Mat points, normals;
  tsdf->fetchPointsNormals(points, normals);
  if (points.depth() != CV_32F || points.channels() < 3) {
    throw std::runtime_error("OpenCV rgbd peer: fetchPointsNormals gave type " +
                             std::to_string(points.type()) + ", not 3 or 4 floats");
  }
  const cv::Mat flat = points.reshape(1, static_cast<int>(points.total()));
  out.surface.positions.reserve(static_cast<std::size_t>(flat.rows));
  for (int i = 0; i < flat.rows; ++i) {
    const float* p = flat.ptr<float>(i);
    out.surface.positions.emplace_back(p[0], p[1], p[2]);
  }
  return out;
}

}  // namespace booth::bench

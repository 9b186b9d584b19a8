// SPDX-License-Identifier: Apache-2.0
#pragma once
// The peers of bench_recon, each in its own source file (one per vendor library) and compiled in
// only where CMake found the library (BOOTH_BENCH_OPENCV_RGBD, BOOTH_BENCH_OPEN3D): the product
// never links them. Every peer takes the same frames the booth took, with the booth's volume
// (centre, voxel size, resolution, truncation, weight cap), and hands back its poses and its
// surface in the reference frame (the first camera frame, metres).

#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "booth/core/mesh.hpp"
#include "booth/core/recon.hpp"

namespace booth::bench {

struct PeerResult {
  std::string method;
  double fps = 0.0;              // frames / (tracking + integration seconds), wall clock
  std::size_t volume_bytes = 0;  // the peer's voxel storage (how it is counted: see the source)
  std::vector<Eigen::Isometry3d> poses;  // camera to reference, one per frame
  core::TriMesh surface;  // a mesh, or (OpenCV) only its points in positions with no faces
};

// OpenCV 4 rgbd: cv::rgbd::FastICPOdometry frame to frame for tracking, a dense cv::kinfu TSDF
// volume (cv::kinfu::makeVolume, CPU) for fusion; its surface is the volume's zero-crossing points
// (fetchPointsNormals: the CPU TSDF volume extracts no mesh).
PeerResult run_opencv_rgbd(const std::vector<core::DepthImage>& frames,
                           const core::ReconSettings& volume, int threads);

// Open3D: t::geometry::VoxelBlockGrid (CPU, 16^3-voxel blocks, float TSDF and weight) fed with the
// given poses (the booth's); marching cubes by ExtractTriangleMesh.
PeerResult run_open3d_vbg(const std::vector<core::DepthImage>& frames,
                          const std::vector<Eigen::Isometry3d>& poses,
                          const core::ReconSettings& volume, int threads);

}  // namespace booth::bench

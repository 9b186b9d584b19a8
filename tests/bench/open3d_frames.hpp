// SPDX-License-Identifier: Apache-2.0
#pragma once
// What the benchmarks' Open3D peers (peer_open3d.cpp, bench_colour_open3d.cpp) hand Open3D for one
// frame: its depth image, intrinsics and extrinsic as tensors on the CPU. Included only by
// sources built with Open3D.

#include <open3d/core/Tensor.h>
#include <open3d/t/geometry/Image.h>

#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "booth/core/recon.hpp"

namespace booth::bench::open3d_frames {

// The frame's depth (millimetres, UInt16, height x width x 1).
inline open3d::t::geometry::Image depth_image(const core::DepthImage& f,
                                              const open3d::core::Device& device) {
  return open3d::t::geometry::Image(
      open3d::core::Tensor(f.depth_mm, {f.height, f.width, 1}, open3d::core::UInt16, device));
}

// The frame's pinhole intrinsics as Open3D's 3 x 3 matrix.
inline open3d::core::Tensor intrinsic(const core::DepthImage& f,
                                      const open3d::core::Device& device) {
  return open3d::core::Tensor::Init<double>({{f.fx, 0.0, f.cx}, {0.0, f.fy, f.cy}, {0.0, 0.0, 1.0}},
                                            device);
}

// Open3D's extrinsic (world to camera, 4 x 4) of a camera-to-reference pose.
inline open3d::core::Tensor extrinsic(const Eigen::Isometry3d& camera_to_reference,
                                      const open3d::core::Device& device) {
  const Eigen::Matrix4d w2c = camera_to_reference.inverse().matrix();
  std::vector<double> e(16);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) e[static_cast<std::size_t>(r * 4 + c)] = w2c(r, c);
  }
  return open3d::core::Tensor(e, {4, 4}, open3d::core::Float64, device);
}

}  // namespace booth::bench::open3d_frames

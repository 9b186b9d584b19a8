// SPDX-License-Identifier: Apache-2.0
// The Open3D peer of bench_recon (recon_peers.hpp): the one source that includes Open3D.
//
// t::geometry::VoxelBlockGrid on the CPU with float TSDF and weight in 16^3-voxel blocks at the
// booth's voxel size and truncation, fed with the booth's poses (Open3D's own odometry does not
// work in Debian's build); the frames go in unfiltered and uncropped, as to the other peer, up to
// the booth's maximum depth. Its surface is ExtractTriangleMesh at the library's default weight
// threshold (3).

#include <omp.h>

#include <open3d/core/Tensor.h>
#include <open3d/core/hashmap/HashMap.h>
#include <open3d/t/geometry/Image.h>
#include <open3d/t/geometry/TriangleMesh.h>
#include <open3d/t/geometry/VoxelBlockGrid.h>
#include <chrono>

#include "open3d_frames.hpp"
#include "recon_peers.hpp"

namespace booth::bench {
namespace {

namespace o3c = open3d::core;
namespace o3g = open3d::t::geometry;
using Clock = std::chrono::steady_clock;

constexpr int kBlockResolution = 16;
// Initial blocks (32 KiB each): the head's surface band at 1.25 mm voxels needs about 1,500; the
// hash map grows (rehashes) past it, and the reported memory is its capacity at the end.
constexpr int kBlockCount = 2000;

}  // namespace

PeerResult run_open3d_vbg(const std::vector<core::DepthImage>& frames,
                          const std::vector<Eigen::Isometry3d>& poses,
                          const core::ReconSettings& volume, int threads) {
  PeerResult out;
  out.method = "Open3D VBG, booth poses";
  if (frames.empty()) return out;
  omp_set_num_threads(threads);
  const o3c::Device cpu("CPU:0");
  o3g::VoxelBlockGrid vbg({"tsdf", "weight"}, {o3c::Float32, o3c::Float32}, {{1}, {1}},
                          static_cast<float>(volume.voxel_size_m), kBlockResolution, kBlockCount,
                          cpu);
  const auto trunc = static_cast<float>(volume.truncation_m / volume.voxel_size_m);
  const auto depth_max = static_cast<float>(volume.max_depth_m);
  double seconds = 0.0;
  const std::size_t n = std::min(frames.size(), poses.size());
  for (std::size_t k = 0; k < n; ++k) {
    const core::DepthImage& f = frames[k];
    const auto t0 = Clock::now();
    const o3g::Image depth = open3d_frames::depth_image(f, cpu);
    const o3c::Tensor intrinsic = open3d_frames::intrinsic(f, cpu);
    const o3c::Tensor extrinsic = open3d_frames::extrinsic(poses[k], cpu);
    const o3c::Tensor blocks =
        vbg.GetUniqueBlockCoordinates(depth, intrinsic, extrinsic, 1000.0f, depth_max, trunc);
    vbg.Integrate(blocks, depth, intrinsic, extrinsic, 1000.0f, depth_max, trunc);
    seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  out.fps = seconds > 0 ? static_cast<double>(n) / seconds : 0.0;
  out.poses.assign(poses.begin(), poses.begin() + static_cast<std::ptrdiff_t>(n));
  const std::size_t block_bytes =
      static_cast<std::size_t>(kBlockResolution * kBlockResolution * kBlockResolution) * 8;
  out.volume_bytes = static_cast<std::size_t>(vbg.GetHashMap().GetCapacity()) * block_bytes;

  const o3g::TriangleMesh mesh = vbg.ExtractTriangleMesh(3.0f);
  const o3c::Tensor vp = mesh.GetVertexPositions().To(o3c::Float32).Contiguous();
  const o3c::Tensor ti = mesh.GetTriangleIndices().To(o3c::Int64).Contiguous();
  const auto* pv = vp.GetDataPtr<float>();
  const auto* pt = ti.GetDataPtr<std::int64_t>();
  for (std::int64_t i = 0; i < vp.GetLength(); ++i) {
    out.surface.positions.emplace_back(pv[3 * i], pv[3 * i + 1], pv[3 * i + 2]);
  }
  for (std::int64_t i = 0; i < ti.GetLength(); ++i) {
    out.surface.faces.push_back({static_cast<std::uint32_t>(pt[3 * i]),
                                 static_cast<std::uint32_t>(pt[3 * i + 1]),
                                 static_cast<std::uint32_t>(pt[3 * i + 2])});
  }
  return out;
}

}  // namespace booth::bench

// SPDX-License-Identifier: Apache-2.0
// extract_mesh of the reconstruction (recon.hpp): marching cubes in its tetrahedral form (Kuhn's
// six tetrahedra a cube) over the observed bricks of the TSDF volume. See recon/volume.hpp.
#include <Eigen/LU>
#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <utility>

#include "volume.hpp"

namespace booth::core::recon_parts {

namespace {

// The six tetrahedra of a cube around its diagonal 0-7 (Kuhn): 0, e_i, e_i + e_j, 7.
constexpr int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};

// The mesh of one extraction: its vertices welded by lattice edge, its faces cube by cube.
class Mesher {
 public:
  explicit Mesher(const VolumeView& v) : v_(v) {}

  // Every cube of brick (bx, by, bz) whose corners all have weight (the last layer of the volume
  // has no cube).
  void brick(int bx, int by, int bz) {
    const int n = v_.n;
    for (int z = bz * kBrick; z < std::min(n - 1, (bz + 1) * kBrick); ++z) {
      for (int y = by * kBrick; y < std::min(n - 1, (by + 1) * kBrick); ++y) {
        for (int x = bx * kBrick; x < std::min(n - 1, (bx + 1) * kBrick); ++x) cube(x, y, z);
      }
    }
  }

  TriMesh take() { return std::move(mesh_); }

 private:
  // The cube at voxel (x, y, z): its six tetrahedra, when all eight corners were seen and the
  // surface crosses it.
  void cube(int x, int y, int z) {
    x_ = x;
    y_ = y;
    z_ = z;
    bool pos = false, neg = false;
    for (int c = 0; c < 8; ++c) {
      const std::size_t i = corner_index(c);
      if (v_.weight[i] == 0) return;
      f_[c] = v_.tsdf[i] * (1.0f / 32767.0f);
      (f_[c] < 0.0f ? neg : pos) = true;
    }
    if (!pos || !neg) return;
    for (const auto& pm : kPerm) tetrahedron(pm);
  }

  std::size_t corner_index(int c) const {
    return v_.index(x_ + (c & 1), y_ + ((c >> 1) & 1), z_ + ((c >> 2) & 1));
  }
  Eigen::Vector3d corner_pos(int c) const {
    return v_.origin + v_.voxel_size_m * Eigen::Vector3d(x_ + (c & 1) + 0.5,
                                                         y_ + ((c >> 1) & 1) + 0.5,
                                                         z_ + ((c >> 2) & 1) + 0.5);
  }

  // The welded vertex where the surface crosses the cube's edge from corner ca to corner cb (ca a
  // subset of cb's bits: the lattice edge from ca's voxel along cb ^ ca).
  std::uint32_t vertex_on(int ca, int cb) {
    const std::uint64_t key =
        static_cast<std::uint64_t>(corner_index(ca)) * 8 + static_cast<std::uint64_t>(ca ^ cb);
    const auto [it, fresh] =
        edge_vertex_.try_emplace(key, static_cast<std::uint32_t>(mesh_.positions.size()));
    if (fresh) {
      const Eigen::Vector3d pa = corner_pos(ca);
      const Eigen::Vector3d pb = corner_pos(cb);
      const double tt = f_[ca] / (f_[ca] - f_[cb]);
      mesh_.positions.push_back((pa + tt * (pb - pa)).cast<float>());
    }
    return it->second;
  }
  std::uint32_t edge(int a, int b) { return a < b ? vertex_on(a, b) : vertex_on(b, a); }

  // A face, turned to face toward positive TSDF (`grad`); none when two of its corners weld.
  void emit(std::uint32_t a, std::uint32_t b, std::uint32_t c, const Eigen::Vector3d& grad) {
    if (a == b || b == c || a == c) return;
    const Eigen::Vector3f nrm =
        (mesh_.positions[b] - mesh_.positions[a]).cross(mesh_.positions[c] - mesh_.positions[a]);
    if (nrm.cast<double>().dot(grad) < 0.0) std::swap(b, c);
    mesh_.faces.push_back({a, b, c});
  }

  // One of the cube's tetrahedra (corners 0, e_pm[0], e_pm[0] + e_pm[1], 7): its iso-triangle or
  // quad.
  void tetrahedron(const int (&pm)[3]) {
    const int c1 = 1 << pm[0];
    const int tet[4] = {0, c1, c1 | (1 << pm[1]), 7};
    int negs[4], poss[4], nn = 0, np = 0;
    for (int t : tet) (f_[t] < 0.0f ? negs[nn++] : poss[np++]) = t;
    if (nn == 0 || np == 0) return;
    // Outward = toward positive TSDF: the gradient of the linear interpolant on the
    // tetrahedron, to which its iso-triangle is exactly perpendicular.
    Eigen::Matrix3d edges;
    Eigen::Vector3d df;
    for (int e = 0; e < 3; ++e) {
      const int t = tet[e + 1];
      edges.row(e) = Eigen::Vector3d(t & 1, (t >> 1) & 1, (t >> 2) & 1);
      df[e] = static_cast<double>(f_[t] - f_[0]);
    }
    const Eigen::Vector3d grad = edges.inverse() * df;
    if (nn == 1) {
      emit(edge(negs[0], poss[0]), edge(negs[0], poss[1]), edge(negs[0], poss[2]), grad);
    } else if (np == 1) {
      emit(edge(poss[0], negs[0]), edge(poss[0], negs[1]), edge(poss[0], negs[2]), grad);
    } else {
      const std::uint32_t ac = edge(negs[0], poss[0]), ad = edge(negs[0], poss[1]),
                          bd = edge(negs[1], poss[1]), bc = edge(negs[1], poss[0]);
      emit(ac, ad, bd, grad);
      emit(ac, bd, bc, grad);
    }
  }

  const VolumeView& v_;
  TriMesh mesh_;
  std::unordered_map<std::uint64_t, std::uint32_t> edge_vertex_;
  int x_ = 0, y_ = 0, z_ = 0;  // the cube being meshed
  float f_[8] = {};            // its corners' TSDF, in [-1, 1]
};

}  // namespace

TriMesh VolumeView::extract() const {
  Mesher mesher(*this);
  for (int bz = 0; bz < nb; ++bz) {
    for (int by = 0; by < nb; ++by) {
      for (int bx = 0; bx < nb; ++bx) {
        if (brick_seen[(static_cast<std::size_t>(bz) * nb + by) * nb + bx])
          mesher.brick(bx, by, bz);
      }
    }
  }
  return mesher.take();
}

}  // namespace booth::core::recon_parts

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

TriMesh VolumeView::extract() const {
  TriMesh mesh;
  std::unordered_map<std::uint64_t, std::uint32_t> edge_vertex;
  const double vs = voxel_size_m;
  auto corner_pos = [&](int x, int y, int z) -> Eigen::Vector3d {
    return origin + vs * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
  };
  // The six tetrahedra of a cube around its diagonal 0-7 (Kuhn): 0, e_i, e_i + e_j, 7.
  static constexpr int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                      {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int bz = 0; bz < nb; ++bz) {
    for (int by = 0; by < nb; ++by) {
      for (int bx = 0; bx < nb; ++bx) {
        if (!brick_seen[(static_cast<std::size_t>(bz) * nb + by) * nb + bx]) continue;
        for (int z = bz * kBrick; z < std::min(n - 1, (bz + 1) * kBrick); ++z) {
          for (int y = by * kBrick; y < std::min(n - 1, (by + 1) * kBrick); ++y) {
            for (int x = bx * kBrick; x < std::min(n - 1, (bx + 1) * kBrick); ++x) {
              float f[8];
              bool ok = true, pos = false, neg = false;
              for (int c = 0; c < 8 && ok; ++c) {
                const std::size_t i = index(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1));
                if (weight[i] == 0) {
                  ok = false;
                  break;
                }
                f[c] = tsdf[i] * (1.0f / 32767.0f);
                (f[c] < 0.0f ? neg : pos) = true;
              }
              if (!ok || !pos || !neg) continue;
              auto vertex_on = [&](int ca, int cb) -> std::uint32_t {
                // ca is a subset of cb's bits: the lattice edge from ca's voxel along cb ^ ca.
                const std::uint64_t key =
                    static_cast<std::uint64_t>(
                        index(x + (ca & 1), y + ((ca >> 1) & 1), z + ((ca >> 2) & 1))) *
                        8 +
                    static_cast<std::uint64_t>(ca ^ cb);
                const auto [it, fresh] =
                    edge_vertex.try_emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
                if (fresh) {
                  const Eigen::Vector3d pa =
                      corner_pos(x + (ca & 1), y + ((ca >> 1) & 1), z + ((ca >> 2) & 1));
                  const Eigen::Vector3d pb =
                      corner_pos(x + (cb & 1), y + ((cb >> 1) & 1), z + ((cb >> 2) & 1));
                  const double tt = f[ca] / (f[ca] - f[cb]);
                  mesh.positions.push_back((pa + tt * (pb - pa)).cast<float>());
                }
                return it->second;
              };
              for (const auto& pm : kPerm) {
                const int c1 = 1 << pm[0];
                const int tet[4] = {0, c1, c1 | (1 << pm[1]), 7};
                int negs[4], poss[4], nn = 0, np = 0;
                for (int t : tet) (f[t] < 0.0f ? negs[nn++] : poss[np++]) = t;
                if (nn == 0 || np == 0) continue;
                // Outward = toward positive TSDF: the gradient of the linear interpolant on the
                // tetrahedron, to which its iso-triangle is exactly perpendicular.
                Eigen::Matrix3d edges;
                Eigen::Vector3d df;
                for (int e = 0; e < 3; ++e) {
                  const int t = tet[e + 1];
                  edges.row(e) = Eigen::Vector3d(t & 1, (t >> 1) & 1, (t >> 2) & 1);
                  df[e] = static_cast<double>(f[t] - f[0]);
                }
                const Eigen::Vector3d grad = edges.inverse() * df;
                auto emit = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
                  if (a == b || b == c || a == c) return;
                  const Eigen::Vector3f nrm = (mesh.positions[b] - mesh.positions[a])
                                                  .cross(mesh.positions[c] - mesh.positions[a]);
                  if (nrm.cast<double>().dot(grad) < 0.0) std::swap(b, c);
                  mesh.faces.push_back({a, b, c});
                };
                auto edge = [&](int a, int b) { return a < b ? vertex_on(a, b) : vertex_on(b, a); };
                if (nn == 1) {
                  emit(edge(negs[0], poss[0]), edge(negs[0], poss[1]), edge(negs[0], poss[2]));
                } else if (np == 1) {
                  emit(edge(poss[0], negs[0]), edge(poss[0], negs[1]), edge(poss[0], negs[2]));
                } else {
                  const std::uint32_t ac = edge(negs[0], poss[0]), ad = edge(negs[0], poss[1]),
                                      bd = edge(negs[1], poss[1]), bc = edge(negs[1], poss[0]);
                  emit(ac, ad, bd);
                  emit(ac, bd, bc);
                }
              }
            }
          }
        }
      }
    }
  }
  return mesh;
}

}  // namespace booth::core::recon_parts

// SPDX-License-Identifier: Apache-2.0
// Skeletons and skin weights: the checks, the four strongest influences, the transfer from one
// surface to another, and the PLY vertex properties that carry them (skin.hpp).

#include "booth/core/skin.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "booth/core/mesh_io.hpp"
#include "booth/core/surface_distance.hpp"

namespace booth::core {
namespace {

constexpr double kWeightSumTolerance = 1e-4;

// The skin at barycentric coordinates `bary` of a face whose corners have these skins.
VertexSkin blend(const std::array<const VertexSkin*, 3>& corners, const Vec3d& bary) {
  std::vector<std::pair<std::uint16_t, double>> influences;
  influences.reserve(3 * kSkinInfluences);
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t k = 0; k < kSkinInfluences; ++k) {
      const double w = bary[static_cast<Eigen::Index>(c)] * corners[c]->weights[k];
      if (w > 0.0) influences.emplace_back(corners[c]->joints[k], w);
    }
  }
  return strongest_influences(std::move(influences));
}

}  // namespace

std::optional<std::size_t> Skeleton::find(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return i;
  }
  return std::nullopt;
}

Vec3d Skeleton::local_offset(std::size_t j) const {
  const Joint& joint = joints[j];
  if (joint.parent < 0) return joint.position;
  return joint.position - joints[static_cast<std::size_t>(joint.parent)].position;
}

void check_skeleton(const Skeleton& skeleton, std::string_view source) {
  if (skeleton.empty()) throw SkinError(fmt::format("{}: the skeleton has no joints", source));
  if (skeleton.size() > kMaxJoints) {
    throw SkinError(
        fmt::format("{}: {} joints, more than {}", source, skeleton.size(), kMaxJoints));
  }
  std::set<std::string_view> names;
  for (std::size_t i = 0; i < skeleton.size(); ++i) {
    const Joint& j = skeleton.joints[i];
    if (j.name.empty()) throw SkinError(fmt::format("{}: joint {} has no name", source, i));
    if (!names.insert(j.name).second) {
      throw SkinError(fmt::format("{}: joint name '{}' is used twice", source, j.name));
    }
    if (j.parent < -1 || j.parent >= static_cast<int>(i)) {
      throw SkinError(
          fmt::format("{}: joint '{}' ({}) has parent {}: a parent must come before its child",
                      source, j.name, i, j.parent));
    }
    if (!j.position.allFinite()) {
      throw SkinError(fmt::format("{}: joint '{}' has a non-finite position", source, j.name));
    }
  }
}

VertexSkin strongest_influences(std::vector<std::pair<std::uint16_t, double>> influences) {
  std::sort(influences.begin(), influences.end());
  // Merge a joint named twice.
  std::vector<std::pair<std::uint16_t, double>> merged;
  for (const auto& [joint, w] : influences) {
    if (!(w > 0.0)) continue;
    if (!merged.empty() && merged.back().first == joint) {
      merged.back().second += w;
    } else {
      merged.emplace_back(joint, w);
    }
  }
  if (merged.empty()) throw SkinError("no influence with a positive weight");
  std::stable_sort(merged.begin(), merged.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  const std::size_t n = std::min(merged.size(), kSkinInfluences);
  double total = 0.0;
  for (std::size_t k = 0; k < n; ++k) total += merged[k].second;
  VertexSkin s;
  float sum = 0.0f;
  for (std::size_t k = 0; k < n; ++k) {
    s.joints[k] = merged[k].first;
    s.weights[k] = static_cast<float>(merged[k].second / total);
    sum += s.weights[k];
  }
  s.weights[0] += 1.0f - sum;  // the float rounding onto the strongest: the sum is 1 in float
  return s;
}

void check_skin(const SkinWeights& skin, std::size_t vertex_count, std::size_t joint_count,
                std::string_view source) {
  if (skin.size() != vertex_count) {
    throw SkinError(
        fmt::format("{}: {} skin entries for {} vertices", source, skin.size(), vertex_count));
  }
  for (std::size_t v = 0; v < skin.size(); ++v) {
    double sum = 0.0;
    for (std::size_t k = 0; k < kSkinInfluences; ++k) {
      const float w = skin[v].weights[k];
      if (!std::isfinite(w) || w < 0.0f) {
        throw SkinError(
            fmt::format("{}: vertex {}: weight{} = {} is not a weight", source, v, k, w));
      }
      if (w > 0.0f && skin[v].joints[k] >= joint_count) {
        throw SkinError(fmt::format("{}: vertex {}: joint{} = {}, but the skeleton has {} joints",
                                    source, v, k, skin[v].joints[k], joint_count));
      }
      sum += w;
    }
    if (std::abs(sum - 1.0) > kWeightSumTolerance) {
      throw SkinError(fmt::format("{}: vertex {}: weights sum to {:.6g}, not 1", source, v, sum));
    }
  }
}

SkinWeights transfer_skin(const TriMesh& source, const SkinWeights& source_skin,
                          const TriMesh& target) {
  SkinWeights out;
  out.reserve(target.vertex_count());
  for (const SurfacePlace& place : surface_places(source, target)) {
    // On a corner (what a halfedge collapse or a cleaner keeps): that vertex's skin, exactly.
    if (place.vertex) {
      out.push_back(source_skin[*place.vertex]);
      continue;
    }
    const Face& f = source.faces[place.face];
    out.push_back(blend({&source_skin[f[0]], &source_skin[f[1]], &source_skin[f[2]]}, place.bary));
  }
  return out;
}

void smooth_skin(const TriMesh& mesh, SkinWeights& skin, std::span<const std::uint8_t> fixed,
                 std::size_t joint_count, int iterations) {
  const std::size_t nv = mesh.vertex_count();
  std::vector<std::vector<std::uint32_t>> neighbours(nv);
  for (const Face& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      neighbours[f[k]].push_back(f[(k + 1) % 3]);
      neighbours[f[(k + 1) % 3]].push_back(f[k]);
    }
  }
  // Dense weights, joint by joint (each edge was listed from both of its faces: the mean is the
  // same with every neighbour counted twice).
  std::vector<float> w(nv * joint_count, 0.0f);
  for (std::size_t v = 0; v < nv; ++v) {
    for (std::size_t k = 0; k < kSkinInfluences; ++k) {
      if (skin[v].weights[k] > 0.0f) w[v * joint_count + skin[v].joints[k]] += skin[v].weights[k];
    }
  }
  std::vector<float> next = w;
  for (int it = 0; it < iterations; ++it) {
    for (std::size_t v = 0; v < nv; ++v) {
      if ((!fixed.empty() && fixed[v] != 0) || neighbours[v].empty()) continue;
      float* out = &next[v * joint_count];
      std::fill(out, out + joint_count, 0.0f);
      for (const std::uint32_t u : neighbours[v]) {
        const float* in = &w[u * joint_count];
        for (std::size_t j = 0; j < joint_count; ++j) out[j] += in[j];
      }
      const float n = static_cast<float>(neighbours[v].size());
      for (std::size_t j = 0; j < joint_count; ++j) out[j] /= n;
    }
    w.swap(next);
    // Fixed and isolated vertices were not written to `next`: keep both buffers equal there.
    next = w;
  }
  for (std::size_t v = 0; v < nv; ++v) {
    if ((!fixed.empty() && fixed[v] != 0) || neighbours[v].empty()) continue;
    std::vector<std::pair<std::uint16_t, double>> influences;
    for (std::size_t j = 0; j < joint_count; ++j) {
      if (w[v * joint_count + j] > 0.0f) {
        influences.emplace_back(static_cast<std::uint16_t>(j), w[v * joint_count + j]);
      }
    }
    skin[v] = strongest_influences(std::move(influences));
  }
}

void transform_skeleton(Skeleton& skeleton, const Eigen::Affine3d& transform) {
  for (Joint& j : skeleton.joints) j.position = transform * j.position;
}

namespace {

// The mesh of `path` and, when `optional` allows a file without them, its skin columns turned into
// a checked skin (empty when the file has none).
SkinnedMesh read_with_skin(const std::filesystem::path& path, bool optional) {
  std::vector<std::vector<double>> columns;
  SkinnedMesh out;
  out.mesh = read_mesh_columns(path, skin_property_names(), columns, optional);
  if (!columns.empty())
    out.skin = skin_from_columns(columns, out.mesh.vertex_count(), path.string());
  return out;
}

}  // namespace

std::vector<std::string> skin_property_names() {
  std::vector<std::string> names;
  for (std::size_t k = 0; k < kSkinInfluences; ++k) names.push_back(fmt::format("joint{}", k));
  for (std::size_t k = 0; k < kSkinInfluences; ++k) names.push_back(fmt::format("weight{}", k));
  return names;
}

SkinWeights skin_from_columns(std::span<const std::vector<double>> columns, std::size_t vertices,
                              const std::string& source) {
  SkinWeights skin(vertices);
  for (std::size_t v = 0; v < vertices; ++v) {
    for (std::size_t k = 0; k < kSkinInfluences; ++k) {
      const double joint = columns[k][v];
      if (!(joint >= 0.0 && joint <= static_cast<double>(kMaxJoints) &&
            joint == std::floor(joint))) {
        throw SkinError(
            fmt::format("{}: vertex {}: joint{} = {} is not a joint index", source, v, k, joint));
      }
      skin[v].joints[k] = static_cast<std::uint16_t>(joint);
      skin[v].weights[k] = static_cast<float>(columns[kSkinInfluences + k][v]);
    }
  }
  check_skin(skin, vertices, kMaxJoints, source);
  return skin;
}

std::vector<VertexColumn> skin_columns(const SkinWeights& skin) {
  const std::vector<std::string> names = skin_property_names();
  std::vector<VertexColumn> columns(names.size());
  for (std::size_t c = 0; c < names.size(); ++c) {
    columns[c].name = names[c];
    columns[c].type =
        c < kSkinInfluences ? VertexColumn::Type::kUInt16 : VertexColumn::Type::kFloat32;
    columns[c].values.resize(skin.size());
  }
  for (std::size_t v = 0; v < skin.size(); ++v) {
    for (std::size_t k = 0; k < kSkinInfluences; ++k) {
      columns[k].values[v] = skin[v].joints[k];
      columns[kSkinInfluences + k].values[v] = skin[v].weights[k];
    }
  }
  return columns;
}

SkinnedMesh read_skinned_mesh(const std::filesystem::path& path) {
  return read_with_skin(path, false);
}

void write_skinned_mesh(const std::filesystem::path& path, const TriMesh& mesh,
                        const SkinWeights& skin, bool binary) {
  const std::vector<VertexColumn> columns = skin_columns(skin);
  WriteOptions options;
  options.binary = binary;
  options.columns = columns;
  write_mesh(path, mesh, options);
}

}  // namespace booth::core

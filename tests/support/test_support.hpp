// SPDX-License-Identifier: Apache-2.0
#pragma once
// Small inline meshes for the tests: each is built by a formula whose expected properties are
// stated where it is used.

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <utility>

#include "booth/core/mesh.hpp"

namespace booth::test {

// True under BOOTH_REQUIRE_TOOLS=1 (firmware/scripts/dev test sets it, and so CI): a declared tool
// that is missing (node, the glTF-Validator) then fails its test instead of skipping it.
inline bool require_tools() {
  const char* s = std::getenv("BOOTH_REQUIRE_TOOLS");
  return s != nullptr && std::string(s) == "1";
}

inline std::filesystem::path data_path(const std::string& name) {
  return std::filesystem::path(BOOTH_TEST_DATA_DIR) / name;
}

// A folder of this test process's files, <gtest's temp dir>/<prefix><pid>, made at construction
// and removed with everything in it at destruction (the process's end, for a function static).
struct ScratchDir {
  std::filesystem::path path;
  explicit ScratchDir(const std::string& prefix)
      : path(std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};

// A regular tetrahedron: 4 vertices, 4 faces, closed, outward-facing.
inline core::TriMesh tetrahedron() {
  core::TriMesh m;
  m.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.faces = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  return m;
}

// A flat n x n grid of quads split into 2n^2 triangles in the z = 0 plane, spacing 1/n,
// facing +z. (n+1)^2 vertices; its boundary is one loop of 4n edges.
inline core::TriMesh grid(int n) {
  core::TriMesh m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      m.positions.emplace_back(static_cast<float>(i) / static_cast<float>(n),
                               static_cast<float>(j) / static_cast<float>(n), 0.0f);
    }
  }
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

// An icosphere of radius 1: the icosahedron (12 vertices, 20 faces) subdivided `levels` times,
// each level splitting every face in four and projecting the new vertices onto the sphere:
// 20 * 4^levels faces, 10 * 4^levels + 2 vertices, closed, genus 0.
inline core::TriMesh icosphere(int levels) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  core::TriMesh m;
  m.positions = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : m.positions) p.normalize();
  m.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      core::Vec3f p = (m.positions[a] + m.positions[b]).normalized();
      m.positions.push_back(p);
      auto id = static_cast<std::uint32_t>(m.positions.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<core::Face> next;
    for (const auto& f : m.faces) {
      std::uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    m.faces = std::move(next);
  }
  return m;
}

}  // namespace booth::test

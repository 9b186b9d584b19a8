// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the fusion of a head with a body (core/fusion.hpp) on small inputs built
// from the fuzz bytes (fuzz_bytes.hpp): two "cups" as in tests/unit/test_fusion.cpp (open
// cylinders closed at the far end by a fan, oriented outward), each with its own segment count
// (3-24), rows (1-6), radius, open and closed heights, a tilt and a radial jitter per vertex, plus
// random bands (width or rings), row limit and head flags; sometimes the loop given is rotated or
// reversed. Contract checked: fuse either throws FusionError ("fuse: ...") or returns a mesh that
// is clean (check_topology: manifold, no duplicate or degenerate face, consistently oriented),
// closed and one component, with one flag per vertex and the counts its report gives; anything
// else (a crash, another exception, a broken contract) is a finding.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string_view>
#include <vector>

#include "booth/core/fusion.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/topology.hpp"
#include "fuzz_bytes.hpp"

namespace {

using booth::core::TriMesh;
using booth::fuzz::Bytes;

double signed_volume(const TriMesh& m) {
  double v = 0.0;
  for (const booth::core::Face& f : m.faces) {
    v += m.positions[f[0]].cast<double>().dot(
        m.positions[f[1]].cast<double>().cross(m.positions[f[2]].cast<double>()));
  }
  return v / 6.0;
}

TriMesh cup(Bytes& in, float y_open, float y_closed) {
  const unsigned n = in.range(3, 24), rings = in.range(1, 6);
  const float radius = in.grid(0.2f, 2.0f), tilt = in.grid(-0.5f, 0.5f);
  const float jitter = in.bit() ? in.grid(0.0f, 0.3f) : 0.0f;
  TriMesh m;
  for (unsigned k = 0; k <= rings; ++k) {
    const float y =
        y_open + (y_closed - y_open) * static_cast<float>(k) / static_cast<float>(rings);
    for (unsigned i = 0; i < n; ++i) {
      const double a = 2.0 * std::numbers::pi * i / n;
      const float r = radius * (1.0f + jitter * in.grid(-1.0f, 1.0f));
      const float x = r * static_cast<float>(std::cos(a)), z = r * static_cast<float>(std::sin(a));
      m.positions.emplace_back(x, y + tilt * x, z);
    }
  }
  const auto apex = static_cast<std::uint32_t>(m.positions.size());
  m.positions.emplace_back(0.0f, y_closed, 0.0f);
  for (unsigned k = 0; k < rings; ++k) {
    for (unsigned i = 0; i < n; ++i) {
      const std::uint32_t a = k * n + i, b = k * n + (i + 1) % n;
      m.faces.push_back({a, b, b + n});
      m.faces.push_back({a, b + n, a + n});
    }
  }
  for (unsigned i = 0; i < n; ++i)
    m.faces.push_back({rings * n + i, rings * n + (i + 1) % n, apex});
  TriMesh closed = m;
  (void)booth::core::fill_all_holes(closed);
  if (signed_volume(closed) < 0.0) {
    for (booth::core::Face& f : m.faces) std::swap(f[1], f[2]);
  }
  return m;
}

booth::core::BoundaryLoop loop_of(const TriMesh& m, Bytes& in) {
  booth::core::BoundaryLoop loop = booth::core::boundary_loops(m).at(0);
  const std::uint8_t how = in.u8();
  if (how < 16) std::reverse(loop.vertices.begin(), loop.vertices.end());
  if (how >= 16 && how < 64) {
    std::rotate(loop.vertices.begin(),
                loop.vertices.begin() + static_cast<std::ptrdiff_t>(how % loop.vertices.size()),
                loop.vertices.end());
  }
  return loop;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // BOOTH_FUZZ_VERBOSE=1: one line per input saying what became of it (to see how much of a
  // corpus gets past the input checks).
  static const bool verbose = std::getenv("BOOTH_FUZZ_VERBOSE") != nullptr;
  Bytes in(data, size);
  const float gap = in.grid(-0.5f, 1.0f);
  const TriMesh head = cup(in, 0.0f, in.grid(0.3f, 2.0f));
  const TriMesh body = cup(in, -gap, -gap - in.grid(0.3f, 2.0f));
  const booth::core::BoundaryLoop head_loop = loop_of(head, in);
  const booth::core::BoundaryLoop body_loop = loop_of(body, in);

  booth::core::FusionParams params;
  if (in.bit()) {
    params.band_width = 0.0;
    params.band_rings = in.range(0, 3);
  } else {
    params.band_width = in.grid(0.0f, 0.5f);
  }
  params.variant =
      in.bit() ? booth::core::FusionVariant::kOriginal : booth::core::FusionVariant::kImproved;
  std::vector<std::uint8_t> flags;
  if (in.bit()) {
    for (std::size_t v = 0; v < head.positions.size(); ++v)
      flags.push_back(static_cast<std::uint8_t>(in.u8() & 1u));
  }

  booth::core::FusionResult r;
  try {
    r = booth::core::fuse(head, head_loop, body, body_loop, params, flags);
  } catch (const booth::core::FusionError& e) {
    if (std::string_view(e.what()).substr(0, 6) != "fuse: ") std::abort();
    if (verbose) std::fprintf(stderr, "  refused: %s\n", e.what());
    return 0;
  }
  if (verbose) {
    std::fprintf(stderr, "  fused: %zu faces, Fc %zu vertices%s%s\n", r.mesh.faces.size(),
                 r.report.fc_vertices,
                 r.report.fallback.empty() ? "" : ", fell back: ", r.report.fallback.c_str());
  }
  const auto topo = booth::core::check_topology(r.mesh);
  if (!topo.clean() || topo.boundary_edges != 0 || topo.components != 1) std::abort();
  if (r.flags.size() != r.mesh.positions.size()) std::abort();
  if (r.report.output_faces != r.mesh.faces.size()) std::abort();
  if (r.report.output_vertices != r.mesh.positions.size()) std::abort();
  if (!flags.empty()) {
    // Head vertices keep their flag; body and transition vertices get 0: no more flags than given.
    const auto given = std::count(flags.begin(), flags.end(), 1);
    if (std::count(r.flags.begin(), r.flags.end(), 1) > given) std::abort();
  }
  return 0;
}

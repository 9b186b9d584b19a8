// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the simplifier (core/simplify.hpp) on small meshes built from the input
// (fuzz_bytes.hpp): either a height field over a grid of up to 9 x 9 vertices, each quad split
// along the diagonal the input picks, or up to 48 triangles over up to 40 vertices at grid points,
// optionally through core::repair. Then random parameters: a rate or a face target, the curvature
// weight, the normal limit, the placement, preserve weights and lock flags. Contract checked:
//   - a clean input (check_topology) is simplified without an exception, and the output is clean
//     too (no non-manifold edge or vertex, no duplicate or degenerate face, consistent
//     orientation), has no more boundary edges than the input, at most the target's faces unless
//     stopped early, and the counts the report gives;
//   - an input that is not clean is either simplified or refused with std::invalid_argument
//     ("simplify: ...");
// anything else (a crash, another exception, a broken contract) is a finding.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "booth/core/clean.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/topology.hpp"
#include "fuzz_bytes.hpp"

namespace {

using booth::core::TriMesh;
using booth::fuzz::Bytes;

TriMesh height_field(Bytes& in) {
  const unsigned w = in.range(1, 8), h = in.range(1, 8);
  TriMesh m;
  for (unsigned j = 0; j <= h; ++j) {
    for (unsigned i = 0; i <= w; ++i) {
      m.positions.emplace_back(static_cast<float>(i), static_cast<float>(j), in.grid(-2.0f, 2.0f));
    }
  }
  auto id = [w](unsigned i, unsigned j) { return static_cast<std::uint32_t>(j * (w + 1) + i); };
  for (unsigned j = 0; j < h; ++j) {
    for (unsigned i = 0; i < w; ++i) {
      if (in.bit()) {
        m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        m.faces.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
        m.faces.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  }
  return m;
}

TriMesh triangle_soup(Bytes& in) {
  const unsigned nv = in.range(3, 40), nf = in.range(1, 48);
  TriMesh m;
  for (unsigned v = 0; v < nv; ++v) {
    m.positions.emplace_back(in.grid(-1.0f, 1.0f), in.grid(-1.0f, 1.0f), in.grid(-1.0f, 1.0f));
  }
  for (unsigned f = 0; f < nf; ++f) {
    m.faces.push_back({in.u8() % nv, in.u8() % nv, in.u8() % nv});
  }
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // BOOTH_FUZZ_VERBOSE=1: one line per input saying what became of it (to see how much of a
  // corpus reaches the simplifier with a clean mesh).
  static const bool verbose = std::getenv("BOOTH_FUZZ_VERBOSE") != nullptr;
  Bytes in(data, size);
  const unsigned mode = in.u8() % 3;
  TriMesh mesh = mode == 0 ? height_field(in) : triangle_soup(in);
  if (mode == 1) (void)booth::core::repair(mesh);
  if (mesh.faces.empty()) return 0;

  booth::core::SimplifyParams params;
  if (in.bit()) {
    params.rate = static_cast<double>(in.u8()) / 256.0;
  } else {
    params.target_faces = in.u8() % (mesh.faces.size() + 1);
  }
  params.curvature_weight = static_cast<double>(in.u8()) / 64.0;
  params.max_normal_change_deg = 1.0 + 179.0 * static_cast<double>(in.u8()) / 255.0;
  // One byte, as before the third mode: bit 0 places, bit 1 chooses how (the corpus keeps its
  // meaning up to that choice).
  const std::uint8_t place = in.u8();
  params.placement = (place & 1u) == 0   ? booth::core::Placement::kHalfedge
                     : (place & 2u) == 0 ? booth::core::Placement::kQuadric
                                         : booth::core::Placement::kCandidates;
  params.seed = in.u8();
  std::vector<float> preserve;
  std::vector<std::uint8_t> locked;
  const std::uint8_t extras = in.u8();
  if ((extras & 1u) != 0) {
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
      const std::uint8_t b = in.u8();
      preserve.push_back(b < 128 ? -1.0f : static_cast<float>(b - 128) / 16.0f);
    }
    params.preserve = preserve;
  }
  if ((extras & 2u) != 0) {
    for (std::size_t v = 0; v < mesh.positions.size(); ++v)
      locked.push_back(in.u8() < 32 ? std::uint8_t{1} : std::uint8_t{0});
    params.locked = locked;
  }

  const auto before = booth::core::check_topology(mesh);
  const std::size_t input_faces = mesh.faces.size();
  booth::core::SimplifyReport report;
  if (!before.clean()) {
    try {
      report = booth::core::simplify(mesh, params);
    } catch (const std::invalid_argument& e) {
      if (std::string_view(e.what()).substr(0, 10) != "simplify: ") std::abort();
      if (verbose) std::fprintf(stderr, "  unclean input refused: %s\n", e.what());
      return 0;
    }
    if (verbose) std::fprintf(stderr, "  unclean input simplified\n");
    return 0;
  }
  report = booth::core::simplify(mesh, params);
  if (verbose) {
    std::fprintf(stderr, "  clean input: %zu -> %zu faces%s\n", input_faces, mesh.faces.size(),
                 report.stopped_early ? " (stopped early)" : "");
  }
  const auto after = booth::core::check_topology(mesh);
  if (!after.clean()) std::abort();
  if (after.boundary_edges > before.boundary_edges) std::abort();
  if (report.output_faces != mesh.faces.size() || report.input_faces != input_faces) std::abort();
  if (report.output_vertices != mesh.positions.size()) std::abort();
  if (mesh.faces.size() > input_faces) std::abort();
  if (!report.stopped_early && mesh.faces.size() > report.target_faces) std::abort();
  for (const auto& f : mesh.faces) {
    for (std::uint32_t v : f) {
      if (v >= mesh.positions.size()) std::abort();
    }
  }
  for (const auto& p : mesh.positions) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) std::abort();
  }
  return 0;
}

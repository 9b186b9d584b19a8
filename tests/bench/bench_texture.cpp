// SPDX-License-Identifier: Apache-2.0
// bench_texture: what each LOD level's baked baseColorTexture (core/texture_bake.hpp) buys over
// the level's vertex colours (COLOR_0, what the booth wrote before), on the same levels of the
// same coloured mesh: by default the bundled head painted in each palette (core/paint.hpp); with
// --mesh, any coloured PLY (a fused avatar from `booth fuse`). For each level of the LOD chain
// (build_lod_set with boothd's ladder, config/ladders/crowd.toml):
//   dE76:   at random points of the level's surface (area-weighted, fixed seed), the colour the
//           level shows there against the input's colour at its closest point: the texture
//           sampled bilinearly at the point's UV, or the vertex colours interpolated; median, 90th
//           and 99th percentiles (a painted head is mostly one skin colour: its features are the
//           tail);
//   verts:  the level's vertices, and the file's (a vertex is written once per chart it lies in);
//   ms:     the atlas and the bake of the level.
// The peer is the level's own vertex colours: Debian packages no atlas library (its Open3D is
// built without UVAtlas: docs/decisions.md, "The LOD levels' textures").
// Usage: bench_texture [--mesh FILE.ply [--above Y]] [--ladder FILE.toml] [--samples N]
//                      [--markdown]

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "booth/config/lod_ladder.hpp"
#include "booth/core/attributes.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/paint.hpp"
#include "booth/core/surface_distance.hpp"
#include "booth/core/texture_bake.hpp"

namespace {

using namespace booth;  // NOLINT(google-build-using-namespace): a benchmark's main file

struct Options {
  std::string mesh;
  std::string ladder = std::string(BOOTH_SOURCE_DIR) + "/config/ladders/crowd.toml";
  std::size_t samples = 20000;
  double above = -1e9;  // only the surface above this height (m, +Y)
  int texture_size = core::LodParams{}.max_texture_size;
  bool markdown = false;
};

struct Sample {
  std::size_t face = 0;
  core::Vec3d bary;
};

// Area-weighted random points of the mesh's faces whose centres lie above `above` (m, +Y).
std::vector<Sample> surface_samples(const core::TriMesh& mesh, std::size_t n, double above) {
  std::vector<double> cumulative;
  double total = 0.0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const core::Face& face = mesh.faces[f];
    const double y =
        (mesh.positions[face[0]].y() + mesh.positions[face[1]].y() + mesh.positions[face[2]].y()) /
        3.0;
    if (y > above) total += core::face_cross(mesh, f).norm();
    cumulative.push_back(total);
  }
  if (!(total > 0.0)) {
    throw std::invalid_argument("no surface above " + std::to_string(above) + " m to measure");
  }
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Sample> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double at = unit(rng) * total;
    const auto f = static_cast<std::size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), at) - cumulative.begin());
    double a = unit(rng), b = unit(rng);
    if (a + b > 1.0) {
      a = 1.0 - a;
      b = 1.0 - b;
    }
    out.push_back({std::min(f, mesh.faces.size() - 1), core::Vec3d(1.0 - a - b, a, b)});
  }
  return out;
}

// The input's colour at the point closest to p.
core::Rgb8 truth_at(const core::AttributedMesh& input, const core::TriangleBvh& bvh,
                    const core::Vec3d& p) {
  const core::TriangleBvh::Hit hit = bvh.closest(p);
  const core::Face& f = input.mesh.faces[hit.face];
  const core::Vec3d w = core::barycentric(hit.point, input.mesh.positions[f[0]].cast<double>(),
                                          input.mesh.positions[f[1]].cast<double>(),
                                          input.mesh.positions[f[2]].cast<double>());
  return core::interpolate(input.colours[f[0]], input.colours[f[1]], input.colours[f[2]], w);
}

struct Errors {
  double median = 0.0;
  double p90 = 0.0;
  double p99 = 0.0;
};

Errors summarise(std::vector<double> e) {
  std::sort(e.begin(), e.end());
  return {e[e.size() / 2], e[e.size() * 9 / 10], e[e.size() * 99 / 100]};
}

// The vertices a file holds for a level textured through `corner_uv`: one per distinct (vertex,
// UV).
std::size_t file_vertices(const core::TriMesh& mesh,
                          const std::vector<std::array<core::Vec2f, 3>>& corner_uv) {
  std::set<std::tuple<std::uint32_t, float, float>> copies;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      copies.emplace(mesh.faces[f][k], corner_uv[f][k].x(), corner_uv[f][k].y());
    }
  }
  return copies.size();
}

struct Measured {
  Errors textured;
  Errors per_vertex;
};

// The level's colour error through its texture and through its vertex colours (see above).
Measured measure(const core::AttributedMesh& input, const core::TriangleBvh& bvh,
                 const core::LodLevel& l, const core::UvAtlas& atlas, const core::Texture& texture,
                 const Options& o) {
  std::vector<double> textured, per_vertex;
  for (const Sample& s : surface_samples(l.mesh, o.samples, o.above)) {
    const core::Face& f = l.mesh.faces[s.face];
    core::Vec3d p = core::Vec3d::Zero();
    core::Vec2f uv = core::Vec2f::Zero();
    for (int k = 0; k < 3; ++k) {
      p += s.bary[k] * l.mesh.positions[f[k]].cast<double>();
      uv += static_cast<float>(s.bary[k]) * atlas.corner_uv[s.face][k];
    }
    const core::Rgb8 truth = truth_at(input, bvh, p);
    textured.push_back(core::delta_e76(core::sample_gltf_texture(texture, uv), truth));
    per_vertex.push_back(core::delta_e76(
        core::interpolate(l.colours[f[0]], l.colours[f[1]], l.colours[f[2]], s.bary), truth));
  }
  return {summarise(textured), summarise(per_vertex)};
}

void print_row(const Options& o, const std::string& name, std::size_t i, const core::LodLevel& l,
               int size, std::size_t file_verts, const Measured& m, double ms) {
  const char* format =
      o.markdown ? "| %s | %zu | %zu | %zu | %d | %zu | %.2f / %.2f / %.1f | %.2f / %.2f / %.1f | "
                   "%.0f |\n"
                 : "%-6s %3zu %7zu %7zu %5d %6zu  %5.2f / %5.2f / %5.1f  %5.2f / %5.2f / %5.1f "
                   "%7.0f\n";
  std::printf(format, name.c_str(), i, l.mesh.faces.size(), l.mesh.positions.size(), size,
              file_verts, m.textured.median, m.textured.p90, m.textured.p99, m.per_vertex.median,
              m.per_vertex.p90, m.per_vertex.p99, ms);
}

void run(const std::string& name, const core::AttributedMesh& input, const Options& o) {
  const config::LodLadder ladder = config::load_lod_ladder(o.ladder);
  core::LodParams params;
  params.colours = input.colours;
  params.max_texture_size = o.texture_size;
  const core::LodSet set = core::build_lod_set(input.mesh, ladder, params);
  const core::TriangleBvh bvh(input.mesh);
  for (std::size_t i = 0; i < set.levels.size(); ++i) {
    const core::LodLevel& l = set.levels[i];
    print_row(o, name, i, l, l.texture.width, file_vertices(l.mesh, l.atlas.corner_uv),
              measure(input, bvh, l, l.atlas, l.texture, o), l.texture_ms);
  }
}

core::AttributedMesh painted_head(const core::HeadPalette& palette) {
  core::AttributedMesh head;
  head.mesh =
      core::read_attributed_mesh(std::string(BOOTH_SOURCE_DIR) + "/tests/data/igea-head.ply").mesh;
  core::HeadFrameParams params;
  params.up_hint = core::Vec3d::UnitY();
  params.viewpoint = core::Vec3d(0.0, 0.0, 10.0);
  head.colours =
      core::paint_head(head.mesh, core::head_frame(head.mesh, params).frame, palette).colours;
  return head;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"bench_texture: the LOD levels' baked textures against their vertex colours"};
  app.add_option("--mesh", o.mesh, "a coloured PLY (default: the bundled head, painted)");
  app.add_option("--ladder", o.ladder, "the LOD ladder")->capture_default_str();
  app.add_option("--samples", o.samples, "surface samples per level")->capture_default_str();
  app.add_option("--above", o.above,
                 "measure only the surface above this height, m (a fused avatar's head: its neck)");
  app.add_option("--texture-size", o.texture_size, "LodParams::max_texture_size")
      ->capture_default_str();
  app.add_flag("--markdown", o.markdown, "a Markdown table");
  CLI11_PARSE(app, argc, argv);

  if (o.markdown) {
    std::printf(
        "| mesh | lod | faces | verts | texture | file verts | dE texture (median / p90 / "
        "p99) | dE COLOR_0 (median / p90 / p99) | ms |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  } else {
    std::printf("%-6s %3s %7s %7s %5s %6s  %-21s  %-21s %7s\n", "mesh", "lod", "faces", "verts",
                "tex", "fverts", "dE texture", "dE COLOR_0", "ms");
  }
  if (!o.mesh.empty()) {
    const core::AttributedMesh input = core::read_attributed_mesh(o.mesh);
    if (input.colours.empty()) {
      std::fprintf(stderr, "bench_texture: %s has no vertex colours\n", o.mesh.c_str());
      return 2;
    }
    run("mesh", input, o);
    return 0;
  }
  for (const char* name : {"light", "dark"}) run(name, painted_head(core::head_palette(name)), o);
  return 0;
}

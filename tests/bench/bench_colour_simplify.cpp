// SPDX-License-Identifier: Apache-2.0
// bench_colour_simplify: what the simplifier's colour term (SimplifyParams::colour_weight) buys on
// painted heads, beside the peers that keep their input's vertices (meshoptimizer, OpenMesh's
// Decimater: their survivors keep their colours as the booth's do). The bundled head painted in
// each palette (core/paint.hpp), simplified from its 268,686 faces to each target, then
//   dE76: each fine vertex's painted colour against the level's colour at its closest point (the
//         colour a viewer sees where the fine surface was): median and 90th percentile;
//   RMS:  the two-sided surface distance to the fine head, mm (the geometry the colour costs);
//   ms:   the simplification call alone.
// Usage: bench_colour_simplify [MESH] [--targets N...] [--weights W...] [--markdown]

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/paint.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/surface_distance.hpp"
#include "methods.hpp"

namespace {

using namespace booth;  // NOLINT(google-build-using-namespace): a benchmark's main file
using Clock = std::chrono::steady_clock;

struct Options {
  std::string mesh = std::string(BOOTH_SOURCE_DIR) + "/tests/data/igea-head.ply";
  std::vector<std::size_t> targets{43000, 5000, 1200};
  std::vector<double> weights{0.0, 0.03, 0.1, 0.3, 1.0};
  bool markdown = false;
};

struct Row {
  std::string method;
  std::string palette;
  std::size_t faces = 0;
  core::ColourError error;
  double rms_mm = 0.0;
  double ms = 0.0;
};

core::VertexColours paint(const core::TriMesh& mesh, const core::HeadPalette& palette) {
  core::HeadFrameParams params;
  params.up_hint = core::Vec3d::UnitY();
  params.viewpoint = core::Vec3d(0.0, 0.0, 10.0);
  return core::paint_head(mesh, core::head_frame(mesh, params).frame, palette).colours;
}

Row measure(const std::string& method, const std::string& palette, const core::TriMesh& fine,
            const core::VertexColours& colours, bench::PreparedRun& run) {
  Row row;
  row.method = method;
  row.palette = palette;
  const auto t0 = Clock::now();
  run.run();
  row.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const core::TriMesh level = run.result();
  row.faces = level.faces.size();
  // The level's vertices are fine vertices (each keeps its colour: transfer_colours takes a
  // coinciding vertex's own), then what the level shows at each fine vertex's closest point.
  const core::VertexColours level_colours = core::transfer_colours(fine, colours, level);
  row.error = core::colour_error(fine, colours, level, level_colours);
  row.rms_mm = core::surface_distance(fine, level).rms * 1000.0;
  return row;
}

void print(const std::vector<Row>& rows, bool markdown) {
  const char* head =
      markdown ? "| palette | method | faces | dE median | dE p90 | RMS mm | ms |\n"
                 "| --- | --- | ---: | ---: | ---: | ---: | ---: |\n"
               : "palette  method                  faces   dE med  dE p90  RMS mm      ms\n";
  std::fputs(head, stdout);
  for (const Row& r : rows) {
    if (markdown) {
      std::printf("| %s | %s | %zu | %.2f | %.2f | %.4f | %.0f |\n", r.palette.c_str(),
                  r.method.c_str(), r.faces, r.error.median, r.error.p90, r.rms_mm, r.ms);
    } else {
      std::printf("%-8s %-22s %6zu  %7.2f %7.2f %7.4f %7.0f\n", r.palette.c_str(), r.method.c_str(),
                  r.faces, r.error.median, r.error.p90, r.rms_mm, r.ms);
    }
  }
}

int run(const Options& o) {
  const core::TriMesh fine = core::read_mesh(o.mesh);
  std::printf("bench_colour_simplify: %s, %zu faces\n", o.mesh.c_str(), fine.faces.size());
  std::vector<Row> rows;
  for (const core::HeadPalette& palette : core::head_palettes()) {
    const core::VertexColours colours = paint(fine, palette);
    for (const std::size_t target : o.targets) {
      for (const double w : o.weights) {
        core::SimplifyParams p;
        p.target_faces = target;
        p.colours = colours;
        p.colour_weight = w;
        char name[48];
        std::snprintf(name, sizeof name, "booth colour %.3g", w);
        rows.push_back(measure(name, palette.name, fine, colours, *bench::prepare_booth(fine, p)));
      }
      rows.push_back(measure("meshoptimizer", palette.name, fine, colours,
                             *bench::prepare_meshopt(fine, target)));
      rows.push_back(measure("OpenMesh ModQuadric", palette.name, fine, colours,
                             *bench::prepare_openmesh(fine, target)));
    }
  }
  print(rows, o.markdown);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"The simplifier's colour term on painted heads, beside meshoptimizer and OpenMesh"};
  app.add_option("mesh", o.mesh, "Input mesh (PLY, OBJ, OFF)")->capture_default_str();
  app.add_option("--targets", o.targets, "Face counts to simplify to")->capture_default_str();
  app.add_option("--weights", o.weights, "The booth's colour weights to run")
      ->capture_default_str();
  app.add_flag("--markdown", o.markdown, "Print the table as Markdown");
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_colour_simplify: %s\n", e.what());
    return 1;
  }
}

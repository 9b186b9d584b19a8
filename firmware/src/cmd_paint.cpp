// SPDX-License-Identifier: Apache-2.0
// `booth paint HEAD OUT.ply`: the head painted procedurally (core/paint.hpp), written as a PLY with
// per-vertex red, green and blue: the colour truth for the virtual Kinect's RGB camera and the
// colour targets (issue 17), made from the bundled head scan, which has no colour.

#include <spdlog/fmt/fmt.h>

#include <CLI/CLI.hpp>
#include <array>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/paint.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"
#include "vector_options.hpp"

namespace booth::firmware {
namespace {

struct PaintOptions {
  std::filesystem::path head, out, report;
  std::string palette = "light";
  // The booth's frame (+Y up, facing +Z), as the bundled head and booth fuse's heads are.
  std::string up = "0,1,0";
  std::string viewpoint = "0,0,10";
};

core::HeadFrameParams frame_params(const PaintOptions& o) {
  core::HeadFrameParams params;
  params.up_hint = parse_vec3(o.up);
  if (!params.up_hint) throw CLI::ValidationError("--up", "\"" + o.up + "\": expected x,y,z");
  const std::optional<core::Vec3d> view = parse_vec3(o.viewpoint);
  if (!view) throw CLI::ValidationError("--viewpoint", "\"" + o.viewpoint + "\": expected x,y,z");
  params.viewpoint = *view;
  return params;
}

// How many vertices each region got.
std::array<std::size_t, 7> region_counts(const core::PaintedHead& painted) {
  std::array<std::size_t, 7> n{};
  for (const core::PaintRegion r : painted.regions) ++n[static_cast<std::size_t>(r)];
  return n;
}

void write_paint_report(const PaintOptions& o, const core::HeadFrame& f,
                        const std::array<std::size_t, 7>& counts, std::size_t vertices) {
  nlohmann::json regions = nlohmann::json::object();
  for (std::size_t k = 0; k < counts.size(); ++k) {
    regions[std::string(core::to_string(static_cast<core::PaintRegion>(k)))] = counts[k];
  }
  const nlohmann::json j = {{"head", o.head.string()},    {"output", o.out.string()},
                            {"palette", o.palette},       {"vertices", vertices},
                            {"regions", regions},         {"up", vec_json(f.up)},
                            {"front", vec_json(f.front)}, {"height", f.height}};
  write_json_report(o.report, j);
}

void run_paint(const PaintOptions& o) {
  check_outputs({o.head}, {{"OUT", o.out, {".ply"}}, {"--report", o.report, kJsonExtension}});
  const core::HeadFrameParams params = frame_params(o);
  const core::HeadPalette& palette = core::head_palette(o.palette);  // one of them: --palette
  const core::TriMesh head = core::read_mesh(o.head);
  const core::HeadFrameReport hf = core::head_frame(head, params);
  const core::PaintedHead painted = core::paint_head(head, hf.frame, palette);
  core::write_coloured_mesh(o.out, head, painted.colours);
  const std::array<std::size_t, 7> counts = region_counts(painted);
  fmt::print("{} -> {} (palette {}, {} vertices)\n", o.head.string(), o.out.string(), o.palette,
             head.vertex_count());
  for (std::size_t k = 0; k < counts.size(); ++k) {
    fmt::print("  {:<7} {} vertices\n", core::to_string(static_cast<core::PaintRegion>(k)),
               counts[k]);
  }
  if (!o.report.empty()) write_paint_report(o, hf.frame, counts, head.vertex_count());
}

}  // namespace

void add_paint_command(CLI::App& app) {
  auto o = std::make_shared<PaintOptions>();
  CLI::App* cmd = app.add_subcommand(
      "paint",
      "Paint a head procedurally (skin, hair, brows, lips, eyes; placed from its head frame, as\n"
      "the mask presets are) and write it as a PLY with per-vertex red, green and blue: the\n"
      "colour truth the virtual Kinect's RGB camera films. HEAD is in the booth's frame (metres,\n"
      "+Y up, facing +Z) unless --up and --viewpoint say otherwise.");
  cmd->add_option("HEAD", o->head, "head mesh (.ply, .obj or .off)")->required()->type_name("FILE");
  cmd->add_option("OUT", o->out, "the painted head (.ply)")->required()->type_name("FILE.ply");
  std::vector<std::string> palettes;
  for (const core::HeadPalette& p : core::head_palettes()) palettes.push_back(p.name);
  cmd->add_option("--palette", o->palette, "skin, hair and eye colours")
      ->check(CLI::IsMember(palettes))
      ->capture_default_str();
  cmd->add_option("--up", o->up, "the head's up, x,y,z (default the booth's +Y)");
  cmd->add_option("--viewpoint", o->viewpoint,
                  "a point the face looks toward, x,y,z (default in front: 0,0,10)");
  cmd->add_option("--report", o->report, "write a JSON report here")->type_name("FILE.json");
  cmd->callback([o] { run_paint(*o); });
}

}  // namespace booth::firmware

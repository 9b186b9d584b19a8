// SPDX-License-Identifier: Apache-2.0
// booth render: a shaded picture of a mesh or a LOD set (ui/renderer.hpp), or a LOD set's contact
// sheet (ui/contact_sheet.hpp), as PNG, offscreen through EGL.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "booth/config/errors.hpp"
#include "booth/core/gltf_writer.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/ui/contact_sheet.hpp"
#include "booth/ui/image.hpp"
#include "booth/ui/renderer.hpp"
#include "commands.hpp"
#include "outputs.hpp"

namespace booth::firmware {
namespace {

namespace fs = std::filesystem;

struct RenderCommandOptions {
  std::string input, output, size, view;
  std::size_t level = 0;
};

// "640x480" -> (640, 480); a CLI::ValidationError naming --size for anything else, or for a
// size the renderer does not take.
std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x') {
    throw CLI::ValidationError("--size " + s, "expected WxH, e.g. 640x480");
  }
  if (const std::string why = ui::render_size_problem(w, h); !why.empty()) {
    throw CLI::ValidationError("--size " + s, why);
  }
  return {w, h};
}

core::TriMesh read_any_mesh(const fs::path& path) {
  if (path.extension() == ".glb") {
    try {
      return core::decode_glb(storage::read_whole_file(path));
    } catch (const core::MeshIoError& e) {
      throw core::MeshIoError(path.string() + ": read: " + e.what());
    }
  }
  return core::read_mesh(path);
}

int run_render(const RenderCommandOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  check_outputs({o.input}, {{"OUT", o.output, {".png"}}});
  const bool is_set = fs::is_directory(o.input);
  const std::string view = !o.view.empty() ? o.view : is_set ? "sheet" : "three-quarter";
  std::optional<std::pair<int, int>> size;
  if (!o.size.empty()) size = parse_size(o.size);
  // Inputs first, then the display: a bad file is reported as such even without EGL.
  std::optional<ui::LoadedSet> set;
  core::TriMesh mesh;
  std::vector<ui::SheetLevel> levels;
  std::string title;
  if (is_set) {
    set = ui::load_set(o.input);
    levels = set->levels();
    title = set->manifest.set_id;
  } else {
    mesh = read_any_mesh(o.input);
    if (mesh.empty()) throw booth::InputError(o.input + ": the mesh has no faces");
    title = fs::path(o.input).filename().string();
    levels.push_back({fs::path(o.input).stem().string(), mesh.faces.size(), 0.0, 0.0, 0.0, &mesh});
  }
  if (o.level >= levels.size()) {
    spdlog::error("{}: --level {}: the {} has {} level{}", o.input, o.level,
                  is_set ? "set" : "mesh", levels.size(), levels.size() == 1 ? "" : "s");
    return kExitUsage;
  }

  ui::Renderer renderer;
  ui::Image image;
  if (view == "sheet") {
    ui::SheetOptions so;
    so.title = title;
    if (size) std::tie(so.cell_width, so.cell_height) = *size;
    image = ui::render_contact_sheet(renderer, levels, so);
  } else {
    ui::RenderOptions ro;
    ro.view = *ui::parse_view(view);  // CLI11 checked the name
    if (size) {
      std::tie(ro.width, ro.height) = *size;
    } else {
      ro.width = 640;
      ro.height = 480;
    }
    ro.frame = core::bounding_box(*levels[0].mesh);  // a set's levels at LOD0's scale
    image = renderer.render(*levels[o.level].mesh, ro);
  }
  ui::write_png(o.output, image);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %dx%d, %s of %s (%zu level%s), %.0f ms on %s\n", o.output.c_str(), image.width,
              image.height, view.c_str(), o.input.c_str(), levels.size(),
              levels.size() == 1 ? "" : "s", ms, renderer.description().c_str());
  return kExitOk;
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render",
      "Render a mesh or a LOD set offscreen (EGL, OpenGL ES 3; llvmpipe without a GPU) to PNG:\n"
      "a shaded view (metres, +Y up, the subject facing +Z), or a LOD set's contact sheet (every\n"
      "level from the front, three-quarter and side, with its name, faces, error and distances).\n"
      "Exit 6 when no EGL display can be opened.");
  cmd->add_option("INPUT", o->input, "a mesh (.ply, .obj, .off, .glb) or a LOD set's folder")
      ->required();
  cmd->add_option("OUT", o->output, "the PNG to write")->required();
  cmd->add_option("--view", o->view,
                  "front, three-quarter, side, or sheet (default: sheet for a set, three-quarter "
                  "for a mesh)")
      ->check(CLI::IsMember({"front", "three-quarter", "side", "sheet"}));
  cmd->add_option("--size", o->size,
                  "WxH pixels: of the picture (default 640x480), or with --view sheet of each "
                  "picture in the sheet (default 200x260)");
  cmd->add_option("--level", o->level, "for a set and a single view: the level to show")
      ->capture_default_str()
      ->check(kUnsigned);
  cmd->callback([o] {
    const int rc = run_render(*o);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
}

}  // namespace booth::firmware

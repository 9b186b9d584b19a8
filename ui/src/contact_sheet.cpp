// SPDX-License-Identifier: Apache-2.0
// Contact sheets and thumbnails of LOD sets: see contact_sheet.hpp for the layout and the files.

#include "booth/ui/contact_sheet.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "booth/core/gltf_writer.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/storage/file_io.hpp"
#include "text.hpp"

namespace booth::ui {
namespace {

// A level's colours for the renderer: its vertex colours when it has one a vertex, else none.
std::span<const core::Rgb8> colours_of(const SheetLevel& level) {
  if (level.colours == nullptr || level.colours->size() != level.mesh->positions.size()) return {};
  return *level.colours;
}

constexpr int kPad = 8;  // around the sheet and between pictures

int line_pitch(const SheetOptions& o) {
  return static_cast<int>(std::lround(1.3 * o.font_px));
}
int title_band(const SheetOptions& o) {
  return o.title.empty() ? 0 : line_pitch(o) + kPad;
}
constexpr int kCaptionLines = 4;
int caption_band(const SheetOptions& o) {
  return kCaptionLines * line_pitch(o) + kPad / 2;
}

std::string thousands(std::size_t n) {
  std::string digits = std::to_string(n), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i != 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

std::string millimetres(double metres) {
  const double mm = 1000.0 * metres;
  char buf[32];
  std::snprintf(buf, sizeof buf, mm < 10.0 ? "%.2f mm" : "%.1f mm", mm);
  return buf;
}

std::string metres(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g m", m);
  return buf;
}

// Cuts `text` to fit `width` pixels, ending it with "..." when cut.
std::string fit(const Font& font, std::string text, int width) {
  if (font.width(text) <= width) return text;
  while (!text.empty() && font.width(text + "...") > width) text.pop_back();
  return text + "...";
}

}  // namespace

std::filesystem::path default_font() {
  return BOOTH_FONT;
}

std::vector<std::string> caption_lines(const SheetLevel& level, std::size_t index,
                                       double next_switch_m) {
  std::vector<std::string> lines;
  lines.push_back("LOD" + std::to_string(index) + " " + level.name);
  lines.push_back(thousands(level.faces) + " faces");
  lines.push_back(index == 0
                      ? std::string("error reference")
                      : "RMS " + millimetres(level.rms_m) + "  max " + millimetres(level.max_m));
  if (index == 0) {
    lines.push_back(next_switch_m > 0.0 ? "up to " + metres(next_switch_m) : "at all distances");
  } else if (next_switch_m > 0.0) {
    lines.push_back(metres(level.switch_distance_m) + " to " + metres(next_switch_m));
  } else {
    lines.push_back("from " + metres(level.switch_distance_m));
  }
  return lines;
}

int sheet_width(std::size_t levels, const SheetOptions& o) {
  const int n = static_cast<int>(levels);
  return 2 * kPad + n * o.cell_width + std::max(0, n - 1) * kPad;
}

int sheet_height(const SheetOptions& o) {
  const int rows = static_cast<int>(o.views.size());
  return 2 * kPad + title_band(o) + rows * o.cell_height + std::max(0, rows - 1) * kPad +
         caption_band(o);
}

Image render_contact_sheet(Renderer& renderer, std::span<const SheetLevel> levels,
                           const SheetOptions& o) {
  if (levels.empty()) throw std::invalid_argument("contact sheet: no levels");
  if (o.views.empty()) throw std::invalid_argument("contact sheet: no views");
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (levels[i].mesh == nullptr || levels[i].mesh->empty()) {
      throw std::invalid_argument("contact sheet: level " + std::to_string(i) + " has no mesh");
    }
  }
  const Font font(o.font, o.font_px);
  Image sheet(sheet_width(levels.size(), o), sheet_height(o), o.background.r, o.background.g,
              o.background.b);
  const int pitch = line_pitch(o);
  if (!o.title.empty()) {
    font.draw(sheet, kPad, kPad + font.ascender(), fit(font, o.title, sheet.width - 2 * kPad),
              o.text);
  }
  // One frame for every level: LOD0's box, so the levels are drawn at one scale.
  RenderOptions ro;
  ro.width = o.cell_width;
  ro.height = o.cell_height;
  ro.background = o.background;
  ro.frame = core::bounding_box(*levels[0].mesh);
  const int grid_top = kPad + title_band(o);
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const int x = kPad + static_cast<int>(i) * (o.cell_width + kPad);
    for (std::size_t r = 0; r < o.views.size(); ++r) {
      ro.view = o.views[r];
      ro.colours = colours_of(levels[i]);
      blit(sheet, renderer.render(*levels[i].mesh, ro), x,
           grid_top + static_cast<int>(r) * (o.cell_height + kPad));
    }
    const double next = i + 1 < levels.size() ? levels[i + 1].switch_distance_m : 0.0;
    int baseline = sheet.height - kPad - caption_band(o) + kPad / 2 + font.ascender();
    for (const std::string& line : caption_lines(levels[i], i, next)) {
      const std::string shown = fit(font, line, o.cell_width);
      font.draw(sheet, x + (o.cell_width - font.width(shown)) / 2, baseline, shown, o.text);
      baseline += pitch;
    }
  }
  return sheet;
}

std::vector<SheetLevel> sheet_levels(const core::LodSet& set) {
  std::vector<SheetLevel> out;
  for (const core::LodLevel& l : set.levels) {
    out.push_back({l.name, l.mesh.faces.size(), l.error.rms_m, l.error.max_m, l.switch_distance_m,
                   &l.mesh, &l.colours});
  }
  return out;
}

std::vector<SheetLevel> LoadedSet::levels() const {
  std::vector<SheetLevel> out;
  for (std::size_t i = 0; i < manifest_levels.size() && i < meshes.size(); ++i) {
    const core::ManifestLevel& l = manifest_levels[i];
    out.push_back({l.name, meshes[i].faces.size(), l.rms_m, l.max_m, l.switch_distance_m,
                   &meshes[i], i < colours.size() ? &colours[i] : nullptr});
  }
  return out;
}

LoadedSet load_set(const std::filesystem::path& set_dir) {
  LoadedSet set;
  set.manifest = core::read_manifest(set_dir);
  // Every file as the manifest has it: a swapped lod0.glb must not draw as the set's.
  core::verify_set(set_dir, set.manifest);
  set.manifest_levels = core::read_manifest_levels(set_dir);
  for (const core::ManifestLevel& l : set.manifest_levels) {
    const std::filesystem::path file = set_dir / l.glb;
    try {
      const std::string bytes = storage::read_whole_file(file);
      set.meshes.push_back(core::decode_glb(bytes));
      set.colours.push_back(core::decode_glb_colours(bytes));
      std::optional<core::GlbSkin> skin = core::decode_glb_skin(bytes);
      if (skin && skin->skin.size() == set.meshes.back().vertex_count()) {
        if (!set.skeleton) set.skeleton = std::move(skin->skeleton);
        set.skins.push_back(std::move(skin->skin));
      }
    } catch (const core::MeshIoError& e) {
      throw core::MeshIoError(file.string() + ": read: " + e.what());
    }
  }
  // Rigged only when every level is: a set mixing skinned and static levels is drawn static.
  if (set.skins.size() != set.meshes.size()) {
    set.skins.clear();
    set.skeleton.reset();
  }
  return set;
}

std::string thumbnail_file(std::size_t level) {
  return "lod" + std::to_string(level) + ".png";
}

std::vector<core::SetExtraFile> render_set_thumbnails(Renderer& renderer,
                                                      std::span<const SheetLevel> levels,
                                                      const std::string& title,
                                                      const ThumbnailOptions& options) {
  SheetOptions sheet = options.sheet;
  sheet.title = title;
  std::vector<core::SetExtraFile> files;
  files.push_back(
      {std::string(kSheetFile), encode_png(render_contact_sheet(renderer, levels, sheet))});
  RenderOptions ro;
  ro.width = options.width;
  ro.height = options.height;
  ro.view = options.view;
  ro.background = sheet.background;
  if (!levels.empty()) ro.frame = core::bounding_box(*levels[0].mesh);
  for (std::size_t i = 0; i < levels.size(); ++i) {
    ro.colours = colours_of(levels[i]);
    files.push_back({thumbnail_file(i), encode_png(renderer.render(*levels[i].mesh, ro))});
  }
  return files;
}

core::LodManifest write_set_thumbnails(Renderer& renderer, const std::filesystem::path& set_dir,
                                       const ThumbnailOptions& options) {
  const LoadedSet set = load_set(set_dir);
  const std::vector<SheetLevel> levels = set.levels();
  return core::add_files_to_set(
      set_dir, render_set_thumbnails(renderer, levels, set.manifest.set_id, options));
}

}  // namespace booth::ui

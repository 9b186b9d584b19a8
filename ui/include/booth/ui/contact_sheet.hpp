// SPDX-License-Identifier: Apache-2.0
#pragma once
// Contact sheets and thumbnails of a LOD set: what boothd writes into every set on the stick, and
// what `booth render SET` shows.
//
// A contact sheet is a grid: one column per level (finest on the left), one row per view (front,
// three-quarter, side by default), every picture framed by LOD0's bounding box so the levels are
// drawn at the same scale; a title line on top (the set id); under each column its caption:
//   "LOD1 medium"
//   "3,200 faces"
//   "RMS 0.31 mm  max 1.9 mm"     (the level's error against LOD0, from the manifest)
//   "from 40 m"                   (its switch distance; LOD0: "up to 40 m")
// Captions are set in DejaVu Sans (fonts-dejavu-core) through FreeType, anti-aliased.
//
// The files boothd adds to a set (render_set_thumbnails / write_set_thumbnails):
//   sheet.png              the contact sheet, 200x260 pixels a picture
//   lod0.png, lod1.png...  one thumbnail per level, 240x320, three-quarter view
// all listed in the set's manifest (core::add_files_to_set), so they are verified and copied with
// it.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/skin.hpp"
#include "booth/ui/image.hpp"
#include "booth/ui/renderer.hpp"

namespace booth::ui {

// One column of a sheet: a level's mesh and what its caption says.
struct SheetLevel {
  std::string name;  // the ladder's ("fine")
  std::size_t faces = 0;
  double rms_m = 0.0;  // error against LOD0
  double max_m = 0.0;
  double switch_distance_m = 0.0;       // shown from this distance on
  const core::TriMesh* mesh = nullptr;  // not owned; must outlive the call
  // Its vertex colours (drawn in place of the clay), or null / empty: clay. Not owned.
  const core::VertexColours* colours = nullptr;
};

// The font the sheets use unless told otherwise (the BOOTH_FONT build setting).
[[nodiscard]] std::filesystem::path default_font();

struct SheetOptions {
  int cell_width = 200;  // pixels of one picture
  int cell_height = 260;
  std::vector<View> views{View::kFront, View::kThreeQuarter, View::kSide};
  std::string title;  // the line on top; empty: none
  std::filesystem::path font = default_font();
  int font_px = 13;
  Rgb background{40, 43, 48};
  Rgb text{235, 235, 235};
};

// The caption lines under level `index` (see the top of this file). `next_switch_m` is the next
// level's switch distance (0 for the last level), shown as "up to" on LOD0.
[[nodiscard]] std::vector<std::string> caption_lines(const SheetLevel& level, std::size_t index,
                                                     double next_switch_m);

// The sheet's size for `levels` levels with `options` (title and caption bands included).
[[nodiscard]] int sheet_width(std::size_t levels, const SheetOptions& options);
[[nodiscard]] int sheet_height(const SheetOptions& options);

// Renders the sheet. Throws std::invalid_argument for no levels, a level without a mesh or no
// views; RenderError as Renderer::render does, or when the font cannot be opened.
[[nodiscard]] Image render_contact_sheet(Renderer& renderer, std::span<const SheetLevel> levels,
                                         const SheetOptions& options = {});

// The columns of a LOD set built in memory (pointing into `set`).
[[nodiscard]] std::vector<SheetLevel> sheet_levels(const core::LodSet& set);

// A set folder read back: its manifest and every level's mesh (from the level's .glb).
struct LoadedSet {
  core::LodManifest manifest;
  std::vector<core::ManifestLevel> manifest_levels;
  std::vector<core::TriMesh> meshes;
  // A rigged set's (every level's .glb has the skin): the skeleton, and each level's skin.
  std::optional<core::Skeleton> skeleton;
  std::vector<core::SkinWeights> skins;
  std::vector<core::VertexColours> colours;  // each level's COLOR_0, empty where it has none
  [[nodiscard]] std::vector<SheetLevel> levels() const;  // pointing into `meshes`, `colours`
};
// Throws core::LodLibraryError for a folder without a valid manifest or whose files are not the
// manifest's (verify_set: sizes and SHA-256), storage::FileError or core::MeshIoError for a level
// file that cannot be read.
[[nodiscard]] LoadedSet load_set(const std::filesystem::path& set_dir);

struct ThumbnailOptions {
  int width = 240;  // of each level's thumbnail
  int height = 320;
  View view = View::kThreeQuarter;
  SheetOptions sheet;  // of sheet.png
};

inline constexpr std::string_view kSheetFile = "sheet.png";
[[nodiscard]] std::string thumbnail_file(std::size_t level);  // "lod0.png"

// sheet.png and lodN.png as PNG bytes, named as above, ready for core::add_files_to_set (or
// core::write_lod_set's caller). `title` goes on top of the sheet.
[[nodiscard]] std::vector<core::SetExtraFile> render_set_thumbnails(
    Renderer& renderer, std::span<const SheetLevel> levels, const std::string& title,
    const ThumbnailOptions& options = {});

// Reads the set in `set_dir`, renders its sheet (titled with the set id) and thumbnails, writes
// them into the folder and lists them in its manifest (core::add_files_to_set). Returns the new
// manifest. Throws what load_set, render_set_thumbnails and add_files_to_set throw.
core::LodManifest write_set_thumbnails(Renderer& renderer, const std::filesystem::path& set_dir,
                                       const ThumbnailOptions& options = {});

}  // namespace booth::ui

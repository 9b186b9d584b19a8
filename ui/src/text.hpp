// SPDX-License-Identifier: Apache-2.0
#pragma once
// Captions: one TrueType font at one pixel size, drawn anti-aliased into an Image. Private to ui;
// FreeType's types stay in text.cpp, the one file that includes it.

#include <filesystem>
#include <memory>
#include <string_view>

#include "booth/ui/image.hpp"

namespace booth::ui {

class Font {
 public:
  // Throws RenderError naming the file when FreeType cannot open it or set the size.
  Font(const std::filesystem::path& file, int pixel_height);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  [[nodiscard]] int ascender() const;     // pixels above the baseline
  [[nodiscard]] int line_height() const;  // baseline to baseline
  // Advance width of UTF-8 `text`, in pixels.
  [[nodiscard]] int width(std::string_view text) const;
  // Draws `text` with its baseline at y, starting at x, blending `colour` by coverage; clipped.
  void draw(Image& image, int x, int baseline, std::string_view text, Rgb colour) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace booth::ui

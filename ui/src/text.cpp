// SPDX-License-Identifier: Apache-2.0
// FreeType: the one <ft2build.h> user. Light hinting keeps small captions crisp without the
// glyph distortion of full hinting; the result depends only on the font file and FreeType's
// version, both Debian packages, so golden images stay stable on one release.

#include "text.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <string>

#include "booth/ui/renderer.hpp"

namespace booth::ui {
namespace {

// Code points of UTF-8 text; a malformed byte reads as U+FFFD.
template <class F>
void for_each_code_point(std::string_view s, F&& f) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    int extra = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    if (extra < 0 || i + std::size_t(extra) >= s.size()) {
      f(char32_t{0xFFFD});
      ++i;
      continue;
    }
    char32_t cp = extra == 0 ? c : c & (0x3F >> extra);
    bool ok = true;
    for (int k = 1; k <= extra; ++k) {
      const auto d = static_cast<unsigned char>(s[i + std::size_t(k)]);
      ok = ok && (d >> 6) == 2;
      cp = (cp << 6) | (d & 0x3F);
    }
    f(ok ? cp : char32_t{0xFFFD});
    i += ok ? std::size_t(extra) + 1 : 1;
  }
}

}  // namespace

struct Font::Impl {
  FT_Library library = nullptr;
  FT_Face face = nullptr;
  ~Impl() {
    if (face != nullptr) FT_Done_Face(face);
    if (library != nullptr) FT_Done_FreeType(library);
  }
};

Font::Font(const std::filesystem::path& file, int pixel_height) : impl_(std::make_unique<Impl>()) {
  if (FT_Init_FreeType(&impl_->library) != 0) throw RenderError("FreeType: cannot initialise");
  if (FT_New_Face(impl_->library, file.c_str(), 0, &impl_->face) != 0) {
    throw RenderError(file.string() +
                      ": open font: FreeType cannot read it (missing? Debian: fonts-dejavu-core)");
  }
  if (FT_Set_Pixel_Sizes(impl_->face, 0, static_cast<FT_UInt>(pixel_height)) != 0) {
    throw RenderError(file.string() + ": set font size " + std::to_string(pixel_height) +
                      " px: not supported");
  }
}

Font::~Font() = default;

int Font::ascender() const {
  return static_cast<int>(impl_->face->size->metrics.ascender >> 6);
}

int Font::line_height() const {
  return static_cast<int>(impl_->face->size->metrics.height >> 6);
}

int Font::width(std::string_view text) const {
  long w = 0;
  for_each_code_point(text, [&](char32_t cp) {
    if (FT_Load_Char(impl_->face, cp, FT_LOAD_DEFAULT | FT_LOAD_TARGET_LIGHT) == 0) {
      w += impl_->face->glyph->advance.x;
    }
  });
  return static_cast<int>(w >> 6);
}

void Font::draw(Image& image, int x, int baseline, std::string_view text, Rgb colour) const {
  long pen = long(x) << 6;
  for_each_code_point(text, [&](char32_t cp) {
    if (FT_Load_Char(impl_->face, cp, FT_LOAD_RENDER | FT_LOAD_TARGET_LIGHT) != 0) return;
    const FT_GlyphSlot g = impl_->face->glyph;
    const FT_Bitmap& bm = g->bitmap;
    const int left = static_cast<int>(pen >> 6) + g->bitmap_left;
    const int top = baseline - g->bitmap_top;
    for (int row = 0; row < static_cast<int>(bm.rows); ++row) {
      const int y = top + row;
      if (y < 0 || y >= image.height) continue;
      for (int col = 0; col < static_cast<int>(bm.width); ++col) {
        const int px = left + col;
        if (px < 0 || px >= image.width) continue;
        const int a = bm.buffer[row * bm.pitch + col];
        if (a == 0) continue;
        std::uint8_t* p = image.pixel(px, y);
        const auto mix = [a](std::uint8_t under, std::uint8_t over) {
          return static_cast<std::uint8_t>((int(over) * a + int(under) * (255 - a) + 127) / 255);
        };
        p[0] = mix(p[0], colour.r);
        p[1] = mix(p[1], colour.g);
        p[2] = mix(p[2], colour.b);
      }
    }
    pen += g->advance.x;
  });
}

}  // namespace booth::ui

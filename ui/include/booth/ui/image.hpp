// SPDX-License-Identifier: Apache-2.0
#pragma once
// An 8-bit RGBA picture in memory (what the renderer returns and the contact sheet is made of),
// its PNG encoding (libpng) and the comparison the golden-image tests use.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/ui/colour.hpp"

namespace booth::ui {

// Row-major, top row first, 4 bytes a pixel (R, G, B, A; straight alpha).
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;

  Image() = default;
  // A width x height image filled with one colour. Throws std::invalid_argument for a negative
  // size or one over kMaxImageSide.
  Image(int w, int h, std::uint8_t r = 0, std::uint8_t g = 0, std::uint8_t b = 0,
        std::uint8_t a = 255);

  [[nodiscard]] bool empty() const { return width == 0 || height == 0; }
  [[nodiscard]] std::uint8_t* pixel(int x, int y) {
    return rgba.data() + 4 * (std::size_t(y) * std::size_t(width) + std::size_t(x));
  }
  [[nodiscard]] const std::uint8_t* pixel(int x, int y) const {
    return rgba.data() + 4 * (std::size_t(y) * std::size_t(width) + std::size_t(x));
  }
  friend bool operator==(const Image&, const Image&) = default;
};

inline constexpr int kMaxImageSide = 16384;

// Copies `src` into `dst` with its top-left corner at (x, y), clipped to dst. O(pixels).
void blit(Image& dst, const Image& src, int x, int y);

// A PNG could not be encoded, decoded, read or written. what() names the file (or "PNG") and why.
class PngError : public booth::InputError {
 public:
  using booth::InputError::InputError;
};

// 8-bit RGBA PNG bytes of `image`, deflate level 6, no time stamp or text chunks: the same image
// gives the same bytes (the manifest's SHA-256 of a thumbnail is repeatable).
[[nodiscard]] std::string encode_png(const Image& image);
// Any PNG libpng reads (palette, grey, 16-bit, with or without alpha) as 8-bit RGBA. Throws
// PngError for bytes that are not a PNG, a truncated or corrupt one, or one over kMaxImageSide.
[[nodiscard]] Image decode_png(std::string_view bytes);
// encode_png written atomically (core/file_io.hpp); decode_png of a file. Throw PngError naming
// the path (and FileError's reason for I/O).
void write_png(const std::filesystem::path& path, const Image& image);
[[nodiscard]] Image read_png(const std::filesystem::path& path);

// How far two images of the same size are apart. A pixel "differs" when any channel differs by
// more than the threshold given to compare_images.
struct ImageDiff {
  bool same_size = false;
  std::size_t differing_pixels = 0;
  int max_channel_diff = 0;      // 0..255 over all channels
  double mean_channel_diff = 0;  // over all channels of all pixels
  Image diff;  // per pixel: grey copy of `a` darkened, differing pixels in red (brighter = more)
};
[[nodiscard]] ImageDiff compare_images(const Image& a, const Image& b, int threshold);

// The structural similarity (Wang, Bovik, Sheikh and Simoncelli 2004) of two images of the same
// size, on luma (Rec. 601), over the pixels of the rectangle [x0, x1) x [y0, y1): the mean of
// SSIM over every 7x7 window inside it (C1 = (0.01 * 255)^2, C2 = (0.03 * 255)^2); a rectangle
// smaller than a window is one window. 1 for identical pixels. Throws std::invalid_argument for
// images of different sizes or an empty rectangle.
[[nodiscard]] double ssim(const Image& a, const Image& b, int x0, int y0, int x1, int y1);

}  // namespace booth::ui

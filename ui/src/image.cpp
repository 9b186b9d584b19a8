// SPDX-License-Identifier: Apache-2.0
// Images in memory: construction, blit, and the comparison of the golden-image tests.

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "booth/ui/image.hpp"

namespace booth::ui {

Image::Image(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b, std::uint8_t a)
    : width(w), height(h) {
  if (w < 0 || h < 0 || w > kMaxImageSide || h > kMaxImageSide) {
    throw std::invalid_argument("image size " + std::to_string(w) + "x" + std::to_string(h) +
                                ": each side must be 0.." + std::to_string(kMaxImageSide));
  }
  rgba.resize(4 * std::size_t(w) * std::size_t(h));
  for (std::size_t i = 0; i < rgba.size(); i += 4) {
    rgba[i] = r;
    rgba[i + 1] = g;
    rgba[i + 2] = b;
    rgba[i + 3] = a;
  }
}

void blit(Image& dst, const Image& src, int x, int y) {
  const int x0 = std::max(0, x), x1 = std::min(dst.width, x + src.width);
  const int y0 = std::max(0, y), y1 = std::min(dst.height, y + src.height);
  if (x0 >= x1) return;
  for (int yy = y0; yy < y1; ++yy) {
    std::copy_n(src.pixel(x0 - x, yy - y), 4 * std::size_t(x1 - x0), dst.pixel(x0, yy));
  }
}

ImageDiff compare_images(const Image& a, const Image& b, int threshold) {
  ImageDiff d;
  d.same_size = a.width == b.width && a.height == b.height;
  if (!d.same_size) return d;
  d.diff = Image(a.width, a.height);
  long long sum = 0;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      const std::uint8_t* p = a.pixel(x, y);
      const std::uint8_t* q = b.pixel(x, y);
      int worst = 0;
      for (int c = 0; c < 4; ++c) {
        const int delta = std::abs(int(p[c]) - int(q[c]));
        worst = std::max(worst, delta);
        sum += delta;
      }
      d.max_channel_diff = std::max(d.max_channel_diff, worst);
      std::uint8_t* o = d.diff.pixel(x, y);
      if (worst > threshold) {
        ++d.differing_pixels;
        o[0] = static_cast<std::uint8_t>(std::min(255, 128 + worst));
        o[1] = o[2] = 0;
      } else {
        // The picture itself, dim, so that the red marks can be placed.
        const auto grey = static_cast<std::uint8_t>((int(p[0]) + int(p[1]) + int(p[2])) / 9);
        o[0] = o[1] = o[2] = grey;
      }
    }
  }
  d.mean_channel_diff = double(sum) / double(std::max<std::size_t>(1, a.rgba.size()));
  return d;
}

double ssim(const Image& a, const Image& b, int x0, int y0, int x1, int y1) {
  if (a.width != b.width || a.height != b.height) {
    throw std::invalid_argument("ssim: the images differ in size");
  }
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, a.width);
  y1 = std::min(y1, a.height);
  if (x0 >= x1 || y0 >= y1) throw std::invalid_argument("ssim: the rectangle is empty");
  const auto luma = [](const Image& img, int x, int y) {
    const std::uint8_t* p = img.pixel(x, y);
    return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
  };
  constexpr double c1 = (0.01 * 255) * (0.01 * 255), c2 = (0.03 * 255) * (0.03 * 255);
  const int wx = std::min(7, x1 - x0), wy = std::min(7, y1 - y0);
  double sum = 0.0;
  int windows = 0;
  for (int y = y0; y + wy <= y1; ++y) {
    for (int x = x0; x + wx <= x1; ++x) {
      double ma = 0, mb = 0, va = 0, vb = 0, cov = 0;
      for (int j = 0; j < wy; ++j) {
        for (int i = 0; i < wx; ++i) {
          ma += luma(a, x + i, y + j);
          mb += luma(b, x + i, y + j);
        }
      }
      const double n = double(wx * wy);
      ma /= n;
      mb /= n;
      for (int j = 0; j < wy; ++j) {
        for (int i = 0; i < wx; ++i) {
          const double da = luma(a, x + i, y + j) - ma, db = luma(b, x + i, y + j) - mb;
          va += da * da;
          vb += db * db;
          cov += da * db;
        }
      }
      va /= n - 1 > 0 ? n - 1 : 1;
      vb /= n - 1 > 0 ? n - 1 : 1;
      cov /= n - 1 > 0 ? n - 1 : 1;
      sum += ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
      ++windows;
    }
  }
  return sum / windows;
}

}  // namespace booth::ui

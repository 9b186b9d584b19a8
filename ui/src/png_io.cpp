// SPDX-License-Identifier: Apache-2.0
// PNG through libpng's simplified API (png_image, libpng 1.6): the one <png.h> user.

#include <png.h>

#include <cstring>
#include <memory>
#include <string>

#include "booth/storage/file_io.hpp"
#include "booth/ui/image.hpp"

namespace booth::ui {
namespace {

// png_image owns libpng's state; png_image_free releases it on every path.
struct PngImage {
  png_image image;
  PngImage() {
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
  }
  ~PngImage() { png_image_free(&image); }
  PngImage(const PngImage&) = delete;
  PngImage& operator=(const PngImage&) = delete;
};

std::string reason(const png_image& image) {
  return image.message[0] != '\0' ? std::string(image.message) : std::string("libpng failed");
}

}  // namespace

std::string encode_png(const Image& image) {
  if (image.empty() || image.rgba.size() != 4 * std::size_t(image.width) * image.height) {
    throw PngError("PNG: encode: the image is empty or its pixels do not match " +
                   std::to_string(image.width) + "x" + std::to_string(image.height));
  }
  PngImage png;
  png.image.width = static_cast<png_uint_32>(image.width);
  png.image.height = static_cast<png_uint_32>(image.height);
  png.image.format = PNG_FORMAT_RGBA;
  png_alloc_size_t size = 0;
  // First call measures, second writes (libpng's documented two-step memory write).
  if (png_image_write_to_memory(&png.image, nullptr, &size, 0, image.rgba.data(), 0, nullptr) ==
      0) {
    throw PngError("PNG: encode: " + reason(png.image));
  }
  std::string bytes(size, '\0');
  if (png_image_write_to_memory(&png.image, bytes.data(), &size, 0, image.rgba.data(), 0,
                                nullptr) == 0) {
    throw PngError("PNG: encode: " + reason(png.image));
  }
  bytes.resize(size);
  return bytes;
}

Image decode_png(std::string_view bytes) {
  PngImage png;
  if (png_image_begin_read_from_memory(&png.image, bytes.data(), bytes.size()) == 0) {
    throw PngError("PNG: decode: " + reason(png.image));
  }
  if (png.image.width > kMaxImageSide || png.image.height > kMaxImageSide) {
    throw PngError("PNG: decode: " + std::to_string(png.image.width) + "x" +
                   std::to_string(png.image.height) + " is larger than " +
                   std::to_string(kMaxImageSide) + " a side");
  }
  png.image.format = PNG_FORMAT_RGBA;
  Image out(static_cast<int>(png.image.width), static_cast<int>(png.image.height));
  if (png_image_finish_read(&png.image, nullptr, out.rgba.data(), 0, nullptr) == 0) {
    throw PngError("PNG: decode: " + reason(png.image));
  }
  return out;
}

void write_png(const std::filesystem::path& path, const Image& image) {
  std::string bytes;
  try {
    bytes = encode_png(image);
  } catch (const PngError& e) {
    throw PngError(path.string() + ": " + e.what());
  }
  try {
    storage::write_file_atomically(path, bytes);
  } catch (const storage::FileError& e) {
    throw PngError(e.what());
  }
}

Image read_png(const std::filesystem::path& path) {
  std::string bytes;
  try {
    bytes = storage::read_whole_file(path);
  } catch (const storage::FileError& e) {
    throw PngError(e.what());
  }
  try {
    return decode_png(bytes);
  } catch (const PngError& e) {
    throw PngError(path.string() + ": " + e.what());
  }
}

}  // namespace booth::ui

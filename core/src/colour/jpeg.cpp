// SPDX-License-Identifier: Apache-2.0
// JPEG decoding and encoding through TurboJPEG (jpeg.hpp).

#include "booth/core/jpeg.hpp"

#include <turbojpeg.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace booth::core {
namespace {

struct TurboJpegFree {
  void operator()(void* handle) const { tjDestroy(handle); }
};
using TurboJpeg = std::unique_ptr<void, TurboJpegFree>;

// One decompressor per thread: a source decodes on its caller's thread, frame after frame.
void* decompressor() {
  thread_local const TurboJpeg handle(tjInitDecompress());
  if (!handle) throw std::runtime_error("cannot start the JPEG decoder");
  return handle.get();
}

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

JpegSize jpeg_size(std::span<const std::uint8_t> in) {
  if (in.empty()) throw std::runtime_error("an empty JPEG image");
  void* handle = decompressor();
  JpegSize size;
  int subsampling = 0;
  int colourspace = 0;
  if (tjDecompressHeader3(handle, in.data(), static_cast<unsigned long>(in.size()), &size.width,
                          &size.height, &subsampling, &colourspace) != 0) {
    throw std::runtime_error(std::string("not a JPEG image: ") + tjGetErrorStr2(handle));
  }
  return size;
}

void decode_jpeg(std::span<const std::uint8_t> in, int width, int height,
                 std::span<std::uint8_t> out) {
  if (width <= 0 || height <= 0 ||
      out.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3) {
    throw std::invalid_argument("decode_jpeg: the output is not " + size_text(width, height) +
                                " RGB888");
  }
  const JpegSize size = jpeg_size(in);
  if (size.width != width || size.height != height) {
    throw std::runtime_error("a " + size_text(size.width, size.height) + " JPEG image, not " +
                             size_text(width, height));
  }
  void* handle = decompressor();
  if (tjDecompress2(handle, in.data(), static_cast<unsigned long>(in.size()), out.data(), width,
                    width * 3, height, TJPF_RGB, TJFLAG_ACCURATEDCT) != 0) {
    throw std::runtime_error(std::string("corrupt JPEG data: ") + tjGetErrorStr2(handle));
  }
}

std::size_t max_jpeg_bytes(int width, int height) {
  return tjBufSize(width, height, TJSAMP_420);
}

std::size_t encode_jpeg(std::span<const std::uint8_t> rgb, int width, int height,
                        std::span<std::uint8_t> out) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3 ||
      out.size() < max_jpeg_bytes(width, height)) {
    throw std::invalid_argument("encode_jpeg: " + size_text(width, height) +
                                " does not fit the image or the output");
  }
  // One compressor per thread, as the decoder.
  thread_local const TurboJpeg handle(tjInitCompress());
  if (!handle) throw std::runtime_error("cannot start the JPEG encoder");
  unsigned char* dst = out.data();
  unsigned long size = out.size();
  // TJFLAG_NOREALLOC: into the caller's buffer, which max_jpeg_bytes makes large enough.
  if (tjCompress2(handle.get(), rgb.data(), width, width * 3, height, TJPF_RGB, &dst, &size,
                  TJSAMP_420, 90, TJFLAG_NOREALLOC | TJFLAG_ACCURATEDCT) != 0) {
    throw std::runtime_error(std::string("JPEG encoding failed: ") + tjGetErrorStr2(handle.get()));
  }
  return size;
}

std::vector<std::uint8_t> encode_jpeg(std::span<const std::uint8_t> rgb, int width, int height) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("encode_jpeg: " + size_text(width, height) + " is not an image");
  }
  std::vector<std::uint8_t> out(max_jpeg_bytes(width, height));
  out.resize(encode_jpeg(rgb, width, height, out));
  return out;
}

}  // namespace booth::core

// SPDX-License-Identifier: Apache-2.0
// The colour frames of a .oni recording: uncompressed RGB888, or the JPEG OpenNI2's Recorder
// writes when lossy compression is allowed (one baseline JPEG image a frame), decoded by core's
// decoder (core/jpeg.hpp) and, for the booth's own writer, encoded through libjpeg-turbo's
// TurboJPEG API (no longjmp error handling to wrap: every call returns a status).

#include <turbojpeg.h>

#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include "booth/core/jpeg.hpp"
#include "oni_reader.hpp"
#include "oni_writer.hpp"

namespace booth::device::oni {
namespace {

struct TurboJpegFree {
  void operator()(void* handle) const { tjDestroy(handle); }
};
using TurboJpeg = std::unique_ptr<void, TurboJpegFree>;

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

// A colour frame of the stream: core's decoder, the size checked against the stream's first.
void decode_jpeg_frame(std::span<const std::uint8_t> in, int width, int height,
                       std::span<std::uint8_t> out) {
  if (in.empty()) throw std::runtime_error("an empty JPEG frame");
  const core::JpegSize size = core::jpeg_size(in);
  if (size.width != width || size.height != height) {
    throw std::runtime_error("a " + size_text(size.width, size.height) + " JPEG image in a " +
                             size_text(width, height) + " stream");
  }
  core::decode_jpeg(in, width, height, out);
}

}  // namespace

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
  if (!handle) {
    throw std::runtime_error("cannot start the JPEG encoder");
  }
  unsigned char* dst = out.data();
  unsigned long size = out.size();
  // TJFLAG_NOREALLOC: into the caller's buffer, which max_jpeg_bytes makes large enough.
  if (tjCompress2(handle.get(), rgb.data(), width, width * 3, height, TJPF_RGB, &dst, &size,
                  TJSAMP_420, 90, TJFLAG_NOREALLOC | TJFLAG_ACCURATEDCT) != 0) {
    throw std::runtime_error(std::string("JPEG encoding failed: ") + tjGetErrorStr2(handle.get()));
  }
  return size;
}

void decode_colour(ColourCodec codec, std::span<const std::uint8_t> in, int width, int height,
                   std::span<std::uint8_t> out) {
  const std::size_t bytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3;
  if (width <= 0 || height <= 0 || out.size() != bytes) {
    throw std::invalid_argument("decode_colour: the output is not " + size_text(width, height) +
                                " RGB888");
  }
  switch (codec) {
    case ColourCodec::kUncompressed:
      if (in.size() != bytes) {
        throw std::runtime_error(std::to_string(in.size()) + " bytes for a " +
                                 size_text(width, height) + " RGB888 frame of " +
                                 std::to_string(bytes));
      }
      std::memcpy(out.data(), in.data(), bytes);
      return;
    case ColourCodec::kJpeg:
      decode_jpeg_frame(in, width, height, out);
      return;
  }
}

}  // namespace booth::device::oni

// SPDX-License-Identifier: Apache-2.0
// The colour frames of a .oni recording: uncompressed RGB888, or the JPEG OpenNI2's Recorder
// writes when lossy compression is allowed (one baseline JPEG image a frame), decoded and, for the
// booth's own writer, encoded by core's JPEG codec (core/jpeg.hpp).

#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include "booth/core/jpeg.hpp"
#include "oni_reader.hpp"
#include "oni_writer.hpp"

namespace booth::device::oni {
namespace {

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

// SPDX-License-Identifier: Apache-2.0
#pragma once
// JPEG images decoded through libjpeg-turbo's TurboJPEG API (every call returns a status: no
// longjmp error handling to wrap), one decompressor per thread: the .oni colour frames (device/)
// and the textures of textured meshes (texture.hpp) both decode here.

#include <cstdint>
#include <span>

namespace booth::core {

struct JpegSize {
  int width = 0;
  int height = 0;
};

// The size a JPEG image states in its header. Throws std::runtime_error "an empty JPEG image" or
// "not a JPEG image: <decoder's reason>".
[[nodiscard]] JpegSize jpeg_size(std::span<const std::uint8_t> in);

// Decodes `in`, a width x height JPEG image, into `out` as RGB888 (width * height * 3 bytes, rows
// from the top). No allocation. Throws std::invalid_argument when out is not that size,
// std::runtime_error as jpeg_size does, for an image of another size, and for corrupt data
// (warnings too: a JPEG cut short decodes with grey rows, which is not the image taken).
void decode_jpeg(std::span<const std::uint8_t> in, int width, int height,
                 std::span<std::uint8_t> out);

}  // namespace booth::core

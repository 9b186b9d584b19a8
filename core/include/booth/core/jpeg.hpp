// SPDX-License-Identifier: Apache-2.0
#pragma once
// JPEG images decoded and encoded through libjpeg-turbo's TurboJPEG API (every call returns a
// status: no longjmp error handling to wrap), one decompressor and one compressor per thread: the
// .oni colour frames (device/), the textures of textured meshes (texture.hpp) and the LOD levels'
// baked textures (texture_bake.hpp) are all coded here.

#include <cstdint>
#include <span>
#include <vector>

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

// The most bytes encode_jpeg writes for a width x height image (TurboJPEG's bound).
[[nodiscard]] std::size_t max_jpeg_bytes(int width, int height);

// Encodes width x height RGB888 pixels (rgb: 3 bytes a pixel, row-major, rows from the top) as one
// baseline JPEG image (quality 90, 4:2:0, as OpenNI2's Recorder compresses colour) into out, whose
// size must be at least max_jpeg_bytes(width, height); returns the bytes written. No allocation.
// Throws std::invalid_argument for a size that does not fit rgb or out, std::runtime_error when
// the encoder fails.
std::size_t encode_jpeg(std::span<const std::uint8_t> rgb, int width, int height,
                        std::span<std::uint8_t> out);

// The same into a new buffer of the image's own size.
[[nodiscard]] std::vector<std::uint8_t> encode_jpeg(std::span<const std::uint8_t> rgb, int width,
                                                    int height);

}  // namespace booth::core

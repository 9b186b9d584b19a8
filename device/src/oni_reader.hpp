// SPDX-License-Identifier: Apache-2.0
#pragma once
// The booth's own .oni reader (private to device/; oni_reader.cpp says why it exists). A .oni file
// is OpenNI's recording format: a 24-byte file header ("NI10", a version), then records, each a
// header ("NIR\0", type, node, sizes), fields and a payload. The reader scans the record headers
// once when it opens a file, keeps an index of the depth node's frames, and decodes a frame's
// payload when it is asked for it.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "booth/device/depth_source.hpp"

namespace booth::device::oni {

enum class Codec {
  kUncompressed,  // "NONE": little-endian uint16
  k16z,           // "16zP": OpenNI's delta/run-length code of 16-bit values
  k16zT,          // "16zT": 16z over indices into a table of the frame's distinct values
};

struct FrameRecord {
  std::uint64_t payload_offset = 0;  // byte offset of the compressed data in the file
  std::uint32_t payload_size = 0;
  std::uint64_t timestamp_us = 0;
  std::uint32_t frame_id = 0;  // as recorded (OpenNI2's Recorder counts from 1)
};

enum class ColourCodec {
  kUncompressed,  // "NONE": RGB888, 3 bytes a pixel
  kJpeg,          // "JPEG": one JPEG image a frame (the Recorder's lossy colour)
};

// The colour stream of a recording (an image node of RGB888 pixels).
struct ColourTrack {
  std::uint32_t node_id = 0;
  std::string node_name;  // "Image"
  ColourCodec codec = ColourCodec::kUncompressed;
  std::string codec_name;
  // The camera: size and intrinsics from the node's resolution and field of view (the principal
  // point from the booth's own "boothPrincipalPoint" when the file has it, else at the centre,
  // as OpenNI2 takes it); where it sits from the booth's own
  // "boothDepthToColour" property (12 doubles: the rotation row-major, then the translation, m)
  // when the file has it, else kinect_v1_colour_camera's.
  ColourCamera camera;
  std::vector<FrameRecord> frames;
};

struct Recording {
  std::filesystem::path path;
  std::string version;  // "1.0.1.0"
  Codec codec = Codec::kUncompressed;
  std::string codec_name;   // the four characters, "16zT"
  std::string node_name;    // "Depth"
  std::string device_name;  // "oniOriginalDevice", empty when the file does not say
  // The capturing device's own registration data as the booth's writer keeps it (a Kinect's
  // through libfreenect: device.json's JSON, oni_writer.hpp), empty when the file has none.
  std::string device_registration;
  int width = 0;
  int height = 0;
  int fps = 0;
  double hfov = 0.0;  // radians
  double vfov = 0.0;
  // The principal point in pixels: the booth writer's "boothPrincipalPoint" (two doubles), else
  // the image centre (width / 2, height / 2: OpenNI's files hold only the field of view).
  double cx = 0.0;
  double cy = 0.0;
  bool finalised = false;        // has its END record (the Recorder was destroyed properly)
  std::uint64_t end_offset = 0;  // the byte after the END record (or after the last record)
  std::vector<FrameRecord> frames;
  std::optional<ColourTrack> colour;  // nullopt: the recording has no colour stream
};

// Scans and validates a whole file. Throws DepthSourceError "<path>: open: <reason>" for a missing
// or unreadable file, a bad header or version, a record that is corrupt or cut short (with its byte
// offset and how many whole frames came before it), a frame count that disagrees with the one the
// file states, no depth node, a pixel format other than 1 mm depth, a missing or changing
// resolution, no field of view, a principal point outside the image, cropping, a codec that is not
// a depth codec, or no frames; and for a colour stream that is there but unusable (its pixel
// format not RGB888, its resolution missing or changing, no field of view, a codec other than
// NONE and JPEG, a calibration property of the wrong size, its frame count not the one the file
// states): "<path>: open: colour stream <id> (<name>): <reason>". O(number of records) reads;
// payloads are not read.
[[nodiscard]] Recording scan(const std::filesystem::path& path);

// True once a file that OpenNI2's Recorder is still writing holds a NODE_DATA_BEGIN record: the
// Recorder writes it right before it starts accepting frames. Never throws.
[[nodiscard]] bool data_begun(const std::filesystem::path& path) noexcept;

// Decodes one payload into out, which must receive exactly out.size() values. Throws
// std::runtime_error with the reason (too short, too long, a table index out of range...).
void decode_depth(Codec codec, std::span<const std::uint8_t> in, std::span<std::uint16_t> out);

// Decodes one colour payload of a width x height RGB888 stream into out (width * height * 3
// bytes). Throws std::runtime_error with the reason: a size that does not fit, a JPEG that does
// not decode or is of another size. oni_colour.cpp; the one TurboJPEG user.
void decode_colour(ColourCodec codec, std::span<const std::uint8_t> in, int width, int height,
                   std::span<std::uint8_t> out);

}  // namespace booth::device::oni

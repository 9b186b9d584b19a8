// SPDX-License-Identifier: Apache-2.0
#pragma once
// The booth's own .oni writer (private to device/, beside oni_reader.hpp): a depth stream, and a
// colour stream beside it when asked, recorded as OpenNI2's Recorder records them, for the
// backends whose library has no recorder ("freenect"). A depth node (codec 16zT) and a colour node
// (RGB888 as JPEG, as the Recorder with lossy compression allowed), the properties the Recorder
// writes for each (video mode, pixel format, field of view, cropping off, required frame size...),
// one NEW_DATA record per frame, and on close each node's NODE_REMOVED record and seek table, the
// NODE_ADDED records rewritten with their frame counts and the END record: the file the booth's
// reader and OpenNI2's OniFile player both read. oni_writer.cpp lists the records.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "booth/device/depth_source.hpp"

namespace booth::device::oni {

// How often each branch of the 16z code was taken (a test shows that its frames take every one).
struct Code16zBranches {
  std::size_t pairs = 0, padded_half = 0, short_runs = 0, runs_of_15 = 0;
  std::size_t delta_escape = 0, delta_escape_after_half = 0;  // 0xFF, 0x?F, then d + 192
  std::size_t full_value = 0, full_value_after_half = 0;      // 0xFF, 0x?F, then the value
};

// Appends OpenNI's 16z code of `values` to `out` (the code decode_depth reads; oni_writer.cpp gives
// its rules and where they come from). Nothing for no values. Never allocates when out's capacity
// holds max_16z_bytes(values.size()) more bytes. `used`, when given, counts the branches taken.
void encode_16z(std::span<const std::uint16_t> values, std::vector<std::uint8_t>& out,
                Code16zBranches* used = nullptr);

// The most bytes encode_16z writes for n values: 2 for the first, at most 3 for each other.
[[nodiscard]] constexpr std::size_t max_16z_bytes(std::size_t n) {
  return n == 0 ? 0 : 3 * n;
}

// 16zT: u16 n, the frame's n distinct values in increasing order, then 16z over their indices, as
// OpenNI2's Recorder writes it. Allocates (the writer below keeps its own buffers).
[[nodiscard]] std::vector<std::uint8_t> encode_16zt(std::span<const std::uint16_t> values);

// Writes one .oni recording of depth frames, and of colour frames when opened with a colour
// camera. Memory is fixed at open: one frame's buffers (about 5 bytes a depth pixel plus 256 KiB,
// and about 2 bytes a colour pixel); the seek tables are built on close from the file itself. Every
// write is checked: a failure (a full disk, an I/O error) throws DepthSourceError
// "<path>: write: <strerror>" and leaves the writer closed; the file is then not a whole recording.
// Not thread-safe.
class OniWriter {
 public:
  OniWriter() = default;
  ~OniWriter();  // closes (errors on that close are swallowed: call close() to see them)
  OniWriter(const OniWriter&) = delete;
  OniWriter& operator=(const OniWriter&) = delete;

  // Creates (or truncates) `path` and writes the file header and the stream's records. width and
  // height in 1..4096, fps > 0, intrinsics.fx and fy > 0, cx in [0, width], cy in [0, height]: a
  // .oni stores the field of view (hfov = 2 atan(width / 2 fx), as doubles here), so the booth's
  // reader gives fx and fy back to about 1e-9 px; cx and cy go into a property of the booth's own
  // ("boothPrincipalPoint"), which the reader gives back exactly (OpenNI2 takes the centre).
  // device_name (at most 255 bytes) is the "oniOriginalDevice" the reader reports. With a colour
  // camera (its size and intrinsics checked as depth's), a colour stream of that size at the same
  // rate, its placement in the booth's "boothDepthToColour" (the reader gives the camera back:
  // fx, fy to rounding, cx, cy and the placement exactly). Throws std::invalid_argument for a bad
  // size, rate or intrinsics, DepthSourceError "<path>: open: <strerror>" when the file cannot be
  // created or written. device_registration, when not empty, is kept as the booth's
  // "boothDeviceRegistration" property of the depth node (the capturing device's calibration as
  // it gave it, which the reader returns as is).
  void open(const std::filesystem::path& path, int width, int height, int fps,
            const Intrinsics& intrinsics, const std::string& device_name = "",
            const std::optional<ColourCamera>& colour = std::nullopt,
            const std::string& device_registration = "");

  // Appends one frame: its depth_mm (width x height values, the size given to open) in 16zT, its
  // timestamp_us as the record's timestamp (microseconds, as given: the reader returns it as is),
  // frame ids counting from 1 as the Recorder's. Throws std::invalid_argument for a frame of
  // another size or a negative timestamp, std::logic_error when not open, DepthSourceError on a
  // failed write. No allocation.
  void write(const DepthFrame& frame);

  // Appends one colour frame (JPEG), its timestamp_us on the depth frames' clock, frame ids
  // counting from 1. Frames of the two streams go in the order they are written; each colour
  // frame once (the reader pairs depth with the colour frame nearest in time). Throws
  // std::logic_error when not open or opened without colour, std::invalid_argument for an image
  // of another size or a negative timestamp, DepthSourceError on a failed write. No allocation.
  void write_colour(const ColourImage& image);

  // Finishes the file: each node's NODE_REMOVED and seek table, the NODE_ADDED records with the
  // frame counts and timestamps, END, the file header's max timestamp; then closes it (no fsync:
  // the caller syncs when it needs the file durable). No-op when not open. Throws DepthSourceError
  // on a failed write or close.
  void close();

  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] std::int64_t frames() const { return depth_stream_.frames; }
  [[nodiscard]] std::int64_t colour_frames() const { return colour_stream_.frames; }
  [[nodiscard]] bool has_colour() const { return colour_.has_value(); }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  // One node's place in the file and what it has written.
  struct Stream {
    std::uint32_t node = 0;
    std::uint64_t added_pos = 0;  // its NODE_ADDED record, rewritten on close
    std::uint64_t last_pos = 0;   // its previous NEW_DATA record (the undo position), 0: none
    std::uint64_t first_ts = 0;
    std::uint64_t last_ts = 0;
    std::int64_t frames = 0;
  };

  void put(const void* data, std::size_t n);                        // at the end, advancing
  void put_at(std::uint64_t pos, const void* data, std::size_t n);  // anywhere
  void get_at(std::uint64_t pos, void* data, std::size_t n);
  [[noreturn]] void fail(const char* operation, int err);
  void node_added(const Stream& stream, std::uint64_t seek_table);  // 0: still open
  void general_property(std::uint32_t node, const char* name, const void* data, std::size_t n);
  void int_property(std::uint32_t node, const char* name, std::uint64_t value);
  void image_properties(std::uint32_t node, int width, int height, int fps,
                        const Intrinsics& intrinsics);
  static void new_data(Stream& stream, std::uint64_t at, std::uint64_t ts);
  std::uint64_t remove_node(const Stream& stream, std::uint64_t frames_end);

  std::filesystem::path path_;
  int fd_ = -1;
  int width_ = 0;
  int height_ = 0;
  std::optional<ColourCamera> colour_;
  std::uint64_t pos_ = 0;              // where the next record goes
  std::uint64_t first_frame_pos_ = 0;  // the first NEW_DATA record
  Stream depth_stream_;
  Stream colour_stream_;
  std::vector<std::uint8_t> record_;  // one record: header, fields, payload
  std::vector<std::uint16_t> index_;  // the frame as indices into its value table
  std::vector<std::uint16_t> slot_;   // value -> index + 1 (0: not in the frame), 65536 entries
  std::vector<std::uint8_t> jpeg_;    // one colour frame's JPEG
};

}  // namespace booth::device::oni

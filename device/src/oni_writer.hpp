// SPDX-License-Identifier: Apache-2.0
#pragma once
// The booth's own .oni writer (private to device/, beside oni_reader.hpp): a depth stream recorded
// as OpenNI2's Recorder records one, for the backends whose library has no recorder ("freenect").
// One depth node, codec 16zT, the properties the Recorder writes for a 1 mm depth stream (video
// mode, pixel format, field of view, cropping off, required frame size...), one NEW_DATA record
// per frame, and on close the NODE_REMOVED record, the seek table, the NODE_ADDED record rewritten
// with the frame count and the END record: the file the booth's reader and OpenNI2's OniFile player
// both read. oni_writer.cpp lists the records.

#include <cstdint>
#include <filesystem>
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

// Writes one .oni recording of depth frames. Memory is fixed at open: one frame's buffers (about
// 5 bytes a pixel plus 256 KiB); the seek table is built on close from the file itself. Every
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
  // device_name (at most 255 bytes) is the "oniOriginalDevice" the reader reports. Throws
  // std::invalid_argument for a bad size, rate or intrinsics, DepthSourceError
  // "<path>: open: <strerror>" when the file cannot be created or written.
  void open(const std::filesystem::path& path, int width, int height, int fps,
            const Intrinsics& intrinsics, const std::string& device_name = "");

  // Appends one frame: its depth_mm (width x height values, the size given to open) in 16zT, its
  // timestamp_us as the record's timestamp (microseconds, as given: the reader returns it as is),
  // frame ids counting from 1 as the Recorder's. Throws std::invalid_argument for a frame of
  // another size or a negative timestamp, std::logic_error when not open, DepthSourceError on a
  // failed write. No allocation.
  void write(const DepthFrame& frame);

  // Finishes the file: NODE_REMOVED, the seek table, the NODE_ADDED record with the frame count
  // and the last timestamp, END, the file header's max timestamp; then closes it (no fsync: the
  // caller syncs when it needs the file durable). No-op when not open. Throws DepthSourceError on
  // a failed write or close.
  void close();

  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] std::int64_t frames() const { return frames_; }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  void put(const void* data, std::size_t n);                        // at the end, advancing
  void put_at(std::uint64_t pos, const void* data, std::size_t n);  // anywhere
  void get_at(std::uint64_t pos, void* data, std::size_t n);
  [[noreturn]] void fail(const char* operation, int err);
  void node_added(std::uint32_t frames, std::uint64_t min_ts, std::uint64_t max_ts,
                  std::uint64_t seek_table);

  std::filesystem::path path_;
  int fd_ = -1;
  int width_ = 0;
  int height_ = 0;
  std::uint64_t pos_ = 0;              // where the next record goes
  std::uint64_t node_added_pos_ = 0;   // the NODE_ADDED record, rewritten on close
  std::uint64_t first_frame_pos_ = 0;  // the first NEW_DATA record
  std::uint64_t last_frame_pos_ = 0;   // the previous NEW_DATA record (its undo position)
  std::uint64_t first_timestamp_ = 0;
  std::uint64_t last_timestamp_ = 0;
  std::int64_t frames_ = 0;
  std::vector<std::uint8_t> record_;  // one record: header, fields, payload
  std::vector<std::uint16_t> index_;  // the frame as indices into its value table
  std::vector<std::uint16_t> slot_;   // value -> index + 1 (0: not in the frame), 65536 entries
};

}  // namespace booth::device::oni

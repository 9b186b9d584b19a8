// SPDX-License-Identifier: Apache-2.0
// The booth writes .oni files itself for the backends whose library has no recorder (freenect).
// The records are the ones OpenNI2's Recorder writes for a 1 mm depth stream (Source/Core/
// OniRecorder.cpp and OniDataRecords.cpp, github.com/OpenNI/OpenNI2, the 2.2 source Debian 12's
// libopenni2 is built from), in its order; oni_reader.cpp gives the record layout:
//
//   file header: "NI10", version 1.0.1.0, max timestamp (the last frame's, patched on close; the
//     Recorder leaves XN_MAX_UINT64), max node id (1, or 2 with colour)
//   NODE_ADDED node 1 "Depth", type 2, codec "16zT", frames XN_MAX_UINT32, min timestamp, max
//     timestamp XN_MAX_UINT64, seek table 0 (rewritten in place on close with the real values)
//   properties: oniOriginalDevice (256 bytes), oniRequiredFrameSize, xnIsGenerating,
//     xnDeviceMaxDepth (10000, the Kinect's, as PS1080 says), xnSupportedMapOutputModesCount,
//     xnSupportedMapOutputModes, xnMapOutputMode (width, height, fps), xnSupportedPixelFormats,
//     xnPixelFormat (4: 16-bit grayscale), oniPixelFormat (100: 1 mm depth), xnFOV (two doubles,
//     radians), boothPrincipalPoint (the booth's own: cx, cy as two doubles), Cropping and
//     xnCropping (off). OniFile's PlayerStream drops every frame of a
//     stream without a CROPPING property (oni_reader.cpp, point 2), so xnCropping is written.
//     With the capturing device's registration data: boothDeviceRegistration (the booth's own).
//   with colour, NODE_ADDED node 2 "Image", type 3, codec "JPEG", and its properties: the same
//     but oniOriginalDevice and xnDeviceMaxDepth, xnSupportedPixelFormats m_bRGB24, xnPixelFormat
//     1 (RGB24), oniPixelFormat 200 (RGB888), oniRequiredFrameSize 3 bytes a pixel, and the
//     booth's boothDepthToColour (12 doubles: the rotation row-major, the translation in metres)
//   each node's NODE_STATE_READY, NODE_DATA_BEGIN (frames XN_MAX_UINT32, max timestamp
//     XN_MAX_UINT64), in node order, as the Recorder writes them after both nodes
//   NEW_DATA per frame: timestamp, frame id from 1 (per node), the 16zT or JPEG payload; its undo
//     position is the same node's previous NEW_DATA record's (0 for the first), which OniFile's
//     backward seek follows
//   on close, per node: NODE_REMOVED (undo position: the NODE_ADDED record), SEEK_TABLE (an empty
//     entry, then per frame of the node u64 timestamp, u32 configuration id 0, u64 record
//     position: 20 bytes packed); the NODE_ADDED records rewritten; END.
//
// The 16z code, from XnStreamCompressDepth16Z and XnStreamCompressDepth16ZWithEmbTable in
// OpenNI2's Source/Drivers/OniFile/Formats/XnStreamCompression.cpp: the first value as u16; then
// per value its delta d = previous - value; |d| <= 6 goes, d + 6, into a nibble of a byte of two,
// and two zero deltas (0x66) are counted instead, written as 0xE0 + n (n pairs, at most 15) before
// the next byte; a larger delta ends the counted pairs and a half-filled byte (as 0x?F) or writes
// 0xFF, then d + 192 for |d| <= 63, else the value big-endian. At the end OpenNI2 pads a
// half-filled byte with 0xD and only then writes the counted pairs: so a frame that ends in pairs
// of equal values and one last value a small step away decodes with that value before the pairs
// (OpenNI2's own decoder, and the booth's, read it so), a wrong last pixel or two. A Kinect's
// frame can end so (a sloping wall in the bottom-right corner: the freenect test's scene did);
// this encoder then writes the pairs first, the only place where it departs from OpenNI2's (when
// the last delta is 0 both orders give the same frame, and it keeps OpenNI2's). Otherwise it
// reproduces the Recorder's 16zT payloads byte for byte (tests/unit/test_depth_source.cpp checks
// it on Recorder-written files, which end in equal values).

#include "oni_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "booth/core/jpeg.hpp"
#include "oni_format.hpp"

namespace booth::device::oni {
namespace {

using namespace format;  // NOLINT(google-build-using-namespace): the format's own names

static_assert(std::endian::native == std::endian::little,
              "the .oni writer assumes a little-endian host");

constexpr std::size_t kRecordHeader = 28;  // from file format 1.0.1.0 on
constexpr std::size_t kSeekEntry = 20;     // DataIndexEntry, packed
constexpr std::uint32_t kDepthNode = 1;
constexpr std::uint32_t kColourNode = 2;
constexpr std::uint32_t kCodec16zT = codec_id('1', '6', 'z', 'T');
constexpr std::uint32_t kCodecJpeg = codec_id('J', 'P', 'E', 'G');
constexpr std::uint64_t kMax64 = std::numeric_limits<std::uint64_t>::max();
constexpr std::uint32_t kMax32 = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint64_t kMaxDepthMm = 10000;
constexpr std::size_t kDeviceNameSize = 256;  // ONI_MAX_STR

// Assembles one record in a buffer whose capacity is reserved up front.
class Record {
 public:
  Record(std::vector<std::uint8_t>& buf, std::uint32_t type, std::uint64_t undo,
         std::uint32_t node = kDepthNode)
      : buf_(buf) {
    buf_.clear();
    buf_.resize(kRecordHeader);
    const std::uint32_t h[5] = {kRecordMagic, type, node, 0, 0};
    std::memcpy(buf_.data(), h, sizeof(h));
    std::memcpy(buf_.data() + 20, &undo, 8);
  }
  template <typename T>
  Record& field(const T& v) {
    return bytes(&v, sizeof(v));
  }
  Record& string(const char* s) {
    const auto n = static_cast<std::uint32_t>(std::strlen(s) + 1);
    field(n);
    return bytes(s, n);
  }
  Record& bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    buf_.insert(buf_.end(), b, b + n);
    return *this;
  }
  // Ends the fields; what is appended after this is the payload.
  Record& end_fields() {
    fields_ = static_cast<std::uint32_t>(buf_.size());
    std::memcpy(buf_.data() + 12, &fields_, 4);
    return *this;
  }
  // Ends the payload (or a record without one).
  std::vector<std::uint8_t>& done() {
    if (fields_ == 0) end_fields();
    const auto payload = static_cast<std::uint32_t>(buf_.size() - fields_);
    std::memcpy(buf_.data() + 16, &payload, 4);
    return buf_;
  }

 private:
  std::vector<std::uint8_t>& buf_;
  std::uint32_t fields_ = 0;
};

// 16zT of `values` appended to out, with the caller's buffers: slot (65536 entries, all 0, left
// all 0) and index (values.size() entries).
void encode_16zt_into(std::span<const std::uint16_t> values, std::vector<std::uint8_t>& out,
                      std::span<std::uint16_t> slot, std::span<std::uint16_t> index) {
  for (const std::uint16_t v : values) slot[v] = 1;
  const std::size_t at = out.size();
  out.resize(at + 2);
  std::uint32_t n = 0;
  for (std::uint32_t v = 0; v < slot.size(); ++v) {
    if (slot[v] == 0) continue;
    if (n == 0xFFFF) {
      std::fill(slot.begin(), slot.end(), std::uint16_t{0});
      throw std::invalid_argument("16zT: a frame of 65536 distinct values has no table size");
    }
    slot[v] = static_cast<std::uint16_t>(++n);
    out.push_back(static_cast<std::uint8_t>(v & 0xFF));
    out.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  const auto n16 = static_cast<std::uint16_t>(n);
  std::memcpy(out.data() + at, &n16, 2);
  for (std::size_t i = 0; i < values.size(); ++i) {
    index[i] = static_cast<std::uint16_t>(slot[values[i]] - 1);
  }
  for (const std::uint16_t v : values) slot[v] = 0;
  encode_16z(index.first(values.size()), out);
}

}  // namespace

void encode_16z(std::span<const std::uint16_t> values, std::vector<std::uint8_t>& out,
                Code16zBranches* used) {
  if (values.empty()) return;
  Code16zBranches unused;
  Code16zBranches& u = used != nullptr ? *used : unused;
  out.push_back(static_cast<std::uint8_t>(values[0] & 0xFF));
  out.push_back(static_cast<std::uint8_t>(values[0] >> 8));
  int half = -1;  // the high nibble of a byte waiting for its second delta
  int runs = 0;   // pairs of zero deltas counted, not yet written
  auto write_runs = [&] {
    if (runs > 0) {
      out.push_back(static_cast<std::uint8_t>(0xE0 + runs));
      ++u.short_runs;
      runs = 0;
    }
  };
  for (std::size_t i = 1; i < values.size(); ++i) {
    const int d = static_cast<std::int16_t>(values[i - 1] - values[i]);  // XnInt16, as OpenNI2
    if (std::abs(d) <= 6) {
      if (half < 0) {
        half = d + 6;
        continue;
      }
      const int byte = half << 4 | (d + 6);
      half = -1;
      if (byte == 0x66) {
        if (++runs == 15) {
          out.push_back(0xEF);
          ++u.runs_of_15;
          runs = 0;
        }
        continue;
      }
      write_runs();
      out.push_back(static_cast<std::uint8_t>(byte));
      ++u.pairs;
      continue;
    }
    write_runs();
    const bool after_half = half >= 0;
    out.push_back(static_cast<std::uint8_t>(after_half ? half << 4 | 0x0F : 0xFF));
    half = -1;
    if (std::abs(d) <= 63) {
      out.push_back(static_cast<std::uint8_t>(d + 192));
      ++(after_half ? u.delta_escape_after_half : u.delta_escape);
    } else {
      out.push_back(static_cast<std::uint8_t>(values[i] >> 8));
      out.push_back(static_cast<std::uint8_t>(values[i] & 0xFF));
      ++(after_half ? u.full_value_after_half : u.full_value);
    }
  }
  // The counted pairs belong before the last half-filled byte, whose value follows them. OpenNI2
  // writes them after it (see the top of this file), which is the same frame when that last delta
  // is 0: then its order is kept, so that the bytes stay the Recorder's.
  if (half >= 0 && half != 6) write_runs();
  if (half >= 0) {
    out.push_back(static_cast<std::uint8_t>(half << 4 | 0x0D));
    ++u.padded_half;
  }
  write_runs();
}

std::vector<std::uint8_t> encode_16zt(std::span<const std::uint16_t> values) {
  std::vector<std::uint16_t> slot(65536, 0);
  std::vector<std::uint16_t> index(values.size());
  std::vector<std::uint8_t> out;
  encode_16zt_into(values, out, slot, index);
  return out;
}

OniWriter::~OniWriter() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor cannot report; close() can
  }
}

void OniWriter::fail(const char* operation, int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  throw DepthSourceError(path_.string() + ": " + operation + ": " + std::strerror(err));
}

void OniWriter::put(const void* data, std::size_t n) {
  put_at(pos_, data, n);
  pos_ += n;
}

void OniWriter::put_at(std::uint64_t pos, const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (n > 0) {
    const ssize_t w = ::pwrite(fd_, p, n, static_cast<off_t>(pos));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) fail("write", w < 0 ? errno : ENOSPC);
    p += w;
    pos += static_cast<std::uint64_t>(w);
    n -= static_cast<std::size_t>(w);
  }
}

void OniWriter::get_at(std::uint64_t pos, void* data, std::size_t n) {
  auto* p = static_cast<std::uint8_t*>(data);
  while (n > 0) {
    const ssize_t r = ::pread(fd_, p, n, static_cast<off_t>(pos));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) fail("read back", r < 0 ? errno : EIO);
    p += r;
    pos += static_cast<std::uint64_t>(r);
    n -= static_cast<std::size_t>(r);
  }
}

void OniWriter::node_added(const Stream& stream, std::uint64_t seek_table) {
  const bool depth = stream.node == kDepthNode;
  const bool closed = seek_table != 0;
  Record(record_, kNodeAdded, 0, stream.node)
      .string(depth ? "Depth" : "Image")
      .field(depth ? kNodeTypeDepth : kNodeTypeImage)
      .field(depth ? kCodec16zT : kCodecJpeg)
      .field(closed ? static_cast<std::uint32_t>(stream.frames) : kMax32)
      .field(closed ? stream.first_ts : std::uint64_t{0})
      .field(closed ? stream.last_ts : kMax64)
      .field(seek_table)
      .done();
}

void OniWriter::general_property(std::uint32_t node, const char* name, const void* data,
                                 std::size_t n) {
  const auto size = static_cast<std::uint32_t>(n);
  Record(record_, kGeneralProperty, 0, node).string(name).field(size).bytes(data, n).done();
  put(record_.data(), record_.size());
}

void OniWriter::int_property(std::uint32_t node, const char* name, std::uint64_t value) {
  const std::uint32_t size = 8;
  Record(record_, kIntProperty, 0, node).string(name).field(size).field(value).done();
  put(record_.data(), record_.size());
}

// The properties both of the Recorder's streams have: the mode, the field of view, cropping off
// (and the booth's principal point, which OpenNI2 puts at the centre).
void OniWriter::image_properties(std::uint32_t node, int width, int height, int fps,
                                 const Intrinsics& intrinsics) {
  int_property(node, "xnSupportedMapOutputModesCount", 1);
  const std::uint32_t mode[3] = {static_cast<std::uint32_t>(width),
                                 static_cast<std::uint32_t>(height),
                                 static_cast<std::uint32_t>(fps)};
  general_property(node, "xnSupportedMapOutputModes", mode, sizeof(mode));
  general_property(node, "xnMapOutputMode", mode, sizeof(mode));
  const bool depth = node == kDepthNode;
  // XnSupportedPixelFormats: m_bGrayscale16Bit or m_bRGB24; XN_PIXEL_FORMAT_GRAYSCALE_16_BIT (4)
  // or XN_PIXEL_FORMAT_RGB24 (1); ONI_PIXEL_FORMAT_DEPTH_1_MM (100) or _RGB888 (200).
  const std::uint32_t pixel_formats = depth ? 1u << 3 : 1u;
  general_property(node, "xnSupportedPixelFormats", &pixel_formats, sizeof(pixel_formats));
  int_property(node, "xnPixelFormat", depth ? 4 : 1);
  int_property(node, "oniPixelFormat", depth ? 100 : 200);
  const double fov[2] = {2.0 * std::atan(width / (2.0 * intrinsics.fx)),
                         2.0 * std::atan(height / (2.0 * intrinsics.fy))};
  general_property(node, "xnFOV", fov, sizeof(fov));
  // Not in OpenNI's format (its player ignores a property it does not know): the booth's reader
  // takes the principal point from it, which OpenNI puts at the centre.
  const double principal[2] = {intrinsics.cx, intrinsics.cy};
  general_property(node, "boothPrincipalPoint", principal, sizeof(principal));
  int_property(node, "Cropping", 1);
  const std::uint8_t cropping[12] = {};  // XnCropping: XnBool enabled = 0, four u16 = 0
  general_property(node, "xnCropping", cropping, sizeof(cropping));
}

namespace {

// What open() takes, checked before the file is touched.
void check_image(const std::string& name, const char* what, int width, int height,
                 const Intrinsics& intrinsics) {
  if (width <= 0 || height <= 0 || width > 4096 || height > 4096) {
    throw std::invalid_argument(name + ": open: impossible " + what + " size " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  if (!(intrinsics.fx > 0.0 && intrinsics.fy > 0.0)) {
    throw std::invalid_argument(name + ": open: " + what + " focal lengths must be positive");
  }
  if (!(intrinsics.cx >= 0.0 && intrinsics.cx <= width && intrinsics.cy >= 0.0 &&
        intrinsics.cy <= height)) {
    throw std::invalid_argument(name + ": open: " + what + " principal point outside the image");
  }
}

}  // namespace

void OniWriter::open(const std::filesystem::path& path, int width, int height, int fps,
                     const Intrinsics& intrinsics, const std::string& device_name,
                     const std::optional<ColourCamera>& colour,
                     const std::string& device_registration) {
  if (is_open()) throw std::logic_error(path_.string() + ": open: the writer is open already");
  const std::string name = path.string();
  check_image(name, "depth", width, height, intrinsics);
  if (colour) check_image(name, "colour", colour->width, colour->height, colour->intrinsics);
  if (fps <= 0) throw std::invalid_argument(name + ": open: fps " + std::to_string(fps));
  if (device_name.size() >= kDeviceNameSize) {
    throw std::invalid_argument(name + ": open: device name longer than 255 bytes");
  }
  if (device_registration.size() > (1u << 20)) {
    throw std::invalid_argument(name + ": open: device registration over 1 MiB");
  }
  path_ = path;
  width_ = width;
  height_ = height;
  colour_ = colour;
  depth_stream_ = Stream{kDepthNode};
  colour_stream_ = Stream{kColourNode};
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  // One NEW_DATA record: header, timestamp and frame id, 16zT (table, then the code), or JPEG.
  std::size_t record =
      kRecordHeader + 12 + 2 + 2 * std::min<std::size_t>(pixels, 65536) + max_16z_bytes(pixels);
  jpeg_.clear();
  if (colour) {
    jpeg_.resize(core::max_jpeg_bytes(colour->width, colour->height));
    record = std::max(record, kRecordHeader + 12 + jpeg_.size());
  }
  record_.reserve(record);
  index_.assign(pixels, 0);
  slot_.assign(65536, 0);

  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) fail("open", errno);
  pos_ = 0;

  std::uint8_t header[kFileHeaderSize] = {'N', 'I', '1', '0', 1, 0, 1, 0, 0, 0, 0, 0};
  const std::uint32_t max_node = colour ? kColourNode : kDepthNode;
  std::memcpy(header + 12, &kMax64, 8);
  std::memcpy(header + 20, &max_node, 4);
  put(header, sizeof(header));

  // As the Recorder: each stream's NODE_ADDED and properties, then each one's STATE_READY and
  // DATA_BEGIN.
  depth_stream_.added_pos = pos_;
  node_added(depth_stream_, 0);
  put(record_.data(), record_.size());
  char device[kDeviceNameSize] = {};
  std::memcpy(device, device_name.data(), device_name.size());
  general_property(kDepthNode, "oniOriginalDevice", device, sizeof(device));
  int_property(kDepthNode, "oniRequiredFrameSize", 2 * pixels);
  int_property(kDepthNode, "xnIsGenerating", 1);
  int_property(kDepthNode, "xnDeviceMaxDepth", kMaxDepthMm);
  image_properties(kDepthNode, width, height, fps, intrinsics);
  if (!device_registration.empty()) {
    general_property(kDepthNode, "boothDeviceRegistration", device_registration.data(),
                     device_registration.size());
  }
  if (colour) {
    colour_stream_.added_pos = pos_;
    node_added(colour_stream_, 0);
    put(record_.data(), record_.size());
    int_property(kColourNode, "oniRequiredFrameSize",
                 3 * static_cast<std::uint64_t>(colour->width) * colour->height);
    int_property(kColourNode, "xnIsGenerating", 1);
    image_properties(kColourNode, colour->width, colour->height, fps, colour->intrinsics);
    double placement[12];
    std::copy(colour->rotation.begin(), colour->rotation.end(), placement);
    std::copy(colour->translation.begin(), colour->translation.end(), placement + 9);
    general_property(kColourNode, "boothDepthToColour", placement, sizeof(placement));
  }
  for (std::uint32_t node = kDepthNode; node <= max_node; ++node) {
    Record(record_, kNodeStateReady, 0, node).done();
    put(record_.data(), record_.size());
    Record(record_, kNodeDataBegin, 0, node).field(kMax32).field(kMax64).done();
    put(record_.data(), record_.size());
  }
  first_frame_pos_ = pos_;
}

void OniWriter::new_data(Stream& stream, std::uint64_t at, std::uint64_t ts) {
  if (stream.frames == 0) stream.first_ts = ts;
  stream.last_ts = ts;
  stream.last_pos = at;
  ++stream.frames;
}

void OniWriter::write(const DepthFrame& frame) {
  if (!is_open()) throw std::logic_error("oni writer: write: not open");
  if (frame.width != width_ || frame.height != height_ || frame.depth_mm.size() != index_.size()) {
    throw std::invalid_argument(path_.string() + ": write: a " + std::to_string(frame.width) + "x" +
                                std::to_string(frame.height) + " frame in a " +
                                std::to_string(width_) + "x" + std::to_string(height_) +
                                " recording");
  }
  if (frame.timestamp_us < 0) {
    throw std::invalid_argument(path_.string() + ": write: negative timestamp " +
                                std::to_string(frame.timestamp_us));
  }
  const auto ts = static_cast<std::uint64_t>(frame.timestamp_us);
  const auto id = static_cast<std::uint32_t>(depth_stream_.frames + 1);
  Record r(record_, kNewData, depth_stream_.last_pos, kDepthNode);
  r.field(ts).field(id).end_fields();
  encode_16zt_into(frame.depth_mm, record_, slot_, index_);
  r.done();
  const std::uint64_t at = pos_;
  put(record_.data(), record_.size());
  new_data(depth_stream_, at, ts);
}

void OniWriter::write_colour(const ColourImage& image) {
  if (!is_open()) throw std::logic_error("oni writer: write_colour: not open");
  if (!colour_) throw std::logic_error(path_.string() + ": write_colour: no colour stream");
  if (image.width != colour_->width || image.height != colour_->height ||
      image.rgb.size() != 3 * static_cast<std::size_t>(image.width) * image.height) {
    throw std::invalid_argument(path_.string() + ": write_colour: a " +
                                std::to_string(image.width) + "x" + std::to_string(image.height) +
                                " image (" + std::to_string(image.rgb.size()) + " bytes) in a " +
                                std::to_string(colour_->width) + "x" +
                                std::to_string(colour_->height) + " colour stream");
  }
  if (image.timestamp_us < 0) {
    throw std::invalid_argument(path_.string() + ": write_colour: negative timestamp " +
                                std::to_string(image.timestamp_us));
  }
  const std::size_t bytes = core::encode_jpeg(image.rgb, image.width, image.height, jpeg_);
  const auto ts = static_cast<std::uint64_t>(image.timestamp_us);
  const auto id = static_cast<std::uint32_t>(colour_stream_.frames + 1);
  Record r(record_, kNewData, colour_stream_.last_pos, kColourNode);
  r.field(ts).field(id).end_fields();
  r.bytes(jpeg_.data(), bytes);
  r.done();
  const std::uint64_t at = pos_;
  put(record_.data(), record_.size());
  new_data(colour_stream_, at, ts);
}

// One stream's NODE_REMOVED and seek table (an empty entry, then each of its frames' timestamp,
// configuration 0 and record position), the table built from the file's NEW_DATA records of that
// node (so that memory stays fixed); returns the table's position.
std::uint64_t OniWriter::remove_node(const Stream& stream, std::uint64_t frames_end) {
  Record(record_, kNodeRemoved, stream.added_pos, stream.node).done();
  put(record_.data(), record_.size());
  const std::uint64_t seek_table = pos_;
  const auto frames = static_cast<std::uint32_t>(stream.frames);
  Record(record_, kSeekTable, 0, stream.node).done();
  const auto payload = static_cast<std::uint32_t>((frames + 1) * kSeekEntry);
  std::memcpy(record_.data() + 16, &payload, 4);
  put(record_.data(), record_.size());
  record_.assign(kSeekEntry, 0);  // frame 0: an empty entry, as the Recorder's
  std::uint64_t at = first_frame_pos_;
  while (at < frames_end) {
    std::uint8_t h[kRecordHeader + 8];
    get_at(at, h, sizeof(h));
    std::uint32_t magic = 0, type = 0, node = 0, fields = 0, size = 0;
    std::memcpy(&magic, h, 4);
    std::memcpy(&type, h + 4, 4);
    std::memcpy(&node, h + 8, 4);
    std::memcpy(&fields, h + 12, 4);
    std::memcpy(&size, h + 16, 4);
    if (magic != kRecordMagic || type != kNewData || fields < kRecordHeader) {
      fail("close: the file changed under the writer", EIO);
    }
    if (node == stream.node) {
      record_.insert(record_.end(), h + kRecordHeader, h + kRecordHeader + 8);  // timestamp
      record_.insert(record_.end(), 4, 0);                                      // configuration 0
      const auto* p = reinterpret_cast<const std::uint8_t*>(&at);
      record_.insert(record_.end(), p, p + 8);
      if (record_.size() + kSeekEntry > record_.capacity()) {
        put(record_.data(), record_.size());
        record_.clear();
      }
    }
    at += static_cast<std::uint64_t>(fields) + size;
  }
  put(record_.data(), record_.size());
  return seek_table;
}

void OniWriter::close() {
  if (!is_open()) return;
  const std::uint64_t frames_end = pos_;
  const std::uint64_t depth_table = remove_node(depth_stream_, frames_end);
  const std::uint64_t colour_table = colour_ ? remove_node(colour_stream_, frames_end) : 0;
  node_added(depth_stream_, depth_table);
  put_at(depth_stream_.added_pos, record_.data(), record_.size());
  if (colour_) {
    node_added(colour_stream_, colour_table);
    put_at(colour_stream_.added_pos, record_.data(), record_.size());
  }
  Record(record_, kEnd, 0, 0).done();  // END belongs to no node
  put(record_.data(), record_.size());
  const std::uint64_t max_ts = std::max(depth_stream_.last_ts, colour_stream_.last_ts);
  put_at(12, &max_ts, 8);

  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    throw DepthSourceError(path_.string() + ": close: " + std::strerror(errno));
  }
}

}  // namespace booth::device::oni

// SPDX-License-Identifier: Apache-2.0
// The booth reads .oni files itself. What we found when OpenNI2's Recorder wrote a file that
// Debian 12's OniFile driver would not play (issue 4; libopenni2 2.2.0.33+dfsg, whose source we
// read: Source/Core/OniRecorder.cpp, OniDataRecords.cpp, Source/Drivers/OniFile/Player*.cpp,
// Source/Drivers/DummyDevice/DummyDevice.cpp; and what we reproduced with gdb):
//
//  1. The eight 0xFF bytes in the file header are normal. Recorder::onInitialize writes the
//     header's maxTimeStamp as XN_MAX_UINT64 and onTerminate patches only maxNodeId. The frame
//     count, the last timestamp and the seek table's position are in the stream's NODE_ADDED
//     record, which the Recorder rewrites when the stream is detached from it: when the Recorder
//     is destroyed, or when the stream is (VideoStream's destructor detaches its recorders). A
//     finished file ends with an END record. Our DummyDevice recordings were finished, and came
//     out byte for byte the same whichever was destroyed first.
//  2. No frames on playback, at any speed: OniFile's PlayerStream::OnNewDataCallback reads the
//     VIDEO_MODE, STRIDE and CROPPING properties of its source and silently returns (XN_ASSERT is
//     empty in a release build) when one is missing. A source has CROPPING only when the file has
//     an "xnCropping" property, and the Recorder writes that only when the recorded stream answers
//     ONI_STREAM_PROPERTY_CROPPING. DummyDevice's stream answers only VIDEO_MODE: every frame is
//     dropped. (Its files have no "xnFOV" either.) The player thread then reaches the end and
//     spins at 100% CPU in PlayerDevice::MainLoop, calling ReadNext on the end of the file; the
//     ready-for-data wait is never reached in this version (any stream of the source is "ready").
//  3. The crash in OpenNI::shutdown is DummyDevice's: its stream thread is never joined (stop()
//     only clears a flag), so after destroyStream, or after shutdown unloads the driver, the
//     thread runs on in freed memory or returns into unmapped code (gdb: SIGSEGV at an address in
//     libDummyDevice.so's range, 4 runs in 5, whatever the order of the calls).
//  4. Pacing (ONI_DEVICE_PROPERTY_PLAYBACK_SPEED): 1.0 sleeps to the recorded timestamps; 0.0
//     pushes frames as fast as the player thread can, with no backpressure, and OpenNI2 keeps only
//     the newest frame of a stream (StreamFrameHolder), so a slower reader loses frames; -1.0 is
//     manual: the player waits for tryManualTrigger, which OpenNI2 calls only from
//     waitForAnyStream when no frame is pending. PlaybackControl::seek goes through the seek table
//     and the player thread.
//  5. Every file the Recorder writes here is twice as long as its records, zeros after the END
//     record: Recorder::onTerminate truncates the file at its current offset before writing END,
//     and XnLib's Linux xnOSTruncateFile64 (XnLinuxFiles.cpp) calls ftruncate(fd, old + new
//     position), which doubles the file instead. OniFile stops at END and so does this reader;
//     record_virtual_kinect cuts the zeros off. (Debian's Recorder also writes no
//     "oniOriginalDevice", so its files do not name the device.)
//
// So OniFile can play a recording once the recorded stream answers CROPPING (our driver does),
// stepped one frame per waitForAnyStream in manual mode; the "openni2" backend does that, and a
// test checks it against this reader. But the booth's replay should not rest on a player thread
// and one internal call path, nor see a damaged file only as missing frames (OniFile logs its
// errors to its own log; its 16z decoders index the value table and read escape bytes without
// bounds checks; and its player thread races stream destruction when it has reached the end of a
// file: openni2_source.cpp). This reader is single-threaded, reads each frame once when asked
// (never paced), needs no xnCropping, and turns every defect into an error that names the file, the
// byte and the reason. The format, from the writer (OniDataRecords.cpp) and the codecs
// (XnStreamCompression.cpp):
//
//   file header (24 bytes): "NI10", version u8 major, u8 minor, u16 maintenance, u32 build,
//     u64 max timestamp, u32 max node id
//   record header: u32 magic "NIR\0", u32 type, u32 node id, u32 fields size (header included),
//     u32 payload size, and the undo position: u64 from version 1.0.1.0, u32 before (28 or 24
//     bytes)
//   fields, by type: NODE_ADDED (0x0D; 0x0C and 0x02 are older) string node name, u32 node type
//     (2 = depth), u32 codec, [u32 frames, u64 min and max timestamp], [u64 seek table position];
//     INT/REAL/STRING/GENERAL_PROPERTY (3/4/5/6) string name, u32 data size, data; NEW_DATA (0x0A)
//     u64 timestamp, u32 frame id, then the payload; NODE_DATA_BEGIN (8), NODE_STATE_READY (9),
//     NODE_REMOVED (7), SEEK_TABLE (0x0E), END (0x0B). A string is u32 size (with its NUL), bytes.
//   16z: the first value as u16; then per byte b: b < 0xE0 holds two 4-bit deltas (value -= d - 6),
//     the low one 0xD for "none" (padding) or 0xF for "the next value follows as an escape"; 0xFF
//     is an escape; 0xE0 + n repeats the last value 2n times. An escape byte c is a delta
//     (value -= c - 192) when c >= 0x80, else the high byte of a full value whose low byte follows.
//   16zT: u16 n, n u16 table entries, then 16z over table indices.

#include "oni_reader.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>

#include "backends.hpp"
#include "oni_format.hpp"

namespace booth::device::oni {
namespace {

using namespace format;  // NOLINT(google-build-using-namespace): the format's own names

// Fields and uncompressed pixels are memcpy'd out of the byte buffers (never a cast of a byte
// pointer to a wider type: no unaligned loads, no aliasing) in the host's byte order, which is the
// file's on every board the booth runs on (x86-64, arm64 Linux).
static_assert(std::endian::native == std::endian::little,
              "the .oni reader assumes a little-endian host");

constexpr std::uint32_t kMaxFieldsSize = 1u << 20;  // properties are small; S2D tables are 4 KiB
constexpr std::uint32_t kMaxPayloadSize = 64u << 20;

std::string codec_text(std::uint32_t id) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<char>((id >> (8 * i)) & 0xFF);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

// Reads little-endian values out of a field buffer, failing with a reason instead of overrunning.
class Fields {
 public:
  Fields(const std::vector<std::uint8_t>& data, std::size_t offset) : data_(data), pos_(offset) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    T v{};
    std::memcpy(&v, data_.data() + pos_,
                sizeof(T));  // the format is little-endian, as is the board
    pos_ += sizeof(T);
    return v;
  }
  std::string string() {
    const auto n = get<std::uint32_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(data_.data() + pos_), n);
    pos_ += n;
    if (const auto nul = s.find('\0'); nul != std::string::npos) {
      s.resize(nul);
    }
    return s;
  }
  std::vector<std::uint8_t> bytes(std::size_t n) {
    need(n);
    std::vector<std::uint8_t> b(data_.begin() + static_cast<std::ptrdiff_t>(pos_),
                                data_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
    pos_ += n;
    return b;
  }
  [[nodiscard]] std::size_t left() const { return data_.size() - pos_; }

 private:
  void need(std::size_t n) const {
    if (n > data_.size() - pos_) {
      throw std::runtime_error("fields end early");
    }
  }
  const std::vector<std::uint8_t>& data_;
  std::size_t pos_;
};

struct Node {
  std::string name;
  std::uint32_t type = 0;
  std::uint32_t codec = 0;
  std::optional<std::uint32_t> stated_frames;  // from NODE_ADDED, when the file was finished
  std::map<std::string, std::vector<std::uint8_t>> general;
  std::map<std::string, std::uint64_t> ints;
  std::optional<std::array<std::uint32_t, 3>> mode;  // xnMapOutputMode: width, height, fps
  bool mode_changed = false;
  std::vector<FrameRecord> frames;
};

struct ScanResult {
  std::string version;
  bool finalised = false;
  std::uint64_t end_offset = 0;
  bool data_begun = false;
  std::map<std::uint32_t, Node> nodes;
};

class ScanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The file's size in bytes; leaves `in` at its start.
std::uint64_t file_size(std::ifstream& in) {
  in.seekg(0, std::ios::end);
  const auto end_pos = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  return end_pos;
}

// The file header's version: major, minor, maintenance, build.
using Version = std::array<std::uint32_t, 4>;

Version read_file_header(std::ifstream& in, std::uint64_t end_pos) {
  if (end_pos < kFileHeaderSize) {
    throw ScanError("not an .oni recording: " + std::to_string(end_pos) +
                    " bytes, shorter than the 24-byte file header");
  }
  std::array<std::uint8_t, kFileHeaderSize> header{};
  in.read(reinterpret_cast<char*>(header.data()), header.size());
  if (!in) {
    throw ScanError("cannot read the file header");
  }
  if (std::memcmp(header.data(), "NI10", 4) != 0) {
    throw ScanError("not an .oni recording: the file does not start with \"NI10\"");
  }
  std::uint16_t maintenance = 0;
  std::uint32_t build = 0;
  std::memcpy(&maintenance, header.data() + 6, 2);
  std::memcpy(&build, header.data() + 8, 4);
  return {header[4], header[5], maintenance, build};
}

std::string version_text(const Version& version) {
  return std::to_string(version[0]) + "." + std::to_string(version[1]) + "." +
         std::to_string(version[2]) + "." + std::to_string(version[3]);
}

// The size of a record header in a file of this version; throws for a version OpenNI never wrote.
std::size_t record_header_size(const Version& version, const std::string& text) {
  // OpenNI reads 1.0.0.4 to 1.0.1.0; files from 1.0.1.0 on have 64-bit undo positions.
  if (version < Version{1, 0, 0, 4} || version > Version{1, 0, 1, 0}) {
    throw ScanError("file format version " + text +
                    " is not one OpenNI wrote (1.0.0.4 to 1.0.1.0)");
  }
  return version >= Version{1, 0, 1, 0} ? 28 : 24;
}

// A file that ends inside `what`, the record starting at `pos`: with `partial` the walk just stops
// there, otherwise this throws.
void check_cut_allowed(bool partial, const std::string& what, std::uint64_t end_pos,
                       std::uint64_t pos, std::size_t whole_frames) {
  if (partial) {
    return;
  }
  throw ScanError("truncated at byte " + std::to_string(end_pos) + " inside " + what +
                  " starting at byte " + std::to_string(pos) + "; " + std::to_string(whole_frames) +
                  " whole frames before it");
}

struct RecordHeader {
  std::uint32_t magic = 0;
  std::uint32_t type = 0;
  std::uint32_t node_id = 0;
  std::uint32_t fields_size = 0;  // header included
  std::uint32_t payload_size = 0;
};

// Reads the record header at `pos` into the start of `fields`.
RecordHeader read_record_header(std::ifstream& in, std::uint64_t pos, std::size_t record_header,
                                std::vector<std::uint8_t>& fields) {
  fields.resize(record_header);
  in.seekg(static_cast<std::streamoff>(pos));
  in.read(reinterpret_cast<char*>(fields.data()), static_cast<std::streamsize>(record_header));
  if (!in) {
    throw ScanError("cannot read the record at byte " + std::to_string(pos));
  }
  std::uint32_t h[5];
  std::memcpy(h, fields.data(), sizeof(h));
  const auto [magic, type, node_id, fields_size, payload_size] = h;
  return {magic, type, node_id, fields_size, payload_size};
}

void check_record_header(const RecordHeader& h, std::size_t record_header, const std::string& at,
                         std::size_t whole_frames) {
  if (h.magic != kRecordMagic) {
    throw ScanError("corrupt: no record" + at + " (bad record magic; " +
                    std::to_string(whole_frames) + " whole frames before it)");
  }
  if (h.fields_size < record_header || h.fields_size > kMaxFieldsSize ||
      h.payload_size > kMaxPayloadSize) {
    throw ScanError("corrupt: record" + at + " has impossible sizes (fields " +
                    std::to_string(h.fields_size) + ", payload " + std::to_string(h.payload_size) +
                    ")");
  }
}

// The record as errors name it.
std::string record_kind(std::uint32_t type, std::size_t whole_frames) {
  return type == kNewData ? "a NEW_DATA record (frame " + std::to_string(whole_frames) + ")"
                          : "a record of type " + std::to_string(type);
}

// Reads the rest of the record's fields, after its header, into `fields`.
void read_record_fields(std::ifstream& in, const RecordHeader& h, std::size_t record_header,
                        const std::string& at, std::vector<std::uint8_t>& fields) {
  fields.resize(h.fields_size);
  in.read(reinterpret_cast<char*>(fields.data() + record_header),
          static_cast<std::streamsize>(h.fields_size - record_header));
  if (!in) {
    throw ScanError("cannot read the record" + at);
  }
}

// NODE_ADDED (any of its versions): the node's name, type and codec, and the frames it states.
void read_node_added(std::uint32_t type, Fields& f, Node& n) {
  n.name = f.string();
  n.type = f.get<std::uint32_t>();
  n.codec = f.get<std::uint32_t>();
  if (type != kNodeAdded_1_0_0_4) {
    const auto frames = f.get<std::uint32_t>();
    if (frames != std::numeric_limits<std::uint32_t>::max()) {
      n.stated_frames = frames;
    }
  }
}

// An INT/REAL/STRING/GENERAL_PROPERTY record of node `node_id`: kept by name, the integers and the
// resolution also as values.
void read_property(std::uint32_t type, std::uint32_t node_id, Fields& f,
                   std::map<std::uint32_t, Node>& nodes) {
  const std::string name = f.string();
  const auto size = f.get<std::uint32_t>();
  std::vector<std::uint8_t> data = f.bytes(size);
  Node& n = nodes[node_id];
  if (type == kIntProperty && size == 8) {
    std::uint64_t v = 0;
    std::memcpy(&v, data.data(), 8);
    n.ints[name] = v;
  }
  if (name == "xnMapOutputMode" && size == 12) {
    std::array<std::uint32_t, 3> m{};
    std::memcpy(m.data(), data.data(), 12);
    if (n.mode && *n.mode != m && !n.frames.empty()) {
      n.mode_changed = true;
    }
    n.mode = m;
  }
  n.general[name] = std::move(data);
}

// Adds the record at `pos` to `r`; true at END, the end of the recording. Throws ScanError for an
// unknown record type and std::runtime_error for fields that end early.
bool apply_record(const RecordHeader& h, Fields& f, std::uint64_t pos, const std::string& at,
                  ScanResult& r, std::size_t& whole_frames) {
  switch (h.type) {
    case kNodeAdded:
    case kNodeAdded_1_0_0_5:
    case kNodeAdded_1_0_0_4:
      read_node_added(h.type, f, r.nodes[h.node_id]);
      return false;
    case kIntProperty:
    case kRealProperty:
    case kStringProperty:
    case kGeneralProperty:
      read_property(h.type, h.node_id, f, r.nodes);
      return false;
    case kNewData: {
      FrameRecord fr;
      fr.timestamp_us = f.get<std::uint64_t>();
      fr.frame_id = f.get<std::uint32_t>();
      fr.payload_offset = pos + h.fields_size;
      fr.payload_size = h.payload_size;
      r.nodes[h.node_id].frames.push_back(fr);
      ++whole_frames;
      return false;
    }
    case kNodeDataBegin:
      r.data_begun = true;
      return false;
    case kEnd:
      r.finalised = true;
      r.end_offset = pos + h.fields_size + h.payload_size;
      return true;  // anything after END is not part of the recording (see 5 above)
    case kNodeRemoved:
    case kNodeStateReady:
    case kSeekTable:
      return false;
    default:
      throw ScanError("corrupt: unknown record type " + std::to_string(h.type) + at);
  }
}

// apply_record, with fields that end early reported as a corrupt record.
bool apply_record_checked(const RecordHeader& h, Fields& f, std::uint64_t pos,
                          const std::string& kind, const std::string& at, ScanResult& r,
                          std::size_t& whole_frames) {
  try {
    return apply_record(h, f, pos, at, r, whole_frames);
  } catch (const ScanError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw ScanError("corrupt: " + kind + at + ": " + std::string(e.what()));
  }
}

// Walks the records. With `partial`, a file cut short (still being written) is not an error: the
// walk just stops.
ScanResult walk(const std::filesystem::path& path, bool partial) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ScanError("cannot open the file");
  }
  const std::uint64_t end_pos = file_size(in);
  const Version version = read_file_header(in, end_pos);
  ScanResult r;
  r.version = version_text(version);
  const std::size_t record_header = record_header_size(version, r.version);

  std::uint64_t pos = kFileHeaderSize;
  std::size_t whole_frames = 0;
  std::vector<std::uint8_t> fields;
  while (pos < end_pos) {
    if (end_pos - pos < record_header) {
      check_cut_allowed(partial, "a record header", end_pos, pos, whole_frames);
      return r;
    }
    const RecordHeader h = read_record_header(in, pos, record_header, fields);
    const std::string at = " at byte " + std::to_string(pos);
    check_record_header(h, record_header, at, whole_frames);
    const std::string kind = record_kind(h.type, whole_frames);
    if (end_pos - pos < static_cast<std::uint64_t>(h.fields_size) + h.payload_size) {
      check_cut_allowed(partial, kind, end_pos, pos, whole_frames);
      return r;
    }
    read_record_fields(in, h, record_header, at, fields);
    Fields f(fields, record_header);
    if (apply_record_checked(h, f, pos, kind, at, r, whole_frames)) {
      return r;
    }
    pos += static_cast<std::uint64_t>(h.fields_size) + h.payload_size;
  }
  r.end_offset = pos;
  return r;
}

// Runs of the last value and escapes, as in the comment at the top; `table` maps indices (16zT).
void decode_16z(std::span<const std::uint8_t> in, std::span<std::uint16_t> out,
                std::span<const std::uint16_t> table, bool use_table) {
  std::size_t n = 0;
  std::size_t p = 0;
  std::uint16_t value = 0;
  auto emit = [&] {
    if (n == out.size()) {
      throw std::runtime_error("more values than the frame has pixels");
    }
    if (use_table) {
      if (value >= table.size()) {
        throw std::runtime_error("value index " + std::to_string(value) + " beyond the table of " +
                                 std::to_string(table.size()));
      }
      out[n++] = table[value];
    } else {
      out[n++] = value;
    }
  };
  auto escape = [&] {
    if (p >= in.size()) {
      throw std::runtime_error("ends inside an escape");
    }
    const std::uint8_t c = in[p++];
    if (c & 0x80) {
      value = static_cast<std::uint16_t>(value - (c - 192));
    } else {
      if (p >= in.size()) {
        throw std::runtime_error("ends inside a full value");
      }
      value = static_cast<std::uint16_t>(c << 8 | in[p++]);
    }
    emit();
  };
  if (in.size() < 2) {
    throw std::runtime_error("shorter than its first value");
  }
  value = static_cast<std::uint16_t>(in[0] | in[1] << 8);
  p = 2;
  emit();
  while (p < in.size()) {
    const std::uint8_t b = in[p++];
    if (b < 0xE0) {
      const int hi = b >> 4;
      const int lo = b & 0x0F;
      value = static_cast<std::uint16_t>(value - (hi - 6));
      emit();
      if (lo == 0x0F) {
        escape();
      } else if (lo != 0x0D) {
        value = static_cast<std::uint16_t>(value - (lo - 6));
        emit();
      }
    } else if (b == 0xFF) {
      escape();
    } else {
      for (int i = 0; i < 2 * (b - 0xE0); ++i) {
        emit();
      }
    }
  }
  if (n != out.size()) {
    throw std::runtime_error(std::to_string(n) + " values for a frame of " +
                             std::to_string(out.size()) + " pixels");
  }
}

}  // namespace

void decode_depth(Codec codec, std::span<const std::uint8_t> in, std::span<std::uint16_t> out) {
  switch (codec) {
    case Codec::kUncompressed:
      if (in.size() != out.size() * 2) {
        throw std::runtime_error(std::to_string(in.size()) + " bytes for a frame of " +
                                 std::to_string(out.size()) + " 16-bit pixels");
      }
      if (!in.empty()) std::memcpy(out.data(), in.data(), in.size());  // (null data() when empty)
      return;
    case Codec::k16z:
      decode_16z(in, out, {}, false);
      return;
    case Codec::k16zT: {
      if (in.size() < 2) {
        throw std::runtime_error("shorter than its table size");
      }
      const std::size_t entries = static_cast<std::size_t>(in[0] | in[1] << 8);
      if (in.size() < 2 + 2 * entries) {
        throw std::runtime_error("shorter than its value table");
      }
      std::vector<std::uint16_t> table(entries);
      // An empty table is legal (every value then comes as a delta); memcpy into its null data()
      // would not be, even for 0 bytes (found by tests/fuzz/fuzz_oni under UBSan).
      if (entries > 0) std::memcpy(table.data(), in.data() + 2, 2 * entries);
      decode_16z(in.subspan(2 + 2 * entries), out, table, true);
      return;
    }
  }
}

namespace {

// The colour stream of an image node; ScanError with the reason when it is unusable.
ColourTrack colour_track(const Node& n, std::uint32_t id) {
  ColourTrack t;
  t.node_id = id;
  t.node_name = n.name;
  if (auto it = n.ints.find("oniPixelFormat"); it == n.ints.end() || it->second != 200) {
    throw ScanError("pixel format " +
                    (it == n.ints.end() ? std::string("not given") : std::to_string(it->second)) +
                    ", not RGB888 (ONI_PIXEL_FORMAT_RGB888 = 200)");
  }
  if (!n.mode) {
    throw ScanError("no resolution (xnMapOutputMode)");
  }
  if (n.mode_changed) {
    throw ScanError("the resolution changes during the recording");
  }
  const int w = static_cast<int>((*n.mode)[0]);
  const int h = static_cast<int>((*n.mode)[1]);
  if (w <= 0 || h <= 0 || w > 4096 || h > 4096) {
    throw ScanError("impossible resolution " + std::to_string(w) + "x" + std::to_string(h));
  }
  auto fov = n.general.find("xnFOV");
  double hfov = 0.0;
  double vfov = 0.0;
  if (fov == n.general.end() || fov->second.size() != 16) {
    throw ScanError("no field of view (xnFOV), so no intrinsics");
  }
  std::memcpy(&hfov, fov->second.data(), 8);
  std::memcpy(&vfov, fov->second.data() + 8, 8);
  if (!(hfov > 0.0 && hfov < 3.0 && vfov > 0.0 && vfov < 3.0)) {
    throw ScanError("impossible field of view (" + std::to_string(hfov) + ", " +
                    std::to_string(vfov) + " rad)");
  }
  t.camera = kinect_v1_colour_camera(w, h);
  t.camera.intrinsics = Intrinsics{w / (2.0 * std::tan(hfov / 2.0)),
                                   h / (2.0 * std::tan(vfov / 2.0)), w / 2.0, h / 2.0};
  if (auto it = n.general.find("boothPrincipalPoint");
      it != n.general.end() && it->second.size() == 16) {
    Intrinsics& k = t.camera.intrinsics;
    std::memcpy(&k.cx, it->second.data(), 8);
    std::memcpy(&k.cy, it->second.data() + 8, 8);
    if (!(k.cx >= 0.0 && k.cx <= w && k.cy >= 0.0 && k.cy <= h)) {
      throw ScanError("principal point (" + std::to_string(k.cx) + ", " + std::to_string(k.cy) +
                      ") outside the image");
    }
  }
  if (auto it = n.general.find("boothDepthToColour"); it != n.general.end()) {
    if (it->second.size() != 12 * sizeof(double)) {
      throw ScanError("boothDepthToColour holds " + std::to_string(it->second.size()) +
                      " bytes, not 12 doubles");
    }
    std::memcpy(t.camera.rotation.data(), it->second.data(), 9 * sizeof(double));
    std::memcpy(t.camera.translation.data(), it->second.data() + 9 * sizeof(double),
                3 * sizeof(double));
  }
  t.codec_name = codec_text(n.codec);
  if (n.codec == codec_id('N', 'O', 'N', 'E')) {
    t.codec = ColourCodec::kUncompressed;
  } else if (n.codec == codec_id('J', 'P', 'E', 'G')) {
    t.codec = ColourCodec::kJpeg;
  } else {
    throw ScanError("codec \"" + t.codec_name + "\" is not a colour codec (NONE, JPEG)");
  }
  t.frames = n.frames;
  if (n.stated_frames && *n.stated_frames != t.frames.size()) {
    throw ScanError("truncated or corrupt: the file says " + std::to_string(*n.stated_frames) +
                    " frames, it holds " + std::to_string(t.frames.size()));
  }
  return t;
}

}  // namespace

Recording scan(const std::filesystem::path& path) {
  const std::string name = path.string();
  auto fail = [&](const std::string& reason) -> DepthSourceError {
    return DepthSourceError(name + ": open: " + reason);
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw fail(std::filesystem::exists(path, ec) ? "not a regular file" : "no such file");
  }
  ScanResult r;
  try {
    r = walk(path, false);
  } catch (const ScanError& e) {
    throw fail(e.what());
  }
  const Node* depth = nullptr;
  std::uint32_t depth_id = 0;
  const Node* image = nullptr;
  std::uint32_t image_id = 0;
  std::string kinds;
  for (const auto& [id, n] : r.nodes) {
    if (n.name.empty() && n.type == 0) {
      continue;  // properties of a node never added
    }
    kinds += (kinds.empty() ? "" : ", ") + n.name;
    if (n.type == kNodeTypeDepth && depth == nullptr) {
      depth = &n;
      depth_id = id;
    }
    if (n.type == kNodeTypeImage && image == nullptr) {
      image = &n;
      image_id = id;
    }
  }
  if (depth == nullptr) {
    throw fail(
        "no depth stream in the recording (its streams: " + (kinds.empty() ? "none" : kinds) + ")");
  }
  const std::string node = "stream " + std::to_string(depth_id) + " (" + depth->name + ")";
  if (auto it = depth->ints.find("oniPixelFormat"); it != depth->ints.end() && it->second != 100) {
    throw fail(node + ": pixel format " + std::to_string(it->second) +
               ", not 1 mm depth (ONI_PIXEL_FORMAT_DEPTH_1_MM = 100)");
  }
  if (!depth->mode) {
    throw fail(node + ": no resolution (xnMapOutputMode)");
  }
  if (depth->mode_changed) {
    throw fail(node + ": the resolution changes during the recording");
  }
  Recording rec;
  rec.path = path;
  rec.version = r.version;
  rec.finalised = r.finalised;
  rec.end_offset = r.end_offset;
  rec.node_name = depth->name;
  rec.width = static_cast<int>((*depth->mode)[0]);
  rec.height = static_cast<int>((*depth->mode)[1]);
  rec.fps = static_cast<int>((*depth->mode)[2]);
  if (rec.width <= 0 || rec.height <= 0 || rec.width > 4096 || rec.height > 4096) {
    throw fail(node + ": impossible resolution " + std::to_string(rec.width) + "x" +
               std::to_string(rec.height));
  }
  if (auto it = depth->general.find("xnCropping");
      it != depth->general.end() && !it->second.empty() && it->second[0] != 0) {
    throw fail(node + ": cropped frames (xnCropping enabled) are not supported");
  }
  auto fov = depth->general.find("xnFOV");
  if (fov == depth->general.end() || fov->second.size() != 16) {
    throw fail(node + ": no field of view (xnFOV), so no intrinsics");
  }
  std::memcpy(&rec.hfov, fov->second.data(), 8);
  std::memcpy(&rec.vfov, fov->second.data() + 8, 8);
  if (!(rec.hfov > 0.0 && rec.hfov < 3.0 && rec.vfov > 0.0 && rec.vfov < 3.0)) {
    throw fail(node + ": impossible field of view (" + std::to_string(rec.hfov) + ", " +
               std::to_string(rec.vfov) + " rad)");
  }
  rec.cx = rec.width / 2.0;
  rec.cy = rec.height / 2.0;
  if (auto it = depth->general.find("boothPrincipalPoint");
      it != depth->general.end() && it->second.size() == 16) {
    std::memcpy(&rec.cx, it->second.data(), 8);
    std::memcpy(&rec.cy, it->second.data() + 8, 8);
    if (!(rec.cx >= 0.0 && rec.cx <= rec.width && rec.cy >= 0.0 && rec.cy <= rec.height)) {
      throw fail(node + ": principal point (" + std::to_string(rec.cx) + ", " +
                 std::to_string(rec.cy) + ") outside the image");
    }
  }
  if (auto it = depth->general.find("oniOriginalDevice"); it != depth->general.end()) {
    rec.device_name.assign(it->second.begin(), std::find(it->second.begin(), it->second.end(), 0));
  }
  if (auto it = depth->general.find("boothDeviceRegistration"); it != depth->general.end()) {
    rec.device_registration.assign(it->second.begin(), it->second.end());
  }
  rec.codec_name = codec_text(depth->codec);
  if (depth->codec == codec_id('N', 'O', 'N', 'E')) {
    rec.codec = Codec::kUncompressed;
  } else if (depth->codec == codec_id('1', '6', 'z', 'P')) {
    rec.codec = Codec::k16z;
  } else if (depth->codec == codec_id('1', '6', 'z', 'T')) {
    rec.codec = Codec::k16zT;
  } else {
    throw fail(node + ": codec \"" + rec.codec_name + "\" is not a depth codec (NONE, 16zP, 16zT)");
  }
  rec.frames = depth->frames;
  if (rec.frames.empty()) {
    throw fail(node + ": no frames");
  }
  if (depth->stated_frames && *depth->stated_frames != rec.frames.size()) {
    throw fail(node + ": truncated or corrupt: the file says " +
               std::to_string(*depth->stated_frames) + " frames, it holds " +
               std::to_string(rec.frames.size()));
  }
  if (image != nullptr) {
    try {
      rec.colour = colour_track(*image, image_id);
    } catch (const ScanError& e) {
      throw fail("colour stream " + std::to_string(image_id) + " (" + image->name +
                 "): " + e.what());
    }
  }
  return rec;
}

bool data_begun(const std::filesystem::path& path) noexcept {
  try {
    return walk(path, true).data_begun;
  } catch (...) {
    return false;
  }
}

namespace {

class OniSource final : public DepthSource {
 public:
  explicit OniSource(Recording rec) : rec_(std::move(rec)), in_(rec_.path, std::ios::binary) {
    if (!in_) {
      throw DepthSourceError(rec_.path.string() + ": open: cannot open the file");
    }
    info_.backend = "oni";
    info_.uri = rec_.path.string();
    info_.device_name = rec_.device_name;
    info_.width = rec_.width;
    info_.height = rec_.height;
    info_.fps = rec_.fps;
    info_.intrinsics.fx = rec_.width / (2.0 * std::tan(rec_.hfov / 2.0));
    info_.intrinsics.fy = rec_.height / (2.0 * std::tan(rec_.vfov / 2.0));
    info_.intrinsics.cx = rec_.cx;
    info_.intrinsics.cy = rec_.cy;
    info_.is_recording = true;
    info_.frame_count = static_cast<std::int64_t>(rec_.frames.size());
    if (rec_.colour) {
      info_.colour = rec_.colour->camera;
      // Half the colour stream's frame period: a colour frame further from a depth frame than
      // this belongs to another.
      half_period_us_ = 500000 / std::max(1, rec_.fps);
    }
  }

  [[nodiscard]] const DepthSourceInfo& info() const override { return info_; }

  FrameStatus next_frame(DepthFrame& frame, std::chrono::milliseconds /*timeout*/) override {
    if (next_ >= rec_.frames.size()) {
      return FrameStatus::kEnd;
    }
    const std::size_t i = next_;
    next_ = rec_.frames.size();  // a throw below leaves the source at its end
    const FrameRecord& fr = rec_.frames[i];
    const std::string where = rec_.path.string() + ": frame " + std::to_string(i) + " (byte " +
                              std::to_string(fr.payload_offset) + "): ";
    payload_.resize(fr.payload_size);
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(fr.payload_offset));
    in_.read(reinterpret_cast<char*>(payload_.data()),
             static_cast<std::streamsize>(payload_.size()));
    if (!in_) {
      throw DepthSourceError(where + "read: the file changed or cannot be read");
    }
    frame.width = rec_.width;
    frame.height = rec_.height;
    frame.depth_mm.resize(static_cast<std::size_t>(rec_.width) *
                          static_cast<std::size_t>(rec_.height));
    try {
      decode_depth(rec_.codec, payload_, frame.depth_mm);
    } catch (const std::runtime_error& e) {
      throw DepthSourceError(where + "decode: corrupt " + rec_.codec_name + " data: " + e.what());
    }
    frame.intrinsics = info_.intrinsics;
    frame.timestamp_us = static_cast<std::int64_t>(fr.timestamp_us);
    frame.index = static_cast<std::int64_t>(i);
    pair_colour(frame);
    next_ = i + 1;
    return FrameStatus::kFrame;
  }

 private:
  // The colour frame nearest in time to `frame` (colour frames in increasing time, so a cursor
  // that only moves forward finds it), decoded into frame.colour; its status says what came.
  void pair_colour(DepthFrame& frame) {
    frame.colour.width = 0;
    frame.colour_problem.clear();
    if (!rec_.colour) {
      frame.colour_status = ColourStatus::kNoStream;
      return;
    }
    const std::vector<FrameRecord>& colour = rec_.colour->frames;
    const auto t = static_cast<std::int64_t>(frame.timestamp_us);
    auto distance = [&](std::size_t j) {
      return std::abs(static_cast<std::int64_t>(colour[j].timestamp_us) - t);
    };
    while (colour_next_ + 1 < colour.size() &&
           distance(colour_next_ + 1) <= distance(colour_next_)) {
      ++colour_next_;
    }
    if (colour.empty() || distance(colour_next_) > half_period_us_) {
      frame.colour_status = ColourStatus::kMissing;
      return;
    }
    const FrameRecord& cr = colour[colour_next_];
    const ColourCamera& cam = rec_.colour->camera;
    frame.colour.rgb.resize(static_cast<std::size_t>(cam.width) *
                            static_cast<std::size_t>(cam.height) * 3);
    try {
      payload_.resize(cr.payload_size);
      in_.clear();
      in_.seekg(static_cast<std::streamoff>(cr.payload_offset));
      in_.read(reinterpret_cast<char*>(payload_.data()),
               static_cast<std::streamsize>(payload_.size()));
      if (!in_) {
        throw std::runtime_error("cannot read it (the file changed?)");
      }
      decode_colour(rec_.colour->codec, payload_, cam.width, cam.height, frame.colour.rgb);
    } catch (const std::runtime_error& e) {
      frame.colour_status = ColourStatus::kCorrupt;
      frame.colour_problem = "colour frame " + std::to_string(colour_next_) + " (byte " +
                             std::to_string(cr.payload_offset) + "): " + e.what();
      return;
    }
    frame.colour.width = cam.width;
    frame.colour.height = cam.height;
    frame.colour.timestamp_us = static_cast<std::int64_t>(cr.timestamp_us);
    frame.colour.index = static_cast<std::int64_t>(colour_next_);
    frame.colour_status = ColourStatus::kPaired;
  }

  Recording rec_;
  std::ifstream in_;
  DepthSourceInfo info_;
  std::size_t next_ = 0;
  std::vector<std::uint8_t> payload_;
  std::size_t colour_next_ = 0;  // the colour frame the last depth frame was nearest to
  std::int64_t half_period_us_ = 0;
};

}  // namespace

std::unique_ptr<DepthSource> open_source(const DepthSourceOptions& options) {
  if (options.uri.empty()) {
    throw DepthSourceError("oni: open: no recording given (uri is empty)");
  }
  Recording rec = scan(options.uri);
  if (static_cast<std::int64_t>(rec.frames.size()) < options.min_frames) {
    throw DepthSourceError(options.uri +
                           ": open: too few frames: " + std::to_string(rec.frames.size()) +
                           ", fewer than the " + std::to_string(options.min_frames) + " required");
  }
  return std::make_unique<OniSource>(std::move(rec));
}

}  // namespace booth::device::oni

// SPDX-License-Identifier: Apache-2.0
#pragma once
// The .oni format's constants shared by the booth's reader (oni_reader.cpp, which describes the
// layout) and writer (oni_writer.cpp). Private to device/.

#include <cstddef>
#include <cstdint>

namespace booth::device::oni::format {

inline constexpr std::uint32_t kRecordMagic = 0x0052494E;  // "NIR\0"
inline constexpr std::size_t kFileHeaderSize = 24;

enum RecordType : std::uint32_t {
  kNodeAdded_1_0_0_4 = 0x02,
  kIntProperty = 0x03,
  kRealProperty = 0x04,
  kStringProperty = 0x05,
  kGeneralProperty = 0x06,
  kNodeRemoved = 0x07,
  kNodeDataBegin = 0x08,
  kNodeStateReady = 0x09,
  kNewData = 0x0A,
  kEnd = 0x0B,
  kNodeAdded_1_0_0_5 = 0x0C,
  kNodeAdded = 0x0D,
  kSeekTable = 0x0E,
};

// The node types of NODE_ADDED records (OpenNI's XnProductionNodeType) the booth reads.
inline constexpr std::uint32_t kNodeTypeDepth = 2;
inline constexpr std::uint32_t kNodeTypeImage = 3;

// A codec's four characters as the little-endian u32 the node-added record holds ("16zT").
constexpr std::uint32_t codec_id(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(a)) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b)) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(c)) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(d)) << 24;
}

}  // namespace booth::device::oni::format

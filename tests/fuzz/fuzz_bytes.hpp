// SPDX-License-Identifier: Apache-2.0
#pragma once
// The fuzz targets' reader of their input as a stream of small values: past the end every read is
// 0, so any input, even an empty one, describes a case.

#include <cstddef>
#include <cstdint>

namespace booth::fuzz {

class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  // An integer in [lo, hi] (hi - lo < 256).
  unsigned range(unsigned lo, unsigned hi) { return lo + u8() % (hi - lo + 1); }
  bool bit() { return (u8() & 1u) != 0; }
  // A value in [lo, hi] on a 256-step grid (so that equal values, and thus degenerate cases,
  // come up often).
  float grid(float lo, float hi) { return lo + (hi - lo) * static_cast<float>(u8()) / 255.0f; }
  [[nodiscard]] bool done() const { return pos_ >= size_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace booth::fuzz

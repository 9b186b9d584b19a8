// SPDX-License-Identifier: Apache-2.0
#pragma once
// Shared by the mesh formats' readers and writers (core/src/mesh/mesh_io/*.cpp) and their dispatch
// (core/src/mesh/mesh_io.cpp): the failure every parser throws, the text helpers and the validation
// of vertices and faces that every format applies alike. Internal to booth_core.

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"

namespace booth::core::mesh_format {

// The reason of a read or write failure; read_mesh and write_mesh prefix "<path>: <operation>: ".
class Failure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <class... Args>
inline std::string cat(const Args&... args) {
  std::ostringstream s;
  (s << ... << args);
  return s.str();
}

template <class... Args>
[[noreturn]] void fail(const Args&... args) {
  throw Failure(cat(args...));
}

constexpr std::size_t kMaxVertices = std::numeric_limits<std::uint32_t>::max();

// ---------------------------------------------------------------------------------------------
// Text helpers

// Iterates over the lines of text from `offset`, without their "\n" or "\r\n".
class Lines {
 public:
  explicit Lines(std::string_view text, std::size_t offset = 0) : text_(text), pos_(offset) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) {
      return false;
    }
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) {
      end = text_.size();
    }
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') {
      line.remove_suffix(1);
    }
    pos_ = end + 1;
    ++number_;
    for (const char c : line) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 && u != '\t' && u != '\v' && u != '\f' && u != '\r') {
        fail("line ", number_, ": byte 0x", std::hex, std::setw(2), std::setfill('0'),
             static_cast<unsigned>(u), " is not text: a garbage or binary file?");
      }
    }
    return true;
  }
  [[nodiscard]] std::size_t number() const { return number_; }
  [[nodiscard]] std::size_t offset() const { return std::min(pos_, text_.size()); }
  [[nodiscard]] std::size_t remaining() const { return text_.size() - offset(); }

 private:
  std::string_view text_;
  std::size_t pos_;
  std::size_t number_ = 0;
};

inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == '\r';
}

inline void split(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) {
      ++i;
    }
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) {
      ++i;
    }
    if (i > start) {
      tokens.push_back(line.substr(start, i - start));
    }
  }
}

inline std::string_view strip_comment(std::string_view line) {
  const std::size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

inline bool drop_plus(std::string_view& s) {
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    return s.empty() || s.front() != '-';
  }
  return true;
}

inline bool parse_int(std::string_view s, std::int64_t& value) {
  if (!drop_plus(s)) {
    return false;
  }
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

// "nan" and "inf" parse (and are rejected later as non-finite, naming the vertex); a value beyond
// the double range (ec == result_out_of_range) does not.
inline bool parse_real(std::string_view s, double& value) {
  if (!drop_plus(s)) {
    return false;
  }
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

// ---------------------------------------------------------------------------------------------
// Shared validation

constexpr std::array<char, 3> kAxis = {'x', 'y', 'z'};

// `at` yields the location prefix ("line 7: " or ""); it is called only to build a message.
template <class At>
inline Vec3f checked_vertex(const std::array<double, 3>& xyz, std::size_t index, const At& at) {
  Vec3f p;
  for (int k = 0; k < 3; ++k) {
    const double v = xyz[static_cast<std::size_t>(k)];
    if (!std::isfinite(v)) {
      fail(at(), "vertex ", index, " has a non-finite coordinate (",
           kAxis[static_cast<std::size_t>(k)], " = ", v, ")");
    }
    // From FLT_MAX plus half an ulp up, a double rounds to infinity as a float. FLT_MAX itself
    // is written as 3.4028235e38, a little above FLT_MAX as a double, and must read back.
    if (std::abs(v) >= 0x1.ffffffp127) {
      fail(at(), "vertex ", index, " has ", kAxis[static_cast<std::size_t>(k)], " = ", v,
           ", beyond the float range");
    }
    p[k] = static_cast<float>(v);
  }
  return p;
}

// Appends the fan (v0, vi, vi+1) of a polygon whose indices are already checked.
inline void add_fan(TriMesh& mesh, const std::vector<std::int64_t>& poly) {
  const auto v0 = static_cast<std::uint32_t>(poly[0]);
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
    mesh.faces.push_back(
        {v0, static_cast<std::uint32_t>(poly[k]), static_cast<std::uint32_t>(poly[k + 1])});
  }
}

template <class At>
inline void check_polygon(const std::vector<std::int64_t>& poly, std::size_t face,
                          std::size_t vertices, const At& at) {
  if (poly.size() < 3) {
    fail(at(), "face ", face, " has ", poly.size(), poly.size() == 1 ? " vertex" : " vertices",
         "; a face needs at least 3");
  }
  for (const std::int64_t v : poly) {
    if (v < 0 || static_cast<std::uint64_t>(v) >= vertices) {
      fail(at(), "face ", face, " references vertex ", v, ", but the file has ", vertices,
           " vertices");
    }
  }
}

inline std::size_t reserve_hint(std::uint64_t count, std::size_t bytes_left) {
  return static_cast<std::size_t>(std::min<std::uint64_t>(count, bytes_left));
}

inline void append_float(std::string& out, float v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), r.ptr);
}

inline void append_uint(std::string& out, std::uint64_t v) {
  std::array<char, 24> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), r.ptr);
}

// The readers: the file's bytes to a mesh, or Failure with the reason (the location in it first).
// read_ply also fills `columns` (when not null) with the vertex properties `names`, in order.
// With `optional`, a missing property leaves `columns` empty instead of failing.
[[nodiscard]] TriMesh read_ply(std::string_view bytes, std::span<const std::string> names = {},
                               std::vector<std::vector<double>>* columns = nullptr,
                               bool optional = false);
// The names of the scalar properties of a PLY's vertex element, in file order (Failure for a
// header read_ply would refuse).
[[nodiscard]] std::vector<std::string> ply_vertex_scalars(std::string_view bytes);
using ObjTexture = TextureMapping;  // mesh_io.hpp
// With `texture`, also the texture mapping (Failure for a vt reference out of range, a vt line
// without two numbers, or faces that use more than one material).
[[nodiscard]] TriMesh read_obj(std::string_view text, ObjTexture* texture = nullptr);
[[nodiscard]] TriMesh read_off(std::string_view text);

// The writers: a mesh check_writable accepted, as the file's bytes.
[[nodiscard]] std::string ply_binary(const TriMesh& mesh,
                                     std::span<const VertexColumn> columns = {});
[[nodiscard]] std::string ply_ascii(const TriMesh& mesh,
                                    std::span<const VertexColumn> columns = {});
[[nodiscard]] std::string obj_text(const TriMesh& mesh);

}  // namespace booth::core::mesh_format

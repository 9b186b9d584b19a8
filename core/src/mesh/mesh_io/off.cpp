// SPDX-License-Identifier: Apache-2.0
// OFF read (written: not supported).

#include "formats.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iomanip>
#include <limits>
#include <new>
#include <optional>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

namespace booth::core::mesh_format {
namespace {

// ---------------------------------------------------------------------------------------------
// OFF

// Next line with content, comments stripped; false at the end of the file.
bool next_tokens(Lines& lines, std::vector<std::string_view>& tok) {
  std::string_view line;
  while (lines.next(line)) {
    split(strip_comment(line), tok);
    if (!tok.empty()) {
      return true;
    }
  }
  return false;
}

// The keyword is [ST][C][N][4][n]OFF; the 4D and n-dimensional variants are not meshes for us.
void check_off_keyword(std::string_view key) {
  if (!key.ends_with("OFF")) {
    fail("not an OFF file: the first line must be 'OFF', found '", key, "'");
  }
  std::string_view prefix = key.substr(0, key.size() - 3);
  for (const std::string_view part : {"ST", "C", "N"}) {
    if (prefix.starts_with(part)) {
      prefix.remove_prefix(part.size());
    }
  }
  if (prefix == "4" || prefix == "n" || prefix == "4n") {
    fail("'", key, "' (4D or nD) is not supported");
  }
  if (!prefix.empty()) {
    fail("not an OFF file: unknown keyword '", key, "'");
  }
}

}  // namespace

TriMesh read_off(std::string_view text) {
  Lines lines(text);
  std::vector<std::string_view> tok;
  if (!next_tokens(lines, tok)) {
    fail("empty file");
  }
  check_off_keyword(tok[0]);
  if (tok.size() > 1 && tok[1] == "BINARY") {
    fail("binary OFF is not supported");
  }
  tok.erase(tok.begin());
  if (tok.empty() && !next_tokens(lines, tok)) {
    fail("truncated: no vertex and face counts");
  }
  std::int64_t nv = 0, nf = 0, ne = 0;
  if (tok.size() < 2 || tok.size() > 3 || !parse_int(tok[0], nv) || !parse_int(tok[1], nf) ||
      (tok.size() == 3 && !parse_int(tok[2], ne)) || nv < 0 || nf < 0) {
    fail("line ", lines.number(), ": expected '<vertices> <faces> [<edges>]'");
  }
  if (static_cast<std::uint64_t>(nv) > kMaxVertices) {
    fail("the header declares ", nv, " vertices, beyond 32-bit indices");
  }
  if (nf == 0) {
    fail("no faces (the header declares ", nv, " vertices and 0 faces)");
  }
  const auto vertex_count = static_cast<std::size_t>(nv);
  TriMesh mesh;
  mesh.positions.reserve(reserve_hint(static_cast<std::uint64_t>(nv), lines.remaining()));
  mesh.faces.reserve(reserve_hint(static_cast<std::uint64_t>(nf), lines.remaining()));
  for (std::size_t i = 0; i < vertex_count; ++i) {
    if (!next_tokens(lines, tok)) {
      fail("truncated: the header declares ", nv, " vertices, but the file ends after ", i);
    }
    if (tok.size() < 3) {
      fail("line ", lines.number(), ": vertex ", i, " has ", tok.size(), " values, needs 3");
    }
    std::array<double, 3> xyz{};
    for (std::size_t k = 0; k < 3; ++k) {
      if (!parse_real(tok[k], xyz[k])) {
        fail("line ", lines.number(), ": vertex ", i, ": '", tok[k], "' is not a number");
      }
    }
    mesh.positions.push_back(
        checked_vertex(xyz, i, [&lines] { return cat("line ", lines.number(), ": "); }));
  }
  std::vector<std::int64_t> poly;
  for (std::size_t f = 0; f < static_cast<std::size_t>(nf); ++f) {
    if (!next_tokens(lines, tok)) {
      fail("truncated: the header declares ", nf, " faces, but the file ends after ", f);
    }
    const auto at = [&lines] { return cat("line ", lines.number(), ": "); };
    std::int64_t n = 0;
    if (!parse_int(tok[0], n)) {
      fail(at(), "face ", f, ": '", tok[0], "' is not a vertex count");
    }
    if (n < 0 || static_cast<std::uint64_t>(n) > tok.size() - 1) {
      fail(at(), "face ", f, " declares ", n, " vertices, but the line lists ", tok.size() - 1);
    }
    poly.clear();
    for (std::size_t k = 1; k <= static_cast<std::size_t>(n); ++k) {
      std::int64_t idx = 0;
      if (!parse_int(tok[k], idx)) {
        fail(at(), "face ", f, ": '", tok[k], "' is not a vertex index");
      }
      poly.push_back(idx);
    }
    // Values after the indices are the face's colour.
    check_polygon(poly, f, vertex_count, at);
    add_fan(mesh, poly);
  }
  if (next_tokens(lines, tok)) {
    fail("line ", lines.number(), ": data after the last of the ", nf,
         " faces the header declares");
  }
  return mesh;
}
}  // namespace booth::core::mesh_format

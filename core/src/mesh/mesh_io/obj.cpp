// SPDX-License-Identifier: Apache-2.0
// Wavefront OBJ read (v and f lines; polygons as fans) and written.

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
// OBJ

}  // namespace

TriMesh read_obj(std::string_view text) {
  TriMesh mesh;
  Lines lines(text);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<std::int64_t> poly;
  // Faces may name vertices defined further down; those are checked once all are known.
  struct Forward {
    std::size_t line, face;
    std::int64_t index;
  };
  std::vector<Forward> forward;
  std::size_t face = 0;
  while (lines.next(line)) {
    split(strip_comment(line), tok);
    if (tok.empty()) {
      continue;
    }
    if (tok[0] == "v") {
      const std::size_t index = mesh.positions.size();
      if (tok.size() < 4) {
        fail("line ", lines.number(), ": vertex ", index, " has ", tok.size() - 1,
             " coordinates, needs 3");
      }
      if (index == kMaxVertices) {
        fail("line ", lines.number(), ": more vertices than 32-bit indices");
      }
      std::array<double, 3> xyz{};
      for (std::size_t k = 0; k < 3; ++k) {
        if (!parse_real(tok[k + 1], xyz[k])) {
          fail("line ", lines.number(), ": vertex ", index, ": '", tok[k + 1], "' is not a number");
        }
      }
      mesh.positions.push_back(
          checked_vertex(xyz, index, [&lines] { return cat("line ", lines.number(), ": "); }));
    } else if (tok[0] == "f") {
      poly.clear();
      const std::size_t defined = mesh.positions.size();
      for (std::size_t k = 1; k < tok.size(); ++k) {
        const std::string_view ref = tok[k].substr(0, tok[k].find('/'));
        std::int64_t idx = 0;
        if (!parse_int(ref, idx)) {
          fail("line ", lines.number(), ": face ", face, ": '", tok[k],
               "' is not a vertex reference");
        }
        if (idx == 0) {
          fail("line ", lines.number(), ": face ", face,
               " references vertex 0, but OBJ indices start at 1");
        }
        if (idx < 0) {
          if (idx < -static_cast<std::int64_t>(defined)) {
            fail("line ", lines.number(), ": face ", face, " references vertex ", idx,
                 ", but only ", defined, " vertices precede it");
          }
          poly.push_back(static_cast<std::int64_t>(defined) + idx);
        } else {
          if (static_cast<std::uint64_t>(idx) > kMaxVertices) {
            fail("line ", lines.number(), ": face ", face, " references vertex ", idx,
                 ", beyond 32-bit indices");
          }
          if (static_cast<std::uint64_t>(idx) > defined) {
            forward.push_back({lines.number(), face, idx});
          }
          poly.push_back(idx - 1);
        }
      }
      if (poly.size() < 3) {
        fail("line ", lines.number(), ": face ", face, " has ", poly.size(),
             poly.size() == 1 ? " vertex" : " vertices", "; a face needs at least 3");
      }
      add_fan(mesh, poly);
      ++face;
    }
    // Everything else (vn, vt, g, o, s, usemtl, mtllib, l, p, ...) carries nothing the booth uses.
  }
  for (const Forward& f : forward) {
    if (static_cast<std::uint64_t>(f.index) > mesh.positions.size()) {
      fail("line ", f.line, ": face ", f.face, " references vertex ", f.index,
           ", but the file has ", mesh.positions.size(), " vertices");
    }
  }
  if (mesh.faces.empty()) {
    fail("no faces (the file has ", mesh.positions.size(), " vertices)");
  }
  return mesh;
}

std::string obj_text(const TriMesh& mesh) {
  std::string out = "# written by booth\n";
  out.reserve(out.size() + mesh.positions.size() * 32 + mesh.faces.size() * 24);
  for (const Vec3f& v : mesh.positions) {
    out += 'v';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_float(out, v[k]);
    }
    out += '\n';
  }
  for (const Face& f : mesh.faces) {
    out += 'f';
    for (const std::uint32_t v : f) {
      out += ' ';
      append_uint(out, std::uint64_t{v} + 1);
    }
    out += '\n';
  }
  return out;
}
}  // namespace booth::core::mesh_format

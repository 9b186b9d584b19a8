// SPDX-License-Identifier: Apache-2.0
// Wavefront OBJ read (v and f lines, polygons as fans; on request vt, mtllib and usemtl) and
// written.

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

namespace {

// The texture coordinate reference of a face corner "v/vt[/vn]": the vt index as written (0: none).
std::int64_t vt_reference(std::string_view corner) {
  const std::size_t slash = corner.find('/');
  if (slash == std::string_view::npos) return 0;
  const std::string_view rest = corner.substr(slash + 1);
  const std::string_view ref = rest.substr(0, rest.find('/'));
  std::int64_t idx = 0;
  if (ref.empty() || !parse_int(ref, idx)) return 0;
  return idx;
}

// What read_obj gathers of the texture mapping: the vt lines, each corner's vt reference (0-based,
// resolved at the end since they may come later; -1: none), the materials named.
struct TextureRefs {
  std::vector<Vec2f> uv;
  std::vector<std::int64_t> corners;  // three per triangle
  std::vector<std::size_t> corner_lines;
  bool complete = true;
  std::string mtllib;
  std::string material;
};

void read_vt(const std::vector<std::string_view>& tok, std::size_t line, TextureRefs& t) {
  double u = 0.0, v = 0.0;
  if (tok.size() < 3 || !parse_real(tok[1], u) || !parse_real(tok[2], v) || !std::isfinite(u) ||
      !std::isfinite(v)) {
    fail("line ", line, ": a texture coordinate (vt) needs two finite numbers");
  }
  t.uv.emplace_back(static_cast<float>(u), static_cast<float>(v));
}

void read_material_line(const std::vector<std::string_view>& tok, std::size_t line,
                        TextureRefs& t) {
  if (tok.size() < 2) fail("line ", line, ": ", tok[0], " names nothing");
  const std::string name(tok[1]);
  std::string& slot = tok[0] == "mtllib" ? t.mtllib : t.material;
  if (!slot.empty() && slot != name) {
    fail("line ", line, ": a second ", tok[0] == "mtllib" ? "material library" : "material", " '",
         name, "' after '", slot, "': the booth reads one textured material a mesh");
  }
  slot = name;
}

// A face's corners' vt references, fanned as add_fan fans the polygon.
void add_corner_fan(const std::vector<std::string_view>& tok, std::size_t line, TextureRefs& t) {
  std::vector<std::int64_t> refs;
  const auto defined = static_cast<std::int64_t>(t.uv.size());
  for (std::size_t k = 1; k < tok.size(); ++k) {
    std::int64_t r = vt_reference(tok[k]);
    if (r == 0) {
      t.complete = false;
      return;
    }
    if (r < 0) {
      if (r < -defined) {
        fail("line ", line, ": texture coordinate ", r, ", but only ", defined, " precede it");
      }
      r += defined + 1;
    }
    refs.push_back(r - 1);
  }
  for (std::size_t k = 1; k + 1 < refs.size(); ++k) {
    t.corners.insert(t.corners.end(), {refs[0], refs[k], refs[k + 1]});
    t.corner_lines.insert(t.corner_lines.end(), 3, line);
  }
}

void resolve_texture(const TextureRefs& t, ObjTexture& out) {
  out.mtllib = t.mtllib;
  out.material = t.material;
  out.corner_uv.clear();
  if (!t.complete || t.corners.empty()) return;
  out.corner_uv.resize(t.corners.size() / 3);
  for (std::size_t c = 0; c < t.corners.size(); ++c) {
    const std::int64_t r = t.corners[c];
    if (r >= static_cast<std::int64_t>(t.uv.size())) {
      fail("line ", t.corner_lines[c], ": texture coordinate ", r + 1, ", but the file has ",
           t.uv.size());
    }
    out.corner_uv[c / 3][c % 3] = t.uv[static_cast<std::size_t>(r)];
  }
}

}  // namespace

TriMesh read_obj(std::string_view text, ObjTexture* texture) {
  TriMesh mesh;
  TextureRefs refs;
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
      if (texture != nullptr) add_corner_fan(tok, lines.number(), refs);
      ++face;
    } else if (texture != nullptr && tok[0] == "vt") {
      read_vt(tok, lines.number(), refs);
    } else if (texture != nullptr && (tok[0] == "mtllib" || tok[0] == "usemtl")) {
      read_material_line(tok, lines.number(), refs);
    }
    // Everything else (vn, g, o, s, l, p, ...) carries nothing the booth uses.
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
  if (texture != nullptr) resolve_texture(refs, *texture);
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

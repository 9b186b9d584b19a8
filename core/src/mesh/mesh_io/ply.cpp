// SPDX-License-Identifier: Apache-2.0
// PLY (ASCII and binary, either byte order) read and written: the header, its elements and
// properties, the two body layouts.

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
// PLY

enum class Scalar : std::uint8_t {
  kInt8,
  kUInt8,
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kFloat32,
  kFloat64
};

std::optional<Scalar> scalar_from_name(std::string_view n) {
  if (n == "char" || n == "int8") {
    return Scalar::kInt8;
  }
  if (n == "uchar" || n == "uint8") {
    return Scalar::kUInt8;
  }
  if (n == "short" || n == "int16") {
    return Scalar::kInt16;
  }
  if (n == "ushort" || n == "uint16") {
    return Scalar::kUInt16;
  }
  if (n == "int" || n == "int32") {
    return Scalar::kInt32;
  }
  if (n == "uint" || n == "uint32") {
    return Scalar::kUInt32;
  }
  if (n == "float" || n == "float32") {
    return Scalar::kFloat32;
  }
  if (n == "double" || n == "float64") {
    return Scalar::kFloat64;
  }
  return std::nullopt;
}

std::size_t scalar_size(Scalar t) {
  switch (t) {
    case Scalar::kInt8:
    case Scalar::kUInt8:
      return 1;
    case Scalar::kInt16:
    case Scalar::kUInt16:
      return 2;
    case Scalar::kInt32:
    case Scalar::kUInt32:
    case Scalar::kFloat32:
      return 4;
    case Scalar::kFloat64:
      return 8;
  }
  return 8;
}

bool is_integer(Scalar t) {
  return t != Scalar::kFloat32 && t != Scalar::kFloat64;
}

struct PlyProperty {
  std::string name;
  Scalar type = Scalar::kFloat32;
  bool list = false;
  Scalar count_type = Scalar::kUInt8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> props;
};

enum class PlyEncoding { kAscii, kBinaryLittle, kBinaryBig };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  std::size_t body = 0;       // byte offset of the first byte after "end_header\n"
  std::size_t body_line = 0;  // number of the header's last line
};

// "vertices", "faces", "'edge' elements": for the truncation messages.
std::string plural(const PlyElement& e) {
  if (e.name == "vertex") {
    return "vertices";
  }
  if (e.name == "face") {
    return "faces";
  }
  return cat("'", e.name, "' elements");
}

// An element with instances but no properties holds no data: its instances take no bytes, so a
// binary body could declare trillions of them and the reader would loop over nothing. Refused.
void check_elements_hold_data(const PlyHeader& h) {
  for (const PlyElement& e : h.elements) {
    if (e.count > 0 && e.props.empty()) {
      fail("the header declares ", e.count, " ", plural(e),
           " but no properties for them: an element without properties holds no data");
    }
  }
}

PlyHeader parse_ply_header(std::string_view text) {
  if (!(text.starts_with("ply\n") || text.starts_with("ply\r\n"))) {
    fail("not a PLY file: it does not start with a 'ply' line");
  }
  PlyHeader h;
  Lines lines(text);
  std::string_view line;
  std::vector<std::string_view> tok;
  lines.next(line);
  bool have_format = false;
  while (true) {
    if (!lines.next(line)) {
      fail("truncated: the header has no 'end_header' line");
    }
    split(line, tok);
    if (tok.empty()) {
      continue;
    }
    const std::size_t n = lines.number();
    const std::string_view key = tok[0];
    if (key == "end_header") {
      break;
    }
    if (key == "comment" || key == "obj_info") {
      continue;
    }
    if (key == "format") {
      if (tok.size() != 3) {
        fail("header line ", n, ": expected 'format <encoding> <version>'");
      }
      if (tok[1] == "ascii") {
        h.encoding = PlyEncoding::kAscii;
      } else if (tok[1] == "binary_little_endian") {
        h.encoding = PlyEncoding::kBinaryLittle;
      } else if (tok[1] == "binary_big_endian") {
        h.encoding = PlyEncoding::kBinaryBig;
      } else {
        fail("header line ", n, ": unknown format '", tok[1], "'");
      }
      have_format = true;
    } else if (key == "element") {
      std::int64_t count = 0;
      if (tok.size() != 3 || !parse_int(tok[2], count) || count < 0) {
        fail("header line ", n, ": expected 'element <name> <count>', got '", line, "'");
      }
      for (const PlyElement& e : h.elements) {
        if (e.name == tok[1]) {
          fail("header line ", n, ": element '", tok[1], "' declared twice");
        }
      }
      h.elements.push_back({std::string(tok[1]), static_cast<std::uint64_t>(count), {}});
    } else if (key == "property") {
      if (h.elements.empty()) {
        fail("header line ", n, ": property before any element");
      }
      PlyProperty p;
      if (tok.size() == 5 && tok[1] == "list") {
        const auto count_type = scalar_from_name(tok[2]);
        const auto item_type = scalar_from_name(tok[3]);
        if (!count_type || !item_type) {
          fail("header line ", n, ": unknown type in '", line, "'");
        }
        if (!is_integer(*count_type)) {
          fail("header line ", n, ": a list count must be an integer");
        }
        p = {std::string(tok[4]), *item_type, true, *count_type};
      } else if (tok.size() == 3) {
        const auto type = scalar_from_name(tok[1]);
        if (!type) {
          fail("header line ", n, ": unknown type '", tok[1], "'");
        }
        p = {std::string(tok[2]), *type, false, Scalar::kUInt8};
      } else {
        fail("header line ", n,
             ": expected 'property <type> <name>' or "
             "'property list <count type> <item type> <name>', got '",
             line, "'");
      }
      h.elements.back().props.push_back(std::move(p));
    } else {
      fail("header line ", n, ": unknown keyword '", key, "'");
    }
  }
  if (!have_format) {
    fail("the header has no 'format' line");
  }
  check_elements_hold_data(h);
  h.body = lines.offset();
  h.body_line = lines.number();
  return h;
}

// Where the vertex coordinates and the face indices sit in the header's elements.
struct PlyLayout {
  std::size_t vertex = SIZE_MAX, face = SIZE_MAX;
  std::array<std::size_t, 3> xyz{SIZE_MAX, SIZE_MAX, SIZE_MAX};
  std::size_t indices = SIZE_MAX;
};

PlyLayout ply_layout(const PlyHeader& h) {
  PlyLayout lay;
  for (std::size_t e = 0; e < h.elements.size(); ++e) {
    if (h.elements[e].name == "vertex") {
      lay.vertex = e;
    }
    if (h.elements[e].name == "face") {
      lay.face = e;
    }
  }
  if (lay.face == SIZE_MAX || h.elements[lay.face].count == 0) {
    std::string names;
    for (const PlyElement& e : h.elements) {
      names += cat(names.empty() ? "" : ", ", e.name, " ", e.count);
    }
    fail("no faces (the header declares: ", names.empty() ? "no elements" : names, ")");
  }
  if (lay.vertex == SIZE_MAX) {
    fail("the header declares faces but no 'vertex' element");
  }
  const PlyElement& v = h.elements[lay.vertex];
  if (v.count > kMaxVertices) {
    fail("the header declares ", v.count, " vertices, beyond 32-bit indices");
  }
  for (std::size_t p = 0; p < v.props.size(); ++p) {
    for (std::size_t k = 0; k < 3; ++k) {
      if (v.props[p].name == std::string_view(&kAxis[k], 1)) {
        if (v.props[p].list) {
          fail("the vertex property '", kAxis[k], "' is a list");
        }
        lay.xyz[k] = p;
      }
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    if (lay.xyz[k] == SIZE_MAX) {
      fail("the vertex element has no '", kAxis[k], "' property");
    }
  }
  const PlyElement& f = h.elements[lay.face];
  for (std::size_t p = 0; p < f.props.size(); ++p) {
    const PlyProperty& prop = f.props[p];
    if (prop.list && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
      if (!is_integer(prop.type)) {
        fail("the face list '", prop.name, "' has a non-integer type");
      }
      lay.indices = p;
    }
  }
  if (lay.indices == SIZE_MAX) {
    fail("the face element has no 'vertex_indices' list property");
  }
  return lay;
}

template <class T>
T load(const unsigned char* p, bool swap) {
  std::array<unsigned char, sizeof(T)> b{};
  std::memcpy(b.data(), p, sizeof(T));
  if (swap) {
    std::reverse(b.begin(), b.end());
  }
  T value;
  std::memcpy(&value, b.data(), sizeof(T));
  return value;
}

// A binary PLY body, element instance by instance, every read bounds-checked.
class BinaryBody {
 public:
  BinaryBody(std::string_view bytes, bool swap)
      : p_(reinterpret_cast<const unsigned char*>(bytes.data())),
        end_(p_ + bytes.size()),
        swap_(swap) {}

  [[nodiscard]] std::size_t bytes_left() const { return static_cast<std::size_t>(end_ - p_); }
  [[nodiscard]] std::string at() const { return {}; }

  void begin(const PlyElement& e, std::uint64_t i) {
    element_ = &e;
    index_ = i;
    if (p_ == end_) {
      fail("truncated: the header declares ", e.count, " ", plural(e), ", but the file ends after ",
           i);
    }
  }
  void end() {}
  void expect(std::int64_t n, Scalar t) {
    if (static_cast<std::uint64_t>(n) > bytes_left() / scalar_size(t)) {
      truncated();
    }
  }
  std::int64_t integer(Scalar t) {
    need(scalar_size(t));
    const unsigned char* q = p_;
    p_ += scalar_size(t);
    switch (t) {
      case Scalar::kInt8:
        return load<std::int8_t>(q, swap_);
      case Scalar::kUInt8:
        return load<std::uint8_t>(q, swap_);
      case Scalar::kInt16:
        return load<std::int16_t>(q, swap_);
      case Scalar::kUInt16:
        return load<std::uint16_t>(q, swap_);
      case Scalar::kInt32:
        return load<std::int32_t>(q, swap_);
      case Scalar::kUInt32:
        return load<std::uint32_t>(q, swap_);
      case Scalar::kFloat32:
      case Scalar::kFloat64:
        break;
    }
    return 0;  // unreachable: the header check allows integer types only here
  }
  double real(Scalar t) {
    if (is_integer(t)) {
      return static_cast<double>(integer(t));
    }
    need(scalar_size(t));
    const unsigned char* q = p_;
    p_ += scalar_size(t);
    return t == Scalar::kFloat32 ? static_cast<double>(load<float>(q, swap_))
                                 : load<double>(q, swap_);
  }
  void finish() const {
    if (p_ != end_) {
      fail(bytes_left(), " bytes of data after the last element the header declares");
    }
  }

 private:
  void need(std::size_t n) {
    if (bytes_left() < n) {
      truncated();
    }
  }
  [[noreturn]] void truncated() const {
    fail("truncated: the header declares ", element_->count, " ", plural(*element_),
         ", but the file ends inside ", element_->name, " ", index_);
  }

  const unsigned char* p_;
  const unsigned char* end_;
  bool swap_;
  const PlyElement* element_ = nullptr;
  std::uint64_t index_ = 0;
};

// An ASCII PLY body: one element instance per line.
class AsciiBody {
 public:
  AsciiBody(std::string_view text, std::size_t offset, std::size_t line) : lines_(text, offset) {
    line_base_ = line;
  }

  [[nodiscard]] std::size_t bytes_left() const { return lines_.remaining(); }
  [[nodiscard]] std::string at() const { return cat("line ", line(), ": "); }

  void begin(const PlyElement& e, std::uint64_t i) {
    element_ = &e;
    index_ = i;
    std::string_view text;
    do {
      if (!lines_.next(text)) {
        fail("truncated: the header declares ", e.count, " ", plural(e),
             ", but the file ends after ", i);
      }
      split(text, tok_);
    } while (tok_.empty());
    next_ = 0;
  }
  void end() const {
    if (next_ != tok_.size()) {
      fail(at(), element_->name, " ", index_, " has ", tok_.size(),
           " values, more than the header's ", element_->name, " properties take");
    }
  }
  void expect(std::int64_t n, Scalar) const {
    if (static_cast<std::uint64_t>(n) > tok_.size() - next_) {
      fail(at(), element_->name, " ", index_, " lists ", n, " values, but the line has only ",
           tok_.size() - next_, " left");
    }
  }
  std::int64_t integer(Scalar) {
    const std::string_view s = token();
    std::int64_t v = 0;
    if (!parse_int(s, v)) {
      fail(at(), element_->name, " ", index_, ": '", s, "' is not an integer");
    }
    return v;
  }
  double real(Scalar t) {
    if (is_integer(t)) {
      return static_cast<double>(integer(t));
    }
    const std::string_view s = token();
    double v = 0.0;
    if (!parse_real(s, v)) {
      fail(at(), element_->name, " ", index_, ": '", s, "' is not a number");
    }
    return v;
  }
  void finish() {
    std::string_view text;
    while (lines_.next(text)) {
      split(text, tok_);
      if (!tok_.empty()) {
        fail(at(), "data after the last element the header declares");
      }
    }
  }

 private:
  [[nodiscard]] std::size_t line() const { return line_base_ + lines_.number(); }
  std::string_view token() {
    if (next_ == tok_.size()) {
      fail(at(), element_->name, " ", index_, " has ", tok_.size(),
           " values, fewer than the header's ", element_->name, " properties take");
    }
    return tok_[next_++];
  }

  Lines lines_;
  std::size_t line_base_ = 0;
  std::vector<std::string_view> tok_;
  std::size_t next_ = 0;
  const PlyElement* element_ = nullptr;
  std::uint64_t index_ = 0;
};

// The vertex element's property index of each name asked for; fails naming the first missing one
// or one that is a list.
std::vector<std::size_t> column_properties(const PlyHeader& h, const PlyLayout& lay,
                                           std::span<const std::string> names) {
  const PlyElement& v = h.elements[lay.vertex];
  std::vector<std::size_t> found;
  for (const std::string& name : names) {
    const auto it = std::find_if(v.props.begin(), v.props.end(),
                                 [&name](const PlyProperty& p) { return p.name == name; });
    if (it == v.props.end()) {
      fail("the vertex element has no '", name, "' property");
    }
    if (it->list) {
      fail("the vertex property '", name, "' is a list");
    }
    found.push_back(static_cast<std::size_t>(it - v.props.begin()));
  }
  return found;
}

// One vertex property's value into the columns asked for (column_of[p]: its column, or SIZE_MAX).
void store_column(std::vector<std::vector<double>>* columns,
                  const std::vector<std::size_t>& column_of, std::size_t p, double value) {
  if (columns != nullptr && p < column_of.size() && column_of[p] != SIZE_MAX) {
    (*columns)[column_of[p]].push_back(value);
  }
}

// The vertex's x, y or z when property `p` is one of them.
void set_coordinate(const PlyLayout& lay, std::size_t p, double value, std::array<double, 3>& xyz) {
  for (std::size_t k = 0; k < 3; ++k) {
    if (lay.xyz[k] == p) xyz[k] = value;
  }
}

template <class Body>
TriMesh read_ply_body(Body& body, const PlyHeader& h, const PlyLayout& lay,
                      const std::vector<std::size_t>& column_of,
                      std::vector<std::vector<double>>* columns) {
  TriMesh mesh;
  const std::uint64_t vertex_count = h.elements[lay.vertex].count;
  mesh.positions.reserve(reserve_hint(vertex_count, body.bytes_left()));
  mesh.faces.reserve(reserve_hint(h.elements[lay.face].count, body.bytes_left()));
  std::vector<std::int64_t> poly;
  std::array<double, 3> xyz{};
  for (std::size_t e = 0; e < h.elements.size(); ++e) {
    const PlyElement& el = h.elements[e];
    const bool is_vertex = e == lay.vertex;
    const bool is_face = e == lay.face;
    for (std::uint64_t i = 0; i < el.count; ++i) {
      body.begin(el, i);
      for (std::size_t p = 0; p < el.props.size(); ++p) {
        const PlyProperty& prop = el.props[p];
        if (!prop.list) {
          const double value = body.real(prop.type);
          if (is_vertex) {
            set_coordinate(lay, p, value, xyz);
            store_column(columns, column_of, p, value);
          }
          continue;
        }
        const std::int64_t n = body.integer(prop.count_type);
        if (n < 0) {
          fail(body.at(), el.name, " ", i, ": negative list length ", n);
        }
        body.expect(n, prop.type);
        const bool indices = is_face && p == lay.indices;
        if (indices) {
          poly.clear();
        }
        for (std::int64_t k = 0; k < n; ++k) {
          if (indices) {
            poly.push_back(body.integer(prop.type));  // an integer type, as ply_layout checked
          } else {
            static_cast<void>(body.real(prop.type));
          }
        }
      }
      body.end();
      const auto at = [&body] { return body.at(); };
      if (is_vertex) {
        mesh.positions.push_back(checked_vertex(xyz, static_cast<std::size_t>(i), at));
      }
      if (is_face) {
        check_polygon(poly, static_cast<std::size_t>(i), static_cast<std::size_t>(vertex_count),
                      at);
        add_fan(mesh, poly);
      }
    }
  }
  body.finish();
  return mesh;
}

const char* column_type_name(VertexColumn::Type t) {
  switch (t) {
    case VertexColumn::Type::kUInt8:
      return "uchar";
    case VertexColumn::Type::kUInt16:
      return "ushort";
    case VertexColumn::Type::kFloat32:
      return "float";
  }
  return "float";
}

std::string ply_header(const TriMesh& mesh, bool binary, std::span<const VertexColumn> columns) {
  std::string extra;
  for (const VertexColumn& c : columns) {
    extra += cat("property ", column_type_name(c.type), " ", c.name, "\n");
  }
  return cat("ply\nformat ", binary ? "binary_little_endian" : "ascii",
             " 1.0\ncomment written by booth\nelement vertex ", mesh.positions.size(),
             "\nproperty float x\nproperty float y\nproperty float z\n", extra, "element face ",
             mesh.faces.size(), "\nproperty list uchar int vertex_indices\nend_header\n");
}

std::size_t column_bytes(std::span<const VertexColumn> columns) {
  std::size_t n = 0;
  for (const VertexColumn& c : columns) {
    n += c.type == VertexColumn::Type::kUInt8 ? 1 : c.type == VertexColumn::Type::kUInt16 ? 2 : 4;
  }
  return n;
}

template <class T>
unsigned char* store_le(unsigned char* p, T value) {
  std::array<unsigned char, sizeof(T)> b{};
  std::memcpy(b.data(), &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) {
    std::reverse(b.begin(), b.end());
  }
  std::memcpy(p, b.data(), sizeof(T));
  return p + sizeof(T);
}

}  // namespace

// Whether the vertex element has every one of `names` as a scalar property.
static bool has_columns(const PlyHeader& h, const PlyLayout& lay,
                        std::span<const std::string> names) {
  const PlyElement& v = h.elements[lay.vertex];
  return std::all_of(names.begin(), names.end(), [&v](const std::string& name) {
    return std::any_of(v.props.begin(), v.props.end(),
                       [&name](const PlyProperty& p) { return p.name == name && !p.list; });
  });
}

std::vector<std::string> ply_vertex_scalars(std::string_view bytes) {
  const PlyHeader h = parse_ply_header(bytes);
  const PlyLayout lay = ply_layout(h);
  std::vector<std::string> names;
  for (const PlyProperty& p : h.elements[lay.vertex].props) {
    if (!p.list) names.push_back(p.name);
  }
  return names;
}

TriMesh read_ply(std::string_view bytes, std::span<const std::string> names,
                 std::vector<std::vector<double>>* columns, bool optional) {
  const PlyHeader h = parse_ply_header(bytes);
  const PlyLayout lay = ply_layout(h);
  std::vector<std::size_t> column_of;
  if (columns != nullptr && optional && !has_columns(h, lay, names)) {
    columns->clear();
    columns = nullptr;
  }
  if (columns != nullptr) {
    const std::vector<std::size_t> props = column_properties(h, lay, names);
    column_of.assign(h.elements[lay.vertex].props.size(), SIZE_MAX);
    for (std::size_t c = 0; c < props.size(); ++c) {
      if (column_of[props[c]] != SIZE_MAX) {
        fail("the vertex property '", names[c], "' is asked for twice");
      }
      column_of[props[c]] = c;
    }
    columns->assign(names.size(), {});
  }
  if (h.encoding == PlyEncoding::kAscii) {
    AsciiBody body(bytes, h.body, h.body_line);  // lines numbered on from the header's
    return read_ply_body(body, h, lay, column_of, columns);
  }
  const bool little = h.encoding == PlyEncoding::kBinaryLittle;
  BinaryBody body(bytes.substr(h.body), little != (std::endian::native == std::endian::little));
  return read_ply_body(body, h, lay, column_of, columns);
}

std::string ply_binary(const TriMesh& mesh, std::span<const VertexColumn> columns) {
  std::string out = ply_header(mesh, true, columns);
  const std::size_t header = out.size();
  out.resize(header + mesh.positions.size() * (12 + column_bytes(columns)) +
             mesh.faces.size() * 13);
  auto* p = reinterpret_cast<unsigned char*>(out.data() + header);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      p = store_le(p, mesh.positions[i][k]);
    }
    for (const VertexColumn& c : columns) {
      const double value = c.values[i];
      switch (c.type) {
        case VertexColumn::Type::kUInt8:
          *p++ = static_cast<std::uint8_t>(std::lround(value));
          break;
        case VertexColumn::Type::kUInt16:
          p = store_le(p, static_cast<std::uint16_t>(std::lround(value)));
          break;
        case VertexColumn::Type::kFloat32:
          p = store_le(p, static_cast<float>(value));
          break;
      }
    }
  }
  for (const Face& f : mesh.faces) {
    *p++ = 3;
    for (const std::uint32_t v : f) {
      p = store_le(p, static_cast<std::int32_t>(v));
    }
  }
  return out;
}

std::string ply_ascii(const TriMesh& mesh, std::span<const VertexColumn> columns) {
  std::string out = ply_header(mesh, false, columns);
  out.reserve(out.size() + mesh.positions.size() * (30 + 10 * columns.size()) +
              mesh.faces.size() * 24);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k > 0) {
        out += ' ';
      }
      append_float(out, mesh.positions[i][k]);
    }
    for (const VertexColumn& c : columns) {
      out += ' ';
      if (c.type == VertexColumn::Type::kFloat32) {
        append_float(out, static_cast<float>(c.values[i]));
      } else {
        append_uint(out, static_cast<std::uint64_t>(std::lround(c.values[i])));
      }
    }
    out += '\n';
  }
  for (const Face& f : mesh.faces) {
    out += '3';
    for (const std::uint32_t v : f) {
      out += ' ';
      append_uint(out, v);
    }
    out += '\n';
  }
  return out;
}
}  // namespace booth::core::mesh_format

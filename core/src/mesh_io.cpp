// SPDX-License-Identifier: Apache-2.0
// Why the booth parses mesh files itself instead of reading them through OpenMesh's IO.
//
// An experiment with Debian 12's OpenMesh 9.0 (IO::read_mesh into PolyMesh_ArrayKernelT and into
// TriMesh_ArrayKernelT, OFF and OBJ input) showed that it returns true for files it has changed:
//  * a face that would make an edge non-manifold (a third face on an edge), or that runs the same
//    way as its neighbour over a shared edge, is a "complex edge" to add_face and is re-added on
//    fresh copies of its vertices: a 5-vertex file with three faces on one edge comes back with 8
//    vertices, the defect gone and vertex i of the file no longer positions[i];
//  * a face that repeats a vertex or references one out of range is dropped, and a truncated file
//    or a NaN vertex line ends in a mesh with fewer faces;
// each with only a line in OpenMesh's log. Validating the raw file first and then reading it again
// with OpenMesh would parse every file twice and still need a reader of our own for exactly the
// files the cleaner exists to repair. So the small validating parsers below are the readers: they
// keep every face in file order with the file's vertex numbering, and everything they cannot
// represent is a MeshIoError. OpenMesh stays in the tests, as a cross-check on well-formed files.
//
// The text readers are line-based (one vertex or face per line, as writers emit them) and reject
// data after the last element the header declares: a header that disagrees with its body is
// reported where it happens, instead of shifting every later value into the wrong place.
//
// Writing is by hand too: the two layouts written are fixed, one buffered write of the 5 MB head
// takes milliseconds, and going through an OpenMesh mesh would run add_face again and split the
// non-manifold input that the cleaner has not repaired yet.

#include "booth/core/mesh_io.hpp"

#include "booth/core/file_io.hpp"
#include "unique_fd.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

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

namespace booth::core {
namespace {

namespace fs = std::filesystem;

// The reason of a read or write failure; read_mesh and write_mesh prefix "<path>: <operation>: ".
class Failure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <class... Args>
std::string cat(const Args&... args) {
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
// Files and descriptors

using detail::UniqueFd;

std::string read_file(const fs::path& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found) {
    fail("no such file");
  }
  if (ec) {
    fail("cannot stat: ", ec.message());
  }
  if (fs::is_directory(st)) {
    fail("is a directory, not a mesh file");
  }
  if (!fs::is_regular_file(st)) {
    fail("not a regular file");
  }
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd.valid()) {
    fail("cannot open: ", std::strerror(errno));
  }
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) {
    fail("cannot stat: ", std::strerror(errno));
  }
  std::string bytes(static_cast<std::size_t>(info.st_size), '\0');
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0) {
      fail("cannot read: ", std::strerror(errno));
    }
    if (n == 0) {
      break;  // the file shrank while we read it: parse what is there
    }
    done += static_cast<std::size_t>(n);
  }
  bytes.resize(done);
  return bytes;
}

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

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == '\r';
}

void split(std::string_view line, std::vector<std::string_view>& tokens) {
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

std::string_view strip_comment(std::string_view line) {
  const std::size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

bool drop_plus(std::string_view& s) {
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    return s.empty() || s.front() != '-';
  }
  return true;
}

bool parse_int(std::string_view s, std::int64_t& value) {
  if (!drop_plus(s)) {
    return false;
  }
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

// "nan" and "inf" parse (and are rejected later as non-finite, naming the vertex); a value beyond
// the double range (ec == result_out_of_range) does not.
bool parse_real(std::string_view s, double& value) {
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
Vec3f checked_vertex(const std::array<double, 3>& xyz, std::size_t index, const At& at) {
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
void add_fan(TriMesh& mesh, const std::vector<std::int64_t>& poly) {
  const auto v0 = static_cast<std::uint32_t>(poly[0]);
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
    mesh.faces.push_back(
        {v0, static_cast<std::uint32_t>(poly[k]), static_cast<std::uint32_t>(poly[k + 1])});
  }
}

template <class At>
void check_polygon(const std::vector<std::int64_t>& poly, std::size_t face, std::size_t vertices,
                   const At& at) {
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

std::size_t reserve_hint(std::uint64_t count, std::size_t bytes_left) {
  return static_cast<std::size_t>(std::min<std::uint64_t>(count, bytes_left));
}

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

template <class Body>
TriMesh read_ply_body(Body& body, const PlyHeader& h, const PlyLayout& lay) {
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
            for (std::size_t k = 0; k < 3; ++k) {
              if (lay.xyz[k] == p) {
                xyz[k] = value;
              }
            }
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

TriMesh read_ply(std::string_view bytes) {
  const PlyHeader h = parse_ply_header(bytes);
  const PlyLayout lay = ply_layout(h);
  if (h.encoding == PlyEncoding::kAscii) {
    AsciiBody body(bytes, h.body, h.body_line);  // lines numbered on from the header's
    return read_ply_body(body, h, lay);
  }
  const bool little = h.encoding == PlyEncoding::kBinaryLittle;
  BinaryBody body(bytes.substr(h.body), little != (std::endian::native == std::endian::little));
  return read_ply_body(body, h, lay);
}

// ---------------------------------------------------------------------------------------------
// OBJ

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

// ---------------------------------------------------------------------------------------------
// Writers

void check_writable(const TriMesh& mesh) {
  if (mesh.positions.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    fail(mesh.positions.size(), " vertices do not fit PLY's int indices");
  }
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(mesh.positions[v][k])) {
        fail("vertex ", v, " has a non-finite coordinate (", kAxis[static_cast<std::size_t>(k)],
             " = ", mesh.positions[v][k], "), which read_mesh would reject");
      }
    }
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (const std::uint32_t v : mesh.faces[f]) {
      if (v >= mesh.positions.size()) {
        fail("face ", f, " references vertex ", v, ", but the mesh has ", mesh.positions.size(),
             " vertices");
      }
    }
  }
}

// Shortest text that reads back as exactly the same float.
void append_float(std::string& out, float v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), r.ptr);
}

void append_uint(std::string& out, std::uint64_t v) {
  std::array<char, 24> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), r.ptr);
}

std::string ply_header(const TriMesh& mesh, bool binary) {
  return cat("ply\nformat ", binary ? "binary_little_endian" : "ascii",
             " 1.0\ncomment written by booth\nelement vertex ", mesh.positions.size(),
             "\nproperty float x\nproperty float y\nproperty float z\nelement face ",
             mesh.faces.size(), "\nproperty list uchar int vertex_indices\nend_header\n");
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

std::string ply_binary(const TriMesh& mesh) {
  std::string out = ply_header(mesh, true);
  const std::size_t header = out.size();
  out.resize(header + mesh.positions.size() * 12 + mesh.faces.size() * 13);
  auto* p = reinterpret_cast<unsigned char*>(out.data() + header);
  for (const Vec3f& v : mesh.positions) {
    for (int k = 0; k < 3; ++k) {
      p = store_le(p, v[k]);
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

std::string ply_ascii(const TriMesh& mesh) {
  std::string out = ply_header(mesh, false);
  out.reserve(out.size() + mesh.positions.size() * 30 + mesh.faces.size() * 24);
  for (const Vec3f& v : mesh.positions) {
    for (int k = 0; k < 3; ++k) {
      if (k > 0) {
        out += ' ';
      }
      append_float(out, v[k]);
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

std::optional<MeshFormat> format_of(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".ply") {
    return MeshFormat::kPly;
  }
  if (ext == ".obj") {
    return MeshFormat::kObj;
  }
  if (ext == ".off") {
    return MeshFormat::kOff;
  }
  return std::nullopt;
}

std::string unknown_extension(const fs::path& path) {
  const std::string ext = path.extension().string();
  return ext.empty() ? std::string("no file extension (accepted: .ply, .obj, .off)")
                     : cat("unknown extension '", ext, "' (accepted: .ply, .obj, .off)");
}

}  // namespace

MeshFormat format_from_path(const std::filesystem::path& path) {
  const auto format = format_of(path);
  if (!format) {
    throw MeshIoError(cat(path.string(), ": format: ", unknown_extension(path)));
  }
  return *format;
}

TriMesh read_mesh(const std::filesystem::path& path) {
  try {
    const auto format = format_of(path);
    if (!format) {
      fail(unknown_extension(path));
    }
    const std::string bytes = read_file(path);
    if (bytes.empty()) {
      fail("empty file");
    }
    switch (*format) {
      case MeshFormat::kPly:
        return read_ply(bytes);
      case MeshFormat::kObj:
        return read_obj(bytes);
      case MeshFormat::kOff:
        return read_off(bytes);
    }
    fail("unreachable format");
  } catch (const Failure& e) {
    throw MeshIoError(cat(path.string(), ": read: ", e.what()));
  } catch (const std::bad_alloc&) {
    throw MeshIoError(cat(path.string(), ": read: out of memory"));
  } catch (const std::length_error&) {
    throw MeshIoError(cat(path.string(), ": read: out of memory"));
  }
}

void write_mesh(const std::filesystem::path& path, const TriMesh& mesh, WriteOptions options) {
  try {
    const auto format = format_of(path);
    if (!format) {
      fail(unknown_extension(path));
    }
    if (*format == MeshFormat::kOff) {
      fail("writing OFF is not supported (write .ply or .obj)");
    }
    check_writable(mesh);
    const std::string bytes = *format == MeshFormat::kObj ? obj_text(mesh)
                              : options.binary            ? ply_binary(mesh)
                                                          : ply_ascii(mesh);
    write_file_atomically(path, bytes);
  } catch (const FileError& e) {
    throw MeshIoError(e.what(), e.error_number());  // already "<path>: write: <reason>"
  } catch (const Failure& e) {
    throw MeshIoError(cat(path.string(), ": write: ", e.what()));
  } catch (const std::bad_alloc&) {
    throw MeshIoError(cat(path.string(), ": write: out of memory"));
  }
}

}  // namespace booth::core

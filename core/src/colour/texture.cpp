// SPDX-License-Identifier: Apache-2.0
// Textured OBJ meshes: the material library's diffuse map found and decoded (PNG through libpng's
// simplified API, JPEG through core's TurboJPEG decoder, jpeg.hpp: neither needs setjmp/longjmp).

#include "booth/core/texture.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "booth/core/jpeg.hpp"
#include "booth/core/mesh_io.hpp"

namespace booth::core {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxSide = 16384;
constexpr std::uintmax_t kMaxImageBytes = std::uintmax_t{256} << 20;

[[noreturn]] void fail(const fs::path& path, const std::string& why) {
  throw MeshIoError(path.string() + ": read: " + why);
}

std::string read_bytes(const fs::path& path, std::uintmax_t limit) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found) fail(path, "no such file");
  if (ec) fail(path, ec.message());
  if (!fs::is_regular_file(st)) fail(path, "not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) fail(path, ec.message());
  if (size > limit) fail(path, std::to_string(size) + " bytes, over " + std::to_string(limit));
  std::ifstream in(path, std::ios::binary);
  std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (!in && !in.eof()) fail(path, "cannot read");
  return bytes;
}

void check_size(const fs::path& path, long width, long height) {
  if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide) {
    fail(path, "an image of " + std::to_string(width) + "x" + std::to_string(height) +
                   " pixels (at most " + std::to_string(kMaxSide) + " a side)");
  }
}

Texture decode_png(const fs::path& path, const std::string& bytes) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_memory(&image, bytes.data(), bytes.size()) == 0) {
    fail(path, std::string("not a PNG image: ") + image.message);
  }
  check_size(path, image.width, image.height);
  image.format = PNG_FORMAT_RGB;
  Texture t;
  t.width = static_cast<int>(image.width);
  t.height = static_cast<int>(image.height);
  t.rgb.resize(PNG_IMAGE_SIZE(image));
  if (png_image_finish_read(&image, nullptr, t.rgb.data(), 0, nullptr) == 0) {
    const std::string why = image.message;
    png_image_free(&image);
    fail(path, "corrupt PNG data: " + why);
  }
  return t;
}

Texture decode_jpeg_texture(const fs::path& path, const std::string& bytes) {
  const std::span<const std::uint8_t> in(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                         bytes.size());
  try {
    const JpegSize size = jpeg_size(in);
    check_size(path, size.width, size.height);
    Texture t;
    t.width = size.width;
    t.height = size.height;
    t.rgb.resize(static_cast<std::size_t>(size.width) * static_cast<std::size_t>(size.height) * 3);
    decode_jpeg(in, t.width, t.height, t.rgb);
    return t;
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const MeshIoError*>(&e) != nullptr) throw;
    fail(path, e.what());
  }
}

// The diffuse map of `material` in the material library `mtl` (its last word: map_Kd's options
// come before the file), relative to the library's folder; nullopt when the material has none.
std::optional<fs::path> diffuse_map(const fs::path& mtl, const std::string& material) {
  std::istringstream lines(read_bytes(mtl, std::uintmax_t{16} << 20));
  std::string line;
  std::string current;
  bool found = false;
  std::optional<fs::path> map;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "newmtl") {
      words >> current;
      found = found || current == material || material.empty();
    } else if (key == "map_Kd" && (current == material || (material.empty() && !map))) {
      std::string word, last;
      while (words >> word) last = word;
      if (last.empty()) throw MeshIoError(mtl.string() + ": read: map_Kd names no image");
      map = mtl.parent_path() / last;
    }
  }
  if (!found) {
    throw MeshIoError(mtl.string() + ": read: no material '" + material + "'");
  }
  return map;
}

}  // namespace

Rgb8 Texture::sample(const Vec2f& uv) const {
  const auto wrap = [](double x, int n) {
    const double f = x - std::floor(x / n) * n;
    return std::min(static_cast<int>(f), n - 1);
  };
  const double x = static_cast<double>(uv.x()) * width - 0.5;
  const double y = (1.0 - static_cast<double>(uv.y())) * height - 0.5;
  const double x0 = std::floor(x), y0 = std::floor(y);
  const double fx = x - x0, fy = y - y0;
  const int xa = wrap(x0, width), xb = wrap(x0 + 1.0, width);
  const int ya = wrap(y0, height), yb = wrap(y0 + 1.0, height);
  const auto at = [this](int px, int py, int c) {
    return static_cast<double>(
        rgb[3 * (static_cast<std::size_t>(py) * static_cast<std::size_t>(width) +
                 static_cast<std::size_t>(px)) +
            static_cast<std::size_t>(c)]);
  };
  std::array<std::uint8_t, 3> out{};
  for (int c = 0; c < 3; ++c) {
    const double top = at(xa, ya, c) * (1.0 - fx) + at(xb, ya, c) * fx;
    const double bottom = at(xa, yb, c) * (1.0 - fx) + at(xb, yb, c) * fx;
    out[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(
        std::clamp(std::lround(top * (1.0 - fy) + bottom * fy), 0L, 255L));
  }
  return {out[0], out[1], out[2]};
}

Texture read_texture(const fs::path& path) {
  const std::string bytes = read_bytes(path, kMaxImageBytes);
  static constexpr unsigned char kPng[] = {0x89, 'P', 'N', 'G'};
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), kPng, 4) == 0) return decode_png(path, bytes);
  if (bytes.size() >= 3 && static_cast<unsigned char>(bytes[0]) == 0xFF &&
      static_cast<unsigned char>(bytes[1]) == 0xD8) {
    return decode_jpeg_texture(path, bytes);
  }
  fail(path, "not a PNG or JPEG image");
}

std::optional<TexturedMesh> read_textured_mesh(const fs::path& path) {
  TextureMapping mapping;
  TexturedMesh out;
  out.mesh = read_mesh_texture_mapping(path, mapping);
  if (mapping.corner_uv.empty() || mapping.mtllib.empty()) return std::nullopt;
  const std::optional<fs::path> image =
      diffuse_map(path.parent_path() / mapping.mtllib, mapping.material);
  if (!image) return std::nullopt;
  out.corner_uv = std::move(mapping.corner_uv);
  out.texture = read_texture(*image);
  out.image = *image;
  return out;
}

void write_textured_obj(const fs::path& path, const TexturedMesh& textured) {
  const TriMesh& mesh = textured.mesh;
  if (textured.corner_uv.size() != mesh.faces.size()) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(textured.corner_uv.size()) +
                                " texture mappings for " + std::to_string(mesh.faces.size()) +
                                " faces");
  }
  const std::string image = fs::absolute(textured.image).string();
  if (image.find_first_of(" \t\r\n") != std::string::npos) {
    throw std::invalid_argument(path.string() + ": the texture's path '" + image +
                                "' has white space, which a material library cannot hold");
  }
  fs::path mtl = path;
  mtl.replace_extension(".mtl");
  std::ostringstream obj;
  obj.precision(9);
  obj << "# written by booth\nmtllib " << mtl.filename().string() << "\nusemtl booth\n";
  for (const Vec3f& p : mesh.positions)
    obj << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  for (const auto& corners : textured.corner_uv) {
    for (const Vec2f& uv : corners) obj << "vt " << uv.x() << ' ' << uv.y() << '\n';
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    obj << 'f';
    for (std::size_t k = 0; k < 3; ++k) obj << ' ' << mesh.faces[f][k] + 1 << '/' << 3 * f + k + 1;
    obj << '\n';
  }
  const auto write = [](const fs::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw MeshIoError(p.string() + ": write: cannot write the file");
  };
  write(mtl, "# written by booth\nnewmtl booth\nmap_Kd " + image + "\n");
  write(path, obj.str());
}

VertexColours vertex_colours(const TexturedMesh& textured) {
  const std::size_t n = textured.mesh.positions.size();
  std::vector<std::array<double, 3>> sum(n, {0.0, 0.0, 0.0});
  std::vector<int> count(n, 0);
  for (std::size_t f = 0; f < textured.mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = textured.mesh.faces[f][static_cast<std::size_t>(k)];
      const Rgb8 c = textured.texture.sample(textured.corner_uv[f][static_cast<std::size_t>(k)]);
      sum[v][0] += c.r;
      sum[v][1] += c.g;
      sum[v][2] += c.b;
      ++count[v];
    }
  }
  const Rgb8 unused = textured.texture.sample(Vec2f(0.0f, 0.0f));
  VertexColours out(n, unused);
  for (std::size_t v = 0; v < n; ++v) {
    if (count[v] == 0) continue;
    const auto mean = [&](int c) {
      return static_cast<std::uint8_t>(std::lround(sum[v][static_cast<std::size_t>(c)] / count[v]));
    };
    out[v] = {mean(0), mean(1), mean(2)};
  }
  return out;
}

}  // namespace booth::core

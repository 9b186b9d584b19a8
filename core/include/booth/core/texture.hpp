// SPDX-License-Identifier: Apache-2.0
#pragma once
// Textured meshes (issue 17): a Wavefront OBJ whose faces give texture coordinates (vt) and whose
// material's diffuse map (map_Kd in its .mtl) is a PNG or JPEG image, as scanning and modelling
// tools export them, read so that the virtual Kinect's colour camera can see the texture.

#include <array>
#include <filesystem>
#include <optional>
#include <vector>

#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"

namespace booth::core {

// A colour image: width * height RGB888 pixels, rows from the top.
struct Texture {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;

  [[nodiscard]] bool empty() const { return width == 0; }
  // The colour at texture coordinate uv (OBJ's convention: u to the right, v up from the image's
  // bottom row; outside [0, 1] the texture repeats), bilinear between the four nearest pixels.
  // Precondition: !empty().
  [[nodiscard]] Rgb8 sample(const Vec2f& uv) const;
};

// A PNG (libpng) or JPEG (libjpeg-turbo) image as RGB (grey and alpha dropped to RGB). Throws
// MeshIoError "<path>: read: <reason>" for a missing file, another format, a corrupt image, or one
// over 16384 pixels a side.
[[nodiscard]] Texture read_texture(const std::filesystem::path& path);

struct TexturedMesh {
  TriMesh mesh;
  std::vector<std::array<Vec2f, 3>> corner_uv;  // one per corner of each face of mesh
  Texture texture;
  std::filesystem::path image;  // where the texture came from
};

// An OBJ whose every face has texture coordinates and whose material (usemtl, in the mtllib
// beside it) has a diffuse map: the mesh, its mapping and the image (paths relative to the .mtl's
// folder). nullopt for a mesh without a texture (not an OBJ, no vt on some face, no mtllib, or
// its material has no map_Kd). Throws MeshIoError naming the file for an OBJ read_mesh refuses, a
// material library or image that is missing or unreadable, or a material not in the library.
[[nodiscard]] std::optional<TexturedMesh> read_textured_mesh(const std::filesystem::path& path);

// Writes `textured` as an OBJ at `path` (v, vt per corner, f v/vt) with its material library
// beside it (path with .mtl: one material whose map_Kd is the absolute path of textured.image),
// so that read_textured_mesh reads it back. Throws std::invalid_argument for a mapping that is not
// one per face or an image path with white space (MTL cannot hold it), MeshIoError on a failed
// write.
void write_textured_obj(const std::filesystem::path& path, const TexturedMesh& textured);

// Each vertex's colour: the mean of the texture at its corners (the vertices no face uses take the
// texture's colour at (0, 0)). Precondition: corner_uv has one entry per face, !texture.empty().
[[nodiscard]] VertexColours vertex_colours(const TexturedMesh& textured);

}  // namespace booth::core

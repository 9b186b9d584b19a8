// SPDX-License-Identifier: Apache-2.0
#include "booth/core/attributes.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include "booth/core/mesh_io.hpp"

namespace booth::core {

AttributedMesh read_attributed_mesh(const std::filesystem::path& path) {
  const std::vector<std::vector<std::string>> groups = {skin_property_names(),
                                                        colour_property_names()};
  std::vector<std::vector<std::vector<double>>> columns;
  AttributedMesh out;
  out.mesh = read_mesh_column_groups(path, groups, columns);
  const std::size_t n = out.mesh.vertex_count();
  if (!columns[0].empty()) out.skin = skin_from_columns(columns[0], n, path.string());
  if (!columns[1].empty()) out.colours = colours_from_columns(columns[1], n);
  return out;
}

KeptAttributes write_mesh_keeping_attributes(const std::filesystem::path& path, const TriMesh& mesh,
                                             const AttributedMesh& source, bool binary) {
  KeptAttributes kept;
  std::vector<VertexColumn> columns;
  const bool ply = format_from_path(path) == MeshFormat::kPly;
  if (ply && !mesh.empty() && !source.skin.empty()) {
    columns = skin_columns(transfer_skin(source.mesh, source.skin, mesh));
    kept.skin = true;
  }
  if (ply && !mesh.empty() && !source.colours.empty()) {
    std::vector<VertexColumn> c =
        colour_columns(transfer_colours(source.mesh, source.colours, mesh));
    columns.insert(columns.end(), c.begin(), c.end());
    kept.colours = true;
  }
  WriteOptions options;
  options.binary = binary;
  options.columns = columns;
  write_mesh(path, mesh, options);
  return kept;
}

void write_attributed_mesh(const std::filesystem::path& path, const AttributedMesh& mesh,
                           bool binary) {
  const std::size_t n = mesh.mesh.vertex_count();
  if ((!mesh.skin.empty() && mesh.skin.size() != n) ||
      (!mesh.colours.empty() && mesh.colours.size() != n)) {
    throw std::invalid_argument(path.string() + ": write: not one skin and colour per vertex");
  }
  std::vector<VertexColumn> columns;
  if (format_from_path(path) == MeshFormat::kPly) {
    if (!mesh.skin.empty()) columns = skin_columns(mesh.skin);
    if (!mesh.colours.empty()) {
      std::vector<VertexColumn> c = colour_columns(mesh.colours);
      columns.insert(columns.end(), c.begin(), c.end());
    }
  }
  WriteOptions options;
  options.binary = binary;
  options.columns = columns;
  write_mesh(path, mesh.mesh, options);
}

}  // namespace booth::core

// SPDX-License-Identifier: Apache-2.0
#include "booth/core/attributes.hpp"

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

}  // namespace booth::core

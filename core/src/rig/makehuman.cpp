// SPDX-License-Identifier: Apache-2.0
// A rigged body from MakeHuman's assets (makehuman.hpp): read, morph, place the joints, weigh.

#include "booth/core/makehuman.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>
#include <utility>

#include "booth/core/mesh_io.hpp"

namespace booth::core {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Ranges = std::vector<std::pair<std::uint32_t, std::uint32_t>>;  // inclusive

constexpr std::array<const char*, 3> kEthnic = {"african", "asian", "caucasian"};

[[noreturn]] void fail(const fs::path& file, const std::string& why) {
  throw MakeHumanError(file.string() + ": " + why);
}

Json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open");
  try {
    return Json::parse(in);
  } catch (const Json::exception& e) {
    fail(path, std::string("not JSON: ") + e.what());
  }
}

// basemesh_vertex_groups.json: {group: [[first, last], ...]}.
std::map<std::string, Ranges> read_groups(const fs::path& path, std::size_t vertex_count) {
  const Json j = read_json(path);
  if (!j.is_object()) fail(path, "expected an object of groups");
  std::map<std::string, Ranges> groups;
  for (const auto& [name, ranges] : j.items()) {
    Ranges& out = groups[name];
    if (!ranges.is_array()) fail(path, "group '" + name + "' is not a list of ranges");
    for (const Json& r : ranges) {
      if (!r.is_array() || r.size() != 2 || !r[0].is_number_unsigned() ||
          !r[1].is_number_unsigned() || r[0].get<std::uint64_t>() > r[1].get<std::uint64_t>() ||
          r[1].get<std::uint64_t>() >= vertex_count) {
        fail(path, fmt::format("group '{}': {} is not a range [first, last] of the base mesh's {} "
                               "vertices",
                               name, r.dump(), vertex_count));
      }
      out.emplace_back(r[0].get<std::uint32_t>(), r[1].get<std::uint32_t>());
    }
  }
  return groups;
}

const Ranges& group(const std::map<std::string, Ranges>& groups, const std::string& name,
                    const fs::path& groups_file, const fs::path& asker) {
  const auto it = groups.find(name);
  if (it == groups.end()) {
    fail(asker, "group '" + name + "' is not in " + groups_file.string());
  }
  return it->second;
}

// One target file's lines "index dx dy dz", added with `weight`.
void apply_target(std::vector<Vec3d>& positions, const WeightedTarget& target) {
  std::ifstream in(target.file);
  if (!in) fail(target.file, "cannot open");
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string_view text = std::string_view(line).substr(0, line.find('#'));
    if (text.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    std::istringstream fields{std::string(text)};
    long long index = -1;
    double d[3];
    std::string rest;
    if (!(fields >> index >> d[0] >> d[1] >> d[2]) || (fields >> rest) || index < 0) {
      fail(target.file, fmt::format("line {}: expected 'vertex dx dy dz', got '{}'", number, line));
    }
    if (static_cast<std::size_t>(index) >= positions.size()) {
      fail(target.file, fmt::format("line {}: vertex {}, but the base mesh has {}: a target of "
                                    "another mesh",
                                    number, index, positions.size()));
    }
    if (!std::isfinite(d[0]) || !std::isfinite(d[1]) || !std::isfinite(d[2])) {
      fail(target.file, fmt::format("line {}: a non-finite offset", number));
    }
    positions[static_cast<std::size_t>(index)] += target.weight * Vec3d(d[0], d[1], d[2]);
  }
}

Vec3d mean_of(const std::vector<Vec3d>& positions, const std::vector<std::uint32_t>& indices) {
  Vec3d sum = Vec3d::Zero();
  for (const std::uint32_t v : indices) sum += positions[v];
  return sum / static_cast<double>(indices.size());
}

std::vector<std::uint32_t> range_indices(const Ranges& ranges) {
  std::vector<std::uint32_t> out;
  for (const auto& [first, last] : ranges) {
    for (std::uint32_t v = first; v <= last; ++v) out.push_back(v);
  }
  return out;
}

// A bone's head: the centre of its joint cube ("CUBE") or the mean of listed vertices ("MEAN").
Vec3d bone_head(const std::string& bone, const Json& head, const std::vector<Vec3d>& positions,
                const std::map<std::string, Ranges>& groups, const MakeHumanFiles& files) {
  const std::string strategy = head.value("strategy", "");
  if (strategy == "CUBE") {
    const std::vector<std::uint32_t> v =
        range_indices(group(groups, head.value("cube_name", ""), files.groups, files.rig));
    if (v.empty()) fail(files.rig, "bone '" + bone + "': its cube has no vertices");
    return mean_of(positions, v);
  }
  if (strategy == "MEAN") {
    std::vector<std::uint32_t> v;
    for (const Json& i : head.value("vertex_indices", Json::array())) {
      if (!i.is_number_unsigned() || i.get<std::uint64_t>() >= positions.size()) {
        fail(files.rig, "bone '" + bone + "': vertex " + i.dump() + " is not in the base mesh");
      }
      v.push_back(i.get<std::uint32_t>());
    }
    if (v.empty()) fail(files.rig, "bone '" + bone + "': MEAN of no vertices");
    return mean_of(positions, v);
  }
  fail(files.rig, "bone '" + bone + "': head strategy '" + strategy + "' (known: CUBE, MEAN)");
}

// The rig's bones as a skeleton, parents first (children of one parent in the file's order).
Skeleton read_skeleton(const MakeHumanFiles& files, const std::vector<Vec3d>& positions,
                       const std::map<std::string, Ranges>& groups) {
  const Json rig = read_json(files.rig);
  if (!rig.is_object() || rig.empty()) fail(files.rig, "expected an object of bones");
  std::map<std::string, std::string> parent_of;
  for (const auto& [name, bone] : rig.items()) {
    if (!bone.is_object() || !bone.contains("head") || !bone["head"].is_object()) {
      fail(files.rig, "bone '" + name + "' has no head");
    }
    const std::string parent = bone.value("parent", "");
    if (!parent.empty() && !rig.contains(parent)) {
      fail(files.rig, "bone '" + name + "' has parent '" + parent + "', which is not a bone");
    }
    parent_of[name] = parent;
  }
  Skeleton skeleton;
  std::map<std::string, int> index;
  // Breadth first from the roots: every parent before its children.
  std::vector<std::string> frontier = {""};
  while (!frontier.empty()) {
    std::vector<std::string> next;
    for (const std::string& parent : frontier) {
      for (const auto& [name, bone] : rig.items()) {
        if (parent_of[name] != parent) continue;
        Joint j;
        j.name = name;
        j.parent = parent.empty() ? -1 : index.at(parent);
        j.position = bone_head(name, bone["head"], positions, groups, files);
        index[name] = static_cast<int>(skeleton.joints.size());
        skeleton.joints.push_back(std::move(j));
        next.push_back(name);
      }
    }
    frontier = std::move(next);
  }
  if (skeleton.size() != rig.size()) {
    fail(files.rig, fmt::format("{} of its {} bones are not reached from a root: a cycle of "
                                "parents",
                                rig.size() - skeleton.size(), rig.size()));
  }
  check_skeleton(skeleton, files.rig.string());
  return skeleton;
}

// weights.json's {"weights": {bone: [[vertex, weight], ...]}} as influences per base-mesh vertex.
std::vector<std::vector<std::pair<std::uint16_t, double>>> read_influences(
    const MakeHumanFiles& files, const Skeleton& skeleton, std::size_t vertex_count) {
  const Json j = read_json(files.weights);
  if (!j.is_object() || !j.contains("weights") || !j["weights"].is_object()) {
    fail(files.weights, "expected an object with \"weights\": {bone: [[vertex, weight], ...]}");
  }
  std::vector<std::vector<std::pair<std::uint16_t, double>>> influences(vertex_count);
  for (const auto& [bone, list] : j["weights"].items()) {
    const auto joint = skeleton.find(bone);
    if (!joint) fail(files.weights, "bone '" + bone + "' is not in the rig " + files.rig.string());
    if (!list.is_array()) fail(files.weights, "bone '" + bone + "': not a list");
    for (const Json& pair : list) {
      if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number_unsigned() ||
          !pair[1].is_number() || pair[0].get<std::uint64_t>() >= vertex_count ||
          !(pair[1].get<double>() >= 0.0) || !std::isfinite(pair[1].get<double>())) {
        fail(files.weights, fmt::format("bone '{}': {} is not [vertex of the base mesh's {}, "
                                        "weight >= 0]",
                                        bone, pair.dump(), vertex_count));
      }
      influences[pair[0].get<std::size_t>()].emplace_back(static_cast<std::uint16_t>(*joint),
                                                          pair[1].get<double>());
    }
  }
  return influences;
}

}  // namespace

std::vector<WeightedTarget> macro_targets(const MacroBody& body) {
  if (!(body.gender >= 0.0 && body.gender <= 1.0)) {
    throw MakeHumanError(
        fmt::format("gender {}: must be in [0, 1] (0 female, 1 male)", body.gender));
  }
  double total = 0.0;
  for (const double e : body.ethnic) {
    if (!(e >= 0.0 && e <= 1.0)) {
      throw MakeHumanError(fmt::format("ethnic share {}: must be in [0, 1]", e));
    }
    total += e;
  }
  if (std::abs(total - 1.0) > 1e-6) {
    throw MakeHumanError(fmt::format("ethnic shares sum to {}: they must sum to 1", total));
  }
  std::vector<WeightedTarget> out;
  for (std::size_t e = 0; e < kEthnic.size(); ++e) {
    const double male = body.ethnic[e] * body.gender;
    const double female = body.ethnic[e] * (1.0 - body.gender);
    if (male > 0.0) {
      out.push_back({body.targets_dir / fmt::format("{}-male-young.target", kEthnic[e]), male});
    }
    if (female > 0.0) {
      out.push_back({body.targets_dir / fmt::format("{}-female-young.target", kEthnic[e]), female});
    }
  }
  return out;
}

RiggedBody load_makehuman_body(const MakeHumanFiles& files,
                               const std::vector<WeightedTarget>& targets) {
  const TriMesh base = read_mesh(files.base_mesh);
  std::vector<Vec3d> positions(base.vertex_count());
  for (std::size_t v = 0; v < positions.size(); ++v)
    positions[v] = base.positions[v].cast<double>();
  for (const WeightedTarget& t : targets) apply_target(positions, t);

  const auto groups = read_groups(files.groups, positions.size());
  RiggedBody out;
  out.skeleton = read_skeleton(files, positions, groups);
  out.rig_name = files.rig.stem().string();
  const auto influences = read_influences(files, out.skeleton, positions.size());

  // The body group's faces, on the body's vertices alone, numbered as in the base mesh.
  std::vector<bool> in_body(positions.size(), false);
  for (const std::uint32_t v : range_indices(group(groups, "body", files.groups, files.groups))) {
    in_body[v] = true;
  }
  out.mesh.positions.resize(positions.size());
  for (std::size_t v = 0; v < positions.size(); ++v)
    out.mesh.positions[v] = positions[v].cast<float>();
  for (const Face& f : base.faces) {
    if (in_body[f[0]] && in_body[f[1]] && in_body[f[2]]) out.mesh.faces.push_back(f);
  }
  const std::vector<std::uint32_t> new_index = remove_unreferenced_vertices(out.mesh);
  out.skin.resize(out.mesh.vertex_count());
  for (std::size_t v = 0; v < new_index.size(); ++v) {
    if (new_index[v] == UINT32_MAX) continue;
    const bool weighed = std::any_of(influences[v].begin(), influences[v].end(),
                                     [](const auto& i) { return i.second > 0.0; });
    if (!weighed) {
      fail(files.weights, fmt::format("the weights do not cover the body: base-mesh vertex {} has "
                                      "no weight",
                                      v));
    }
    out.skin[new_index[v]] = strongest_influences(influences[v]);
  }
  return out;
}

}  // namespace booth::core

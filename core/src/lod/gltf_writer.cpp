// SPDX-License-Identifier: Apache-2.0
// glTF through tinygltf (Debian's libtinygltf-dev, a shared library): the only file that includes
// <tiny_gltf.h>. It lives in core beside mesh_io.cpp because a .glb is one more mesh file format:
// the LOD library (core) writes it, and the firmware and the tests reach it through
// gltf_writer.hpp without seeing tinygltf's types. tinygltf builds the JSON and the GLB container
// (chunk headers, padding); the booth lays out the binary buffer itself, because that is where the
// alignment and accessor rules live that the Khronos validator checks.

#include "booth/core/gltf_writer.hpp"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "booth/config/errors.hpp"
#include "booth/core/mesh_io.hpp"

namespace booth::core {
namespace {

constexpr int kArrayBuffer = 34962;         // GL_ARRAY_BUFFER
constexpr int kElementArrayBuffer = 34963;  // GL_ELEMENT_ARRAY_BUFFER
// Index values must stay below the type's largest value (primitive restart in GL/Vulkan/Metal).
constexpr std::size_t kMaxUint16Vertices = 65535;

void check_mesh(const TriMesh& mesh, const std::string& name) {
  if (mesh.faces.empty()) throw std::invalid_argument("glTF: mesh \"" + name + "\" has no faces");
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (std::uint32_t v : mesh.faces[f]) {
      if (v >= mesh.positions.size()) {
        throw std::invalid_argument("glTF: mesh \"" + name + "\": face " + std::to_string(f) +
                                    " references vertex " + std::to_string(v) + ", but it has " +
                                    std::to_string(mesh.positions.size()) + " vertices");
      }
    }
  }
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (!mesh.positions[v].allFinite()) {
      throw std::invalid_argument("glTF: mesh \"" + name + "\": vertex " + std::to_string(v) +
                                  " is not finite");
    }
  }
}

void pad4(std::vector<unsigned char>& data) {
  while (data.size() % 4 != 0) data.push_back(0);
}

template <class T>
void append(std::vector<unsigned char>& data, const T* values, std::size_t count) {
  const std::size_t at = data.size();
  data.resize(at + count * sizeof(T));
  std::memcpy(data.data() + at, values, count * sizeof(T));
}

int add_view(tinygltf::Model& model, std::size_t offset, std::size_t length, int target) {
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = offset;
  view.byteLength = length;
  view.target = target;
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size() - 1);
}

int add_accessor(tinygltf::Model& model, int view, int component, std::size_t count, int type) {
  tinygltf::Accessor acc;
  acc.bufferView = view;
  acc.byteOffset = 0;
  acc.componentType = component;
  acc.count = count;
  acc.type = type;
  model.accessors.push_back(acc);
  return static_cast<int>(model.accessors.size() - 1);
}

// Appends `values` as a buffer view (no target: not vertex data) and an accessor over it.
template <class T>
int add_data(tinygltf::Model& model, const std::vector<T>& values, int component, std::size_t count,
             int type, int target = 0) {
  std::vector<unsigned char>& data = model.buffers[0].data;
  pad4(data);
  const std::size_t at = data.size();
  append(data, values.data(), values.size());
  const int view = add_view(model, at, values.size() * sizeof(T), target);
  return add_accessor(model, view, component, count, type);
}

void check_skin_for(const TriMesh& mesh, const SkinWeights* skin, const GltfRig& rig,
                    const std::string& name) {
  if (skin == nullptr || skin->size() != mesh.vertex_count()) {
    throw std::invalid_argument("glTF: skinned level \"" + name + "\" needs one skin a vertex");
  }
  for (const VertexSkin& s : *skin) {
    for (std::size_t k = 0; k < kSkinInfluences; ++k) {
      if (s.weights[k] > 0.0f && s.joints[k] >= rig.skeleton->size()) {
        throw std::invalid_argument("glTF: level \"" + name + "\": joint " +
                                    std::to_string(s.joints[k]) + " beyond the skeleton");
      }
    }
  }
}

// JOINTS_0 and WEIGHTS_0 of the vertices kept (old index of each new vertex in `kept_from`).
void add_skin_attributes(tinygltf::Model& model, tinygltf::Primitive& prim, const SkinWeights& skin,
                         const std::vector<std::uint32_t>& new_index, std::size_t v_count,
                         std::size_t joint_count) {
  std::vector<VertexSkin> kept(v_count);
  for (std::size_t v = 0; v < new_index.size(); ++v) {
    if (new_index[v] != UINT32_MAX) kept[new_index[v]] = skin[v];
  }
  std::vector<float> weights;
  weights.reserve(4 * v_count);
  for (const VertexSkin& s : kept)
    weights.insert(weights.end(), s.weights.begin(), s.weights.end());
  if (joint_count <= 256) {
    std::vector<std::uint8_t> joints;
    for (const VertexSkin& s : kept) {
      for (const std::uint16_t j : s.joints) joints.push_back(static_cast<std::uint8_t>(j));
    }
    prim.attributes["JOINTS_0"] = add_data(model, joints, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                           v_count, TINYGLTF_TYPE_VEC4, kArrayBuffer);
  } else {
    std::vector<std::uint16_t> joints;
    for (const VertexSkin& s : kept) joints.insert(joints.end(), s.joints.begin(), s.joints.end());
    prim.attributes["JOINTS_0"] = add_data(model, joints, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                           v_count, TINYGLTF_TYPE_VEC4, kArrayBuffer);
  }
  prim.attributes["WEIGHTS_0"] = add_data(model, weights, TINYGLTF_COMPONENT_TYPE_FLOAT, v_count,
                                          TINYGLTF_TYPE_VEC4, kArrayBuffer);
}

// Appends one level's mesh (buffer data, views, accessors, mesh, node); returns the node index.
// COLOR_0: the vertices' colours as normalised unsigned bytes, RGBA (alpha opaque; four bytes a
// vertex keep every element 4-byte aligned, as glTF asks of vertex attributes).
void add_colour_attribute(tinygltf::Model& model, tinygltf::Primitive& prim,
                          const VertexColours& colours, const std::vector<std::uint32_t>& new_index,
                          std::size_t v_count) {
  std::vector<std::uint8_t> rgba(4 * v_count, 255);
  for (std::size_t v = 0; v < new_index.size(); ++v) {
    if (new_index[v] == UINT32_MAX) continue;
    const std::size_t at = 4 * static_cast<std::size_t>(new_index[v]);
    rgba[at] = colours[v].r;
    rgba[at + 1] = colours[v].g;
    rgba[at + 2] = colours[v].b;
  }
  std::vector<unsigned char>& data = model.buffers[0].data;
  pad4(data);
  const std::size_t at = data.size();
  append(data, rgba.data(), rgba.size());
  const int view = add_view(model, at, rgba.size(), kArrayBuffer);
  const int acc =
      add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, v_count, TINYGLTF_TYPE_VEC4);
  model.accessors[static_cast<std::size_t>(acc)].normalized = true;
  prim.attributes["COLOR_0"] = acc;
}

int add_level(tinygltf::Model& model, const TriMesh& input, const std::string& name,
              const SkinWeights* skin = nullptr, const GltfRig* rig = nullptr,
              const VertexColours* colours = nullptr) {
  check_mesh(input, name);
  if (rig != nullptr) check_skin_for(input, skin, *rig, name);
  if (colours != nullptr && colours->size() != input.vertex_count()) {
    throw std::invalid_argument("glTF level '" + name + "': " + std::to_string(colours->size()) +
                                " colours for " + std::to_string(input.vertex_count()) +
                                " vertices");
  }
  TriMesh mesh = input;
  const std::vector<std::uint32_t> new_index = remove_unreferenced_vertices(mesh);
  const std::vector<Vec3f> normals = vertex_normals(mesh);
  std::vector<unsigned char>& data = model.buffers[0].data;

  const std::size_t v_count = mesh.positions.size();
  pad4(data);
  const std::size_t pos_at = data.size();
  std::vector<float> flat(3 * v_count);
  for (std::size_t v = 0; v < v_count; ++v) {
    for (int k = 0; k < 3; ++k) flat[3 * v + static_cast<std::size_t>(k)] = mesh.positions[v][k];
  }
  append(data, flat.data(), flat.size());
  const int pos_view = add_view(model, pos_at, flat.size() * sizeof(float), kArrayBuffer);
  const int pos =
      add_accessor(model, pos_view, TINYGLTF_COMPONENT_TYPE_FLOAT, v_count, TINYGLTF_TYPE_VEC3);
  // glTF requires POSITION's bounds; taken from the float values as written, so they are exact.
  Vec3f lo = mesh.positions[0];
  Vec3f hi = mesh.positions[0];
  for (const Vec3f& p : mesh.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  model.accessors[static_cast<std::size_t>(pos)].minValues = {lo.x(), lo.y(), lo.z()};
  model.accessors[static_cast<std::size_t>(pos)].maxValues = {hi.x(), hi.y(), hi.z()};

  const std::size_t nrm_at = data.size();
  for (std::size_t v = 0; v < v_count; ++v) {
    for (int k = 0; k < 3; ++k) flat[3 * v + static_cast<std::size_t>(k)] = normals[v][k];
  }
  append(data, flat.data(), flat.size());
  const int nrm_view = add_view(model, nrm_at, flat.size() * sizeof(float), kArrayBuffer);
  const int nrm =
      add_accessor(model, nrm_view, TINYGLTF_COMPONENT_TYPE_FLOAT, v_count, TINYGLTF_TYPE_VEC3);

  const std::size_t idx_at = data.size();
  const std::size_t i_count = 3 * mesh.faces.size();
  int component = 0;
  if (v_count < kMaxUint16Vertices) {
    std::vector<std::uint16_t> idx;
    idx.reserve(i_count);
    for (const Face& f : mesh.faces) {
      for (std::uint32_t v : f) idx.push_back(static_cast<std::uint16_t>(v));
    }
    append(data, idx.data(), idx.size());
    component = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  } else {
    append(data, mesh.faces.data()->data(), i_count);
    component = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  }
  const int idx_view = add_view(model, idx_at, data.size() - idx_at, kElementArrayBuffer);
  const int idx = add_accessor(model, idx_view, component, i_count, TINYGLTF_TYPE_SCALAR);

  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = pos;
  prim.attributes["NORMAL"] = nrm;
  prim.indices = idx;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  if (rig != nullptr) {
    add_skin_attributes(model, prim, *skin, new_index, v_count, rig->skeleton->size());
  }
  if (colours != nullptr) add_colour_attribute(model, prim, *colours, new_index, v_count);
  tinygltf::Mesh gmesh;
  gmesh.name = name;
  gmesh.primitives.push_back(prim);
  model.meshes.push_back(gmesh);

  tinygltf::Node node;
  node.name = name;
  node.mesh = static_cast<int>(model.meshes.size() - 1);
  if (rig != nullptr) node.skin = 0;  // the one skin add_skeleton adds
  model.nodes.push_back(node);
  return static_cast<int>(model.nodes.size() - 1);
}

// The joints as nodes (a tree, each at its bind translation from its parent) and the skin over
// them; returns the first joint node's index.
int add_skeleton(tinygltf::Model& model, const Skeleton& skeleton) {
  const int base = static_cast<int>(model.nodes.size());
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    tinygltf::Node node;
    node.name = skeleton.joints[j].name;
    const Vec3d t = skeleton.local_offset(j);
    node.translation = {t.x(), t.y(), t.z()};
    model.nodes.push_back(node);
  }
  tinygltf::Skin skin;
  skin.name = "skin";
  std::vector<float> inverse_bind;
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    if (joint.parent >= 0) {
      model.nodes[static_cast<std::size_t>(base + joint.parent)].children.push_back(
          base + static_cast<int>(j));
    } else if (skin.skeleton < 0) {
      skin.skeleton = base + static_cast<int>(j);
    }
    skin.joints.push_back(base + static_cast<int>(j));
    // Column-major: the identity with the translation -position in the last column.
    const Vec3f p = joint.position.cast<float>();
    const float m[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -p.x(), -p.y(), -p.z(), 1};
    inverse_bind.insert(inverse_bind.end(), std::begin(m), std::end(m));
  }
  skin.inverseBindMatrices = add_data(model, inverse_bind, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                      skeleton.size(), TINYGLTF_TYPE_MAT4);
  model.skins.push_back(skin);
  return base;
}

// One clip as an animation of the joint nodes from `base` on.
void add_animation(tinygltf::Model& model, const AnimationClip& clip, const Skeleton& skeleton,
                   int base) {
  tinygltf::Animation anim;
  anim.name = clip.name;
  const int input = add_data(model, clip.times, TINYGLTF_COMPONENT_TYPE_FLOAT, clip.times.size(),
                             TINYGLTF_TYPE_SCALAR);
  model.accessors[static_cast<std::size_t>(input)].minValues = {clip.times.front()};
  model.accessors[static_cast<std::size_t>(input)].maxValues = {clip.times.back()};
  auto add_channel = [&](int output, int joint, const char* path) {
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = output;
    sampler.interpolation = "LINEAR";
    anim.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(anim.samplers.size() - 1);
    channel.target_node = base + joint;
    channel.target_path = path;
    anim.channels.push_back(channel);
  };
  for (const JointRotationTrack& track : clip.rotations) {
    std::vector<float> q;
    for (const Eigen::Quaternionf& r : track.rotations)
      q.insert(q.end(), {r.x(), r.y(), r.z(), r.w()});
    add_channel(add_data(model, q, TINYGLTF_COMPONENT_TYPE_FLOAT, track.rotations.size(),
                         TINYGLTF_TYPE_VEC4),
                static_cast<int>(track.joint), "rotation");
  }
  if (clip.translated_joint && !clip.translations.empty()) {
    const std::size_t j = *clip.translated_joint;
    const Vec3f bind = skeleton.local_offset(j).cast<float>();
    std::vector<float> t;
    for (const Vec3f& d : clip.translations)
      t.insert(t.end(), {bind.x() + d.x(), bind.y() + d.y(), bind.z() + d.z()});
    add_channel(add_data(model, t, TINYGLTF_COMPONENT_TYPE_FLOAT, clip.translations.size(),
                         TINYGLTF_TYPE_VEC3),
                static_cast<int>(j), "translation");
  }
  model.animations.push_back(std::move(anim));
}

// The skeleton, skin and animations of a rig, after the levels.
void add_rig(tinygltf::Model& model, const GltfRig& rig, std::vector<int>& scene_nodes) {
  const int base = add_skeleton(model, *rig.skeleton);
  for (std::size_t j = 0; j < rig.skeleton->size(); ++j) {
    if (rig.skeleton->joints[j].parent < 0) scene_nodes.push_back(base + static_cast<int>(j));
  }
  for (const AnimationClip& clip : rig.animations) add_animation(model, clip, *rig.skeleton, base);
}

tinygltf::Model new_model() {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "booth (tinygltf)";
  model.buffers.emplace_back();
  return model;
}

std::string encode(tinygltf::Model& model, std::vector<int> scene_nodes = {0}) {
  pad4(model.buffers[0].data);
  tinygltf::Scene scene;
  scene.nodes = std::move(scene_nodes);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, false, true)) {
    throw booth::InternalError("glTF: tinygltf could not serialise the model");
  }
  return std::move(out).str();
}

}  // namespace

std::vector<Vec3f> vertex_normals(const TriMesh& mesh) {
  std::vector<Vec3d> sum(mesh.positions.size(), Vec3d::Zero());
  std::vector<Vec3d> largest(mesh.positions.size(), Vec3d::Zero());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3d n = face_cross(mesh, f);  // twice the area along the normal: area weighting
    for (std::uint32_t v : mesh.faces[f]) {
      sum[v] += n;
      if (n.squaredNorm() > largest[v].squaredNorm()) largest[v] = n;
    }
  }
  std::vector<Vec3f> out(mesh.positions.size());
  for (std::size_t v = 0; v < out.size(); ++v) {
    Vec3d n = sum[v];
    // A fold whose faces cancel takes its largest face's normal; a bare vertex takes +Y.
    if (n.squaredNorm() == 0.0) n = largest[v];
    if (n.squaredNorm() == 0.0) n = Vec3d::UnitY();
    out[v] = n.normalized().cast<float>();
  }
  return out;
}

std::string encode_glb(const TriMesh& mesh, const std::string& name) {
  tinygltf::Model model = new_model();
  add_level(model, mesh, name);
  return encode(model);
}

std::string encode_glb(const GltfLevel& level, const GltfRig* rig) {
  if (level.mesh == nullptr) throw std::invalid_argument("glTF: level without a mesh");
  tinygltf::Model model = new_model();
  add_level(model, *level.mesh, level.name, level.skin, rig, level.colours);
  std::vector<int> scene_nodes = {0};
  if (rig != nullptr) add_rig(model, *rig, scene_nodes);
  return encode(model, scene_nodes);
}

std::string encode_glb_lod_chain(std::span<const GltfLevel> levels,
                                 std::span<const double> screen_coverage, const GltfRig* rig) {
  if (levels.empty()) throw std::invalid_argument("glTF: a LOD chain needs at least one level");
  if (screen_coverage.size() != levels.size()) {
    throw std::invalid_argument("glTF: " + std::to_string(levels.size()) + " levels but " +
                                std::to_string(screen_coverage.size()) +
                                " screen coverage values; give one per level");
  }
  for (std::size_t i = 0; i < screen_coverage.size(); ++i) {
    const double c = screen_coverage[i];
    if (!(c >= 0.0 && c <= 1.0) || (i > 0 && !(c < screen_coverage[i - 1]))) {
      throw std::invalid_argument("glTF: screen coverage " + std::to_string(i) + " = " +
                                  std::to_string(c) +
                                  ": must be in [0, 1] and less than the one before");
    }
  }
  tinygltf::Model model = new_model();
  tinygltf::Value::Array ids;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (levels[i].mesh == nullptr) throw std::invalid_argument("glTF: level without a mesh");
    const int node =
        add_level(model, *levels[i].mesh, levels[i].name, levels[i].skin, rig, levels[i].colours);
    if (i > 0) ids.emplace_back(node);
  }
  if (levels.size() > 1) {
    tinygltf::Value::Object lod;
    lod["ids"] = tinygltf::Value(std::move(ids));
    model.nodes[0].extensions["MSFT_lod"] = tinygltf::Value(std::move(lod));
    tinygltf::Value::Array coverage;
    for (double c : screen_coverage) coverage.emplace_back(c);
    tinygltf::Value::Object extras;
    extras["MSFT_screencoverage"] = tinygltf::Value(std::move(coverage));
    model.nodes[0].extras = tinygltf::Value(std::move(extras));
    model.extensionsUsed.push_back("MSFT_lod");
  }
  std::vector<int> scene_nodes = {0};
  if (rig != nullptr) add_rig(model, *rig, scene_nodes);
  return encode(model, scene_nodes);
}

namespace {

[[noreturn]] void bad_glb(const std::string& why) {
  throw MeshIoError("glTF: " + why);
}

// The bytes of an accessor's elements, checked against its view and buffer.
const unsigned char* accessor_data(const tinygltf::Model& model, int index, int type,
                                   std::size_t& count, std::size_t& stride, int& component) {
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size()) {
    bad_glb("accessor " + std::to_string(index) + " does not exist");
  }
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(index)];
  if (a.type != type) bad_glb("accessor " + std::to_string(index) + " has the wrong type");
  if (a.sparse.isSparse) bad_glb("accessor " + std::to_string(index) + " is sparse");
  if (a.bufferView < 0 || static_cast<std::size_t>(a.bufferView) >= model.bufferViews.size()) {
    bad_glb("accessor " + std::to_string(index) + " has no buffer view");
  }
  const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
  if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= model.buffers.size()) {
    bad_glb("buffer view " + std::to_string(a.bufferView) + " has no buffer");
  }
  const std::vector<unsigned char>& data = model.buffers[static_cast<std::size_t>(v.buffer)].data;
  const int component_size =
      tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
  const int components = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
  if (component_size <= 0 || components <= 0) {
    bad_glb("accessor " + std::to_string(index) + " has an unknown component type");
  }
  const std::size_t element = std::size_t(component_size) * std::size_t(components);
  stride = v.byteStride != 0 ? v.byteStride : element;
  count = a.count;
  component = a.componentType;
  const std::size_t begin = v.byteOffset + a.byteOffset;
  const std::size_t need = count == 0 ? 0 : (count - 1) * stride + element;
  if (stride < element || v.byteOffset + v.byteLength > data.size() ||
      a.byteOffset + need > v.byteLength) {
    bad_glb("accessor " + std::to_string(index) + " runs past its buffer");
  }
  return data.data() + begin;
}

}  // namespace

namespace {

tinygltf::Model load_glb(std::string_view bytes) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  if (!loader.LoadBinaryFromMemory(&model, &err, &warn,
                                   reinterpret_cast<const unsigned char*>(bytes.data()),
                                   static_cast<unsigned int>(bytes.size()))) {
    bad_glb("not a valid .glb: " + (err.empty() ? std::string("unknown reason") : err));
  }
  return model;
}

// The skin's joints as a skeleton: names, parents (from the node tree), bind positions.
Skeleton skeleton_of(const tinygltf::Model& model, const tinygltf::Skin& skin) {
  Skeleton out;
  std::vector<int> joint_of(model.nodes.size(), -1);
  for (std::size_t j = 0; j < skin.joints.size(); ++j) {
    const int node = skin.joints[j];
    if (node < 0 || static_cast<std::size_t>(node) >= model.nodes.size())
      bad_glb("a joint is not a node");
    joint_of[static_cast<std::size_t>(node)] = static_cast<int>(j);
  }
  std::size_t count = 0, stride = 0;
  int component = 0;
  const unsigned char* m =
      accessor_data(model, skin.inverseBindMatrices, TINYGLTF_TYPE_MAT4, count, stride, component);
  if (component != TINYGLTF_COMPONENT_TYPE_FLOAT || count != skin.joints.size()) {
    bad_glb("the inverse bind matrices do not fit the joints");
  }
  out.joints.resize(skin.joints.size());
  for (std::size_t j = 0; j < skin.joints.size(); ++j) {
    out.joints[j].name = model.nodes[static_cast<std::size_t>(skin.joints[j])].name;
    Eigen::Matrix4f ibm;
    std::memcpy(ibm.data(), m + j * stride, sizeof(float) * 16);
    out.joints[j].position = ibm.inverse().col(3).head<3>().cast<double>();
  }
  for (std::size_t n = 0; n < model.nodes.size(); ++n) {
    for (const int child : model.nodes[n].children) {
      if (child < 0 || static_cast<std::size_t>(child) >= joint_of.size()) continue;
      if (joint_of[static_cast<std::size_t>(child)] >= 0 && joint_of[n] >= 0) {
        out.joints[static_cast<std::size_t>(joint_of[static_cast<std::size_t>(child)])].parent =
            joint_of[n];
      }
    }
  }
  return out;
}

}  // namespace

std::optional<GlbSkin> decode_glb_skin(std::string_view bytes, std::size_t mesh_index) {
  const tinygltf::Model model = load_glb(bytes);
  if (model.skins.empty()) return std::nullopt;
  if (mesh_index >= model.meshes.size())
    bad_glb("mesh " + std::to_string(mesh_index) + " asked for");
  const tinygltf::Mesh& mesh = model.meshes[mesh_index];
  const auto prim = std::find_if(mesh.primitives.begin(), mesh.primitives.end(), [](const auto& p) {
    return p.mode == TINYGLTF_MODE_TRIANGLES && p.attributes.count("POSITION") != 0;
  });
  if (prim == mesh.primitives.end() || prim->attributes.count("JOINTS_0") == 0 ||
      prim->attributes.count("WEIGHTS_0") == 0) {
    return std::nullopt;
  }
  GlbSkin out;
  out.skeleton = skeleton_of(model, model.skins[0]);
  std::size_t count = 0, stride = 0, wcount = 0, wstride = 0;
  int component = 0, wcomponent = 0;
  const unsigned char* j = accessor_data(model, prim->attributes.at("JOINTS_0"), TINYGLTF_TYPE_VEC4,
                                         count, stride, component);
  const unsigned char* w = accessor_data(model, prim->attributes.at("WEIGHTS_0"),
                                         TINYGLTF_TYPE_VEC4, wcount, wstride, wcomponent);
  if (wcount != count || wcomponent != TINYGLTF_COMPONENT_TYPE_FLOAT ||
      (component != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
       component != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)) {
    bad_glb("JOINTS_0 / WEIGHTS_0 are not unsigned joints and float weights of one count");
  }
  out.skin.resize(count);
  for (std::size_t v = 0; v < count; ++v) {
    for (std::size_t k = 0; k < kSkinInfluences; ++k) {
      std::uint16_t joint = 0;
      if (component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) {
        joint = j[v * stride + k];
      } else {
        std::memcpy(&joint, j + v * stride + 2 * k, sizeof joint);
      }
      float weight = 0.0f;
      std::memcpy(&weight, w + v * wstride + 4 * k, sizeof weight);
      if (weight > 0.0f && joint >= out.skeleton.size()) bad_glb("a joint index beyond the skin");
      out.skin[v].joints[k] = joint;
      out.skin[v].weights[k] = weight;
    }
  }
  return out;
}

namespace {

// One channel of a COLOR_0 value as 0..255: float 0..1, or normalised unsigned byte or short.
std::uint8_t colour_channel(const unsigned char* at, int component) {
  double v = 0.0;
  if (component == TINYGLTF_COMPONENT_TYPE_FLOAT) {
    float f = 0.0f;
    std::memcpy(&f, at, sizeof f);
    v = f;
  } else if (component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) {
    v = at[0] / 255.0;
  } else {
    std::uint16_t u = 0;
    std::memcpy(&u, at, sizeof u);
    v = u / 65535.0;
  }
  return static_cast<std::uint8_t>(std::clamp(std::lround(v * 255.0), 0L, 255L));
}

}  // namespace

VertexColours decode_glb_colours(std::string_view bytes, std::size_t mesh_index) {
  const tinygltf::Model model = load_glb(bytes);
  if (mesh_index >= model.meshes.size())
    bad_glb("mesh " + std::to_string(mesh_index) + " asked for");
  const tinygltf::Mesh& mesh = model.meshes[mesh_index];
  const auto prim = std::find_if(mesh.primitives.begin(), mesh.primitives.end(), [](const auto& p) {
    return p.mode == TINYGLTF_MODE_TRIANGLES && p.attributes.count("POSITION") != 0;
  });
  if (prim == mesh.primitives.end() || prim->attributes.count("COLOR_0") == 0) return {};
  const int index = prim->attributes.at("COLOR_0");
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size())
    bad_glb("COLOR_0's accessor does not exist");
  const int type = model.accessors[static_cast<std::size_t>(index)].type;
  if (type != TINYGLTF_TYPE_VEC3 && type != TINYGLTF_TYPE_VEC4) bad_glb("COLOR_0 is not VEC3/4");
  std::size_t count = 0, stride = 0, positions = 0, pstride = 0;
  int component = 0, pcomponent = 0;
  const unsigned char* c = accessor_data(model, index, type, count, stride, component);
  (void)accessor_data(model, prim->attributes.at("POSITION"), TINYGLTF_TYPE_VEC3, positions,
                      pstride, pcomponent);
  if (count != positions) bad_glb("COLOR_0 has not one colour a vertex");
  if (component != TINYGLTF_COMPONENT_TYPE_FLOAT &&
      component != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      component != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
    bad_glb("COLOR_0 is not float or normalised unsigned");
  }
  const std::size_t size = component == TINYGLTF_COMPONENT_TYPE_FLOAT            ? 4
                           : component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                                                                                 : 1;
  VertexColours out(count);
  for (std::size_t v = 0; v < count; ++v) {
    const unsigned char* at = c + v * stride;
    out[v] = {colour_channel(at, component), colour_channel(at + size, component),
              colour_channel(at + 2 * size, component)};
  }
  return out;
}

TriMesh decode_glb(std::string_view bytes, std::size_t mesh_index) {
  const tinygltf::Model model = load_glb(bytes);
  if (mesh_index >= model.meshes.size()) {
    bad_glb("mesh " + std::to_string(mesh_index) + " asked for, the file has " +
            std::to_string(model.meshes.size()));
  }
  const tinygltf::Mesh& m = model.meshes[mesh_index];
  const auto prim = std::find_if(m.primitives.begin(), m.primitives.end(), [](const auto& p) {
    return p.mode == TINYGLTF_MODE_TRIANGLES && p.attributes.count("POSITION") != 0;
  });
  if (prim == m.primitives.end()) bad_glb("mesh \"" + m.name + "\" has no triangle primitive");

  TriMesh out;
  std::size_t count = 0, stride = 0;
  int component = 0;
  const unsigned char* p = accessor_data(model, prim->attributes.at("POSITION"), TINYGLTF_TYPE_VEC3,
                                         count, stride, component);
  if (component != TINYGLTF_COMPONENT_TYPE_FLOAT) bad_glb("POSITION is not float");
  out.positions.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    float xyz[3];
    std::memcpy(xyz, p + i * stride, sizeof xyz);
    out.positions[i] = Vec3f(xyz[0], xyz[1], xyz[2]);
    if (!out.positions[i].allFinite()) bad_glb("vertex " + std::to_string(i) + " is not finite");
  }
  if (prim->indices < 0) bad_glb("mesh \"" + m.name + "\" has no indices");
  const unsigned char* q =
      accessor_data(model, prim->indices, TINYGLTF_TYPE_SCALAR, count, stride, component);
  if (count % 3 != 0) bad_glb("index count " + std::to_string(count) + " is not a multiple of 3");
  out.faces.resize(count / 3);
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t v = 0;
    if (component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) {
      v = q[i * stride];
    } else if (component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
      std::uint16_t s = 0;
      std::memcpy(&s, q + i * stride, sizeof s);
      v = s;
    } else if (component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      std::memcpy(&v, q + i * stride, sizeof v);
    } else {
      bad_glb("indices are not unsigned integers");
    }
    if (v >= out.positions.size()) {
      bad_glb("index " + std::to_string(v) + " is past the " +
              std::to_string(out.positions.size()) + " vertices");
    }
    out.faces[i / 3][i % 3] = v;
  }
  return out;
}

}  // namespace booth::core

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
#include <string_view>
#include <unordered_map>

#include "booth/config/errors.hpp"
#include "booth/core/jpeg.hpp"
#include "booth/core/mesh_io.hpp"

namespace booth::core {
namespace {

constexpr int kArrayBuffer = 34962;         // GL_ARRAY_BUFFER
constexpr int kElementArrayBuffer = 34963;  // GL_ELEMENT_ARRAY_BUFFER
// Index values must stay below the type's largest value (primitive restart in GL/Vulkan/Metal).
constexpr std::size_t kMaxUint16Vertices = 65535;
// A textured level's vertex attribute: the mesh vertex each file vertex is a copy of.
constexpr std::string_view kVertexAttribute = "_BOOTH_VERTEX";
constexpr std::size_t kMaxVertexIds = std::size_t{1} << 24;  // a float's exact integers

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

// JOINTS_0 and WEIGHTS_0 of the file's vertices (source[i]: the mesh vertex file vertex i is).
void add_skin_attributes(tinygltf::Model& model, tinygltf::Primitive& prim, const SkinWeights& skin,
                         const std::vector<std::uint32_t>& source, std::size_t joint_count) {
  const std::size_t v_count = source.size();
  std::vector<VertexSkin> kept(v_count);
  for (std::size_t v = 0; v < v_count; ++v) kept[v] = skin[source[v]];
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

// COLOR_0: the vertices' colours as normalised unsigned bytes, RGBA (alpha opaque; four bytes a
// vertex keep every element 4-byte aligned, as glTF asks of vertex attributes).
void add_colour_attribute(tinygltf::Model& model, tinygltf::Primitive& prim,
                          const VertexColours& colours, const std::vector<std::uint32_t>& source) {
  const std::size_t v_count = source.size();
  std::vector<std::uint8_t> rgba(4 * v_count, 255);
  for (std::size_t v = 0; v < v_count; ++v) {
    const std::size_t at = 4 * v;
    rgba[at] = colours[source[v]].r;
    rgba[at + 1] = colours[source[v]].g;
    rgba[at + 2] = colours[source[v]].b;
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

// The file's vertices: which mesh vertex each is (`source`), the faces over them and, with an
// atlas, each one's UV. Without one, the vertices faces use, in the mesh's order; with one, a
// vertex once per chart it lies in, in the order the faces first reach them.
struct FileVertices {
  std::vector<std::uint32_t> source;
  std::vector<Face> faces;
  std::vector<Vec2f> uv;
};

FileVertices file_vertices(const TriMesh& mesh, const UvAtlas* atlas) {
  FileVertices out;
  out.faces.resize(mesh.faces.size());
  if (atlas == nullptr) {
    std::vector<std::uint32_t> index(mesh.positions.size(), UINT32_MAX);
    for (const Face& f : mesh.faces) {
      for (const std::uint32_t v : f) index[v] = 0;
    }
    for (std::uint32_t v = 0; v < index.size(); ++v) {
      if (index[v] == UINT32_MAX) continue;
      index[v] = static_cast<std::uint32_t>(out.source.size());
      out.source.push_back(v);
    }
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      for (int k = 0; k < 3; ++k) out.faces[f][k] = index[mesh.faces[f][k]];
    }
    return out;
  }
  std::unordered_map<std::uint64_t, std::uint32_t> index;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.faces[f][k];
      const std::uint64_t key = (std::uint64_t{v} << 32) | atlas->chart[f];
      const auto [it, added] = index.emplace(key, static_cast<std::uint32_t>(out.source.size()));
      if (added) {
        out.source.push_back(v);
        out.uv.push_back(atlas->corner_uv[f][k]);
      }
      out.faces[f][k] = it->second;
    }
  }
  return out;
}

// The level's attributes that every file vertex takes from its mesh vertex, as float vec3.
int add_vec3_attribute(tinygltf::Model& model, const std::vector<Vec3f>& values,
                       const std::vector<std::uint32_t>& source) {
  std::vector<float> flat;
  flat.reserve(3 * source.size());
  for (const std::uint32_t v : source)
    flat.insert(flat.end(), {values[v].x(), values[v].y(), values[v].z()});
  return add_data(model, flat, TINYGLTF_COMPONENT_TYPE_FLOAT, source.size(), TINYGLTF_TYPE_VEC3,
                  kArrayBuffer);
}

int add_indices(tinygltf::Model& model, const std::vector<Face>& faces, std::size_t v_count) {
  if (v_count < kMaxUint16Vertices) {
    std::vector<std::uint16_t> idx;
    idx.reserve(3 * faces.size());
    for (const Face& f : faces) {
      for (const std::uint32_t v : f) idx.push_back(static_cast<std::uint16_t>(v));
    }
    return add_data(model, idx, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, idx.size(),
                    TINYGLTF_TYPE_SCALAR, kElementArrayBuffer);
  }
  std::vector<std::uint32_t> idx;
  idx.reserve(3 * faces.size());
  for (const Face& f : faces) idx.insert(idx.end(), f.begin(), f.end());
  return add_data(model, idx, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, idx.size(),
                  TINYGLTF_TYPE_SCALAR, kElementArrayBuffer);
}

// TEXCOORD_0, _BOOTH_VERTEX and the material whose baseColorTexture is the level's JPEG image.
void add_texture(tinygltf::Model& model, tinygltf::Primitive& prim, const FileVertices& vertices,
                 const std::vector<std::uint8_t>& jpeg) {
  std::vector<float> uv;
  uv.reserve(2 * vertices.uv.size());
  for (const Vec2f& t : vertices.uv) uv.insert(uv.end(), {t.x(), t.y()});
  prim.attributes["TEXCOORD_0"] = add_data(model, uv, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                           vertices.uv.size(), TINYGLTF_TYPE_VEC2, kArrayBuffer);
  // As float (glTF allows no uint32 vertex attribute), exact below 2^24 (check_level).
  const std::vector<float> ids(vertices.source.begin(), vertices.source.end());
  prim.attributes[std::string(kVertexAttribute)] = add_data(
      model, ids, TINYGLTF_COMPONENT_TYPE_FLOAT, ids.size(), TINYGLTF_TYPE_SCALAR, kArrayBuffer);

  std::vector<unsigned char>& data = model.buffers[0].data;
  pad4(data);
  const std::size_t at = data.size();
  append(data, jpeg.data(), jpeg.size());
  tinygltf::Image image;
  image.bufferView = add_view(model, at, jpeg.size(), 0);
  image.mimeType = "image/jpeg";
  model.images.push_back(image);
  tinygltf::Sampler sampler;
  sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
  sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
  sampler.wrapS = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
  sampler.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
  model.samplers.push_back(sampler);
  tinygltf::Texture texture;
  texture.sampler = static_cast<int>(model.samplers.size() - 1);
  texture.source = static_cast<int>(model.images.size() - 1);
  model.textures.push_back(texture);
  tinygltf::Material material;
  material.pbrMetallicRoughness.baseColorTexture.index =
      static_cast<int>(model.textures.size() - 1);
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.9;
  model.materials.push_back(material);
  prim.material = static_cast<int>(model.materials.size() - 1);
}

void check_level(const GltfLevel& level, const GltfRig* rig) {
  if (level.mesh == nullptr) throw std::invalid_argument("glTF: level without a mesh");
  const TriMesh& mesh = *level.mesh;
  check_mesh(mesh, level.name);
  if (rig != nullptr) check_skin_for(mesh, level.skin, *rig, level.name);
  if (level.colours != nullptr && level.colours->size() != mesh.vertex_count()) {
    throw std::invalid_argument("glTF level '" + level.name +
                                "': " + std::to_string(level.colours->size()) + " colours for " +
                                std::to_string(mesh.vertex_count()) + " vertices");
  }
  if ((level.atlas == nullptr) != (level.base_colour_jpeg == nullptr)) {
    throw std::invalid_argument("glTF level '" + level.name +
                                "': a texture needs both its atlas and its image");
  }
  if (level.atlas != nullptr && mesh.vertex_count() >= kMaxVertexIds) {
    throw std::invalid_argument("glTF level '" + level.name + "': a textured level of " +
                                std::to_string(mesh.vertex_count()) + " vertices; at most " +
                                std::to_string(kMaxVertexIds - 1));
  }
  if (level.atlas != nullptr && (level.atlas->corner_uv.size() != mesh.faces.size() ||
                                 level.atlas->chart.size() != mesh.faces.size())) {
    throw std::invalid_argument("glTF level '" + level.name + "': an atlas of " +
                                std::to_string(level.atlas->corner_uv.size()) + " faces for " +
                                std::to_string(mesh.faces.size()));
  }
}

// Appends one level's mesh (buffer data, views, accessors, mesh, node); returns the node index.
int add_level(tinygltf::Model& model, const GltfLevel& level, const GltfRig* rig = nullptr) {
  check_level(level, rig);
  const TriMesh& mesh = *level.mesh;
  const FileVertices vertices = file_vertices(mesh, level.atlas);
  std::vector<Vec3f> positions(vertices.source.size());
  for (std::size_t v = 0; v < positions.size(); ++v)
    positions[v] = mesh.positions[vertices.source[v]];

  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = add_vec3_attribute(model, mesh.positions, vertices.source);
  // glTF requires POSITION's bounds; taken from the float values as written, so they are exact.
  Vec3f lo = positions[0];
  Vec3f hi = positions[0];
  for (const Vec3f& p : positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  tinygltf::Accessor& pos = model.accessors[static_cast<std::size_t>(prim.attributes["POSITION"])];
  pos.minValues = {lo.x(), lo.y(), lo.z()};
  pos.maxValues = {hi.x(), hi.y(), hi.z()};
  prim.attributes["NORMAL"] = add_vec3_attribute(model, vertex_normals(mesh), vertices.source);
  prim.indices = add_indices(model, vertices.faces, vertices.source.size());
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  if (rig != nullptr) {
    add_skin_attributes(model, prim, *level.skin, vertices.source, rig->skeleton->size());
  }
  if (level.atlas != nullptr) {
    add_texture(model, prim, vertices, *level.base_colour_jpeg);
  } else if (level.colours != nullptr) {
    add_colour_attribute(model, prim, *level.colours, vertices.source);
  }
  tinygltf::Mesh gmesh;
  gmesh.name = level.name;
  gmesh.primitives.push_back(prim);
  model.meshes.push_back(gmesh);

  tinygltf::Node node;
  node.name = level.name;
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
  add_level(model, GltfLevel{name, &mesh});
  return encode(model);
}

std::string encode_glb(const GltfLevel& level, const GltfRig* rig) {
  tinygltf::Model model = new_model();
  add_level(model, level, rig);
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
    const int node = add_level(model, levels[i], rig);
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

// Whether a buffer view lies within a buffer of `size` bytes (no sum that could wrap).
bool view_within(const tinygltf::BufferView& v, std::size_t size) {
  return v.byteOffset <= size && v.byteLength <= size - v.byteOffset;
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
  // Every sum checked by subtraction: a hostile file's offsets are any 64-bit values.
  const bool view_fits = view_within(v, data.size());
  const std::size_t room =
      view_fits && a.byteOffset <= v.byteLength ? v.byteLength - a.byteOffset : 0;
  const bool elements_fit =
      count == 0 ||
      (room >= element && (count - 1) <= (room - element) / std::max(stride, std::size_t{1}));
  if (stride < element || !view_fits || a.byteOffset > v.byteLength || !elements_fit) {
    bad_glb("accessor " + std::to_string(index) + " runs past its buffer");
  }
  return data.data() + v.byteOffset + a.byteOffset;
}

}  // namespace

namespace {

// Images stay in their buffer views, undecoded (decode_glb_colours decodes the one it samples).
bool keep_image_undecoded(tinygltf::Image* image, const int /*index*/, std::string* /*err*/,
                          std::string* /*warn*/, int /*width*/, int /*height*/,
                          const unsigned char* /*bytes*/, int /*size*/, void* /*user*/) {
  image->as_is = true;
  return true;
}

tinygltf::Model load_glb(std::string_view bytes) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_image_undecoded, nullptr);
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

// Mesh `mesh_index`'s first TRIANGLES primitive with positions, or nullptr.
const tinygltf::Primitive* triangle_primitive(const tinygltf::Model& model,
                                              std::size_t mesh_index) {
  if (mesh_index >= model.meshes.size()) {
    bad_glb("mesh " + std::to_string(mesh_index) + " asked for, the file has " +
            std::to_string(model.meshes.size()));
  }
  const tinygltf::Mesh& mesh = model.meshes[mesh_index];
  const auto prim = std::find_if(mesh.primitives.begin(), mesh.primitives.end(), [](const auto& p) {
    return p.mode == TINYGLTF_MODE_TRIANGLES && p.attributes.count("POSITION") != 0;
  });
  return prim == mesh.primitives.end() ? nullptr : &*prim;
}

std::size_t position_count(const tinygltf::Model& model, const tinygltf::Primitive& prim) {
  std::size_t count = 0, stride = 0;
  int component = 0;
  (void)accessor_data(model, prim.attributes.at("POSITION"), TINYGLTF_TYPE_VEC3, count, stride,
                      component);
  return count;
}

// The mesh vertex of each file vertex, and the mesh's vertex count: a textured level's copies of
// a vertex (the same _BOOTH_VERTEX) are one, numbered in the order of their values; else each
// file vertex is its own.
struct Welding {
  std::vector<std::uint32_t> vertex;
  std::size_t count = 0;
};

Welding welding(const tinygltf::Model& model, const tinygltf::Primitive& prim) {
  const std::size_t positions = position_count(model, prim);
  Welding out;
  out.vertex.resize(positions);
  const auto it = prim.attributes.find(std::string(kVertexAttribute));
  if (it == prim.attributes.end()) {
    for (std::size_t v = 0; v < positions; ++v) out.vertex[v] = static_cast<std::uint32_t>(v);
    out.count = positions;
    return out;
  }
  std::size_t count = 0, stride = 0;
  int component = 0;
  const unsigned char* ids =
      accessor_data(model, it->second, TINYGLTF_TYPE_SCALAR, count, stride, component);
  if (component != TINYGLTF_COMPONENT_TYPE_FLOAT || count != positions) {
    bad_glb(std::string(kVertexAttribute) + " is not one float a vertex");
  }
  std::vector<std::uint32_t> values(count);
  for (std::size_t v = 0; v < count; ++v) {
    float id = 0.0f;
    std::memcpy(&id, ids + v * stride, sizeof id);
    if (!(id >= 0.0f && id < static_cast<float>(kMaxVertexIds)) || id != std::floor(id)) {
      bad_glb(std::string(kVertexAttribute) + " of vertex " + std::to_string(v) +
              " is not a vertex number");
    }
    values[v] = static_cast<std::uint32_t>(id);
  }
  std::vector<std::uint32_t> distinct = values;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  for (std::size_t v = 0; v < count; ++v) {
    out.vertex[v] = static_cast<std::uint32_t>(
        std::lower_bound(distinct.begin(), distinct.end(), values[v]) - distinct.begin());
  }
  out.count = distinct.size();
  return out;
}

}  // namespace

std::optional<GlbSkin> decode_glb_skin(std::string_view bytes, std::size_t mesh_index) {
  const tinygltf::Model model = load_glb(bytes);
  if (model.skins.empty()) return std::nullopt;
  const tinygltf::Primitive* prim = triangle_primitive(model, mesh_index);
  if (prim == nullptr || prim->attributes.count("JOINTS_0") == 0 ||
      prim->attributes.count("WEIGHTS_0") == 0) {
    return std::nullopt;
  }
  const Welding weld = welding(model, *prim);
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
  if (count != weld.vertex.size()) bad_glb("JOINTS_0 has not one value a vertex");
  out.skin.resize(weld.count);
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
      out.skin[weld.vertex[v]].joints[k] = joint;
      out.skin[weld.vertex[v]].weights[k] = weight;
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

namespace {

// The primitive's colours from COLOR_0, one per file vertex.
VertexColours colour_attribute(const tinygltf::Model& model, const tinygltf::Primitive& prim) {
  const int index = prim.attributes.at("COLOR_0");
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size())
    bad_glb("COLOR_0's accessor does not exist");
  const int type = model.accessors[static_cast<std::size_t>(index)].type;
  if (type != TINYGLTF_TYPE_VEC3 && type != TINYGLTF_TYPE_VEC4) bad_glb("COLOR_0 is not VEC3/4");
  std::size_t count = 0, stride = 0;
  int component = 0;
  const unsigned char* c = accessor_data(model, index, type, count, stride, component);
  if (count != position_count(model, prim)) bad_glb("COLOR_0 has not one colour a vertex");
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

// The largest texture decode_glb_colours decodes (the booth writes at most 8192 a side).
constexpr long kMaxTextureTexels = 8192L * 8192L;

// The JPEG baseColorTexture of the primitive's material, decoded; empty without one.
Texture base_colour_texture(const tinygltf::Model& model, const tinygltf::Primitive& prim) {
  if (prim.material < 0 || static_cast<std::size_t>(prim.material) >= model.materials.size()) {
    return {};
  }
  const int t = model.materials[static_cast<std::size_t>(prim.material)]
                    .pbrMetallicRoughness.baseColorTexture.index;
  if (t < 0) return {};
  if (static_cast<std::size_t>(t) >= model.textures.size())
    bad_glb("a texture that does not exist");
  const int i = model.textures[static_cast<std::size_t>(t)].source;
  if (i < 0 || static_cast<std::size_t>(i) >= model.images.size())
    bad_glb("an image that does not exist");
  const tinygltf::Image& image = model.images[static_cast<std::size_t>(i)];
  if (image.mimeType != "image/jpeg" || image.bufferView < 0) return {};  // not the booth's kind
  if (static_cast<std::size_t>(image.bufferView) >= model.bufferViews.size()) {
    bad_glb("the base colour texture's buffer view does not exist");
  }
  const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(image.bufferView)];
  if (view.buffer < 0 || static_cast<std::size_t>(view.buffer) >= model.buffers.size() ||
      !view_within(view, model.buffers[static_cast<std::size_t>(view.buffer)].data.size())) {
    bad_glb("the base colour texture's buffer view runs past its buffer");
  }
  const std::vector<unsigned char>& data =
      model.buffers[static_cast<std::size_t>(view.buffer)].data;
  const std::span<const std::uint8_t> jpeg(data.data() + view.byteOffset, view.byteLength);
  Texture out;
  try {
    const JpegSize size = jpeg_size(jpeg);
    if (size.width <= 0 || size.height <= 0 ||
        static_cast<long>(size.width) * size.height > kMaxTextureTexels) {
      bad_glb("a texture of " + std::to_string(size.width) + "x" + std::to_string(size.height));
    }
    out.width = size.width;
    out.height = size.height;
    out.rgb.resize(static_cast<std::size_t>(size.width) * static_cast<std::size_t>(size.height) *
                   3);
    decode_jpeg(jpeg, size.width, size.height, out.rgb);
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const MeshIoError*>(&e) != nullptr) throw;
    bad_glb(std::string("the base colour texture: ") + e.what());
  }
  return out;
}

// The texture sampled at each file vertex's TEXCOORD_0.
VertexColours sampled_colours(const tinygltf::Model& model, const tinygltf::Primitive& prim,
                              const Texture& texture) {
  if (prim.attributes.count("TEXCOORD_0") == 0) bad_glb("a texture without TEXCOORD_0");
  std::size_t count = 0, stride = 0;
  int component = 0;
  const unsigned char* uv = accessor_data(model, prim.attributes.at("TEXCOORD_0"),
                                          TINYGLTF_TYPE_VEC2, count, stride, component);
  if (component != TINYGLTF_COMPONENT_TYPE_FLOAT || count != position_count(model, prim)) {
    bad_glb("TEXCOORD_0 is not one float vec2 a vertex");
  }
  VertexColours out(count);
  for (std::size_t v = 0; v < count; ++v) {
    float t[2];
    std::memcpy(t, uv + v * stride, sizeof t);
    if (!std::isfinite(t[0]) || !std::isfinite(t[1])) bad_glb("a texture coordinate is not finite");
    out[v] = sample_gltf_texture(texture, Vec2f(t[0], t[1]));
  }
  return out;
}

}  // namespace

VertexColours decode_glb_colours(std::string_view bytes, std::size_t mesh_index) {
  const tinygltf::Model model = load_glb(bytes);
  const tinygltf::Primitive* prim = triangle_primitive(model, mesh_index);
  if (prim == nullptr) return {};
  VertexColours per_file_vertex;
  if (prim->attributes.count("COLOR_0") != 0) {
    per_file_vertex = colour_attribute(model, *prim);
  } else if (const Texture texture = base_colour_texture(model, *prim); !texture.empty()) {
    per_file_vertex = sampled_colours(model, *prim, texture);
  } else {
    return {};
  }
  // Each mesh vertex: the mean of its copies'.
  const Welding weld = welding(model, *prim);
  std::vector<std::array<double, 4>> sum(weld.count, {0.0, 0.0, 0.0, 0.0});
  for (std::size_t v = 0; v < per_file_vertex.size(); ++v) {
    std::array<double, 4>& s = sum[weld.vertex[v]];
    s[0] += per_file_vertex[v].r;
    s[1] += per_file_vertex[v].g;
    s[2] += per_file_vertex[v].b;
    s[3] += 1.0;
  }
  VertexColours out(weld.count);
  for (std::size_t v = 0; v < weld.count; ++v) {
    const auto channel = [&](int c) {
      return static_cast<std::uint8_t>(std::lround(sum[v][c] / std::max(sum[v][3], 1.0)));
    };
    out[v] = {channel(0), channel(1), channel(2)};
  }
  return out;
}

TriMesh decode_glb(std::string_view bytes, std::size_t mesh_index) {
  const tinygltf::Model model = load_glb(bytes);
  const tinygltf::Primitive* prim = triangle_primitive(model, mesh_index);
  if (prim == nullptr) {
    bad_glb("mesh \"" + model.meshes[mesh_index].name + "\" has no triangle primitive");
  }
  const std::string& name = model.meshes[mesh_index].name;
  const Welding weld = welding(model, *prim);

  TriMesh out;
  std::size_t count = 0, stride = 0;
  int component = 0;
  const unsigned char* p = accessor_data(model, prim->attributes.at("POSITION"), TINYGLTF_TYPE_VEC3,
                                         count, stride, component);
  if (component != TINYGLTF_COMPONENT_TYPE_FLOAT) bad_glb("POSITION is not float");
  out.positions.resize(weld.count);
  for (std::size_t i = 0; i < count; ++i) {
    float xyz[3];
    std::memcpy(xyz, p + i * stride, sizeof xyz);
    const Vec3f position(xyz[0], xyz[1], xyz[2]);
    if (!position.allFinite()) bad_glb("vertex " + std::to_string(i) + " is not finite");
    out.positions[weld.vertex[i]] = position;
  }
  const std::size_t file_vertices = count;
  if (prim->indices < 0) bad_glb("mesh \"" + name + "\" has no indices");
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
    if (v >= file_vertices) {
      bad_glb("index " + std::to_string(v) + " is past the " + std::to_string(file_vertices) +
              " vertices");
    }
    out.faces[i / 3][i % 3] = weld.vertex[v];
  }
  return out;
}

}  // namespace booth::core

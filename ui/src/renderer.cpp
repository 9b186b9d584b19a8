// SPDX-License-Identifier: Apache-2.0
// The mesh renderer: one EGL context on the render thread, a clay shader, a multisampled
// framebuffer resolved and read back. See renderer.hpp for what the picture is.

#include "booth/ui/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "booth/core/gltf_writer.hpp"
#include "booth/ui/draw_order.hpp"
#include "egl_context.hpp"
#include "gl_objects.hpp"
#include "render_thread.hpp"

namespace booth::ui {

namespace gl {

void check(const char* what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  const char* name = e == GL_INVALID_ENUM                    ? "GL_INVALID_ENUM"
                     : e == GL_INVALID_VALUE                 ? "GL_INVALID_VALUE"
                     : e == GL_INVALID_OPERATION             ? "GL_INVALID_OPERATION"
                     : e == GL_OUT_OF_MEMORY                 ? "GL_OUT_OF_MEMORY"
                     : e == GL_INVALID_FRAMEBUFFER_OPERATION ? "GL_INVALID_FRAMEBUFFER_OPERATION"
                                                             : "unknown";
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", e);
  throw RenderError(std::string(what) + ": GL error " + code + " (" + name + ")");
}

namespace {
Shader compile(GLenum type, const char* source) {
  Shader s(glCreateShader(type));
  glShaderSource(s.get(), 1, &source, nullptr);
  glCompileShader(s.get());
  GLint ok = GL_FALSE;
  glGetShaderiv(s.get(), GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {};
    glGetShaderInfoLog(s.get(), sizeof log, nullptr, log);
    throw RenderError(std::string("compile ") + (type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                      " shader: " + log);
  }
  return s;
}
}  // namespace

Program build_program(const char* vertex_source, const char* fragment_source) {
  const Shader vs = compile(GL_VERTEX_SHADER, vertex_source);
  const Shader fs = compile(GL_FRAGMENT_SHADER, fragment_source);
  Program p(glCreateProgram());
  glAttachShader(p.get(), vs.get());
  glAttachShader(p.get(), fs.get());
  glLinkProgram(p.get());
  GLint ok = GL_FALSE;
  glGetProgramiv(p.get(), GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    char log[2048] = {};
    glGetProgramInfoLog(p.get(), sizeof log, nullptr, log);
    throw RenderError(std::string("link shader program: ") + log);
  }
  return p;
}

}  // namespace gl

namespace {

// Attribute 6 is the vertex's colour (sRGB, 0..1), multiplied with u_clay: a mesh without colours
// draws with the constant (1, 1, 1) there (kColourAttribute below), so in u_clay alone.
constexpr const char* kVertexShader = R"(#version 300 es
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 6) in vec3 a_colour;
uniform mat4 u_view_projection;
uniform mat3 u_view_rotation;
out vec3 v_normal;
out vec3 v_colour;
void main() {
  v_normal = u_view_rotation * a_normal;
  v_colour = a_colour;
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

// Two lights fixed to the camera (a key from the upper left, a weaker fill from the right), an
// ambient term and a faint highlight: enough to read the shape of a face and of a silhouette.
constexpr const char* kFragmentShader = R"(#version 300 es
precision highp float;
in vec3 v_normal;
in vec3 v_colour;
uniform vec3 u_clay;
out vec4 o_colour;
void main() {
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
  const vec3 key = normalize(vec3(-0.45, 0.55, 0.70));
  const vec3 fill = normalize(vec3(0.70, 0.05, 0.45));
  float light = 0.20 + 0.70 * max(dot(n, key), 0.0) + 0.25 * max(dot(n, fill), 0.0);
  float highlight = 0.12 * pow(max(dot(n, normalize(key + vec3(0.0, 0.0, 1.0))), 0.0), 24.0);
  o_colour = vec4(min(u_clay * v_colour * light + highlight, vec3(1.0)), 1.0);
}
)";

// The crowd's: every instance rotated about +Y by its heading, scaled, and set on the floor.
constexpr const char* kInstancedVertexShader = R"(#version 300 es
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_instance;  // x, z, heading, scale
layout(location = 6) in vec3 a_colour;
uniform mat4 u_view_projection;
uniform mat3 u_view_rotation;
out vec3 v_normal;
out vec3 v_colour;
void main() {
  v_colour = a_colour;
  float c = cos(a_instance.z), s = sin(a_instance.z);
  mat3 turn = mat3(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c);
  vec3 p = turn * (a_position * a_instance.w) + vec3(a_instance.x, 0.0, a_instance.y);
  v_normal = u_view_rotation * (turn * a_normal);
  gl_Position = u_view_projection * vec4(p, 1.0);
}
)";

// The crowd's skinned meshes: the same, after linear blend skinning with the instance's pose
// (joint j's matrix of pose r: texels 4j .. 4j+3 of row r, its columns).
constexpr const char* kSkinnedVertexShader = R"(#version 300 es
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_instance;  // x, z, heading, scale
layout(location = 3) in uvec4 a_joints;
layout(location = 4) in vec4 a_weights;
layout(location = 5) in float a_pose;
layout(location = 6) in vec3 a_colour;
uniform mat4 u_view_projection;
uniform mat3 u_view_rotation;
uniform highp sampler2D u_poses;
out vec3 v_normal;
out vec3 v_colour;
mat4 bone(uint j, int row) {
  int x = int(j) * 4;
  return mat4(texelFetch(u_poses, ivec2(x, row), 0), texelFetch(u_poses, ivec2(x + 1, row), 0),
              texelFetch(u_poses, ivec2(x + 2, row), 0), texelFetch(u_poses, ivec2(x + 3, row), 0));
}
void main() {
  v_colour = a_colour;
  int row = int(a_pose + 0.5);
  mat4 skin = a_weights.x * bone(a_joints.x, row) + a_weights.y * bone(a_joints.y, row) +
              a_weights.z * bone(a_joints.z, row) + a_weights.w * bone(a_joints.w, row);
  vec3 local = (skin * vec4(a_position, 1.0)).xyz;
  vec3 normal = mat3(skin) * a_normal;
  float c = cos(a_instance.z), s = sin(a_instance.z);
  mat3 turn = mat3(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c);
  vec3 p = turn * (local * a_instance.w) + vec3(a_instance.x, 0.0, a_instance.y);
  v_normal = u_view_rotation * (turn * normal);
  gl_Position = u_view_projection * vec4(p, 1.0);
}
)";

constexpr GLuint kColourAttribute = 6;
constexpr int kSamples = 4;
constexpr std::size_t kVertexCache = 16;  // vertices; what Tipsify orders faces for
constexpr double kFovYDeg = 30.0;
constexpr double kMargin = 0.04;

struct Camera {
  Eigen::Matrix4f view_projection;
  Eigen::Matrix3f rotation;  // world to camera
};

Eigen::Vector3d view_direction(View v) {
  // From the frame's centre toward the camera.
  constexpr double kPi = 3.14159265358979323846;
  switch (v) {
    case View::kFront:
      return {0.0, 0.0, 1.0};
    case View::kSide:
      return {1.0, 0.0, 0.0};
    case View::kThreeQuarter: {
      const double az = 45.0 * kPi / 180.0, el = 15.0 * kPi / 180.0;
      return {std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el)};
    }
  }
  return {0.0, 0.0, 1.0};
}

Camera fit_camera(const core::Aabb& box, View v, double aspect) {
  const Eigen::Vector3d lo = box.min.cast<double>(), hi = box.max.cast<double>();
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const Eigen::Vector3d back = view_direction(v);  // camera's +Z
  const Eigen::Vector3d right = Eigen::Vector3d::UnitY().cross(back).normalized();
  const Eigen::Vector3d up = back.cross(right);
  const double tan_v = std::tan(0.5 * kFovYDeg * 3.14159265358979323846 / 180.0);
  const double tan_h = tan_v * aspect;
  // Nearest distance at which every corner of the box projects inside the margin.
  double distance = 0.0;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                            (i & 4) ? hi.z() : lo.z());
    const Eigen::Vector3d rel = p - centre;
    const double z = rel.dot(back);
    distance = std::max(distance, z + std::abs(rel.dot(right)) / (tan_h * (1.0 - kMargin)));
    distance = std::max(distance, z + std::abs(rel.dot(up)) / (tan_v * (1.0 - kMargin)));
  }
  const double radius = 0.5 * (hi - lo).norm();
  const double near = std::max(distance - radius * 1.01, distance * 1e-3);
  const double far = distance + radius * 1.01;
  const Eigen::Vector3d eye = centre + distance * back;

  Eigen::Matrix3d rot;
  rot.row(0) = right.transpose();
  rot.row(1) = up.transpose();
  rot.row(2) = back.transpose();
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.topLeftCorner<3, 3>() = rot;
  view.topRightCorner<3, 1>() = -rot * eye;
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  proj(0, 0) = 1.0 / tan_h;
  proj(1, 1) = 1.0 / tan_v;
  proj(2, 2) = -(far + near) / (far - near);
  proj(2, 3) = -2.0 * far * near / (far - near);
  proj(3, 2) = -1.0;
  return {(proj * view).cast<float>(), rot.cast<float>()};
}

Camera look_at(const core::Vec3f& eye_f, const core::Vec3f& target_f, double fov_y_deg,
               double aspect, double near, double far) {
  const Eigen::Vector3d eye = eye_f.cast<double>(), target = target_f.cast<double>();
  Eigen::Vector3d back = eye - target;
  if (!(back.norm() > 0.0)) back = Eigen::Vector3d::UnitZ();
  back.normalize();
  Eigen::Vector3d right = Eigen::Vector3d::UnitY().cross(back);
  if (!(right.norm() > 1e-9)) right = Eigen::Vector3d::UnitX();  // looking straight down or up
  right.normalize();
  const Eigen::Vector3d up = back.cross(right);
  const double tan_v = std::tan(0.5 * fov_y_deg * 3.14159265358979323846 / 180.0);
  Eigen::Matrix3d rot;
  rot.row(0) = right.transpose();
  rot.row(1) = up.transpose();
  rot.row(2) = back.transpose();
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.topLeftCorner<3, 3>() = rot;
  view.topRightCorner<3, 1>() = -rot * eye;
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  proj(0, 0) = 1.0 / (tan_v * aspect);
  proj(1, 1) = 1.0 / tan_v;
  proj(2, 2) = -(far + near) / (far - near);
  proj(2, 3) = -2.0 * far * near / (far - near);
  proj(3, 2) = -1.0;
  return {(proj * view).cast<float>(), rot.cast<float>()};
}

// A mesh on the GPU for instanced drawing: vertices, indices and its instance buffer.
struct GpuMesh {
  gl::VertexArray vao;
  gl::Buffer vertices, indices, instances;
  std::size_t faces = 0;
  GLenum cull = GL_NONE;  // the faces that cannot be seen: GL_BACK, GL_FRONT or none
  bool skinned = false;   // upload_skinned_mesh: joints and weights, and its poses' texture
  gl::Buffer skin;
  gl::Texture poses;
};

// The checks of a skinned upload (see renderer.hpp).
void check_skinned(const core::TriMesh& mesh, const SkinnedUpload& s) {
  if (s.skin == nullptr || s.skin->size() != mesh.positions.size()) {
    throw std::invalid_argument("upload skinned mesh: one skin a vertex is needed");
  }
  if (s.joints == 0 || s.poses.empty() || s.poses.size() % s.joints != 0) {
    throw std::invalid_argument("upload skinned mesh: " + std::to_string(s.poses.size()) +
                                " matrices are not whole poses of " + std::to_string(s.joints) +
                                " joints");
  }
  for (const core::VertexSkin& v : *s.skin) {
    for (std::size_t k = 0; k < core::kSkinInfluences; ++k) {
      if (v.weights[k] > 0.0f && v.joints[k] >= s.joints) {
        throw std::invalid_argument("upload skinned mesh: joint " + std::to_string(v.joints[k]) +
                                    " beyond the " + std::to_string(s.joints) + " of the poses");
      }
    }
  }
}

// The multisampled framebuffer and its resolve target, kept while the size stays.
struct Target {
  int width = 0, height = 0;
  gl::Renderbuffer ms_colour, ms_depth, colour;
  gl::Framebuffer ms_fbo, fbo;
};

Target make_target(int width, int height) {
  Target t;
  t.width = width;
  t.height = height;
  t.ms_colour = gl::make_renderbuffer();
  t.ms_depth = gl::make_renderbuffer();
  t.colour = gl::make_renderbuffer();
  t.ms_fbo = gl::make_framebuffer();
  t.fbo = gl::make_framebuffer();
  glBindRenderbuffer(GL_RENDERBUFFER, t.ms_colour.get());
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_RGBA8, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, t.ms_depth.get());
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_DEPTH_COMPONENT24, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, t.colour.get());
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, t.ms_fbo.get());
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                            t.ms_colour.get());
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t.ms_depth.get());
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw RenderError("the driver refused a " + std::to_string(width) + "x" +
                      std::to_string(height) + " framebuffer with " + std::to_string(kSamples) +
                      "x multisampling (too little memory for it?): render a smaller image");
  }
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo.get());
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t.colour.get());
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw RenderError("the driver refused a " + std::to_string(width) + "x" +
                      std::to_string(height) + " resolve framebuffer: render a smaller image");
  }
  gl::check("render: make the framebuffers");
  return t;
}

// Resolves the multisampled frame and reads it back, top row first.
Image read_back(const Target& t) {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, t.ms_fbo.get());
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t.fbo.get());
  glBlitFramebuffer(0, 0, t.width, t.height, 0, 0, t.width, t.height, GL_COLOR_BUFFER_BIT,
                    GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, t.fbo.get());
  Image flipped(t.width, t.height);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, t.width, t.height, GL_RGBA, GL_UNSIGNED_BYTE, flipped.rgba.data());
  gl::check("render: read the pixels");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  // GL's rows run bottom-up, the image's top-down.
  Image out(t.width, t.height);
  for (int y = 0; y < t.height; ++y) {
    std::copy_n(flipped.pixel(0, t.height - 1 - y), 4 * std::size_t(t.width), out.pixel(0, y));
  }
  return out;
}

std::vector<float> interleave(const core::TriMesh& mesh) {
  const std::vector<core::Vec3f> normals = core::vertex_normals(mesh);
  std::vector<float> vertices;
  vertices.reserve(6 * mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int c = 0; c < 3; ++c) vertices.push_back(mesh.positions[i][c]);
    for (int c = 0; c < 3; ++c) vertices.push_back(normals[i][c]);
  }
  return vertices;
}

// What lives on the render thread: the context and the program (destroyed in reverse order).
struct GlState {
  EglContext egl;
  gl::Program program;
  GLint u_view_projection = -1, u_view_rotation = -1, u_clay = -1;
  GLint max_renderbuffer = 0;
  std::string description;
  gl::Program instanced;
  GLint i_view_projection = -1, i_view_rotation = -1, i_clay = -1;
  gl::Program skinned;
  GLint s_view_projection = -1, s_view_rotation = -1, s_clay = -1, s_poses = -1;
  std::vector<std::unique_ptr<GpuMesh>> meshes;  // by MeshId - 1; null once released
  std::optional<Target> scene_target;

  GlState() {
    program = gl::build_program(kVertexShader, kFragmentShader);
    instanced = gl::build_program(kInstancedVertexShader, kFragmentShader);
    skinned = gl::build_program(kSkinnedVertexShader, kFragmentShader);
    s_view_projection = glGetUniformLocation(skinned.get(), "u_view_projection");
    s_view_rotation = glGetUniformLocation(skinned.get(), "u_view_rotation");
    s_clay = glGetUniformLocation(skinned.get(), "u_clay");
    s_poses = glGetUniformLocation(skinned.get(), "u_poses");
    i_view_projection = glGetUniformLocation(instanced.get(), "u_view_projection");
    i_view_rotation = glGetUniformLocation(instanced.get(), "u_view_rotation");
    i_clay = glGetUniformLocation(instanced.get(), "u_clay");
    u_view_projection = glGetUniformLocation(program.get(), "u_view_projection");
    u_view_rotation = glGetUniformLocation(program.get(), "u_view_rotation");
    u_clay = glGetUniformLocation(program.get(), "u_clay");
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_renderbuffer);
    GLint max_samples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    gl::check("set up the renderer");
    if (max_samples < kSamples) {
      // A display the renderer cannot use (softpipe under qemu-user): as good as none here.
      throw NoDisplayError("set up the renderer: the driver offers " + std::to_string(max_samples) +
                           " samples, the renderer needs " + std::to_string(kSamples));
    }
    const auto str = [](GLenum e) {
      const auto* s = reinterpret_cast<const char*>(glGetString(e));
      return std::string(s != nullptr ? s : "?");
    };
    description = str(GL_RENDERER) + ", " + str(GL_VERSION) + ", " + egl.platform();
  }

  Image draw(const core::TriMesh& mesh, const RenderOptions& o, const core::Aabb& frame) {
    if (o.width > max_renderbuffer || o.height > max_renderbuffer) {
      throw std::invalid_argument("render: " + std::to_string(o.width) + "x" +
                                  std::to_string(o.height) + " is over the driver's " +
                                  std::to_string(max_renderbuffer) + " a side");
    }
    // Interleaved position + normal; the normals the .glb files carry.
    const std::vector<float> vertices = interleave(mesh);
    const gl::VertexArray vao = gl::make_vertex_array();
    const gl::Buffer vbo = gl::make_buffer();
    const gl::Buffer ibo = gl::make_buffer();
    glBindVertexArray(vao.get());
    glBindBuffer(GL_ARRAY_BUFFER, vbo.get());
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)),
                 vertices.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo.get());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(mesh.faces.size() * sizeof(core::Face)), mesh.faces.data(),
                 GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));
    const gl::Buffer colours = gl::make_buffer();
    const bool coloured = !o.colours.empty();
    if (coloured) {
      glBindBuffer(GL_ARRAY_BUFFER, colours.get());
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(o.colours.size() * sizeof(core::Rgb8)),
                   o.colours.data(), GL_STATIC_DRAW);
      glEnableVertexAttribArray(kColourAttribute);
      glVertexAttribPointer(kColourAttribute, 3, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(core::Rgb8),
                            nullptr);
    } else {
      glDisableVertexAttribArray(kColourAttribute);
      glVertexAttrib3f(kColourAttribute, 1.0f, 1.0f, 1.0f);
    }
    gl::check("render: upload the mesh");

    const Target target = make_target(o.width, o.height);
    glBindFramebuffer(GL_FRAMEBUFFER, target.ms_fbo.get());
    glViewport(0, 0, o.width, o.height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    glClearColor(float(o.background.r) / 255.0f, float(o.background.g) / 255.0f,
                 float(o.background.b) / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const Camera cam = fit_camera(frame, o.view, double(o.width) / double(o.height));
    glUseProgram(program.get());
    glUniformMatrix4fv(u_view_projection, 1, GL_FALSE, cam.view_projection.data());
    glUniformMatrix3fv(u_view_rotation, 1, GL_FALSE, cam.rotation.data());
    const Rgb clay = coloured ? Rgb{255, 255, 255} : o.clay;  // colours: as they are
    glUniform3f(u_clay, float(clay.r) / 255.0f, float(clay.g) / 255.0f, float(clay.b) / 255.0f);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * mesh.faces.size()), GL_UNSIGNED_INT,
                   nullptr);
    gl::check("render: draw");

    Image out = read_back(target);
    glBindVertexArray(0);
    return out;
  }

  MeshId upload(const core::TriMesh& mesh) {
    auto m = std::make_unique<GpuMesh>();
    const std::vector<float> vertices = interleave(mesh);
    m->vao = gl::make_vertex_array();
    m->vertices = gl::make_buffer();
    m->indices = gl::make_buffer();
    m->instances = gl::make_buffer();
    m->faces = mesh.faces.size();
    const HiddenFaces hidden = hidden_faces(mesh);
    m->cull = hidden == HiddenFaces::kBack    ? GL_BACK
              : hidden == HiddenFaces::kFront ? GL_FRONT
                                              : GL_NONE;
    // Scanned and simplified meshes come in no useful face order (about 1.3 vertex transforms
    // per face); reordered, every instance costs the vertex stage about half as much.
    const std::vector<core::Face> faces =
        cache_ordered_faces(mesh.faces, mesh.positions.size(), kVertexCache);
    glBindVertexArray(m->vao.get());
    glBindBuffer(GL_ARRAY_BUFFER, m->vertices.get());
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)),
                 vertices.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m->indices.get());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(faces.size() * sizeof(core::Face)), faces.data(),
                 GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));
    glBindBuffer(GL_ARRAY_BUFFER, m->instances.get());
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, sizeof(Instance), nullptr);
    glVertexAttribDivisor(2, 1);
    glBindVertexArray(0);
    gl::check("upload mesh");
    meshes.push_back(std::move(m));
    return static_cast<MeshId>(meshes.size());
  }

  // upload(), then the skin (joints and weights a vertex, in the vertex order the mesh keeps) and
  // the poses' texture, and the attributes the skinned program reads.
  MeshId upload_skinned(const core::TriMesh& mesh, const SkinnedUpload& s) {
    const MeshId id = upload(mesh);
    GpuMesh& m = *meshes[id - 1];
    m.skinned = true;
    struct SkinVertex {
      std::uint16_t joints[4];
      float weights[4];
    };
    std::vector<SkinVertex> data(mesh.positions.size());
    for (std::size_t v = 0; v < data.size(); ++v) {
      for (std::size_t k = 0; k < 4; ++k) {
        data[v].joints[k] = (*s.skin)[v].weights[k] > 0.0f ? (*s.skin)[v].joints[k] : 0;
        data[v].weights[k] = (*s.skin)[v].weights[k];
      }
    }
    m.skin = gl::make_buffer();
    glBindVertexArray(m.vao.get());
    glBindBuffer(GL_ARRAY_BUFFER, m.skin.get());
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(SkinVertex)),
                 data.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(3);
    glVertexAttribIPointer(3, 4, GL_UNSIGNED_SHORT, sizeof(SkinVertex), nullptr);
    glEnableVertexAttribArray(4);
    glVertexAttribPointer(4, 4, GL_FLOAT, GL_FALSE, sizeof(SkinVertex),
                          reinterpret_cast<const void*>(offsetof(SkinVertex, weights)));
    glBindBuffer(GL_ARRAY_BUFFER, m.instances.get());
    glEnableVertexAttribArray(5);
    glVertexAttribPointer(5, 1, GL_FLOAT, GL_FALSE, sizeof(Instance),
                          reinterpret_cast<const void*>(offsetof(Instance, pose)));
    glVertexAttribDivisor(5, 1);
    glBindVertexArray(0);
    // Column-major matrices: joint j's columns are texels 4j .. 4j+3 of its pose's row.
    const std::size_t rows = s.poses.size() / s.joints;
    std::vector<float> texels;
    texels.reserve(16 * s.poses.size());
    for (const Eigen::Matrix4f& mat : s.poses)
      texels.insert(texels.end(), mat.data(), mat.data() + 16);
    m.poses = gl::make_texture();
    glBindTexture(GL_TEXTURE_2D, m.poses.get());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, static_cast<GLsizei>(4 * s.joints),
                 static_cast<GLsizei>(rows), 0, GL_RGBA, GL_FLOAT, texels.data());
    glBindTexture(GL_TEXTURE_2D, 0);
    gl::check("upload skinned mesh");
    return id;
  }

  GpuMesh& mesh_of(MeshId id) {
    if (id == 0 || id > meshes.size() || !meshes[id - 1]) {
      throw std::invalid_argument("draw scene: mesh id " + std::to_string(id) + " is not uploaded");
    }
    return *meshes[id - 1];
  }

  SceneStats draw_scene(const Scene& scene, int width, int height, Image* out) {
    if (width > max_renderbuffer || height > max_renderbuffer) {
      throw std::invalid_argument("draw scene: " + std::to_string(width) + "x" +
                                  std::to_string(height) + " is over the driver's " +
                                  std::to_string(max_renderbuffer) + " a side");
    }
    for (const Batch& b : scene.batches) (void)mesh_of(b.mesh);
    if (!scene_target || scene_target->width != width || scene_target->height != height) {
      scene_target.reset();
      scene_target = make_target(width, height);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, scene_target->ms_fbo.get());
    glViewport(0, 0, width, height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    glClearColor(float(scene.background.r) / 255.0f, float(scene.background.g) / 255.0f,
                 float(scene.background.b) / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const Camera cam = look_at(scene.eye, scene.target, scene.fov_y_deg,
                               double(width) / double(height), scene.near_m, scene.far_m);
    glUseProgram(skinned.get());
    glUniformMatrix4fv(s_view_projection, 1, GL_FALSE, cam.view_projection.data());
    glUniformMatrix3fv(s_view_rotation, 1, GL_FALSE, cam.rotation.data());
    glUniform1i(s_poses, 0);
    glUseProgram(instanced.get());
    glVertexAttrib3f(kColourAttribute, 1.0f, 1.0f, 1.0f);  // every batch in its own clay
    glUniformMatrix4fv(i_view_projection, 1, GL_FALSE, cam.view_projection.data());
    glUniformMatrix3fv(i_view_rotation, 1, GL_FALSE, cam.rotation.data());
    bool skinning = false;  // which program is in use
    SceneStats stats;
    GLenum culling = GL_NONE;  // as set above
    for (const Batch& b : scene.batches) {
      if (b.instances.empty()) continue;
      GpuMesh& m = mesh_of(b.mesh);
      if (m.cull != culling) {
        if (m.cull == GL_NONE) {
          glDisable(GL_CULL_FACE);
        } else {
          glEnable(GL_CULL_FACE);
          glCullFace(m.cull);
        }
        culling = m.cull;
      }
      if (m.skinned != skinning) {
        glUseProgram(m.skinned ? skinned.get() : instanced.get());
        skinning = m.skinned;
      }
      if (m.skinned) {
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, m.poses.get());
      }
      glBindVertexArray(m.vao.get());
      glBindBuffer(GL_ARRAY_BUFFER, m.instances.get());
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(b.instances.size() * sizeof(Instance)),
                   b.instances.data(), GL_STREAM_DRAW);
      glUniform3f(m.skinned ? s_clay : i_clay, float(b.colour.r) / 255.0f,
                  float(b.colour.g) / 255.0f, float(b.colour.b) / 255.0f);
      glDrawElementsInstanced(GL_TRIANGLES, static_cast<GLsizei>(3 * m.faces), GL_UNSIGNED_INT,
                              nullptr, static_cast<GLsizei>(b.instances.size()));
      ++stats.draw_calls;
      stats.instances += b.instances.size();
      stats.triangles += m.faces * b.instances.size();
    }
    glBindVertexArray(0);
    gl::check("draw scene");
    if (out != nullptr) {
      *out = read_back(*scene_target);
    } else {
      glFinish();
    }
    return stats;
  }
};

}  // namespace

std::string_view view_name(View view) {
  switch (view) {
    case View::kFront:
      return "front";
    case View::kThreeQuarter:
      return "three-quarter";
    case View::kSide:
      return "side";
  }
  return "unknown";
}

std::optional<View> parse_view(std::string_view name) {
  for (const View v : kAllViews) {
    if (view_name(v) == name) return v;
  }
  return std::nullopt;
}

struct Renderer::Impl {
  RenderThread thread;             // first in, last out: the state is torn down on it
  std::unique_ptr<GlState> state;  // touched only by jobs on `thread`
};

Renderer::Renderer() : impl_(std::make_unique<Impl>()) {
  impl_->thread.run([this] { impl_->state = std::make_unique<GlState>(); });
}

Renderer::~Renderer() {
  impl_->thread.run([this] { impl_->state.reset(); });
}

namespace {

void check_uploadable(const core::TriMesh& mesh) {
  if (mesh.faces.empty()) throw std::invalid_argument("upload mesh: the mesh has no faces");
  for (const core::Face& f : mesh.faces) {
    for (const std::uint32_t v : f) {
      if (v >= mesh.positions.size()) {
        throw std::invalid_argument("upload mesh: a face references vertex " + std::to_string(v) +
                                    " of " + std::to_string(mesh.positions.size()));
      }
    }
  }
}

}  // namespace

MeshId Renderer::upload_mesh(const core::TriMesh& mesh) {
  check_uploadable(mesh);
  return impl_->thread.run([&] { return impl_->state->upload(mesh); });
}

MeshId Renderer::upload_skinned_mesh(const core::TriMesh& mesh, const SkinnedUpload& skin) {
  check_uploadable(mesh);
  check_skinned(mesh, skin);
  return impl_->thread.run([&] { return impl_->state->upload_skinned(mesh, skin); });
}

void Renderer::release_mesh(MeshId id) {
  impl_->thread.run([&] {
    if (id != 0 && id <= impl_->state->meshes.size()) impl_->state->meshes[id - 1].reset();
  });
}

std::string render_size_problem(int width, int height) {
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide) {
    return "each side must be 1.." + std::to_string(kMaxImageSide);
  }
  const long long pixels = static_cast<long long>(width) * height;
  if (pixels > kMaxRenderPixels) {
    return std::to_string(pixels) + " pixels, more than the " + std::to_string(kMaxRenderPixels) +
           " a render target may have (its 4x multisampled buffers take 32 bytes a pixel)";
  }
  return {};
}

SceneStats Renderer::draw_scene(const Scene& scene, int width, int height, Image* out) {
  if (const std::string why = render_size_problem(width, height); !why.empty()) {
    throw std::invalid_argument("draw scene: size " + std::to_string(width) + "x" +
                                std::to_string(height) + ": " + why);
  }
  return impl_->thread.run([&] { return impl_->state->draw_scene(scene, width, height, out); });
}

const std::string& Renderer::description() const {
  return impl_->state->description;
}

Image Renderer::render(const core::TriMesh& mesh, const RenderOptions& options) {
  if (mesh.faces.empty()) throw std::invalid_argument("render: the mesh has no faces");
  if (const std::string why = render_size_problem(options.width, options.height); !why.empty()) {
    throw std::invalid_argument("render: size " + std::to_string(options.width) + "x" +
                                std::to_string(options.height) + ": " + why);
  }
  for (const core::Face& f : mesh.faces) {
    for (const std::uint32_t v : f) {
      if (v >= mesh.positions.size()) {
        throw std::invalid_argument("render: a face references vertex " + std::to_string(v) +
                                    " of " + std::to_string(mesh.positions.size()));
      }
    }
  }
  if (!options.colours.empty() && options.colours.size() != mesh.positions.size()) {
    throw std::invalid_argument("render: " + std::to_string(options.colours.size()) +
                                " colours for " + std::to_string(mesh.positions.size()) +
                                " vertices");
  }
  const core::Aabb frame = options.frame ? *options.frame : core::bounding_box(mesh);
  if (!(frame.diagonal() > 0.0f) || !std::isfinite(frame.diagonal())) {
    throw std::invalid_argument("render: the frame box is empty or not finite");
  }
  return impl_->thread.run([&] { return impl_->state->draw(mesh, options, frame); });
}

}  // namespace booth::ui

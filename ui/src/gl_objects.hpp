// SPDX-License-Identifier: Apache-2.0
#pragma once
// RAII handles for the GL objects the renderer makes, and the checks it runs. Private to ui.
// Every handle is created and destroyed on the render thread with the context current (the
// Renderer's jobs own them from start to end).

#include <GLES3/gl3.h>

#include <string>
#include <utility>

namespace booth::ui::gl {

// One GL name with its delete function; move-only.
template <void (*Delete)(GLuint)>
class Name {
 public:
  Name() = default;
  explicit Name(GLuint id) : id_(id) {}
  ~Name() { reset(); }
  Name(Name&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  Name& operator=(Name&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  Name(const Name&) = delete;
  Name& operator=(const Name&) = delete;
  [[nodiscard]] GLuint get() const { return id_; }
  void reset() {
    if (id_ != 0) Delete(std::exchange(id_, 0));
  }

 private:
  GLuint id_ = 0;
};

inline void delete_buffer(GLuint id) {
  glDeleteBuffers(1, &id);
}
inline void delete_vertex_array(GLuint id) {
  glDeleteVertexArrays(1, &id);
}
inline void delete_framebuffer(GLuint id) {
  glDeleteFramebuffers(1, &id);
}
inline void delete_renderbuffer(GLuint id) {
  glDeleteRenderbuffers(1, &id);
}
inline void delete_texture(GLuint id) {
  glDeleteTextures(1, &id);
}
inline void delete_shader(GLuint id) {
  glDeleteShader(id);
}
inline void delete_program(GLuint id) {
  glDeleteProgram(id);
}

using Buffer = Name<delete_buffer>;
using VertexArray = Name<delete_vertex_array>;
using Framebuffer = Name<delete_framebuffer>;
using Renderbuffer = Name<delete_renderbuffer>;
using Texture = Name<delete_texture>;
using Shader = Name<delete_shader>;
using Program = Name<delete_program>;

inline Buffer make_buffer() {
  GLuint id = 0;
  glGenBuffers(1, &id);
  return Buffer(id);
}
inline VertexArray make_vertex_array() {
  GLuint id = 0;
  glGenVertexArrays(1, &id);
  return VertexArray(id);
}
inline Framebuffer make_framebuffer() {
  GLuint id = 0;
  glGenFramebuffers(1, &id);
  return Framebuffer(id);
}
inline Renderbuffer make_renderbuffer() {
  GLuint id = 0;
  glGenRenderbuffers(1, &id);
  return Renderbuffer(id);
}
inline Texture make_texture() {
  GLuint id = 0;
  glGenTextures(1, &id);
  return Texture(id);
}

// Throws RenderError "<what>: GL error 0x0505 (GL_OUT_OF_MEMORY)" when GL has an error pending.
void check(const char* what);
// Compiles and links a vertex and a fragment shader; throws RenderError with the info log.
Program build_program(const char* vertex_source, const char* fragment_source);

}  // namespace booth::ui::gl

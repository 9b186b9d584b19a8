// SPDX-License-Identifier: Apache-2.0
#pragma once
// Shaded offscreen renders of a mesh through EGL and OpenGL ES 3: surfaceless Mesa (EGL_PLATFORM_
// SURFACELESS_MESA), which uses the board's GPU through its DRM render node where there is one and
// Mesa's software rasteriser (llvmpipe) where there is none, so the same code runs in CI, on a
// laptop and on the board. One Renderer owns one EGL context on one thread of its own: every GL
// call runs there (render() hands the job over and waits), and every GL object is an RAII handle
// created and destroyed on that thread.
//
// The picture: the booth's convention (metres, +Y up, the subject facing +Z); a perspective camera
// with a 30 degree vertical field of view looking at the centre of `frame` (default: the mesh's
// bounding box), at the distance where all 8 corners of the box fit in the picture with a 4 %
// margin. Front looks along -Z (the face), side along -X (the subject's left side), three-quarter
// from 45 degrees between them and 15 degrees above. Clay-coloured, two directional lights fixed
// to the camera plus ambient, smooth per-vertex normals (core::vertex_normals: what the .glb files
// carry), both sides of a face lit (scans have holes), 4x multisampling. Deterministic: the same
// mesh and options give the same pixels on the same renderer and driver.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/core/colour.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/skin.hpp"
#include "booth/ui/image.hpp"

namespace booth::ui {

// No EGL display or GLES 3 context can be had, or a GL call failed. what() says which step and
// the EGL/GL error, e.g. "open EGL display: surfaceless Mesa: eglInitialize failed:
// EGL_NOT_INITIALIZED".
class RenderError : public booth::DeviceError {
 public:
  using booth::DeviceError::DeviceError;
};

// The one RenderError that says this machine has no renderer the booth can use: no EGL display
// with a GLES 3 context could be opened (no driver, no device), or its driver lacks what the
// renderer needs (4x multisampling; softpipe has none). Anything else (a shader that does not
// compile, a framebuffer the driver refuses) is a plain RenderError: a defect or a limit.
class NoDisplayError : public RenderError {
 public:
  using RenderError::RenderError;
};

enum class View { kFront, kThreeQuarter, kSide };
inline constexpr View kAllViews[] = {View::kFront, View::kThreeQuarter, View::kSide};

[[nodiscard]] std::string_view view_name(View view);  // "front", "three-quarter", "side"
[[nodiscard]] std::optional<View> parse_view(std::string_view name);

// The most pixels (width x height) one render target may have: its 4x multisampled colour and
// depth take 32 bytes a pixel, so 2^25 pixels (8192x4096) are 1 GiB of framebuffers. A side is
// also at most kMaxImageSide.
inline constexpr long long kMaxRenderPixels = 1LL << 25;

// The reason a width x height render target is refused ("each side must be 1..16384", "...
// pixels, more than ..."), or empty when it is one the renderer takes.
[[nodiscard]] std::string render_size_problem(int width, int height);

struct RenderOptions {
  int width = 320;  // pixels, 1..kMaxImageSide, at most kMaxRenderPixels in all
  int height = 240;
  View view = View::kThreeQuarter;
  std::optional<core::Aabb> frame;  // the box the camera fits; default: the mesh's bounding box
  Rgb background{40, 43, 48};
  Rgb clay{204, 199, 189};
  // The mesh's vertex colours (one per vertex; not owned), drawn lit in place of the clay; empty:
  // the clay. render() throws std::invalid_argument for a count that is not the vertices'.
  std::span<const core::Rgb8> colours;
};

// Scenes of many meshes (the crowd viewer): meshes uploaded once and drawn instanced.
using MeshId = std::uint32_t;

// One copy of a mesh standing on the floor: rotated by `heading` radians about +Y (0: facing +Z,
// pi/2: facing +X), scaled by `scale`, then moved to (x, 0, z). Metres. A skinned mesh
// (upload_skinned_mesh) is drawn in its pose number `pose` (0 .. poses - 1); others ignore it.
struct Instance {
  float x = 0.0f, z = 0.0f, heading = 0.0f, scale = 1.0f;
  float pose = 0.0f;
};

// A mesh's skin and the poses it can be drawn in: per pose, one skinning matrix a joint
// (core::skinning_matrices: bind pose to posed), poses one after the other.
struct SkinnedUpload {
  const core::SkinWeights* skin = nullptr;  // one per vertex of the mesh; not owned
  std::size_t joints = 0;                   // matrices a pose, > every joint index of the skin
  std::span<const Eigen::Matrix4f> poses;   // poses x joints matrices, at least one pose
};

// Every instance of one uploaded mesh, in one colour: one glDrawElementsInstanced call.
struct Batch {
  MeshId mesh = 0;
  std::vector<Instance> instances;
  Rgb colour{204, 199, 189};
};

struct Scene {
  std::vector<Batch> batches;
  core::Vec3f eye{0.0f, 1.7f, 10.0f};  // the camera, metres
  core::Vec3f target{0.0f, 1.0f, 0.0f};
  double fov_y_deg = 60.0;
  double near_m = 0.1, far_m = 500.0;
  Rgb background{40, 43, 48};
};

struct SceneStats {
  std::size_t draw_calls = 0;
  std::size_t instances = 0;
  std::size_t triangles = 0;  // submitted: faces x instances
};

class Renderer {
 public:
  // Starts the render thread and opens the EGL display and a GLES 3 context on it. Throws
  // RenderError when there is no EGL display, no GLES 3 or the shaders do not build.
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders `mesh` (which must have a face; positions finite) with `options`; blocks until done.
  // Throws std::invalid_argument for an empty mesh, a bad size or an empty frame, RenderError
  // when GL fails. O(V + F) upload plus the rasterisation. Safe to call from any thread (calls
  // are serialised on the render thread).
  [[nodiscard]] Image render(const core::TriMesh& mesh, const RenderOptions& options);

  // Uploads `mesh` (positions and the normals of core::vertex_normals) to the GPU for draw_scene;
  // valid until release_mesh or the Renderer's end. Throws std::invalid_argument as render does.
  [[nodiscard]] MeshId upload_mesh(const core::TriMesh& mesh);
  // The same with its skin and poses: draw_scene skins it in the vertex shader, each instance in
  // its own pose (linear blend skinning, the matrices read from a float texture). Throws
  // std::invalid_argument as upload_mesh does, and for a skin of the wrong size, a joint index
  // out of range, no pose or a pose matrix count that is not a multiple of `joints`.
  [[nodiscard]] MeshId upload_skinned_mesh(const core::TriMesh& mesh, const SkinnedUpload& skin);
  void release_mesh(MeshId id);

  // Draws `scene` into a width x height multisampled framebuffer (kept between calls of one size)
  // and waits for the GPU (glFinish), so that the time of the call is the frame's time. When
  // `out` is given the frame is also read back into it. Throws std::invalid_argument for an
  // unknown MeshId or a bad size, RenderError when GL fails.
  SceneStats draw_scene(const Scene& scene, int width, int height, Image* out = nullptr);

  // What draws: "llvmpipe (LLVM 15.0.6, 256 bits), OpenGL ES 3.2 Mesa 22.3.6".
  [[nodiscard]] const std::string& description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace booth::ui

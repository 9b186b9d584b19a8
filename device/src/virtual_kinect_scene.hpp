// SPDX-License-Identifier: Apache-2.0
#pragma once
// The virtual Kinect's renderer (private to device/): a CPU z-buffer rasteriser of the subject
// mesh (with its shoulders, when asked for), the wall and the floor, followed by the Kinect v1
// sensor model of virtual_kinect.hpp. Plain C++, no GL, no OpenNI: the driver wraps it. A scene is
// a value: copy it to render the same subject in another stream.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "booth/core/mesh.hpp"
#include "booth/core/texture.hpp"
#include "booth/device/virtual_kinect.hpp"

namespace booth::device {

class VirtualKinectScene {
 public:
  // Loads settings.mesh (if any) with core::read_mesh and adds the shoulders to it; throws
  // core::MeshIoError naming the file, VirtualKinectConfigError for invalid settings (and for
  // shoulders without a mesh).
  explicit VirtualKinectScene(const VirtualKinectSettings& settings);

  [[nodiscard]] const VirtualKinectSettings& settings() const { return settings_; }

  // Switches to 640x480 or 320x240 (throws VirtualKinectConfigError otherwise).
  void set_resolution(int width, int height);

  // Renders frame k (>= 0) into depth_mm (width * height values, row-major, 0 = no measurement).
  // Deterministic: the same settings and k give the same image. O(V + F + W * H). Not thread-safe
  // (it keeps its scratch buffers).
  void render(std::int64_t frame, std::span<std::uint16_t> depth_mm);

  // Renders colour frame k (>= 0) into rgb (width * height * 3 bytes, R, G, B) as the colour
  // camera of virtual_kinect.hpp sees it, exposed colour_offset_ms after depth frame k.
  // Deterministic as render is. Precondition: settings().colour. O(V + F + W * H).
  void render_colour(std::int64_t frame, std::span<std::uint8_t> rgb);

 private:
  void allocate();
  void rasterise(const std::vector<core::Vec3f>& cam, const std::vector<core::Face>& faces,
                 std::uint32_t id_offset, const Intrinsics& k);
  void place_subject(const Eigen::Isometry3f& subject_to_camera);
  [[nodiscard]] core::Rgb8 surface_colour(std::uint32_t face, const Eigen::Vector3f& ray) const;
  [[nodiscard]] Eigen::Isometry3d depth_to_colour() const;

  VirtualKinectSettings settings_;
  core::TriMesh mesh_;           // the subject (and its shoulders), in W at turn 0
  core::VertexColours colours_;  // one per vertex of mesh_
  // A textured mesh's mapping, one per face of the mesh as read (the shoulders after them take
  // colours_), and its image: the colour camera samples the texture where it has one.
  std::vector<std::array<core::Vec2f, 3>> corner_uv_;
  core::Texture texture_;
  std::vector<core::Rgb8> static_colours_;      // one per static face
  std::vector<core::Vec3f> static_cam_;         // wall and floor, already in the camera frame
  std::vector<core::Vec3f> static_colour_cam_;  // and in the colour camera's frame
  std::vector<core::Face> static_faces_;
  // Scratch, one per pixel or vertex or face.
  std::vector<core::Vec3f> cam_;
  std::vector<core::Vec3f> normals_;  // unit face normals in the camera frame (mesh, then static)
  std::vector<float> zbuf_;
  std::vector<std::uint32_t> face_;
};

}  // namespace booth::device

// SPDX-License-Identifier: Apache-2.0
// The virtual Kinect's renderer. Depth is exact per pixel centre (1/z interpolated linearly in
// the image is exact for planar triangles), then the sensor model adds, in this order: grazing
// dropouts and flying pixels (from the clean depth, which knows the geometry), axial noise,
// disparity quantisation, millimetre rounding and the range limits.

#include "virtual_kinect_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "booth/core/mesh_io.hpp"

namespace booth::device {
namespace {

constexpr float kNoSurface = std::numeric_limits<float>::infinity();
constexpr std::uint32_t kNoFace = std::numeric_limits<std::uint32_t>::max();
constexpr double kNear = 0.05;             // m: triangles closer than this are not drawn
constexpr double kGrazingLimitDeg = 78.0;  // beyond this angle the speckle is lost
constexpr double kEdgeJump = 0.02;         // m: a depth edge
constexpr double kFlyingFraction = 0.5;    // of the front pixels at an edge

// splitmix64: small, fast, and the same sequence on every platform.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double gaussian() {                   // Box-Muller, one of the pair
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::uint64_t state_;
};

std::size_t pixel(int x, int y, int width) {
  return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
         static_cast<std::size_t>(x);
}

void add_quad(std::vector<core::Vec3f>& v, std::vector<core::Face>& f, const core::Vec3f& a,
              const core::Vec3f& b, const core::Vec3f& c, const core::Vec3f& d) {
  const auto base = static_cast<std::uint32_t>(v.size());
  v.insert(v.end(), {a, b, c, d});
  f.push_back({base, base + 1, base + 2});
  f.push_back({base, base + 2, base + 3});
}

// The shoulders of virtual_kinect.hpp: a UV ellipsoid (64 segments, 32 rings; facets within
// 0.3 mm of the surface at 0.43 m wide) appended to the subject, so that it turns, wobbles and is
// hidden or seen exactly as the head is. Faces counter-clockwise seen from outside, as the
// rasteriser's back-face test expects.
void add_shoulders(core::TriMesh& mesh, double width_m) {
  constexpr int kSegments = 64;
  constexpr int kRings = 32;
  const core::Aabb box = core::bounding_box(mesh);
  const double head = box.max.y() - box.min.y();
  const double a = 0.5 * width_m;
  const double b = 0.5 * 0.15 / 0.23 * head;
  const double c = 0.5 * 0.12 / 0.23 * head;
  const core::Vec3f centre(0.5f * (box.min.x() + box.max.x()), box.min.y() - static_cast<float>(b),
                           0.5f * (box.min.z() + box.max.z()));
  const auto base = static_cast<std::uint32_t>(mesh.positions.size());
  auto at = [&](double theta, double phi) -> core::Vec3f {
    const core::Vec3d p(a * std::sin(theta) * std::cos(phi), b * std::cos(theta),
                        c * std::sin(theta) * std::sin(phi));
    return centre + p.cast<float>();
  };
  // Vertex base is the top pole, then rings 1 .. kRings - 1 of kSegments, then the bottom pole.
  mesh.positions.push_back(at(0.0, 0.0));
  for (int i = 1; i < kRings; ++i) {
    for (int j = 0; j < kSegments; ++j) {
      mesh.positions.push_back(
          at(std::numbers::pi * i / kRings, 2.0 * std::numbers::pi * j / kSegments));
    }
  }
  mesh.positions.push_back(at(std::numbers::pi, 0.0));
  const std::uint32_t top = base;
  const std::uint32_t bottom = base + 1 + (kRings - 1) * kSegments;
  auto v = [&](int ring, int segment) {  // ring in [1, kRings - 1]
    return base + 1 + static_cast<std::uint32_t>((ring - 1) * kSegments + segment % kSegments);
  };
  for (int j = 0; j < kSegments; ++j) {
    mesh.faces.push_back({top, v(1, j + 1), v(1, j)});
    for (int i = 1; i + 1 < kRings; ++i) {
      mesh.faces.push_back({v(i, j), v(i, j + 1), v(i + 1, j + 1)});
      mesh.faces.push_back({v(i, j), v(i + 1, j + 1), v(i + 1, j)});
    }
    mesh.faces.push_back({v(kRings - 1, j), v(kRings - 1, j + 1), bottom});
  }
}

}  // namespace

VirtualKinectScene::VirtualKinectScene(const VirtualKinectSettings& settings)
    : settings_(settings) {
  validate(settings_);
  std::optional<core::TexturedMesh> textured;
  if (!settings_.mesh.empty()) textured = core::read_textured_mesh(settings_.mesh);
  if (textured) {
    colours_ = core::vertex_colours(*textured);
    mesh_ = std::move(textured->mesh);
    corner_uv_ = std::move(textured->corner_uv);
    texture_ = std::move(textured->texture);
  } else if (!settings_.mesh.empty()) {
    core::ColouredMesh read = core::read_coloured_mesh(settings_.mesh);
    mesh_ = std::move(read.mesh);
    colours_ = read.colours.empty()
                   ? core::VertexColours(mesh_.positions.size(), kVirtualKinectGrey)
                   : std::move(read.colours);
  }
  if (settings_.shoulders_m > 0.0) {
    if (mesh_.empty()) {
      throw VirtualKinectConfigError("shoulders_m = " + std::to_string(settings_.shoulders_m) +
                                     ": needs a mesh (the shoulders sit under it)");
    }
    add_shoulders(mesh_, settings_.shoulders_m);
    colours_.resize(mesh_.positions.size(), kVirtualKinectShirt);
  }

  // The wall and the floor stand still: put them in the camera frame once. Both face the camera
  // (counter-clockwise seen from it); the floor stops 0.3 m in front of the camera.
  std::vector<core::Vec3f> world;
  const float d = static_cast<float>(settings_.distance_m);
  if (settings_.wall_m > 0.0) {
    const float z = -static_cast<float>(settings_.wall_m);
    add_quad(world, static_faces_, {-4, -4, z}, {4, -4, z}, {4, 4, z}, {-4, 4, z});
    static_colours_.insert(static_colours_.end(), 2, kVirtualKinectWall);
  }
  if (settings_.floor_m > 0.0) {
    const float y = -static_cast<float>(settings_.floor_m);
    const float back = settings_.wall_m > 0.0 ? -static_cast<float>(settings_.wall_m) : -4.0f;
    const float front = d - 0.3f;
    add_quad(world, static_faces_, {-4, y, front}, {4, y, front}, {4, y, back}, {-4, y, back});
    static_colours_.insert(static_colours_.end(), 2, kVirtualKinectFloor);
  }
  const Eigen::Isometry3f c = world_to_camera(settings_).cast<float>();
  const Eigen::Isometry3f to_colour = depth_to_colour().cast<float>();
  for (const auto& p : world) {
    static_cam_.push_back(c * p);
    static_colour_cam_.push_back(to_colour * (c * p));
  }
  normals_.resize(mesh_.faces.size() + static_faces_.size());
  allocate();
}

void VirtualKinectScene::set_resolution(int width, int height) {
  VirtualKinectSettings s = settings_;
  s.width = width;
  s.height = height;
  validate(s);
  settings_ = s;
  allocate();
}

void VirtualKinectScene::allocate() {
  const auto pixels =
      static_cast<std::size_t>(settings_.width) * static_cast<std::size_t>(settings_.height);
  zbuf_.resize(pixels);
  face_.resize(pixels);
}

void VirtualKinectScene::rasterise(const std::vector<core::Vec3f>& cam,
                                   const std::vector<core::Face>& faces, std::uint32_t id_offset,
                                   const Intrinsics& k) {
  const int w = settings_.width;
  const int h = settings_.height;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const core::Vec3f& a = cam[faces[f][0]];
    const core::Vec3f& b = cam[faces[f][1]];
    const core::Vec3f& c = cam[faces[f][2]];
    const core::Vec3f n = (b - a).cross(c - a);
    // Faces are counter-clockwise seen from outside: a face whose normal points away from the
    // camera centre (the origin) is a back face, hidden by the front of a closed surface.
    if (n.dot(a) >= 0.0f) {
      continue;
    }
    if (a.z() < kNear || b.z() < kNear || c.z() < kNear) {
      continue;
    }
    const float len = n.norm();
    if (len <= 0.0f) {
      continue;
    }
    normals_[id_offset + f] = n / len;

    const double u0 = k.fx * a.x() / a.z() + k.cx, v0 = k.fy * a.y() / a.z() + k.cy;
    const double u1 = k.fx * b.x() / b.z() + k.cx, v1 = k.fy * b.y() / b.z() + k.cy;
    const double u2 = k.fx * c.x() / c.z() + k.cx, v2 = k.fy * c.y() / c.z() + k.cy;
    const int x_lo = std::max(0, static_cast<int>(std::ceil(std::min({u0, u1, u2}))));
    const int x_hi = std::min(w - 1, static_cast<int>(std::floor(std::max({u0, u1, u2}))));
    const int y_lo = std::max(0, static_cast<int>(std::ceil(std::min({v0, v1, v2}))));
    const int y_hi = std::min(h - 1, static_cast<int>(std::floor(std::max({v0, v1, v2}))));
    if (x_lo > x_hi || y_lo > y_hi) {
      continue;
    }
    const double area = (u1 - u0) * (v2 - v0) - (u2 - u0) * (v1 - v0);
    if (area == 0.0) {
      continue;
    }
    const double inv_area = 1.0 / area;
    const double iz0 = 1.0 / a.z(), iz1 = 1.0 / b.z(), iz2 = 1.0 / c.z();
    for (int y = y_lo; y <= y_hi; ++y) {
      for (int x = x_lo; x <= x_hi; ++x) {
        // Barycentric weights of the pixel centre; >= 0 on both sides of a shared edge, so a
        // closed surface has no cracks (a pixel on an edge is drawn twice, the z-test keeps one).
        const double l0 = ((u1 - x) * (v2 - y) - (u2 - x) * (v1 - y)) * inv_area;
        const double l1 = ((u2 - x) * (v0 - y) - (u0 - x) * (v2 - y)) * inv_area;
        const double l2 = 1.0 - l0 - l1;
        if (l0 < 0.0 || l1 < 0.0 || l2 < 0.0) {
          continue;
        }
        const auto z = static_cast<float>(1.0 / (l0 * iz0 + l1 * iz1 + l2 * iz2));
        const std::size_t i = pixel(x, y, w);
        if (z < zbuf_[i]) {
          zbuf_[i] = z;
          face_[i] = id_offset + static_cast<std::uint32_t>(f);
        }
      }
    }
  }
}

void VirtualKinectScene::render(std::int64_t frame, std::span<std::uint16_t> depth_mm) {
  const int w = settings_.width;
  const int h = settings_.height;
  std::fill(zbuf_.begin(), zbuf_.end(), kNoSurface);
  std::fill(face_.begin(), face_.end(), kNoFace);

  place_subject((world_to_camera(settings_) * subject_to_world(settings_, frame)).cast<float>());
  const Intrinsics k = virtual_kinect_intrinsics(w, h);
  rasterise(cam_, mesh_.faces, 0, k);
  rasterise(static_cam_, static_faces_, static_cast<std::uint32_t>(mesh_.faces.size()), k);

  const double cos_limit = std::cos(kGrazingLimitDeg * std::numbers::pi / 180.0);
  // One generator per frame, seeded from (seed, frame), drawn in pixel order: frames do not depend
  // on each other, nor on the order in which they are asked for.
  Random rng(settings_.seed * 0x2545F4914F6CDD1Dull + static_cast<std::uint64_t>(frame) + 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = pixel(x, y, w);
      double z = zbuf_[i];
      if (face_[i] == kNoFace) {
        depth_mm[i] = 0;
        continue;
      }
      const Eigen::Vector3d ray =
          Eigen::Vector3d((x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0).normalized();
      const double cos_angle = std::abs(ray.dot(normals_[face_[i]].cast<double>()));
      bool valid = cos_angle >= cos_limit;
      if (settings_.noise) {
        // Flying pixels: a front pixel at a depth edge takes a depth between its surface and the
        // one behind it, or drops out when there is nothing behind.
        double behind = 0.0;
        bool edge = false;
        const int nx[4] = {x - 1, x + 1, x, x};
        const int ny[4] = {y, y, y - 1, y + 1};
        for (int j = 0; j < 4; ++j) {
          if (nx[j] < 0 || nx[j] >= w || ny[j] < 0 || ny[j] >= h) {
            continue;
          }
          const std::size_t q = pixel(nx[j], ny[j], w);
          if (face_[q] == kNoFace) {
            edge = true;
          } else if (zbuf_[q] - z > kEdgeJump) {
            edge = true;
            behind = std::max(behind, static_cast<double>(zbuf_[q]));
          }
        }
        const double u_fly = rng.uniform();
        const double u_mix = rng.uniform();
        const double g = rng.gaussian();
        if (edge && u_fly < kFlyingFraction) {
          if (behind > 0.0) {
            z += u_mix * (behind - z);
          } else {
            valid = false;
          }
        }
        z = kinect_quantise_depth(z + kinect_axial_sigma(z) * g);
      }
      if (!valid || z < kKinectMinDepth || z > kKinectMaxDepth) {
        depth_mm[i] = 0;
        continue;
      }
      depth_mm[i] = static_cast<std::uint16_t>(std::lround(z * 1000.0));
    }
  }
}

void VirtualKinectScene::place_subject(const Eigen::Isometry3f& subject_to_camera) {
  cam_.resize(mesh_.positions.size());
  for (std::size_t i = 0; i < cam_.size(); ++i) {
    cam_[i] = subject_to_camera * mesh_.positions[i];
  }
}

Eigen::Isometry3d VirtualKinectScene::depth_to_colour() const {
  return kinect_v1_colour_camera(settings_.width, settings_.height).depth_to_colour();
}

// The albedo where `ray` (a direction from the colour camera's centre) meets face `face`:
// perspective-correct, the ray cut with the face's plane and the point's barycentric weights
// taken in 3D.
core::Rgb8 VirtualKinectScene::surface_colour(std::uint32_t face,
                                              const Eigen::Vector3f& ray) const {
  const auto subject_faces = static_cast<std::uint32_t>(mesh_.faces.size());
  if (face >= subject_faces) {
    return static_colours_[face - subject_faces];
  }
  const core::Face& f = mesh_.faces[face];
  const Eigen::Vector3f a = cam_[f[0]], b = cam_[f[1]], c = cam_[f[2]];
  const Eigen::Vector3f n = (b - a).cross(c - a);
  const float denom = n.dot(ray);
  if (denom == 0.0f) {
    return colours_[f[0]];
  }
  const Eigen::Vector3f p = ray * (n.dot(a) / denom);
  const float area = n.squaredNorm();
  const float wa = std::clamp((b - p).cross(c - p).dot(n) / area, 0.0f, 1.0f);
  const float wb = std::clamp((c - p).cross(a - p).dot(n) / area, 0.0f, 1.0f);
  const float wc = std::max(0.0f, 1.0f - wa - wb);
  if (face < corner_uv_.size()) {
    const std::array<core::Vec2f, 3>& uv = corner_uv_[face];
    return texture_.sample(wa * uv[0] + wb * uv[1] + wc * uv[2]);
  }
  const core::Rgb8 ca = colours_[f[0]], cb = colours_[f[1]], cc = colours_[f[2]];
  auto channel = [&](std::uint8_t x, std::uint8_t y, std::uint8_t z) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(wa * x + wb * y + wc * z), 0L, 255L));
  };
  return {channel(ca.r, cb.r, cc.r), channel(ca.g, cb.g, cc.g), channel(ca.b, cb.b, cc.b)};
}

void VirtualKinectScene::render_colour(std::int64_t frame, std::span<std::uint8_t> rgb) {
  const int w = settings_.width;
  const int h = settings_.height;
  std::fill(zbuf_.begin(), zbuf_.end(), kNoSurface);
  std::fill(face_.begin(), face_.end(), kNoFace);
  const double t = static_cast<double>(frame) +
                   settings_.colour_offset_ms * 1e-3 * static_cast<double>(kVirtualKinectFps);
  place_subject((depth_to_colour() * world_to_camera(settings_) * subject_to_world_at(settings_, t))
                    .cast<float>());
  const Intrinsics k = kinect_v1_colour_camera(w, h).intrinsics;
  rasterise(cam_, mesh_.faces, 0, k);
  rasterise(static_colour_cam_, static_faces_, static_cast<std::uint32_t>(mesh_.faces.size()), k);

  // The camera's slow drift over the turn, and its noise (a generator of its own per frame).
  const double kf = static_cast<double>(frame);
  const double two_pi = 2.0 * std::numbers::pi;
  const double exposure = 1.0 + 0.04 * std::sin(two_pi * kf / 200.0);
  const double gain[3] = {exposure * (1.0 + 0.03 * std::sin(two_pi * kf / 150.0 + 1.0)), exposure,
                          exposure * (1.0 + 0.03 * std::sin(two_pi * kf / 170.0 + 2.0))};
  const double sigma = settings_.noise ? settings_.colour_noise : 0.0;
  Random rng(settings_.seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(frame) + 7);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = pixel(x, y, w);
      core::Rgb8 albedo{0, 0, 0};  // nothing there: the dark of the room beyond
      if (face_[i] != kNoFace) {
        const Eigen::Vector3f ray(static_cast<float>((x - k.cx) / k.fx),
                                  static_cast<float>((y - k.cy) / k.fy), 1.0f);
        albedo = surface_colour(face_[i], ray);
      }
      const std::uint8_t in[3] = {albedo.r, albedo.g, albedo.b};
      for (int ch = 0; ch < 3; ++ch) {
        const double noise = sigma > 0.0 ? sigma * rng.gaussian() : 0.0;
        const double v = in[ch] * gain[ch] + noise;
        rgb[3 * i + static_cast<std::size_t>(ch)] =
            static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
    }
  }
}

}  // namespace booth::device

// SPDX-License-Identifier: Apache-2.0
// The walk and the idle as sampled joint rotations, and their evaluation (animation.hpp).

#include "booth/core/animation.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

namespace booth::core {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDeg = std::numbers::pi / 180.0;

// A bump of height 1 at `centre` on the gait cycle's circle of phases, `width` its deviation.
double bump(double phase, double centre, double width) {
  double d = std::fmod(phase - centre + 1.5, 1.0) - 0.5;
  return std::exp(-d * d / (2.0 * width * width));
}

// Sagittal joint angles of one leg and one arm over the cycle (degrees; flexion positive), phase
// 0 at this side's heel strike.
double hip_flexion(double p) {
  return 10.0 + 20.0 * std::cos(kTwoPi * (p + 0.05));
}
double knee_flexion(double p) {
  return 3.0 + 12.0 * bump(p, 0.14, 0.07) + 57.0 * bump(p, 0.72, 0.1);
}
double ankle_dorsiflexion(double p) {
  return -4.0 * bump(p, 0.06, 0.04) + 9.0 * bump(p, 0.44, 0.12) - 18.0 * bump(p, 0.62, 0.06);
}
// The arm swings against its own side's leg.
double shoulder_flexion(double p) {
  return -15.0 * std::cos(kTwoPi * (p + 0.05));
}
double elbow_flexion(double p) {
  return 18.0 + 8.0 * std::max(0.0, shoulder_flexion(p)) / 15.0;
}

// A rotation about one of the booth's axes (x: the avatar's left, y: up), in degrees.
Eigen::Quaternionf about(const Vec3d& axis, double degrees) {
  return Eigen::Quaternionf(
      Eigen::AngleAxisf(static_cast<float>(degrees * kDeg), axis.cast<float>()));
}

// Adds a track for the named joint (if the skeleton has it): its rotation at each key time.
void add_track(AnimationClip& clip, const Skeleton& skeleton, const std::string& name,
               const std::function<Eigen::Quaternionf(double)>& at_time) {
  const auto joint = skeleton.find(name);
  if (!joint) return;
  JointRotationTrack track;
  track.joint = *joint;
  for (const float t : clip.times) track.rotations.push_back(at_time(t / clip.duration_s));
  track.rotations.back() = track.rotations.front();  // loops without a jump
  clip.rotations.push_back(std::move(track));
}

std::vector<float> key_times(double duration, std::size_t keys) {
  std::vector<float> times(std::max<std::size_t>(keys, 2));
  for (std::size_t k = 0; k < times.size(); ++k) {
    times[k] = static_cast<float>(duration * static_cast<double>(k) /
                                  static_cast<double>(times.size() - 1));
  }
  return times;
}

// One side's leg and arm tracks; `offset` is that side's phase (the right is half a cycle on).
void add_limb_tracks(AnimationClip& clip, const Skeleton& skeleton, const std::string& side,
                     double offset) {
  const Vec3d x = Vec3d::UnitX();
  auto phase = [offset](double p) { return std::fmod(p + offset, 1.0); };
  // Rotations about +X: a positive angle swings a hanging limb backwards, so flexion is negative
  // at the hip, shoulder and elbow, positive at the knee; dorsiflexion (toes up) is negative.
  add_track(clip, skeleton, "thigh_" + side,
            [&](double p) { return about(x, -hip_flexion(phase(p))); });
  add_track(clip, skeleton, "calf_" + side,
            [&](double p) { return about(x, knee_flexion(phase(p))); });
  add_track(clip, skeleton, "foot_" + side,
            [&](double p) { return about(x, -ankle_dorsiflexion(phase(p))); });
  add_track(clip, skeleton, "upperarm_" + side,
            [&](double p) { return about(x, -shoulder_flexion(phase(p))); });
  add_track(clip, skeleton, "lowerarm_" + side,
            [&](double p) { return about(x, -elbow_flexion(phase(p))); });
}

// Where t falls among the key times: the key before it and the share of the way to the next
// (clamped to the first and last keys).
struct KeySpan {
  std::size_t key = 0;
  float along = 0.0f;
};

KeySpan key_span(const std::vector<float>& times, double t) {
  const auto it = std::upper_bound(times.begin(), times.end(), static_cast<float>(t));
  if (it == times.begin()) return {0, 0.0f};
  if (it == times.end()) return {times.size() - 1, 0.0f};
  const std::size_t k = static_cast<std::size_t>(it - times.begin()) - 1;
  const float span = times[k + 1] - times[k];
  return {k, span > 0.0f ? (static_cast<float>(t) - times[k]) / span : 0.0f};
}

// Track value at time t: the keys around it, slerped (rotations) or interpolated (offsets).
Eigen::Quaternionf sample(const std::vector<float>& times,
                          const std::vector<Eigen::Quaternionf>& keys, double t) {
  const KeySpan s = key_span(times, t);
  return s.key + 1 < keys.size() ? keys[s.key].slerp(s.along, keys[s.key + 1]) : keys[s.key];
}

Vec3f sample(const std::vector<float>& times, const std::vector<Vec3f>& keys, double t) {
  const KeySpan s = key_span(times, t);
  return s.key + 1 < keys.size() ? Vec3f(keys[s.key] + s.along * (keys[s.key + 1] - keys[s.key]))
                                 : keys[s.key];
}

}  // namespace

AnimationClip walk_cycle(const Skeleton& skeleton, const WalkParams& params) {
  for (const char* needed : {"pelvis", "thigh_l", "thigh_r", "calf_l", "calf_r"}) {
    if (!skeleton.find(needed)) {
      throw SkinError(std::string("walk: the skeleton has no joint '") + needed +
                      "' (the game-engine rig's names are expected)");
    }
  }
  AnimationClip clip;
  clip.name = "walk";
  clip.duration_s = params.cycle_s;
  clip.stride_m = params.stride_m;
  clip.times = key_times(params.cycle_s, params.keys);
  add_limb_tracks(clip, skeleton, "l", 0.0);
  add_limb_tracks(clip, skeleton, "r", 0.5);
  const Vec3d y = Vec3d::UnitY();
  // The pelvis turns with the forward leg (the left side forward at 0); the spine turns back.
  add_track(clip, skeleton, "pelvis",
            [&](double p) { return about(y, -4.0 * std::cos(kTwoPi * p)); });
  for (const char* spine : {"spine_01", "spine_02", "spine_03"}) {
    add_track(clip, skeleton, spine,
              [&](double p) { return about(y, 1.6 * std::cos(kTwoPi * p)); });
  }
  clip.translated_joint = skeleton.find("pelvis");
  for (const float t : clip.times) {
    const double p = t / clip.duration_s;
    // Lowest at each heel strike, highest in mid-stance: twice a cycle.
    clip.translations.emplace_back(0.0f, static_cast<float>(-0.0075 * std::cos(2.0 * kTwoPi * p)),
                                   0.0f);
  }
  clip.translations.back() = clip.translations.front();
  return clip;
}

AnimationClip idle_loop(const Skeleton& skeleton) {
  AnimationClip clip;
  clip.name = "idle";
  clip.duration_s = 4.0;
  clip.times = key_times(clip.duration_s, 41);
  const Vec3d x = Vec3d::UnitX();
  const Vec3d y = Vec3d::UnitY();
  const Vec3d z = Vec3d::UnitZ();
  // Breathing: the chest rises and settles once a loop; the head looks a little about.
  add_track(clip, skeleton, "spine_03",
            [&](double p) { return about(x, -1.5 * std::sin(kTwoPi * p)); });
  add_track(clip, skeleton, "neck_01",
            [&](double p) { return about(y, 4.0 * std::sin(kTwoPi * p)); });
  add_track(clip, skeleton, "head",
            [&](double p) { return about(x, 2.0 * std::sin(2.0 * kTwoPi * p)); });
  add_track(clip, skeleton, "upperarm_l",
            [&](double p) { return about(z, 1.5 * std::sin(kTwoPi * p)); });
  add_track(clip, skeleton, "upperarm_r",
            [&](double p) { return about(z, -1.5 * std::sin(kTwoPi * p)); });
  return clip;
}

std::vector<Eigen::Matrix4f> skinning_matrices(const Skeleton& skeleton, const AnimationClip& clip,
                                               double t) {
  const double local_t =
      std::fmod(std::fmod(t, clip.duration_s) + clip.duration_s, clip.duration_s);
  std::vector<Eigen::Quaternionf> rotation(skeleton.size(), Eigen::Quaternionf::Identity());
  for (const JointRotationTrack& track : clip.rotations) {
    rotation[track.joint] = sample(clip.times, track.rotations, local_t);
  }
  std::vector<Eigen::Affine3f> global(skeleton.size());
  std::vector<Eigen::Matrix4f> out(skeleton.size());
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    Vec3f translation = skeleton.local_offset(j).cast<float>();
    if (clip.translated_joint == j && !clip.translations.empty()) {
      translation += sample(clip.times, clip.translations, local_t);
    }
    Eigen::Affine3f local = Eigen::Translation3f(translation) * rotation[j];
    global[j] = joint.parent >= 0 ? global[static_cast<std::size_t>(joint.parent)] * local : local;
    const Eigen::Affine3f inverse_bind(Eigen::Translation3f(-joint.position.cast<float>()));
    out[j] = (global[j] * inverse_bind).matrix();
  }
  return out;
}

TriMesh pose_mesh(const TriMesh& mesh, const SkinWeights& skin,
                  std::span<const Eigen::Matrix4f> matrices) {
  TriMesh out = mesh;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const Eigen::Vector4f p = mesh.positions[v].homogeneous();
    Eigen::Vector4f q = Eigen::Vector4f::Zero();
    for (std::size_t k = 0; k < kSkinInfluences; ++k) {
      const float w = skin[v].weights[k];
      if (w > 0.0f) q += w * (matrices[skin[v].joints[k]] * p);
    }
    out.positions[v] = q.head<3>();
  }
  return out;
}

}  // namespace booth::core

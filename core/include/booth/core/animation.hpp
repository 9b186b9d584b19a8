// SPDX-License-Identifier: Apache-2.0
#pragma once
// Animation clips for a rigged avatar: a looping walk made procedurally from joint-angle curves of
// a normal gait, and an idle (issue 16). No motion data is needed, and none under a free licence
// exists for this rig.
//
// A clip is sampled: keyframe times from 0 to its duration, and per animated joint a local
// rotation at each time (applied after the joint's bind pose, which has none: every bind-pose
// joint frame is the booth's frame, translated), plus one joint's local translation offset (the
// pelvis bobbing). The first and last keys are equal, so a clip loops without a jump; between keys
// an engine interpolates rotations spherically and translations linearly (glTF's LINEAR).
//
// The walk (Winter, "Biomechanics and Motor Control of Human Movement", the sagittal angles of
// normal gait, smoothed): one cycle of `cycle_s` seconds from the left heel's strike; hip flexion
// 30 degrees at strike to 10 of extension at toe-off, the knee's two waves (15 degrees in loading,
// 60 in swing), the ankle's plantar flexion at push-off, the right leg half a cycle later; the
// arms swing against the legs (15 degrees) with the elbows a little bent; the pelvis turns 4
// degrees with the stride and bobs 1.5 cm twice a cycle; the spine turns against it. The walk is
// in place: an engine (or `booth crowd`) moves the avatar along its path at stride_m per cycle.
//
// Joints are found by the game-engine rig's names (pelvis, thigh_l, calf_l, foot_l, upperarm_l,
// lowerarm_l, spine_01..03, neck_01, head and the _r side); a rig that lacks one gets no track for
// it. Axes: +X is the avatar's left, +Y up, +Z its front (the booth's frame).

#include <Eigen/Geometry>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "booth/core/skin.hpp"

namespace booth::core {

struct JointRotationTrack {
  std::size_t joint = 0;
  std::vector<Eigen::Quaternionf> rotations;  // one per key, unit
};

struct AnimationClip {
  std::string name;
  double duration_s = 1.0;
  std::vector<float> times;  // seconds, increasing, first 0, last duration_s
  std::vector<JointRotationTrack> rotations;
  // One joint's local translation offset per key (added to its bind translation), or none.
  std::optional<std::size_t> translated_joint;
  std::vector<Vec3f> translations;
  double stride_m = 0.0;  // ground covered per loop when walking; 0 in place
};

struct WalkParams {
  double cycle_s = 1.1;    // one full gait cycle (two steps): a normal walk's cadence
  double stride_m = 1.45;  // metres covered in one cycle: 1.3 m/s at this cadence
  std::size_t keys = 33;   // samples over the cycle, the last equal to the first
};

// The walk for this skeleton. Throws SkinError when the skeleton has no pelvis, thighs or calves
// (nothing would walk).
[[nodiscard]] AnimationClip walk_cycle(const Skeleton& skeleton, const WalkParams& params = {});

// Standing still and breathing: a 4 s loop of small spine, neck and arm motions.
[[nodiscard]] AnimationClip idle_loop(const Skeleton& skeleton);

// Per joint, the matrix that takes a bind-pose point to its posed place (global pose times the
// inverse bind matrix) at time t of the clip (taken modulo its duration), for skinning on the CPU
// or in a shader. Precondition: the clip was made for this skeleton.
[[nodiscard]] std::vector<Eigen::Matrix4f> skinning_matrices(const Skeleton& skeleton,
                                                             const AnimationClip& clip, double t);

// A mesh posed by linear blend skinning with those matrices.
[[nodiscard]] TriMesh pose_mesh(const TriMesh& mesh, const SkinWeights& skin,
                                std::span<const Eigen::Matrix4f> matrices);

}  // namespace booth::core

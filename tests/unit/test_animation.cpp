// SPDX-License-Identifier: Apache-2.0
// The walk and the idle (core/include/booth/core/animation.hpp) and the rigged avatar they move
// (avatar.hpp): weights on every vertex, the head on the head and neck joints, a seam that a step
// or a nod does not tear or stretch, levels that keep their vertices' weights.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/config/lod_ladder.hpp"
#include "booth/core/animation.hpp"
#include "booth/core/avatar.hpp"
#include "booth/core/gltf_writer.hpp"
#include "booth/core/head.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/skin.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/ui/crowd.hpp"
#include "booth/ui/image.hpp"
#include "booth/ui/renderer.hpp"
#include "test_support.hpp"

namespace booth::core {
namespace {

namespace fs = std::filesystem;
const fs::path kData = BOOTH_TEST_DATA_DIR;
const fs::path kBodies = kData / ".." / ".." / "config" / "bodies";

LoadedTemplate load_body(const std::string& name) {
  return load_template(config::load_body_template(kBodies / name / (name + ".toml")));
}

// boothd's chain for a scan (daemon/pipeline.cpp): the reconstruction of the bundled head.
Avatar scanned_avatar(const LoadedTemplate& body) {
  AvatarParams scan;
  scan.neck = NeckCut::kHeadFrame;
  scan.orient_by_head_frame = true;
  return assemble_avatar(read_mesh(kData / "igea-recon-30k.ply"), body, scan);
}

double angle_deg(const Eigen::Quaternionf& a, const Eigen::Quaternionf& b) {
  return a.angularDistance(b) * 180.0 / 3.14159265358979;
}

TEST(Walk, LoopsAndMovesEveryLegJoint) {
  const LoadedTemplate body = load_body("female");
  const AnimationClip walk = walk_cycle(body.rig->skeleton);
  EXPECT_EQ(walk.name, "walk");
  EXPECT_FLOAT_EQ(walk.times.front(), 0.0f);
  EXPECT_FLOAT_EQ(walk.times.back(), static_cast<float>(walk.duration_s));
  std::set<std::string> animated;
  for (const JointRotationTrack& t : walk.rotations) {
    animated.insert(body.rig->skeleton.joints[t.joint].name);
    ASSERT_EQ(t.rotations.size(), walk.times.size());
    EXPECT_EQ(t.rotations.front().coeffs(), t.rotations.back().coeffs());  // loops
    for (std::size_t k = 1; k < t.rotations.size(); ++k) {
      // Sampled finely enough that an engine's interpolation follows the curve.
      EXPECT_LT(angle_deg(t.rotations[k - 1], t.rotations[k]), 20.0);
    }
  }
  for (const char* j : {"thigh_l", "thigh_r", "calf_l", "calf_r", "foot_l", "foot_r", "upperarm_l",
                        "upperarm_r", "pelvis"}) {
    EXPECT_TRUE(animated.count(j)) << j;
  }
  EXPECT_GT(walk.stride_m, 1.0);
}

TEST(Walk, TheFeetSwingForwardAndBackInTurn) {
  const LoadedTemplate body = load_body("female");
  const Skeleton& s = body.rig->skeleton;
  const AnimationClip walk = walk_cycle(s);
  const std::size_t ball_l = *s.find("ball_l");
  const std::size_t ball_r = *s.find("ball_r");
  // A joint's posed place: its skinning matrix applied to its bind position.
  auto posed = [&](std::size_t j, double t) {
    const auto m = skinning_matrices(s, walk, t);
    return (m[j] * s.joints[j].position.cast<float>().homogeneous()).head<3>().eval();
  };
  // At the left heel's strike the left foot is ahead of the right, half a cycle on behind it.
  const double half = walk.duration_s / 2.0;
  EXPECT_GT(posed(ball_l, 0.0).z() - posed(ball_r, 0.0).z(), 0.2);
  EXPECT_GT(posed(ball_r, half).z() - posed(ball_l, half).z(), 0.2);
  // The bind pose comes back after a whole cycle.
  EXPECT_LT((posed(ball_l, walk.duration_s) - posed(ball_l, 0.0)).norm(), 1e-4);
}

TEST(Walk, ASkeletonWithoutLegsIsAClearError) {
  Skeleton s;
  s.joints = {{"Root", -1, Vec3d::Zero()}, {"pelvis", 0, Vec3d::UnitY()}};
  try {
    static_cast<void>(walk_cycle(s));
    FAIL() << "no error";
  } catch (const SkinError& e) {
    EXPECT_NE(std::string(e.what()).find("no joint 'thigh_l'"), std::string::npos) << e.what();
  }
}

TEST(Idle, IsAQuietLoop) {
  const LoadedTemplate body = load_body("male");
  const AnimationClip idle = idle_loop(body.rig->skeleton);
  EXPECT_EQ(idle.name, "idle");
  EXPECT_FALSE(idle.rotations.empty());
  for (const JointRotationTrack& t : idle.rotations) {
    EXPECT_EQ(t.rotations.front().coeffs(), t.rotations.back().coeffs());
    for (const Eigen::Quaternionf& q : t.rotations) {
      EXPECT_LT(angle_deg(q, Eigen::Quaternionf::Identity()), 5.0);
    }
  }
}

// --- The rigged avatar ---------------------------------------------------------------------------

class RiggedAvatar : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    body_ = new LoadedTemplate(load_body("female"));
    avatar_ = new Avatar(scanned_avatar(*body_));
  }
  static void TearDownTestSuite() {
    delete avatar_;
    delete body_;
  }
  static LoadedTemplate* body_;
  static Avatar* avatar_;
};
LoadedTemplate* RiggedAvatar::body_ = nullptr;
Avatar* RiggedAvatar::avatar_ = nullptr;

TEST_F(RiggedAvatar, EveryVertexCarriesWeightsSummingToOne) {
  ASSERT_TRUE(avatar_->rig.has_value());
  EXPECT_NO_THROW(check_skin(avatar_->rig->skin, avatar_->mesh.vertex_count(),
                             avatar_->rig->skeleton.size(), "avatar"));
  EXPECT_TRUE(avatar_->report.rig.rigged);
  EXPECT_EQ(avatar_->report.rig.joints, 53u);
}

TEST_F(RiggedAvatar, TheHeadFollowsTheHeadAndNeckJoints) {
  EXPECT_GE(avatar_->report.rig.head_on_head_or_neck, 0.95);
  // Every vertex well above the seam (the face, the crown) is on the head joint itself.
  const std::size_t head = *avatar_->rig->skeleton.find("head");
  const std::size_t neck = *avatar_->rig->skeleton.find("neck_01");
  std::size_t checked = 0;
  for (std::size_t v = 0; v < avatar_->mesh.vertex_count(); ++v) {
    const Vec3d p = avatar_->mesh.positions[v].cast<double>();
    if ((p - body_->neck.center).dot(body_->neck.normal) < 0.08) continue;
    ++checked;
    const std::size_t j = dominant_joint(avatar_->rig->skin[v]);
    ASSERT_TRUE(j == head || j == neck)
        << "vertex " << v << " follows " << avatar_->rig->skeleton.joints[j].name;
  }
  EXPECT_GT(checked, 1000u);
}

TEST_F(RiggedAvatar, TheBodyKeepsTheTemplatesWeights) {
  // The template's vertices away from the neck are the avatar's, with the same skin.
  const TriangleBvh bvh(avatar_->mesh);
  std::size_t compared = 0;
  for (std::size_t v = 0; v < body_->mesh.vertex_count(); v += 37) {
    const Vec3d p = body_->mesh.positions[v].cast<double>();
    if ((p - body_->neck.center).dot(body_->neck.normal) > -0.1) continue;  // the bands
    const auto it = std::find(avatar_->mesh.positions.begin(), avatar_->mesh.positions.end(),
                              body_->mesh.positions[v]);
    ASSERT_NE(it, avatar_->mesh.positions.end()) << "template vertex " << v;
    EXPECT_EQ(avatar_->rig->skin[static_cast<std::size_t>(it - avatar_->mesh.positions.begin())],
              body_->rig->skin[v]);
    ++compared;
  }
  EXPECT_GT(compared, 100u);
}

// Edges with an end within 4 cm of the template's neck plane: the seam and the bands around it.
std::vector<std::pair<std::uint32_t, std::uint32_t>> seam_edges(const Avatar& a,
                                                                const LoadedTemplate& body) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  auto near_seam = [&](std::uint32_t v) {
    const Vec3d p = a.mesh.positions[v].cast<double>();
    return std::abs((p - body.neck.center).dot(body.neck.normal)) < 0.04;
  };
  for (const Face& f : a.mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = f[k], w = f[(k + 1) % 3];
      if (u < w && (near_seam(u) || near_seam(w))) edges.emplace_back(u, w);
    }
  }
  return edges;
}

double largest_stretch(const TriMesh& rest, const TriMesh& posed,
                       const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
  double worst = 0.0;
  for (const auto& [u, w] : edges) {
    const double before = (rest.positions[u] - rest.positions[w]).norm();
    const double after = (posed.positions[u] - posed.positions[w]).norm();
    if (before > 0.0 && after / before - 1.0 > 1.0) {
      std::cerr << "edge " << u << "-" << w << " len " << before << " -> " << after << " at "
                << rest.positions[u].transpose() << " / " << rest.positions[w].transpose() << "\n";
    }
    if (before > 0.0) worst = std::max(worst, after / before - 1.0);
  }
  return worst;
}

TEST_F(RiggedAvatar, NoStepOrNodStretchesTheSeamOnAnyLevel) {
  LodParams params;
  params.skin = avatar_->rig->skin;
  const LodSet set = build_lod_set(
      avatar_->mesh,
      config::load_lod_ladder(kData / ".." / ".." / "config" / "ladders" / "crowd.toml"), params);
  const Skeleton& s = avatar_->rig->skeleton;
  for (const LodLevel& level : set.levels) {
    Avatar a;
    a.mesh = level.mesh;
    const auto edges = seam_edges(a, *body_);
    ASSERT_GT(edges.size(), 50u);
    for (const AnimationClip& clip : {walk_cycle(s), idle_loop(s)}) {
      for (int i = 0; i < 8; ++i) {
        const double t = clip.duration_s * i / 8.0;
        const auto m = skinning_matrices(s, clip, t);
        const TriMesh posed = pose_mesh(level.mesh, level.skin, m);
        EXPECT_LE(largest_stretch(level.mesh, posed, edges), 0.20)
            << level.name << ": " << clip.name << " at " << t << " s";
      }
    }
  }
}

TEST_F(RiggedAvatar, EveryLevelKeepsItsVerticesWeights) {
  LodParams params;
  params.skin = avatar_->rig->skin;
  const LodSet set = build_lod_set(avatar_->mesh, config::default_ladder(), params);
  for (const LodLevel& level : set.levels) {
    ASSERT_EQ(level.skin.size(), level.mesh.vertex_count()) << level.name;
    EXPECT_NO_THROW(check_skin(level.skin, level.mesh.vertex_count(), 53, level.name));
    // Survivors keep their place and their skin: found by position in the avatar.
    for (std::size_t v = 0; v < level.mesh.vertex_count(); v += 101) {
      const auto it = std::find(avatar_->mesh.positions.begin(), avatar_->mesh.positions.end(),
                                level.mesh.positions[v]);
      ASSERT_NE(it, avatar_->mesh.positions.end());
      EXPECT_EQ(level.skin[v],
                avatar_->rig->skin[static_cast<std::size_t>(it - avatar_->mesh.positions.begin())]);
    }
  }
  std::vector<VertexSkin> short_skin(3);
  params.skin = short_skin;
  EXPECT_THROW(static_cast<void>(build_lod_set(avatar_->mesh, config::default_ladder(), params)),
               std::invalid_argument);
}

// The JSON chunk of a .glb (12-byte header, then chunk length, type "JSON", data).
nlohmann::json glb_json(const std::string& glb) {
  std::uint32_t length = 0;
  std::memcpy(&length, glb.data() + 12, 4);
  return nlohmann::json::parse(glb.substr(20, length));
}

// One of tests/support's node programs over every .glb of `dir`, with `args` before them: its
// output, whether it passed (exit 0), or said its npm package is missing (exit 77).
struct NodeRun {
  std::string out;
  bool passed = false;
  bool missing = false;
};

NodeRun run_node(const std::string& script, const std::string& args, const fs::path& dir) {
  const fs::path source = kData.parent_path().parent_path();
  const fs::path log = dir / (script + ".txt");
  const std::string cmd = "node " + (source / "tests/support" / script).string() + " " + args +
                          " " + (dir / "*.glb").string() + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  NodeRun run;
  run.out = storage::read_whole_file(log);
  run.passed = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  run.missing = WIFEXITED(status) && WEXITSTATUS(status) == 77;
  return run;
}

TEST_F(RiggedAvatar, TheSetsFilesPassTheValidatorAndPlayInThreeJs) {
  LodParams params;
  params.skin = avatar_->rig->skin;
  const LodSet set = build_lod_set(avatar_->mesh, config::default_ladder(), params);
  const fs::path dir = fs::temp_directory_path() / ("booth-rigged-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  LodSetInfo info;
  info.set_id = "rigged";
  info.created_utc = "2026-12-24T12:00:00Z";
  info.template_name = "female";
  info.ladder = config::default_ladder();
  info.skeleton = &avatar_->rig->skeleton;
  info.rig_name = avatar_->rig->name;
  static_cast<void>(write_lod_set(dir, set, info));

  for (const char* file : {"lod0.glb", "lod2.glb", "lods.glb"}) {
    const nlohmann::json g = glb_json(storage::read_whole_file(dir / file));
    ASSERT_EQ(g["skins"].size(), 1u) << file;
    EXPECT_EQ(g["skins"][0]["joints"].size(), 53u);
    std::set<std::string> names;
    for (const auto& a : g["animations"]) names.insert(a["name"].get<std::string>());
    EXPECT_EQ(names, (std::set<std::string>{"walk", "idle"})) << file;
    for (const auto& mesh : g["meshes"]) {
      const auto& attributes = mesh["primitives"][0]["attributes"];
      EXPECT_TRUE(attributes.contains("JOINTS_0") && attributes.contains("WEIGHTS_0")) << file;
    }
    // The joint nodes carry the rig's names.
    const int root = g["skins"][0]["joints"][0].get<int>();
    EXPECT_EQ(g["nodes"][root]["name"], "Root");
  }
  const nlohmann::json manifest =
      nlohmann::json::parse(storage::read_whole_file(dir / "manifest.json"));
  EXPECT_EQ(manifest["rig"]["name"], "rig.game_engine");
  EXPECT_EQ(manifest["rig"]["joints"].size(), 53u);
  EXPECT_EQ(manifest["rig"]["animations"][0]["name"], "walk");
  EXPECT_EQ(manifest["template"], "female");

  if (std::system("node --version > /dev/null 2>&1") != 0) {
    if (test::require_tools()) FAIL() << "node is not installed (firmware/scripts/dev deps)";
    GTEST_SKIP() << "node is not installed";
  }
  const NodeRun validator = run_node("gltf_validate.js", BOOTH_NPM_DIR + std::string(" "), dir);
  if (validator.missing) {
    if (test::require_tools()) FAIL() << validator.out;
    GTEST_SKIP() << validator.out;
  }
  EXPECT_TRUE(validator.passed) << validator.out;
  std::size_t clean = 0;
  for (std::size_t at = 0;
       (at = validator.out.find(": 0 errors, 0 warnings", at)) != std::string::npos; ++at) {
    ++clean;
  }
  EXPECT_EQ(clean, 4u) << validator.out;  // lod0..lod2 and the chain

  // A real engine: three.js loads each file as a SkinnedMesh and plays the walk.
  const NodeRun three =
      run_node("three_play.mjs", BOOTH_NPM_DIR + std::string(" 53 walk,idle "), dir);
  if (three.missing) {
    if (test::require_tools()) FAIL() << three.out;
    GTEST_SKIP() << three.out;
  }
  std::printf("%s", three.out.c_str());
  EXPECT_TRUE(three.passed) << three.out;
  fs::remove_all(dir);
}

// The crowd's skinning on the GPU (ui/renderer.hpp, upload_skinned_mesh) against the CPU's
// pose_mesh, on the female body seen from its side: in the bind pose it draws as the static mesh,
// in a pose of the walk as the mesh posed on the CPU, and the two poses differ.
TEST(SkinnedRender, TheGpuPosesTheBodyAsTheCpuDoes) {
  std::unique_ptr<ui::Renderer> r;
  try {
    r = std::make_unique<ui::Renderer>();
  } catch (const ui::NoDisplayError& e) {
    if (test::require_tools()) FAIL() << "no EGL display: " << e.what();
    GTEST_SKIP() << "no EGL display: " << e.what();
  }
  const LoadedTemplate body = load_body("female");
  const Skeleton& s = body.rig->skeleton;
  const AnimationClip walk = walk_cycle(s);
  std::vector<Eigen::Matrix4f> poses(s.size(), Eigen::Matrix4f::Identity());
  const std::vector<Eigen::Matrix4f> stride = skinning_matrices(s, walk, walk.duration_s / 4.0);
  poses.insert(poses.end(), stride.begin(), stride.end());
  const ui::SkinnedUpload skin{&body.rig->skin, s.size(), poses};
  const ui::MeshId skinned = r->upload_skinned_mesh(body.mesh, skin);
  const ui::MeshId still = r->upload_mesh(body.mesh);
  const ui::MeshId posed_on_cpu = r->upload_mesh(pose_mesh(body.mesh, body.rig->skin, stride));

  auto draw = [&](ui::MeshId mesh, float pose) {
    ui::Scene scene;
    scene.eye = Vec3f(4.0f, 0.2f, 0.0f);  // from the avatar's left: the legs apart in a stride
    scene.target = Vec3f(0.0f, 0.0f, 0.0f);
    scene.fov_y_deg = 30.0;
    scene.batches.push_back({mesh, {ui::Instance{0.0f, 0.0f, 0.0f, 1.0f, pose}}, {}});
    ui::Image out;
    static_cast<void>(r->draw_scene(scene, 160, 240, &out));
    return out;
  };
  const ui::Image bind = draw(skinned, 0.0f);
  const ui::Image step = draw(skinned, 1.0f);
  EXPECT_GT(ui::ssim(bind, draw(still, 0.0f), 0, 0, 160, 240), 0.99);
  EXPECT_GT(ui::ssim(step, draw(posed_on_cpu, 0.0f), 0, 0, 160, 240), 0.99);
  EXPECT_LT(ui::ssim(bind, step, 0, 0, 160, 240), 0.95);
  const ui::SkinnedUpload no_pose{&body.rig->skin, s.size(), {}};
  EXPECT_THROW(static_cast<void>(r->upload_skinned_mesh(body.mesh, no_pose)),
               std::invalid_argument);
}

TEST_F(RiggedAvatar, AGlbsSkinReadsBackAsWritten) {
  const Skeleton& s = avatar_->rig->skeleton;
  const std::vector<AnimationClip> clips = {walk_cycle(s)};
  const GltfRig rig{&s, clips};
  const GltfLevel level{"lod0", &avatar_->mesh, &avatar_->rig->skin};
  const std::string glb = encode_glb(level, &rig);
  const std::optional<GlbSkin> back = decode_glb_skin(glb);
  ASSERT_TRUE(back.has_value());
  ASSERT_EQ(back->skeleton.size(), s.size());
  for (std::size_t j = 0; j < s.size(); ++j) {
    EXPECT_EQ(back->skeleton.joints[j].name, s.joints[j].name);
    EXPECT_EQ(back->skeleton.joints[j].parent, s.joints[j].parent);
    EXPECT_LT((back->skeleton.joints[j].position - s.joints[j].position).norm(), 1e-5);
  }
  // The avatar has no unreferenced vertex: the file's vertices are the avatar's, in order.
  ASSERT_EQ(back->skin.size(), avatar_->rig->skin.size());
  EXPECT_EQ(back->skin, avatar_->rig->skin);
  EXPECT_FALSE(decode_glb_skin(encode_glb(avatar_->mesh, "static")).has_value());
}

TEST(CrowdWalk, AgentsCountTheMetresTheyWalk) {
  ui::CrowdSimulation sim(ui::teaching_building(), 50, 1, 7);
  for (int i = 0; i < 30; ++i) sim.step(1.0f / 30.0f);
  float walked = 0.0f;
  for (const ui::Agent& a : sim.agents()) {
    EXPECT_GE(a.gait_start, 0.0f);
    EXPECT_LT(a.gait_start, 1.0f);
    walked += a.walked;
  }
  // About a second at 1.1-1.5 m/s, from standing, some of them pushed and blocked.
  EXPECT_GT(walked / 50.0f, 0.3f);
  EXPECT_LT(walked / 50.0f, 2.1f);
}

TEST(StaticAvatar, ATemplateWithoutARigGivesOneAndSaysSo) {
  const LoadedTemplate body = load_body("makehuman");
  const Avatar a = scanned_avatar(body);
  EXPECT_FALSE(a.rig.has_value());
  EXPECT_FALSE(a.report.rig.rigged);
  const std::vector<std::string> lines = a.report.summary();
  EXPECT_NE(std::find(lines.begin(), lines.end(),
                      "rig: none (the body template has no [rig]): a static avatar"),
            lines.end());
}

}  // namespace
}  // namespace booth::core

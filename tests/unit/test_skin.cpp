// SPDX-License-Identifier: Apache-2.0
// Skeletons and skin weights (core/include/booth/core/skin.hpp), MakeHuman's rigged bodies
// (makehuman.hpp) and the shipped body library's rigs (config/bodies/female, male).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/core/attributes.hpp"
#include "booth/core/head.hpp"
#include "booth/core/makehuman.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/skin.hpp"

namespace booth::core {
namespace {

namespace fs = std::filesystem;

const fs::path kData = BOOTH_TEST_DATA_DIR;
const fs::path kMakeHuman = kData / "makehuman";
const fs::path kBodies = kData / ".." / ".." / "config" / "bodies";

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("booth-skin-" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

float weight_sum(const VertexSkin& s) {
  float sum = 0.0f;
  for (const float w : s.weights) sum += w;
  return sum;
}

// Two triangles making the unit square, with a skin per corner.
TriMesh square() {
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

SkinWeights square_skin() {
  return {strongest_influences({{0, 1.0}}), strongest_influences({{1, 1.0}}),
          strongest_influences({{1, 0.5}, {2, 0.5}}), strongest_influences({{3, 1.0}})};
}

TEST(Skin, StrongestInfluencesKeepTheFourLargestRenormalised) {
  const VertexSkin s =
      strongest_influences({{7, 0.05}, {1, 0.4}, {2, 0.2}, {3, 0.1}, {4, 0.15}, {5, 0.1}});
  EXPECT_EQ(s.joints[0], 1);
  EXPECT_EQ(s.joints[1], 2);
  EXPECT_EQ(s.joints[2], 4);
  EXPECT_EQ(s.joints[3], 3);  // ties by joint index: 3 before 5
  EXPECT_NEAR(s.weights[0], 0.4 / 0.85, 1e-6);
  EXPECT_FLOAT_EQ(weight_sum(s), 1.0f);
  for (std::size_t k = 1; k < kSkinInfluences; ++k) EXPECT_LE(s.weights[k], s.weights[k - 1]);
}

TEST(Skin, StrongestInfluencesMergeARepeatedJointAndNeedAPositiveWeight) {
  const VertexSkin s = strongest_influences({{2, 0.25}, {2, 0.25}, {9, 0.5}, {4, 0.0}});
  EXPECT_EQ(s.joints[0], 2);  // 0.5 each: ties by joint index
  EXPECT_EQ(s.joints[1], 9);
  EXPECT_EQ(s.weights[2], 0.0f);
  EXPECT_THROW(static_cast<void>(strongest_influences({{1, 0.0}})), SkinError);
  EXPECT_THROW(static_cast<void>(strongest_influences({})), SkinError);
}

TEST(Skin, CheckSkinNamesTheVertexAndTheReason) {
  SkinWeights skin = square_skin();
  EXPECT_NO_THROW(check_skin(skin, 4, 4, "sq"));
  EXPECT_EQ(error_of([&] { check_skin(skin, 5, 4, "sq"); }), "sq: 4 skin entries for 5 vertices");
  EXPECT_EQ(error_of([&] { check_skin(skin, 4, 3, "sq"); }),
            "sq: vertex 3: joint0 = 3, but the skeleton has 3 joints");
  skin[1].weights[0] = 0.6f;
  EXPECT_EQ(error_of([&] { check_skin(skin, 4, 4, "sq"); }),
            "sq: vertex 1: weights sum to 0.6, not 1");
  skin[1].weights[0] = -1.0f;
  EXPECT_NE(error_of([&] { check_skin(skin, 4, 4, "sq"); }).find("is not a weight"),
            std::string::npos);
}

TEST(Skin, CheckSkeletonRefusesWhatGltfCannotHold) {
  Skeleton s;
  s.joints = {{"root", -1, Vec3d::Zero()}, {"spine", 0, Vec3d::UnitY()}};
  EXPECT_NO_THROW(check_skeleton(s, "rig"));
  s.joints[0].parent = 1;
  EXPECT_NE(error_of([&] { check_skeleton(s, "rig"); }).find("a parent must come before"),
            std::string::npos);
  s.joints[0].parent = -1;
  s.joints[1].name = "root";
  EXPECT_EQ(error_of([&] { check_skeleton(s, "rig"); }), "rig: joint name 'root' is used twice");
  EXPECT_NE(error_of([] { check_skeleton({}, "rig"); }).find("no joints"), std::string::npos);
}

TEST(Skin, TransferOntoTheSameVerticesIsExactAndBetweenThemInterpolates) {
  const TriMesh sq = square();
  const SkinWeights skin = square_skin();
  EXPECT_EQ(transfer_skin(sq, skin, sq), skin);

  TriMesh mid;
  mid.positions = {{0.5f, 0.0f, 0.0f}, {1.0f, 0.5f, 0.01f}};  // the second a little off the plane
  const SkinWeights got = transfer_skin(sq, skin, mid);
  ASSERT_EQ(got.size(), 2u);
  // Half way from joint 0 to joint 1.
  EXPECT_NEAR(got[0].weights[0], 0.5f, 1e-5);
  EXPECT_NEAR(got[0].weights[1], 0.5f, 1e-5);
  // Half way from (1: 1) to (1: 0.5, 2: 0.5): 1 at 0.75, 2 at 0.25.
  EXPECT_EQ(got[1].joints[0], 1);
  EXPECT_NEAR(got[1].weights[0], 0.75f, 1e-5);
  EXPECT_EQ(got[1].joints[1], 2);
  EXPECT_NEAR(got[1].weights[1], 0.25f, 1e-5);
  for (const VertexSkin& s : got) EXPECT_FLOAT_EQ(weight_sum(s), 1.0f);
}

TEST(Skin, SkinnedPlyRoundTripsAndAMeshWithoutWeightsIsAClearError) {
  const TempDir tmp;
  const fs::path file = tmp.path() / "sq.ply";
  write_skinned_mesh(file, square(), square_skin());
  const SkinnedMesh back = read_skinned_mesh(file);
  EXPECT_EQ(back.mesh.positions, square().positions);
  EXPECT_EQ(back.mesh.faces, square().faces);
  EXPECT_EQ(back.skin, square_skin());
  EXPECT_EQ(read_mesh(file).positions, square().positions);  // plain readers skip the weights

  const fs::path plain = tmp.path() / "plain.ply";
  write_mesh(plain, square());
  EXPECT_EQ(error_of([&] { static_cast<void>(read_skinned_mesh(plain)); }),
            plain.string() + ": read: the vertex element has no 'joint0' property");
  const fs::path obj = tmp.path() / "sq.obj";
  write_mesh(obj, square());
  EXPECT_NE(error_of([&] { static_cast<void>(read_skinned_mesh(obj)); }).find("PLY only"),
            std::string::npos);
}

TEST(Skin, ToolsThatChangeAMeshKeepItsSkinAndColours) {
  const TempDir tmp;
  const fs::path skinned = tmp.path() / "sq.ply";
  const fs::path plain = tmp.path() / "plain.ply";
  write_skinned_mesh(skinned, square(), square_skin());
  write_mesh(plain, square());
  EXPECT_EQ(read_attributed_mesh(skinned).skin, square_skin());
  EXPECT_TRUE(read_attributed_mesh(skinned).colours.empty());
  EXPECT_TRUE(read_attributed_mesh(plain).skin.empty());
  EXPECT_THROW(static_cast<void>(read_attributed_mesh(tmp.path() / "none.ply")), MeshIoError);

  // A changed copy (one vertex moved to the middle of an edge) keeps its skin, interpolated.
  AttributedMesh source = read_attributed_mesh(skinned);
  TriMesh changed = source.mesh;
  changed.positions[3] = Vec3f(0.0f, 0.5f, 0.0f);
  const fs::path out = tmp.path() / "out.ply";
  KeptAttributes kept = write_mesh_keeping_attributes(out, changed, source);
  EXPECT_TRUE(kept.skin);
  EXPECT_FALSE(kept.colours);
  const SkinnedMesh back = read_skinned_mesh(out);
  EXPECT_EQ(back.skin[0], source.skin[0]);
  EXPECT_NEAR(back.skin[3].weights[0], 0.5f, 1e-5);

  // With colours too: both written, read back in one pass, the moved vertex's colour between its
  // edge's ends.
  source.colours = {{0, 0, 0}, {200, 0, 0}, {0, 200, 0}, {0, 0, 200}};
  ASSERT_EQ(source.colours.size(), source.mesh.vertex_count());
  kept = write_mesh_keeping_attributes(out, changed, source, /*binary=*/false);
  EXPECT_TRUE(kept.skin && kept.colours);
  const AttributedMesh both = read_attributed_mesh(out);
  EXPECT_EQ(both.skin[0], source.skin[0]);
  EXPECT_EQ(both.colours[0], source.colours[0]);
  EXPECT_EQ(both.colours[1], source.colours[1]);
  EXPECT_NE(both.colours[3], source.colours[3]);

  // No skin to keep, or a format that cannot hold one: the mesh alone.
  kept = write_mesh_keeping_attributes(tmp.path() / "out.obj", changed, source);
  EXPECT_FALSE(kept.skin || kept.colours);
  kept = write_mesh_keeping_attributes(tmp.path() / "out2.ply", changed,
                                       AttributedMesh{square(), {}, {}});
  EXPECT_FALSE(kept.skin || kept.colours);
  EXPECT_TRUE(read_attributed_mesh(tmp.path() / "out2.ply").skin.empty());
}

TEST(Skin, ColumnsThatDoNotFitTheirTypeAreNotWritten) {
  const TempDir tmp;
  VertexColumn c{"joint0", VertexColumn::Type::kUInt16, {0, 1, 70000, 2}};
  WriteOptions o;
  o.columns = std::span<const VertexColumn>(&c, 1);
  const fs::path file = tmp.path() / "bad.ply";
  EXPECT_NE(error_of([&] { write_mesh(file, square(), o); }).find("vertex 2: joint0 = 70000"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(file));
  c.values = {0, 1, 2};
  EXPECT_NE(error_of([&] { write_mesh(file, square(), o); }).find("3 values for 4 vertices"),
            std::string::npos);
}

// --- MakeHuman's rigged bodies -------------------------------------------------------------------

MakeHumanFiles makehuman_files() {
  return {kMakeHuman / "base.obj", kMakeHuman / "basemesh_vertex_groups.json",
          kMakeHuman / "rig.game_engine.json", kMakeHuman / "weights.game_engine.json"};
}

TEST(MakeHuman, TheBaseBodyIsRiggedWithTheWholeSkeleton) {
  const RiggedBody body = load_makehuman_body(makehuman_files(), {});
  EXPECT_EQ(body.mesh.vertex_count(), 13380u);  // the group "body"
  EXPECT_EQ(body.skeleton.size(), 53u);
  EXPECT_EQ(body.skeleton.joints[0].name, "Root");
  EXPECT_NO_THROW(check_skin(body.skin, body.mesh.vertex_count(), body.skeleton.size(), "body"));
  // The neck joint sits on the base mesh's neck (5.89 dm, the data's README).
  const auto neck = body.skeleton.find("neck_01");
  ASSERT_TRUE(neck);
  EXPECT_NEAR(body.skeleton.joints[*neck].position.y(), 5.89, 0.01);
}

TEST(MakeHuman, MacroTargetsFollowTheModelAndRefuseBadShares) {
  MacroBody m;
  m.gender = 0.0;
  m.targets_dir = "t";
  const auto female = macro_targets(m);
  ASSERT_EQ(female.size(), 3u);
  EXPECT_EQ(female[0].file, fs::path("t") / "african-female-young.target");
  EXPECT_NEAR(female[0].weight, 1.0 / 3, 1e-12);
  m.gender = 0.25;
  m.ethnic = {0.0, 0.0, 1.0};
  const auto mixed = macro_targets(m);
  ASSERT_EQ(mixed.size(), 2u);
  EXPECT_NEAR(mixed[0].weight + mixed[1].weight, 1.0, 1e-12);
  m.gender = 1.5;
  EXPECT_THROW(static_cast<void>(macro_targets(m)), MakeHumanError);
  m.gender = 0.5;
  m.ethnic = {0.5, 0.5, 0.5};
  EXPECT_NE(error_of([&] { static_cast<void>(macro_targets(m)); }).find("sum to 1.5"),
            std::string::npos);
}

TEST(MakeHuman, BadFilesAreErrorsNamingTheFileAndTheReason) {
  const TempDir tmp;
  const fs::path alien = tmp.path() / "alien.target";
  write_text(alien, "# a target of a bigger mesh\n12 0.1 0 0\n20001 0.1 0 0\n");
  EXPECT_EQ(error_of([&] {
              static_cast<void>(load_makehuman_body(makehuman_files(), {{alien, 1.0}}));
            }),
            alien.string() +
                ": line 3: vertex 20001, but the base mesh has 19158: a target of another mesh");
  write_text(alien, "12 0.1 zero 0\n");
  EXPECT_NE(error_of([&] {
              static_cast<void>(load_makehuman_body(makehuman_files(), {{alien, 1.0}}));
            }).find("line 1: expected 'vertex dx dy dz'"),
            std::string::npos);

  MakeHumanFiles files = makehuman_files();
  files.weights = tmp.path() / "weights.json";
  write_text(files.weights, R"({"weights": {"tail_01": [[0, 1.0]]}})");
  EXPECT_EQ(error_of([&] { static_cast<void>(load_makehuman_body(files, {})); }),
            files.weights.string() + ": bone 'tail_01' is not in the rig " + files.rig.string());
  write_text(files.weights, R"({"weights": {"head": [[0, 1.0]]}})");
  EXPECT_EQ(error_of([&] { static_cast<void>(load_makehuman_body(files, {})); }),
            files.weights.string() +
                ": the weights do not cover the body: base-mesh vertex 1 has no weight");
  write_text(files.weights, "{\"weights\": ");
  EXPECT_NE(error_of([&] { static_cast<void>(load_makehuman_body(files, {})); }).find("not JSON"),
            std::string::npos);
}

// --- The shipped body library
// ---------------------------------------------------------------------

LoadedTemplate load_body(const std::string& name) {
  return load_template(config::load_body_template(kBodies / name / (name + ".toml")));
}

// Ray parity along a fixed, slightly skewed direction: inside a closed surface or not.
bool inside(const std::vector<const TriMesh*>& meshes, const Vec3d& p) {
  const Vec3d dir = Vec3d(1.0, 0.013, 0.007).normalized();
  int crossings = 0;
  for (const TriMesh* m : meshes) {
    for (const Face& f : m->faces) {
      const Vec3d a = m->positions[f[0]].cast<double>();
      const Vec3d e1 = m->positions[f[1]].cast<double>() - a;
      const Vec3d e2 = m->positions[f[2]].cast<double>() - a;
      const Vec3d h = dir.cross(e2);
      const double det = e1.dot(h);
      if (std::abs(det) < 1e-14) continue;
      const Vec3d s = p - a;
      const double u = s.dot(h) / det;
      if (u < 0.0 || u > 1.0) continue;
      const Vec3d q = s.cross(e1);
      const double v = dir.dot(q) / det;
      if (v < 0.0 || u + v > 1.0) continue;
      if (e2.dot(q) / det > 0.0) ++crossings;
    }
  }
  return crossings % 2 == 1;
}

double height_of(const LoadedTemplate& t) {
  float lo = 1e9f;
  float hi = -1e9f;
  for (const TriMesh* m : {&t.mesh, &t.rig->head}) {
    for (const Vec3f& p : m->positions) {
      lo = std::min(lo, p.y());
      hi = std::max(hi, p.y());
    }
  }
  return hi - lo;
}

class ShippedBody : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedBody, CarriesAWholeRigWithWeightsOnEveryVertex) {
  const LoadedTemplate t = load_body(GetParam());
  ASSERT_TRUE(t.rig.has_value());
  const TemplateRigging& rig = *t.rig;
  EXPECT_EQ(rig.skeleton.size(), 53u);
  EXPECT_EQ(rig.skin.size(), t.mesh.vertex_count());
  EXPECT_EQ(rig.head_skin.size(), rig.head.vertex_count());
  for (const SkinWeights* skin : {&rig.skin, &rig.head_skin}) {
    for (const VertexSkin& s : *skin) ASSERT_NEAR(weight_sum(s), 1.0f, 1e-5f);
  }
}

TEST_P(ShippedBody, JointsLieInsideTheBody) {
  const LoadedTemplate t = load_body(GetParam());
  ASSERT_TRUE(t.rig.has_value());
  const std::vector<const TriMesh*> whole = {&t.mesh, &t.rig->head};
  for (const Joint& j : t.rig->skeleton.joints) {
    if (j.name == "Root") continue;  // on the ground between the feet, by the rig's design
    EXPECT_TRUE(inside(whole, j.position)) << GetParam() << ": joint " << j.name << " at "
                                           << j.position.transpose() << " is outside the body";
  }
}

TEST_P(ShippedBody, TheHeadAboveTheNeckFollowsTheHeadAndNeckJoints) {
  const LoadedTemplate t = load_body(GetParam());
  ASSERT_TRUE(t.rig.has_value());
  const auto head = t.rig->skeleton.find("head");
  const auto neck = t.rig->skeleton.find("neck_01");
  ASSERT_TRUE(head && neck);
  // Right above the cut the neck's base still moves with the upper spine, as on the body below.
  const float above = static_cast<float>(t.neck.center.y() + 0.02);
  for (std::size_t v = 0; v < t.rig->head_skin.size(); ++v) {
    if (t.rig->head.positions[v].y() < above) continue;
    const std::uint16_t j = dominant_joint(t.rig->head_skin[v]);
    ASSERT_TRUE(j == *head || j == *neck)
        << GetParam() << ": head vertex " << v << " follows " << t.rig->skeleton.joints[j].name;
  }
}

INSTANTIATE_TEST_SUITE_P(Bodies, ShippedBody, ::testing::Values("female", "male"));

TEST(ShippedBodies, FemaleAndMaleDiffer) {
  const LoadedTemplate female = load_body("female");
  const LoadedTemplate male = load_body("male");
  // MakeHuman's young female and male of the default ethnic mix: 1.59 m and 1.73 m.
  EXPECT_GT(height_of(male) - height_of(female), 0.08);
  EXPECT_GT(male.neck.radius, female.neck.radius * 1.1);
  const auto hand = female.rig->skeleton.find("hand_l");
  ASSERT_TRUE(hand);
  EXPECT_GT(
      (male.rig->skeleton.joints[*hand].position - female.rig->skeleton.joints[*hand].position)
          .norm(),
      0.03);
}

TEST(ShippedBodies, ARigTheWalkCannotMoveIsRefusedWhenTheTemplateLoads) {
  const TempDir tmp;
  for (const char* f : {"female.ply", "female-head.ply"}) {
    fs::copy_file(kBodies / "female" / f, tmp.path() / f);
  }
  std::ifstream in(kBodies / "female" / "female.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (std::size_t at = 0; (at = text.find("\"thigh_l\"", at)) != std::string::npos; ++at) {
    text.replace(at, 9, "\"femur_l\"");
  }
  write_text(tmp.path() / "female.toml", text);
  const std::string why = error_of([&] {
    static_cast<void>(load_template(config::load_body_template(tmp.path() / "female.toml")));
  });
  EXPECT_NE(why.find("female.ply: [rig]: walk: the skeleton has no joint 'thigh_l'"),
            std::string::npos)
      << why;
}

TEST(ShippedBodies, TheStaticTemplateHasNoRig) {
  EXPECT_FALSE(load_body("makehuman").rig.has_value());
}

TEST(BodyTemplateRig, TheTomlRefusesAJointBeforeItsParent) {
  const std::string text = R"(name = "b"
licence = "l"
mesh = "b.ply"
units = "m"
up = "+y"
front = "+z"
[neck]
center = [0.0, 1.0, 0.0]
normal = [0.0, 1.0, 0.0]
radius = 0.05
[rig]
name = "r"
head = "h.ply"
[[rig.joint]]
name = "spine"
parent = "root"
position = [0.0, 1.0, 0.0]
[[rig.joint]]
name = "root"
position = [0.0, 0.0, 0.0]
)";
  EXPECT_NE(error_of([&] {
              static_cast<void>(config::parse_body_template(text, "b.toml", "."));
            }).find("b.toml:16:10: rig.joint.parent = \"root\": is not a joint before this one"),
            std::string::npos);
  std::string obj = text;
  obj.replace(obj.find("b.ply"), 5, "b.obj");
  obj.replace(obj.find("parent = \"root\"\n"), 16, "");
  EXPECT_NE(error_of([&] {
              static_cast<void>(config::parse_body_template(obj, "b.toml", "."));
            }).find("must be a .ply file with [rig]"),
            std::string::npos);
}

}  // namespace
}  // namespace booth::core

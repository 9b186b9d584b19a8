// SPDX-License-Identifier: Apache-2.0
// LOD sets (core/lod.hpp), their files (core/lod_library.hpp, core/gltf_writer.hpp) and the
// library's index. The head scan's set is built once for the suite from a 50,000-face
// simplification of tests/data/igea-head.ply (the size the issue's timing target names), with the
// bundled face mask and the default ladder.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include "booth/config/lod_ladder.hpp"
#include "booth/config/mask_file.hpp"
#include "booth/core/gltf_writer.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/topology.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/storage/sha256.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path source_dir() {
  return fs::path(BOOTH_TEST_DATA_DIR).parent_path().parent_path();
}

// A fresh, empty folder under the temp dir for one test, removed when the program ends.
fs::path scratch(const std::string& name) {
  struct Folders {
    std::vector<fs::path> made;
    ~Folders() {
      std::error_code ec;
      for (const fs::path& p : made) fs::remove_all(p, ec);
    }
  };
  static Folders folders;
  // The pid keeps two runs apart (ctest in two build trees at once, or ctest -j).
  const fs::path dir =
      fs::temp_directory_path() / ("booth_test_lod_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  folders.made.push_back(dir);
  return dir;
}

std::string read(const fs::path& p) {
  return storage::read_whole_file(p);
}

void write(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << s;
}

// The JSON chunk of a .glb (the container: 12-byte header, then chunk length, type "JSON", data).
json glb_json(const std::string& glb) {
  EXPECT_GE(glb.size(), 20u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  std::uint32_t version = 0, total = 0, length = 0, type = 0;
  std::memcpy(&version, glb.data() + 4, 4);
  std::memcpy(&total, glb.data() + 8, 4);
  std::memcpy(&length, glb.data() + 12, 4);
  std::memcpy(&type, glb.data() + 16, 4);
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(total, glb.size());
  EXPECT_EQ(type, 0x4E4F534Au);  // "JSON"
  return json::parse(glb.substr(20, length));
}

struct HeadSet {
  core::TriMesh input;  // the 50,000-face head
  std::vector<float> preserve;
  core::LodSet set;
};

class LodHead : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    head_ = std::make_unique<HeadSet>();
    head_->input = core::read_mesh(test::data_path("igea-head.ply"));
    core::SimplifyParams sp;
    sp.target_faces = 50000;
    (void)core::simplify(head_->input, sp);
    head_->preserve = core::vertex_preserve_weights(
        head_->input, config::load_mask_file(source_dir() / "config/masks/igea-face.toml"));
    core::LodParams params;
    params.preserve = head_->preserve;
    head_->set = core::build_lod_set(head_->input, config::default_ladder(), params);
  }
  static void TearDownTestSuite() { head_.reset(); }
  static const core::LodSet& set() { return head_->set; }
  static std::unique_ptr<HeadSet> head_;
};
std::unique_ptr<HeadSet> LodHead::head_;

// ---------------------------------------------------------------------------------------------
// The levels.

TEST_F(LodHead, FacesFallAndErrorsRiseDownTheLadder) {
  const core::LodSet& s = set();
  ASSERT_EQ(s.levels.size(), 3u);
  EXPECT_EQ(s.input_faces, 50000u);
  EXPECT_TRUE(s.faces_decrease);
  EXPECT_TRUE(s.errors_rise);
  EXPECT_EQ(s.order_problems, "");
  const std::size_t targets[] = {43000, 3200, 1000};
  for (std::size_t i = 0; i < 3; ++i) {
    const core::LodLevel& l = s.levels[i];
    EXPECT_TRUE(l.simplified);
    EXPECT_FALSE(l.simplify.stopped_early) << l.name;
    EXPECT_LE(l.mesh.faces.size(), targets[i]) << l.name;
    EXPECT_GE(l.mesh.faces.size(), targets[i] - 2) << l.name;  // a collapse removes two faces
    if (i > 0) {
      EXPECT_LT(l.mesh.faces.size(), s.levels[i - 1].mesh.faces.size());
      EXPECT_GT(l.error.rms_m, s.levels[i - 1].error.rms_m) << l.name;
      EXPECT_GT(l.error.max_m, s.levels[i - 1].error.max_m) << l.name;
      EXPECT_GE(l.error.max_m, l.error.rms_m);
      EXPECT_NEAR(l.error.rms_percent, 100.0 * l.error.rms_m / s.lod0_diagonal_m, 1e-12);
    }
  }
  // LOD0's own error is zero by definition; against the 50,000-face input it is measured.
  EXPECT_EQ(s.levels[0].error.rms_m, 0.0);
  ASSERT_TRUE(s.lod0_vs_input.has_value());
  EXPECT_GT(s.lod0_vs_input->rms_m, 0.0);
  EXPECT_LT(s.lod0_vs_input->rms_m, s.levels[1].error.rms_m);
  // Plausible sizes: the head is 0.1 units across (diagonal 0.156); the rough level stays within
  // half a percent of it in RMS (measured 0.19 %).
  EXPECT_NEAR(s.lod0_diagonal_m, 0.156, 0.002);
  EXPECT_LT(s.levels[2].error.rms_percent, 0.5);
}

// One test for three properties of the same set: the suite builds it once per process, and ctest
// runs every test in a process of its own.
TEST_F(LodHead, LevelsAreManifoldNestAndKeepTheMask) {
  // Manifold, with the input's boundary and components.
  const core::TopologyReport t0 = core::check_topology(head_->input);
  for (const core::LodLevel& l : set().levels) {
    const core::TopologyReport t = core::check_topology(l.mesh);
    EXPECT_TRUE(t.clean()) << l.name << ": " << t.summary();
    EXPECT_EQ(t.boundary_loops, t0.boundary_loops) << l.name;
    EXPECT_EQ(t.components, t0.components) << l.name;
  }

  // Halfedge collapse keeps each survivor where it was: every level's vertices are among the
  // previous level's, bit for bit (what lets the preserve weights follow them).
  for (std::size_t i = 1; i < set().levels.size(); ++i) {
    const auto& before = set().levels[i - 1].mesh.positions;
    std::set<std::vector<float>> have;
    for (const auto& p : before) have.insert({p.x(), p.y(), p.z()});
    for (const auto& p : set().levels[i].mesh.positions) {
      ASSERT_TRUE(have.count({p.x(), p.y(), p.z()})) << "level " << i;
    }
  }

  // LOD0 (43,000 of 50,000 faces) keeps the whole face at the mask's a = 4; the default ladder's
  // lower a on the medium and rough levels lets the face simplify, but it still holds a far
  // larger share of their vertices than of the head's surface (6.4 % of the full scan's
  // vertices).
  const std::size_t masked = static_cast<std::size_t>(std::count_if(
      head_->preserve.begin(), head_->preserve.end(), [](float a) { return a >= 0.0f; }));
  const auto& levels = set().levels;
  EXPECT_EQ(levels[0].preserved_vertices, masked);
  EXPECT_EQ(levels[0].simplify.preserved_vertices_kept, masked);
  for (std::size_t i = 1; i < levels.size(); ++i) {
    EXPECT_EQ(levels[i].simplify.preserved_vertices_kept, levels[i].preserved_vertices);
    EXPECT_LT(levels[i].preserved_vertices, levels[i - 1].preserved_vertices);
    EXPECT_GT(static_cast<double>(levels[i].preserved_vertices),
              0.1 * static_cast<double>(levels[i].mesh.positions.size()))
        << levels[i].name;
  }
}

TEST_F(LodHead, TheChainCostsLittleAgainstSimplifyingFromLod0) {
  // The rough level made from the medium one (the chain) against made from LOD0 directly, with
  // the same weights (the mask's regions are shapes, so evaluating them on LOD0 gives what the
  // chain carried): chaining compounds two greedy runs, and may not cost more than a quarter.
  const core::LodLevel& lod0 = set().levels[0];
  config::LodLadder direct;
  const config::LodLadder defaults = config::default_ladder();
  const config::LodLadderLevel& rough = defaults.levels[2];
  direct.levels = {{"lod0", std::nullopt, 0.0, std::nullopt},
                   {"rough", rough.faces, rough.switch_distance_m, rough.a}};
  const std::vector<float> w = core::vertex_preserve_weights(
      lod0.mesh, config::load_mask_file(source_dir() / "config/masks/igea-face.toml"));
  core::LodParams params;
  params.preserve = w;
  const core::LodSet d = core::build_lod_set(lod0.mesh, direct, params);
  const double chain = set().levels[2].error.rms_m;
  const double from_lod0 = d.levels[1].error.rms_m;
  std::printf("rough level RMS against LOD0: chain %.4f mm, from LOD0 %.4f mm\n", 1000 * chain,
              1000 * from_lod0);
  EXPECT_LT(chain, 1.25 * from_lod0);
}

// ---------------------------------------------------------------------------------------------
// The files.

TEST_F(LodHead, ManifestHashesMatchTheFiles) {
  const fs::path dir = scratch("manifest") / "head-1";
  core::LodSetInfo info;
  info.set_id = "head-1";
  info.created_utc = "2024-05-01T12:00:00Z";
  info.template_name = "makehuman-default";
  info.mask_preset = "igea-face";
  info.source = "igea-head.ply";
  info.ladder = config::default_ladder();
  const core::LodManifest written =
      core::write_lod_set(dir, set(), info, core::LodFormats{.obj = true, .ply = true});

  const json m = json::parse(read(dir / "manifest.json"));
  EXPECT_EQ(m["format"], "booth-lod-set/1");
  EXPECT_EQ(m["set_id"], "head-1");
  EXPECT_EQ(m["created_utc"], "2024-05-01T12:00:00Z");
  EXPECT_EQ(m["template"], "makehuman-default");
  EXPECT_EQ(m["mask_preset"], "igea-face");
  EXPECT_EQ(m["units"]["length"], "m");
  ASSERT_EQ(m["levels"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const json& l = m["levels"][i];
    const core::LodLevel& want = set().levels[i];
    EXPECT_EQ(l["name"], want.name);
    EXPECT_EQ(l["faces"], want.mesh.faces.size());
    EXPECT_EQ(l["vertices"], want.mesh.positions.size());
    EXPECT_EQ(l["error"]["rms_m"], want.error.rms_m);
    EXPECT_EQ(l["switch_distance_m"], want.switch_distance_m);
    EXPECT_EQ(l["screen_coverage"], want.screen_coverage);
    EXPECT_EQ(l["files"]["glb"]["path"], "lod" + std::to_string(i) + ".glb");
  }
  EXPECT_EQ(m["levels"][1]["screen_coverage"],
            config::screen_coverage(config::default_ladder(), 40.0));

  // Every file of the folder but the manifest is listed, once, with its size and hash, recomputed
  // here from the bytes on disk; nothing else (no temporary) is left in the folder.
  std::set<std::string> on_disk;
  for (const auto& e : fs::directory_iterator(dir)) on_disk.insert(e.path().filename().string());
  EXPECT_EQ(on_disk, (std::set<std::string>{"lod0.glb", "lod0.obj", "lod0.ply", "lod1.glb",
                                            "lod1.obj", "lod1.ply", "lod2.glb", "lod2.obj",
                                            "lod2.ply", "lods.glb", "manifest.json"}));
  ASSERT_EQ(m["files"].size(), 10u);
  for (const json& f : m["files"]) {
    const std::string bytes = read(dir / f["path"].get<std::string>());
    EXPECT_EQ(f["bytes"], bytes.size()) << f["path"];
    EXPECT_EQ(f["sha256"], storage::sha256_hex(bytes)) << f["path"];
  }
  EXPECT_EQ(written.manifest_sha256, storage::sha256_file(dir / "manifest.json"));
  EXPECT_NO_THROW(core::verify_set(dir, core::read_manifest(dir)));

  // The per-level glb holds the level: counts as the accessors say.
  const json g = glb_json(read(dir / "lod1.glb"));
  EXPECT_EQ(g["asset"]["version"], "2.0");
  const json& prim = g["meshes"][0]["primitives"][0];
  EXPECT_EQ(g["accessors"][prim["indices"].get<int>()]["count"],
            3 * set().levels[1].mesh.faces.size());
  EXPECT_EQ(g["accessors"][prim["attributes"]["POSITION"].get<int>()]["count"],
            set().levels[1].mesh.positions.size());
  EXPECT_TRUE(prim["attributes"].contains("NORMAL"));

  // The chain: node 0 is LOD0, the scene's only node, and lists the others with MSFT_lod.
  const json c = glb_json(read(dir / "lods.glb"));
  EXPECT_EQ(c["extensionsUsed"], json::array({"MSFT_lod"}));
  EXPECT_FALSE(c.contains("extensionsRequired"));
  EXPECT_EQ(c["scenes"][0]["nodes"], json::array({0}));
  EXPECT_EQ(c["nodes"][0]["extensions"]["MSFT_lod"]["ids"], json::array({1, 2}));
  const json cov = c["nodes"][0]["extras"]["MSFT_screencoverage"];
  ASSERT_EQ(cov.size(), 3u);
  EXPECT_EQ(cov[0], set().levels[1].screen_coverage);  // LOD0 down to where LOD1 takes over
  EXPECT_EQ(cov[1], set().levels[2].screen_coverage);
  EXPECT_EQ(cov[2], 0.0);  // the rough level is never culled
  EXPECT_EQ(m["chain"]["msft_screencoverage"], cov);
}

TEST(Sha256, KnownVectors) {
  // FIPS 180-2, appendix B.1, and the empty string.
  EXPECT_EQ(storage::sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(storage::sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  const fs::path f = scratch("sha") / "abc";
  write(f, "abc");
  EXPECT_EQ(storage::sha256_file(f), storage::sha256_hex("abc"));
  EXPECT_THROW((void)storage::sha256_file(f.parent_path() / "missing"), storage::FileError);
}

// Every .glb the suite writes goes through the Khronos glTF-Validator (npm package gltf-validator,
// installed by `firmware/scripts/dev deps`), which must report zero errors.
TEST_F(LodHead, EveryGlbPassesTheKhronosValidator) {
  if (std::system("node --version > /dev/null 2>&1") != 0) {
    if (test::require_tools()) FAIL() << "node is not installed (firmware/scripts/dev deps)";
    GTEST_SKIP() << "node is not installed";
  }
  const fs::path dir = scratch("validator") / "head-v";
  core::LodSetInfo info;
  info.set_id = "head-v";
  info.created_utc = "2024-05-01T12:00:00Z";
  info.ladder = config::default_ladder();
  (void)core::write_lod_set(dir, set(), info);
  // Two more shapes: a tiny mesh (uint16 indices, 4-byte padding after an odd count of shorts)
  // and one of 257^2 = 66,049 vertices, over the 65,534 that uint16 indices can number.
  write(dir / "tetra.glb", core::encode_glb(test::tetrahedron(), "tetra"));
  write(dir / "grid.glb", core::encode_glb(test::grid(256), "grid"));
  EXPECT_EQ(glb_json(read(dir / "tetra.glb"))["accessors"][2]["componentType"], 5123);  // uint16
  EXPECT_EQ(glb_json(read(dir / "grid.glb"))["accessors"][2]["componentType"], 5125);   // uint32
  const std::string cmd = "node " + (source_dir() / "tests/support/gltf_validate.js").string() +
                          " " + BOOTH_NPM_DIR + " " + (dir / "*.glb").string() + " > " +
                          (dir / "validator.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string out = read(dir / "validator.txt");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 77) {
    if (test::require_tools()) FAIL() << out;
    GTEST_SKIP() << out;
  }
  std::printf("%s", out.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << out;
  // Six files, each "0 errors, 0 warnings"; only the chain has infos (MSFT_lod is not known to the
  // validator, and the LOD nodes are outside the scene by the extension's design).
  std::size_t clean = 0;
  for (std::size_t at = 0; (at = out.find(": 0 errors, 0 warnings", at)) != std::string::npos;
       ++at) {
    ++clean;
  }
  EXPECT_EQ(clean, 6u) << out;
}

TEST(GltfWriter, NormalsAreUnitAndOutward) {
  const core::TriMesh s = test::icosphere(2);
  const std::vector<core::Vec3f> n = core::vertex_normals(s);
  ASSERT_EQ(n.size(), s.positions.size());
  for (std::size_t v = 0; v < n.size(); ++v) {
    EXPECT_NEAR(n[v].norm(), 1.0f, 1e-6f);
    EXPECT_GT(n[v].dot(s.positions[v]), 0.99f);  // on a unit sphere the normal is the position
  }
}

TEST(GltfWriter, RefusesBadInput) {
  EXPECT_THROW((void)core::encode_glb(core::TriMesh{}, "empty"), std::invalid_argument);
  core::TriMesh bad = test::tetrahedron();
  bad.faces[0][1] = 9;
  EXPECT_THROW((void)core::encode_glb(bad, "bad"), std::invalid_argument);
  const core::TriMesh t = test::tetrahedron();
  const core::GltfLevel levels[] = {{"a", &t}, {"b", &t}};
  const double rising[] = {0.1, 0.2};
  EXPECT_THROW((void)core::encode_glb_lod_chain(levels, rising), std::invalid_argument);
  const double one[] = {0.1};
  EXPECT_THROW((void)core::encode_glb_lod_chain(levels, one), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Small inputs and bad ones.

TEST(Lod, AnInputSmallerThanLod0IsLod0AsItIs) {
  // 1,280 faces: under the fine target, so LOD0 is the input; under the medium target too (3,200),
  // so the medium level is a copy and the order check says so (booth lod exits 5 for it).
  const core::TriMesh s = test::icosphere(3);
  const core::LodSet set = core::build_lod_set(s, config::default_ladder());
  ASSERT_EQ(set.levels.size(), 3u);
  EXPECT_FALSE(set.levels[0].simplified);
  EXPECT_FALSE(set.lod0_vs_input.has_value());
  EXPECT_EQ(set.levels[0].mesh.faces, s.faces);
  EXPECT_FALSE(set.levels[1].simplified);
  EXPECT_EQ(set.levels[1].error.rms_m, 0.0);
  EXPECT_TRUE(set.levels[2].simplified);
  EXPECT_LE(set.levels[2].mesh.faces.size(), 1000u);
  EXPECT_FALSE(set.faces_decrease);
  EXPECT_EQ(set.order_problems,
            "level 1 (medium) has 1280 faces, not fewer than the 1280 of level 0");
}

TEST(Lod, FullKeepsTheInput) {
  config::LodLadder l;
  l.levels = {{"all", std::nullopt, 0.0, std::nullopt}, {"less", 320, 10.0, std::nullopt}};
  const core::TriMesh s = test::icosphere(3);
  const core::LodSet set = core::build_lod_set(s, l);
  EXPECT_EQ(set.levels[0].mesh.faces.size(), 1280u);
  EXPECT_LE(set.levels[1].mesh.faces.size(), 320u);
  EXPECT_TRUE(set.faces_decrease);
  EXPECT_TRUE(set.errors_rise);
  EXPECT_GT(set.levels[1].error.rms_m, 0.0);
}

// The switch check's search, with a similarity that only looks at the face count (the renderer's
// is ui::switch_ssim, tested in test_crowd.cpp): a level that passes is kept as the ladder says,
// one that does not is made again with a quarter more faces until it passes, and one that never
// can keeps the most alike and is named in switch_problems.
config::LodLadder checked_ladder(std::size_t medium, std::size_t rough) {
  config::LodLadder l;
  l.switch_ssim = 0.97;
  l.levels = {{"all", std::nullopt, 0.0, std::nullopt},
              {"medium", medium, 40.0, std::nullopt},
              {"rough", rough, 100.0, std::nullopt}};
  return l;
}

TEST(LodSwitchCheck, AlikeLevelsAreKeptAsTheLadderSays) {
  const core::TriMesh s = test::icosphere(4);  // 5,120 faces
  core::LodParams p;
  int calls = 0;
  p.switch_similarity = [&calls](const core::TriMesh&, const core::TriMesh&, double) {
    ++calls;
    return 0.99;
  };
  const core::LodSet set = core::build_lod_set(s, checked_ladder(1000, 300), p);
  EXPECT_EQ(calls, 2);  // one a switch
  EXPECT_FALSE(set.levels[0].switch_similarity.has_value());
  for (std::size_t i = 1; i < 3; ++i) {
    EXPECT_EQ(set.levels[i].switch_similarity, 0.99);
    EXPECT_EQ(set.levels[i].raised_from_faces, 0u);
  }
  EXPECT_LE(set.levels[1].mesh.faces.size(), 1000u);
  EXPECT_TRUE(set.switches_hold);
  EXPECT_EQ(set.switch_problems, "");
}

TEST(LodSwitchCheck, ALevelThatShowsGetsMoreFaces) {
  const core::TriMesh s = test::icosphere(4);
  core::LodParams p;
  std::vector<std::pair<double, std::size_t>> asked;  // distance, coarser's faces
  // Alike from 1,500 faces on at 40 m; the rough level always.
  p.switch_similarity = [&asked](const core::TriMesh& finer, const core::TriMesh& coarser,
                                 double d) {
    asked.emplace_back(d, coarser.faces.size());
    EXPECT_GT(finer.faces.size(), coarser.faces.size());
    return d < 50.0 && coarser.faces.size() < 1500 ? 0.9 : 0.98;
  };
  const core::LodSet set = core::build_lod_set(s, checked_ladder(1000, 300), p);
  // 1,000, then 1,250 and 1,562 faces (a quarter more each time): the third holds.
  ASSERT_EQ(asked.size(), 4u);
  EXPECT_EQ(asked[0], std::make_pair(40.0, std::size_t{1000}));
  EXPECT_LE(asked[1].second, 1250u);
  EXPECT_GT(asked[1].second, 1200u);
  EXPECT_GE(asked[2].second, 1500u);
  EXPECT_EQ(asked[3].first, 100.0);
  EXPECT_EQ(set.levels[1].raised_from_faces, 1000u);
  EXPECT_EQ(set.levels[1].mesh.faces.size(), asked[2].second);
  EXPECT_EQ(set.levels[1].target_faces, 1000u);  // the ladder's, as the manifest says
  EXPECT_EQ(set.levels[1].switch_similarity, 0.98);
  EXPECT_EQ(set.levels[2].raised_from_faces, 0u);
  EXPECT_TRUE(set.switches_hold);
  // The levels still nest: every vertex of the rough level is one of the medium level's.
  const auto& medium = set.levels[1].mesh.positions;
  for (const core::Vec3f& v : set.levels[2].mesh.positions) {
    EXPECT_NE(std::find(medium.begin(), medium.end(), v), medium.end());
  }
}

TEST(LodSwitchCheck, ASwitchThatAlwaysShowsIsReportedWithTheMostAlikeKept) {
  const core::TriMesh s = test::icosphere(4);
  core::LodParams p;
  int calls = 0;
  // Worst at the ladder's count, a little better with more faces, never enough.
  p.switch_similarity = [&calls](const core::TriMesh&, const core::TriMesh& coarser, double d) {
    ++calls;
    return d > 50.0 ? 0.99 : 0.5 + 1e-5 * static_cast<double>(coarser.faces.size());
  };
  const core::LodSet set = core::build_lod_set(s, checked_ladder(1000, 300), p);
  EXPECT_EQ(calls, 1 + core::kMaxSwitchRaises + 1);  // bounded: the ladder's, six raises, rough
  EXPECT_EQ(set.levels[1].raised_from_faces, 1000u);
  EXPECT_LT(set.levels[1].mesh.faces.size(), 5120u);
  EXPECT_FALSE(set.switches_hold);
  EXPECT_NE(set.switch_problems.find("level 1 (medium) looks 0.5"), std::string::npos)
      << set.switch_problems;
  EXPECT_NE(set.switch_problems.find("under the ladder's 0.97"), std::string::npos);
}

TEST(LodSwitchCheck, NoCheckWithoutTheLaddersThresholdOrAFunction) {
  const core::TriMesh s = test::icosphere(4);
  core::LodParams p;
  int calls = 0;
  p.switch_similarity = [&calls](const core::TriMesh&, const core::TriMesh&, double) {
    ++calls;
    return 0.0;
  };
  config::LodLadder l = checked_ladder(1000, 300);
  l.switch_ssim.reset();
  const core::LodSet a = core::build_lod_set(s, l, p);
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(a.switches_hold);
  EXPECT_FALSE(a.levels[1].switch_similarity.has_value());
  const core::LodSet b = core::build_lod_set(s, checked_ladder(1000, 300));  // no function
  EXPECT_TRUE(b.switches_hold);
  EXPECT_FALSE(b.levels[1].switch_similarity.has_value());
}

TEST(Lod, RefusesBadInput) {
  const core::TriMesh s = test::icosphere(2);
  EXPECT_THROW((void)core::build_lod_set(s, config::LodLadder{}), std::invalid_argument);
  EXPECT_THROW((void)core::build_lod_set(core::TriMesh{}, config::default_ladder()),
               std::invalid_argument);
  const std::vector<float> wrong(3, 1.0f);
  core::LodParams p;
  p.preserve = wrong;
  try {
    (void)core::build_lod_set(s, config::default_ladder(), p);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "lod: 3 preserve weights for 162 vertices");
  }
}

// A mesh the simplifier refuses is refused before the first level, even where no level needs a
// collapse (it made a set whose levels were out of order).
TEST(Lod, RefusesAMeshTheSimplifierWouldRefuse) {
  core::TriMesh fin;  // three faces on one edge
  fin.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
  fin.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  try {
    (void)core::build_lod_set(fin, config::default_ladder());
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lod: the mesh is not a clean surface"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("1 non-manifold edge"), std::string::npos) << e.what();
  }
  core::TriMesh flat;  // a face of no area
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.faces = {{0, 1, 2}};
  EXPECT_THROW((void)core::build_lod_set(flat, config::default_ladder()), std::invalid_argument);
  core::TriMesh dangling = test::icosphere(1);
  dangling.faces[0][0] = 999;
  try {
    (void)core::build_lod_set(dangling, config::default_ladder());
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "lod: face 0 references vertex 999, but the mesh has 42 vertices");
  }
}

// ---------------------------------------------------------------------------------------------
// The library.

class LodLibrary : public ::testing::Test {
 protected:
  // A small set (icosphere, two levels) written into `dir` under `id`.
  static void make_set(const fs::path& dir, const std::string& id, int levels = 3) {
    config::LodLadder l;
    l.levels = {{"all", std::nullopt, 0.0, std::nullopt}, {"less", 320, 10.0, std::nullopt}};
    const core::LodSet set = core::build_lod_set(test::icosphere(levels), l);
    core::LodSetInfo info;
    info.set_id = id;
    info.created_utc = "2024-05-01T12:00:00Z";
    info.ladder = l;
    (void)core::write_lod_set(dir, set, info);
  }
  static std::string index_error(const fs::path& lib) {
    try {
      (void)core::read_index(lib);
    } catch (const core::LodLibraryError& e) {
      return e.what();
    }
    return "(no error)";
  }
};

TEST_F(LodLibrary, AddingSetsReplacesTheIndex) {
  const fs::path root = scratch("library");
  const fs::path lib = root / "stick/library";
  EXPECT_TRUE(core::read_index(lib).sets.empty());  // no index yet: a new library
  make_set(root / "b-set", "b-set");
  make_set(root / "a-set", "a-set", 4);
  core::LibraryIndex idx = core::add_set(lib, root / "b-set", "2024-05-02T00:00:00Z");
  ASSERT_EQ(idx.sets.size(), 1u);
  idx = core::add_set(lib, root / "a-set", "2024-05-03T00:00:00Z");
  ASSERT_EQ(idx.sets.size(), 2u);
  EXPECT_EQ(idx.sets[0].set_id, "a-set");  // sorted by id
  EXPECT_EQ(idx.sets[1].set_id, "b-set");
  EXPECT_EQ(idx.sets[0].faces, (std::vector<std::size_t>{5120, 320}));

  // What is on disk reads back the same, and the copies verify against their manifests.
  const core::LibraryIndex back = core::read_index(lib);
  EXPECT_EQ(back.updated_utc, "2024-05-03T00:00:00Z");
  ASSERT_EQ(back.sets.size(), 2u);
  EXPECT_EQ(back.sets[1].manifest_sha256, storage::sha256_file(root / "b-set/manifest.json"));
  for (const auto& e : back.sets) {
    EXPECT_NO_THROW(core::verify_set(lib / e.path, core::read_manifest(lib / e.path)));
  }
  EXPECT_FALSE(fs::exists(lib / "index.json.tmp"));
  EXPECT_FALSE(fs::exists(lib / ".incoming-a-set"));

  // Adding a set again is a no-op; another set under a used id is refused.
  EXPECT_EQ(core::add_set(lib, root / "a-set", "2024-05-04T00:00:00Z").sets.size(), 2u);
  make_set(root / "other/a-set", "a-set", 2);
  try {
    (void)core::add_set(lib, root / "other/a-set");
    FAIL() << "no error";
  } catch (const core::LodLibraryError& e) {
    EXPECT_NE(std::string(e.what()).find("set a-set is in the library already with another "
                                         "manifest"),
              std::string::npos)
        << e.what();
  }
  // A set already inside the library folder is indexed where it is.
  make_set(lib / "c-set", "c-set");
  EXPECT_EQ(core::add_set(lib, lib / "c-set").sets.size(), 3u);
}

TEST_F(LodLibrary, ATamperedSetIsRefused) {
  const fs::path root = scratch("tampered");
  make_set(root / "t", "t");
  std::string glb = read(root / "t/lod1.glb");
  glb[glb.size() / 2] = static_cast<char>(glb[glb.size() / 2] ^ 1);
  write(root / "t/lod1.glb", glb);
  try {
    (void)core::add_set(root / "lib", root / "t");
    FAIL() << "no error";
  } catch (const core::LodLibraryError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.substr(0, (root / "t/lod1.glb: verify set: SHA-256 is ").string().size()),
              (root / "t/lod1.glb: verify set: SHA-256 is ").string());
    EXPECT_NE(what.find(", the manifest says "), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(root / "lib/index.json"));  // nothing was added
  fs::remove(root / "t/lod1.glb");
  EXPECT_THROW(core::add_set(root / "lib", root / "t"), core::LodLibraryError);
}

TEST_F(LodLibrary, GarbageIndexIsAClearErrorNeverACrash) {
  const fs::path lib = scratch("garbage");
  const std::string p = (lib / "index.json").string();
  auto with_index = [&](const std::string& text) {
    write(lib / "index.json", text);
    return index_error(lib);
  };
  EXPECT_EQ(with_index("\x7f"
                       "ELF\x02\x01\x01 not an index"),
            p + ": read index: not JSON (parse error at line 1, column 1: syntax error while "
                "parsing value - invalid literal; last read: '\\x7F')");
  EXPECT_EQ(with_index(""), p + ": read index: the file is empty");
  // A real index cut short, as a crash of a non-atomic writer would leave it.
  const fs::path root = scratch("truncated");
  make_set(root / "s", "s");
  fs::remove(lib / "index.json");
  (void)core::add_set(lib, root / "s");
  const std::string whole = read(lib / "index.json");
  EXPECT_EQ(with_index(whole.substr(0, whole.size() / 2)).substr(0, p.size() + 27),
            p + ": read index: not JSON (par");
  // JSON, but not an index.
  EXPECT_EQ(with_index("[1, 2, 3]"), p + ": read index: the document: must be an object");
  EXPECT_EQ(with_index(R"({"format": "booth-lod-set/1"})"),
            p + ": read index: format: is \"booth-lod-set/1\", expected \"booth-lod-library/1\"");
  EXPECT_EQ(with_index(R"({"format": "booth-lod-library/1", "updated_utc": "x"})"),
            p + ": read index: sets: missing");
  EXPECT_EQ(with_index(R"({"format": "booth-lod-library/1", "updated_utc": "x",
                           "sets": [{"set_id": 5}]})"),
            p + ": read index: sets[0].set_id: must be a string");
  EXPECT_EQ(with_index(R"({"format": "booth-lod-library/1", "updated_utc": "x",
                           "sets": [{"set_id": "../../etc"}]})"),
            p + ": read index: sets[0].set_id: \"../../etc\" is not a valid set id");
  EXPECT_EQ(with_index(R"({"format": "booth-lod-library/1", "updated_utc": "x", "sets": [
    {"set_id": "a", "path": "a", "created_utc": "t", "template": null, "mask_preset": null,
     "faces": [10, -1], "manifest_sha256": "x"}]})"),
            p + ": read index: sets[0].faces[1]: must be a non-negative integer");
  // A number beyond any type (nlohmann's out_of_range 406, found by fuzz_lod_index).
  EXPECT_EQ(with_index(R"({"sets": [{"faces": [1)" + std::string(400, '8') + "]}]}")
                .substr(0, p.size() + 30),
            p + ": read index: not JSON (number");
  // Deep nesting: refused at the parse's depth bound, before the document is built.
  EXPECT_NE(with_index(std::string(200000, '[')).find(": read index: nested deeper than 32 levels"),
            std::string::npos);
  // A garbage index also stops add_set, which would otherwise drop the sets it lists.
  write(lib / "index.json", "garbage");
  EXPECT_THROW(core::add_set(lib, root / "s"), core::LodLibraryError);
  EXPECT_EQ(read(lib / "index.json"), "garbage");
}

TEST_F(LodLibrary, GarbageManifestIsAClearError) {
  const fs::path dir = scratch("bad-manifest");
  const std::string p = (dir / "manifest.json").string();
  auto error = [&](const std::string& text) {
    write(dir / "manifest.json", text);
    try {
      (void)core::read_manifest(dir);
    } catch (const core::LodLibraryError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error("{").substr(0, p.size() + 32), p + ": read manifest: not JSON (parse");
  const std::string head = R"({"format": "booth-lod-set/1", "set_id": "s", "created_utc": "t",
    "template": null, "mask_preset": null, "levels": [{"faces": 4}], )";
  EXPECT_EQ(error(head + R"("files": [{"path": "../x", "bytes": 1, "sha256": "0"}]})"),
            p + ": read manifest: files[0].path: \"../x\" is not a file name");
  EXPECT_EQ(error(head + R"("files": [{"path": "x", "bytes": 1, "sha256": "0"}]})"),
            p + ": read manifest: files[0].sha256: is not 64 lowercase hex digits");
  fs::remove(dir / "manifest.json");
  EXPECT_EQ(error("").substr(0, p.size()), p);
}

TEST(LodSetId, Rules) {
  EXPECT_TRUE(core::valid_set_id("igea-head_2024.05"));
  EXPECT_FALSE(core::valid_set_id(""));
  EXPECT_FALSE(core::valid_set_id(".hidden"));
  EXPECT_FALSE(core::valid_set_id("-flag"));
  EXPECT_FALSE(core::valid_set_id("a/b"));
  EXPECT_FALSE(core::valid_set_id(std::string(65, 'a')));
  EXPECT_EQ(core::utc_timestamp(0), "1970-01-01T00:00:00Z");
  EXPECT_EQ(core::utc_timestamp(1714564800), "2024-05-01T12:00:00Z");
}

}  // namespace
}  // namespace booth

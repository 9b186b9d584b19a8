// SPDX-License-Identifier: Apache-2.0
// Body templates: the TOML file's parser and validator (config/body_template.hpp), every error
// message checked whole with its line and column counted by hand in the file above it; axes,
// units and the booth frame (core/frame.hpp); loading a template's mesh (core/head.hpp), the
// shipped static body included; and aligning a head's neck loop to a template's neck hole.

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <string_view>

#include "booth/config/body_template.hpp"
#include "booth/core/cut.hpp"
#include "booth/core/frame.hpp"
#include "booth/core/head.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/topology.hpp"
#include "test_support.hpp"

namespace booth {
namespace {

using config::Axis;
using config::BodyTemplate;
using config::ConfigError;
using config::LengthUnit;
using config::parse_body_template;
using core::Vec3d;

constexpr double kPi = std::numbers::pi;

// A template in decimetres, +Z up, facing -Y (as some modelling tools write): the hole's centre
// (0, -0.2, 15) dm is (0, 1.5, 0.02) m in the booth's frame, its normal +z is +Y.
constexpr std::string_view kGood = R"(name = "Test body"
licence = "CC0 1.0"
mesh = "body.ply"
units = "dm"
up = "+z"
front = "-y"

[neck]
center = [0, -0.2, 15]
normal = [0, 0, 2]
radius = 0.5

[head_scale]
min = 0.9
max = 1.1
)";

std::string replaced(std::string_view from, std::string_view to) {
  std::string s(kGood);
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

std::string error_of(std::string_view text) {
  try {
    (void)parse_body_template(text, "body.toml", "/tpl");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// A fresh folder under the system's temporary folder, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "booth-tpl-XXXXXX").string();
    const char* made = mkdtemp(pattern.data());
    path_ = made != nullptr ? made : "";
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

void write_text(const std::filesystem::path& p, std::string_view text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::filesystem::path shipped_template() {
  return test::data_path("../../config/bodies/makehuman/makehuman.toml");
}

// ---------------------------------------------------------------------------------------------
// Parsing.

TEST(BodyTemplateFile, ParsesEveryKey) {
  const BodyTemplate t = parse_body_template(kGood, "body.toml", "/tpl");
  EXPECT_EQ(t.name, "Test body");
  EXPECT_EQ(t.licence, "CC0 1.0");
  EXPECT_EQ(t.mesh, "body.ply");
  EXPECT_EQ(t.mesh_path, std::filesystem::path("/tpl/body.ply"));
  EXPECT_EQ(t.units, LengthUnit::kDecimetre);
  EXPECT_EQ(t.up, config::kPlusZ);
  EXPECT_EQ(t.front, config::kMinusY);
  EXPECT_EQ(t.neck.center, (std::array<double, 3>{0.0, -0.2, 15.0}));
  EXPECT_EQ(t.neck.normal, (std::array<double, 3>{0.0, 0.0, 1.0}));  // stored unit
  EXPECT_EQ(t.neck.radius, 0.5);
  EXPECT_EQ(t.head_scale.min, 0.9);
  EXPECT_EQ(t.head_scale.max, 1.1);
}

TEST(BodyTemplateFile, HeadScaleDefaultsWhenAbsent) {
  const std::string text(kGood.substr(0, kGood.find("[head_scale]")));
  const BodyTemplate t = parse_body_template(text, "body.toml", "/tpl");
  EXPECT_EQ(t.head_scale.min, 0.8);
  EXPECT_EQ(t.head_scale.max, 1.25);
}

TEST(BodyTemplateFile, FormatReadsBackTheSameValues) {
  BodyTemplate t = parse_body_template(kGood, "body.toml", "/tpl");
  t.neck.center = {0.1, 1.0 / 3.0, -2.5e-7};  // shortest round-trip forms
  const std::string text = format_body_template(t, "made by a test\n\nsecond line");
  EXPECT_EQ(text.rfind("# made by a test\n#\n# second line\n", 0), 0u) << text;
  const BodyTemplate back = parse_body_template(text, "again.toml", "/tpl");
  EXPECT_EQ(back.name, t.name);
  EXPECT_EQ(back.licence, t.licence);
  EXPECT_EQ(back.mesh, t.mesh);
  EXPECT_EQ(back.units, t.units);
  EXPECT_EQ(back.up, t.up);
  EXPECT_EQ(back.front, t.front);
  EXPECT_EQ(back.neck.center, t.neck.center);
  EXPECT_EQ(back.neck.normal, t.neck.normal);
  EXPECT_EQ(back.neck.radius, t.neck.radius);
  EXPECT_EQ(back.head_scale.min, t.head_scale.min);
  EXPECT_EQ(back.head_scale.max, t.head_scale.max);
}

TEST(BodyTemplateFile, AxesAndUnits) {
  EXPECT_EQ(config::parse_axis("+x"), config::kPlusX);
  EXPECT_EQ(config::parse_axis("-y"), config::kMinusY);
  EXPECT_EQ(config::parse_axis("z"), config::kPlusZ);
  EXPECT_EQ(config::parse_axis("Z"), config::kPlusZ);
  EXPECT_FALSE(config::parse_axis(""));
  EXPECT_FALSE(config::parse_axis("+"));
  EXPECT_FALSE(config::parse_axis("xy"));
  EXPECT_FALSE(config::parse_axis("+w"));
  EXPECT_EQ(config::to_string(config::kMinusZ), "-z");
  EXPECT_EQ(config::parse_length_unit("mm"), LengthUnit::kMillimetre);
  EXPECT_FALSE(config::parse_length_unit("MM"));  // SI symbols are case-sensitive
  EXPECT_FALSE(config::parse_length_unit("in"));
  EXPECT_EQ(config::metres_per_unit(LengthUnit::kCentimetre), 0.01);
}

// ---------------------------------------------------------------------------------------------
// Errors. Columns count from 1; a value's error points where the value starts, an unknown key's
// at the key, a missing key's at the table it belongs in (the file's start for top-level keys).

TEST(BodyTemplateFile, ValueErrors) {
  EXPECT_EQ(error_of(replaced(R"(units = "dm")", R"(units = "inch")")),
            R"(body.toml:4:9: units = "inch": must be one of "m", "dm", "cm", "mm")");
  EXPECT_EQ(error_of(replaced(R"(units = "dm")", "units = 10")),
            R"(body.toml:4:9: units = 10: must be one of "m", "dm", "cm", "mm")");
  EXPECT_EQ(error_of(replaced(R"(up = "+z")", R"(up = "+w")")),
            R"(body.toml:5:6: up = "+w": must be one of "+x", "-x", "+y", "-y", "+z", "-z")");
  EXPECT_EQ(error_of(replaced(R"(front = "-y")", R"(front = "z")")),
            R"(body.toml:6:9: front = "z": must be on another axis than up = "+z")");
  EXPECT_EQ(error_of(replaced("normal = [0, 0, 2]", "normal = [0, 0, 0]")),
            "body.toml:10:10: neck.normal = [0, 0, 0]: must not be the zero vector");
  EXPECT_EQ(error_of(replaced("normal = [0, 0, 2]", "normal = [0, 2]")),
            "body.toml:10:10: neck.normal = [0, 2]: must be an array of 3 numbers, has 2");
  EXPECT_EQ(error_of(replaced("center = [0, -0.2, 15]", R"(center = [0, "a", 15])")),
            R"(body.toml:9:14: neck.center[1] = "a": must be a number)");
  EXPECT_EQ(error_of(replaced("radius = 0.5", "radius = -1")),
            "body.toml:11:10: neck.radius = -1: must be greater than 0");
  EXPECT_EQ(error_of(replaced("max = 1.1", "max = 0.5")),
            "body.toml:15:7: head_scale.max = 0.5: must be at least head_scale.min = 0.9");
  EXPECT_EQ(error_of(replaced("min = 0.9", "min = 0")),
            "body.toml:14:7: head_scale.min = 0: must be greater than 0");
  EXPECT_EQ(error_of(replaced(R"(name = "Test body")", R"(name = "")")),
            R"(body.toml:1:8: name = "": must not be empty)");
  EXPECT_EQ(error_of(replaced(R"(name = "Test body")", "name = 3")),
            "body.toml:1:8: name = 3: must be a string");
  EXPECT_EQ(
      error_of(replaced(R"(mesh = "body.ply")", R"(mesh = "/abs/body.ply")")),
      R"(body.toml:3:8: mesh = "/abs/body.ply": must be relative to the template file's folder)");
  EXPECT_EQ(error_of(replaced(R"(mesh = "body.ply")", R"(mesh = "body.stl")")),
            R"(body.toml:3:8: mesh = "body.stl": must name a .ply, .obj or .off file)");
}

TEST(BodyTemplateFile, UnknownKeys) {
  EXPECT_EQ(error_of("colour = \"red\"\n" + std::string(kGood)),
            "body.toml:1:1: colour = \"red\": unknown key (a body template holds only name, "
            "licence, mesh, units, up, front, neck, head_scale, rig)");
  EXPECT_EQ(error_of(replaced("center = [", "centre = [")),
            "body.toml:9:1: neck.centre = [0, -0.2, 15]: unknown key (accepted: center, normal, "
            "radius)");
  EXPECT_EQ(error_of(replaced("max = 1.1", "max = 1.1\navg = 1")),
            "body.toml:16:1: head_scale.avg = 1: unknown key (accepted: min, max)");
}

TEST(BodyTemplateFile, MissingKeys) {
  const std::string no_neck = replaced(
      "[neck]\ncenter = [0, -0.2, 15]\nnormal = [0, 0, 2]\n"
      "radius = 0.5\n",
      "");
  EXPECT_EQ(error_of(no_neck),
            "body.toml:1:1: neck = (missing): every body template needs its neck hole");
  EXPECT_EQ(error_of(replaced("radius = 0.5\n", "")),
            "body.toml:8:1: neck.radius = (missing): required");
  EXPECT_EQ(error_of(replaced("licence = \"CC0 1.0\"\n", "")),
            "body.toml:1:1: licence = (missing): every body template needs the licence line of "
            "its mesh");
}

TEST(BodyTemplateFile, TablesMustBeTables) {
  const std::string head(kGood.substr(0, kGood.find("\n[neck]")));
  EXPECT_EQ(error_of(head + "\nneck = 3\n"),  // line 7 stays empty
            "body.toml:8:8: neck = 3: must be a table: write [neck]");
  std::string scale(kGood.substr(0, kGood.find("[head_scale]")));
  scale.insert(scale.find("\n\n[neck]") + 1, "head_scale = [1, 2]\n");
  EXPECT_EQ(error_of(scale),
            "body.toml:7:14: head_scale = [1, 2]: must be a table: write [head_scale]");
}

TEST(BodyTemplateFile, SyntaxErrorNamesThePlace) {
  const std::string e = error_of(replaced(R"(units = "dm")", "units = dm"));
  EXPECT_EQ(e.rfind("body.toml:4:9: syntax error: ", 0), 0u) << e;
}

TEST(BodyTemplateFile, LoadChecksTheFilesExist) {
  const TempDir dir;
  const std::filesystem::path toml = dir.path() / "body.toml";
  try {
    (void)config::load_body_template(toml);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              toml.string() + ": cannot open body template: No such file or directory");
  }
  write_text(toml, kGood);
  try {
    (void)config::load_body_template(toml);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), toml.string() +
                                         ":3:8: mesh = \"body.ply\": no such file (looked for " +
                                         (dir.path() / "body.ply").string() + ")");
  }
  write_text(dir.path() / "body.ply", "");
  EXPECT_EQ(config::load_body_template(toml).mesh_path, dir.path() / "body.ply");
}

TEST(BodyTemplateFile, WriteIsAtomicAndReadsBack) {
  const TempDir dir;
  const BodyTemplate t = parse_body_template(kGood, "body.toml", dir.path());
  write_text(dir.path() / "body.ply", "");
  config::write_body_template(dir.path() / "out.toml", t);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out.toml.tmp"));
  EXPECT_EQ(config::load_body_template(dir.path() / "out.toml").neck.center, t.neck.center);
  try {
    config::write_body_template(dir.path() / "no-such-dir" / "out.toml", t);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("out.toml: write: cannot create"), std::string::npos);
  }
}

// ---------------------------------------------------------------------------------------------
// The booth frame.

TEST(BoothFrame, AxesAndUnitsConvert) {
  // +Z up, -Y front, millimetres: x' = (up x front) . p = x, y' = z, z' = -y, times 0.001.
  const Eigen::Affine3d t =
      core::booth_frame_transform(config::kPlusZ, config::kMinusY, LengthUnit::kMillimetre);
  EXPECT_TRUE((t * Vec3d(1, 2, 3)).isApprox(Vec3d(0.001, 0.003, -0.002), 1e-15));
  EXPECT_NEAR(t.linear().determinant(), 1e-9, 1e-20);
  try {
    (void)core::booth_frame_transform(config::kPlusY, config::kMinusY, LengthUnit::kMetre);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "booth frame: up = +y, front = -y: must be on different axes");
  }
}

// A rotation keeps faces facing out: the enclosed volume stays positive.
TEST(BoothFrame, KeepsOrientation) {
  auto volume = [](const core::TriMesh& m) {
    double v = 0.0;
    for (const core::Face& f : m.faces) {
      v += m.positions[f[0]].cast<double>().dot(
               m.positions[f[1]].cast<double>().cross(m.positions[f[2]].cast<double>())) /
           6.0;
    }
    return v;
  };
  core::TriMesh m = test::icosphere(2);
  const double before = volume(m);
  (void)core::to_booth_frame(m, config::kMinusX, config::kPlusY, LengthUnit::kCentimetre);
  EXPECT_NEAR(volume(m), before * 1e-6, 1e-9 * before);
  EXPECT_GT(volume(m), 0.0);
}

TEST(BoothFrame, TemplateNeckInTheBoothFrame) {
  const core::TemplateNeck n = core::template_neck(parse_body_template(kGood, "b.toml", "/"));
  EXPECT_TRUE(n.center.isApprox(Vec3d(0, 1.5, 0.02), 1e-12));
  EXPECT_TRUE(n.normal.isApprox(Vec3d(0, 1, 0), 1e-12));
  EXPECT_EQ(n.front, Vec3d(0, 0, 1));
  EXPECT_NEAR(n.radius, 0.05, 1e-15);
  EXPECT_EQ(n.scale_min, 0.9);
  EXPECT_EQ(n.scale_max, 1.1);
}

// ---------------------------------------------------------------------------------------------
// Loading a template's mesh.

// The shipped static body: config/bodies/makehuman (see its README): clean, one component, one
// boundary loop at the neck, agreeing with its TOML.
TEST(LoadTemplate, ShippedMakeHuman) {
  const BodyTemplate t = config::load_body_template(shipped_template());
  EXPECT_EQ(t.units, LengthUnit::kMetre);
  EXPECT_EQ(t.up, config::kPlusY);
  EXPECT_EQ(t.front, config::kPlusZ);
  EXPECT_NE(t.licence.find("CC0"), std::string::npos);
  const core::LoadedTemplate loaded = core::load_template(t);
  const core::TopologyReport topo = core::check_topology(loaded.mesh);
  EXPECT_TRUE(topo.clean()) << topo.summary();
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(topo.boundary_loops, 1u);
  // A person 1.67 m tall (y from -0.817 m), cut in the middle of the neck: the hole 1.41 m above
  // the soles, facing up, 0.051 m in radius (0.336 m around); config/bodies/README.md.
  const core::Aabb box = core::bounding_box(loaded.mesh);
  EXPECT_NEAR(box.min.y(), -0.81676, 1e-4);
  EXPECT_NEAR(loaded.neck.center.y() - box.min.y(), 1.41, 0.01);
  EXPECT_GT(loaded.neck.normal.y(), 0.999);
  EXPECT_NEAR(loaded.neck.radius, 0.051, 0.001);
  EXPECT_LT((loaded.measured.centroid - loaded.neck.center).norm(), 1e-6);
}

// A template whose mesh is closed has no neck hole.
TEST(LoadTemplate, WithoutANeckHoleIsAnError) {
  const TempDir dir;
  core::write_mesh(dir.path() / "body.ply", test::icosphere(1));
  std::string text = replaced(R"(units = "dm")", R"(units = "m")");
  write_text(dir.path() / "body.toml", text);
  const BodyTemplate t = config::load_body_template(dir.path() / "body.toml");
  try {
    (void)core::load_template(t);
    FAIL() << "no error";
  } catch (const core::TemplateError& e) {
    EXPECT_EQ(std::string(e.what()), (dir.path() / "body.ply").string() +
                                         ": the template mesh is closed: a body template needs "
                                         "exactly one boundary loop, its neck hole");
  }
}

// A hemisphere whose TOML puts the hole elsewhere: the mismatch is named.
TEST(LoadTemplate, NeckThatDisagreesWithTheMeshIsAnError) {
  const TempDir dir;
  core::TriMesh bowl = test::icosphere(2);
  (void)core::cut_by_plane(bowl, core::Plane{{0, 0.3, 0}, {0, 1, 0}});
  core::write_mesh(dir.path() / "body.ply", bowl);
  const std::string text =
      R"(name = "Bowl"
licence = "test"
mesh = "body.ply"
units = "m"
up = "+y"
front = "+z"
[neck]
center = [0, 0.5, 0]
normal = [0, 1, 0]
radius = 0.95
)";
  write_text(dir.path() / "body.toml", text);
  try {
    (void)core::load_template(config::load_body_template(dir.path() / "body.toml"));
    FAIL() << "no error";
  } catch (const core::TemplateError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("body.ply: the mesh's neck hole (centre ("), std::string::npos) << what;
    EXPECT_NE(what.find("does not match the template's [neck] (centre (0, 0.5, 0)"),
              std::string::npos)
        << what;
  }
}

// ---------------------------------------------------------------------------------------------
// Alignment.

// A 0.1 m sphere with its bottom cut off at y = -0.05: the neck loop is (nearly) the circle of
// radius sqrt(0.1^2 - 0.05^2) = 0.0866 m, facing down, centred at (0, -0.05, 0).
core::TriMesh test_head(core::BoundaryLoop& neck) {
  core::TriMesh head = test::icosphere(3);
  core::scale(head, 0.1f);
  const core::CutReport r = core::cut_by_plane(head, core::Plane{{0, -0.05, 0}, {0, -1, 0}});
  neck = r.loop;
  return head;
}

core::TemplateNeck tilted_neck(double radius) {
  core::TemplateNeck t;
  t.center = Vec3d(0.01, 1.45, 0.02);
  const double a = 20.0 * kPi / 180.0;
  t.normal = Vec3d(0, std::cos(a), std::sin(a));  // up, leaning forward 20 degrees
  t.front = Vec3d(0, 0, 1);
  t.radius = radius;
  t.scale_min = 0.8;
  t.scale_max = 1.25;
  return t;
}

TEST(Align, NeckLoopMeetsTheHole) {
  core::BoundaryLoop neck;
  core::TriMesh head = test_head(neck);
  const core::TemplateNeck t = tilted_neck(0.09);
  const core::AlignReport r = core::align_head_to_template(head, neck, t);
  EXPECT_FALSE(r.clamped);
  EXPECT_NEAR(r.raw_scale, 0.09 / r.before.radius, 1e-12);
  EXPECT_EQ(r.scale, r.raw_scale);
  EXPECT_GT(r.scale, 1.0);
  EXPECT_NE(r.reason.find("within the template's head_scale range [0.8, 1.25]"), std::string::npos)
      << r.reason;
  EXPECT_LT(r.centroid_error, 1e-6);
  EXPECT_LT(r.normal_error_deg, 1e-3);
  EXPECT_NEAR(r.after.radius, 0.09, 1e-6);
  EXPECT_NEAR(r.rotation_deg, 20.0, 0.01);  // the head's -y loop normal turned to lean forward
  EXPECT_NEAR(r.rotation.determinant(), 1.0, 1e-12);
  // The head's front (+z) ends up along the template's front projected across its normal.
  const Vec3d front = r.rotation * Vec3d(0, 0, 1);
  const Vec3d want = (t.front - t.front.dot(t.normal) * t.normal).normalized();
  EXPECT_LT((front - want).norm(), 1e-3);
  EXPECT_TRUE(core::check_topology(head).clean());
}

TEST(Align, ScaleIsClampedToTheTemplatesRange) {
  core::BoundaryLoop neck;
  core::TriMesh head = test_head(neck);
  core::TriMesh small = head;
  const core::AlignReport up = core::align_head_to_template(head, neck, tilted_neck(0.2));
  EXPECT_TRUE(up.clamped);
  EXPECT_EQ(up.scale, 1.25);
  EXPECT_GT(up.raw_scale, 2.0);
  EXPECT_NE(up.reason.find("is above the template's head_scale.max 1.25: clamped to 1.25"),
            std::string::npos)
      << up.reason;
  EXPECT_LT(up.centroid_error, 1e-6);  // clamped or not, the centres meet
  const core::AlignReport down = core::align_head_to_template(small, neck, tilted_neck(0.03));
  EXPECT_TRUE(down.clamped);
  EXPECT_EQ(down.scale, 0.8);
  EXPECT_NE(down.reason.find("is below the template's head_scale.min 0.8: clamped to 0.8"),
            std::string::npos)
      << down.reason;
}

TEST(Align, FrontAlongTheNormalIsAnError) {
  core::BoundaryLoop neck;
  core::TriMesh head = test_head(neck);
  core::AlignParams params;
  params.head_front = Vec3d(0, 1, 0);
  try {
    (void)core::align_head_to_template(head, neck, tilted_neck(0.09), params);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("align_head_to_template: the head's front (0, 1, 0) "
                                          "lies along its neck normal (",
                                          0),
              0u)
        << e.what();
  }
}

// The Igea head, in its own units (0.099 tall, taken as metres: a head at about 0.43 of real
// size), cut at 0.2 of its height, onto the shipped MakeHuman template: the loop ratio is about
// 2, beyond the template's 1.25, so the scale is clamped and the report says so; the loop still
// lands on the hole's centre, facing it.
TEST(Align, IgeaOntoTheShippedTemplateIsClamped) {
  const core::TemplateNeck t = core::template_neck(config::load_body_template(shipped_template()));
  core::TriMesh head = core::read_mesh(test::data_path("igea-head.ply"));
  const core::PrepareReport prep = core::prepare_head(head, core::head_neck_plane(head));
  EXPECT_EQ(prep.fill.loops_filled, 0u);  // a closed scan: nothing else to fill
  EXPECT_EQ(prep.cut.other_loops, 0u);
  EXPECT_GT(prep.neck.vertices.size(), 100u);
  const core::AlignReport r = core::align_head_to_template(head, prep.neck, t);
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.scale, t.scale_max);
  EXPECT_GT(r.raw_scale, 1.5);
  EXPECT_LT(r.centroid_error, 1e-5);
  EXPECT_LT(r.normal_error_deg, 0.01);
  EXPECT_LT(r.rotation_deg, 0.01);  // both already in the booth's frame, facing +Z
  const core::TopologyReport topo = core::check_topology(head);
  EXPECT_TRUE(topo.clean()) << topo.summary();
  EXPECT_EQ(topo.boundary_loops, 1u);
}

}  // namespace
}  // namespace booth

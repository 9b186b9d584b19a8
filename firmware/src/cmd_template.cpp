// SPDX-License-Identifier: Apache-2.0
// `booth template IN OUT.toml`: a body template from a whole body, by cutting its head off at the
// neck (issue 3, section 1). Writes OUT.toml and, beside it, the body as OUT's stem + ".ply", in
// the booth's frame (metres, +Y up, facing +Z), then loads both back as the fusion will.

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/config/errors.hpp"
#include "booth/core/cut.hpp"
#include "booth/core/frame.hpp"
#include "booth/core/head.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/makehuman.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/skin.hpp"
#include "booth/core/topology.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"
#include "vector_options.hpp"

namespace booth::firmware {
namespace {

struct TemplateOptions {
  std::filesystem::path input;
  std::filesystem::path output;
  std::string cut_plane;
  std::optional<double> cut_height;
  double search = 0.0;
  std::string units = "m";
  std::string up = "+y";
  std::string front = "+z";
  std::string name;
  std::string licence;
  std::string head_scale =
      fmt::format("{},{}", config::HeadScaleRange{}.min, config::HeadScaleRange{}.max);
  std::filesystem::path report;
  // A rigged body from MakeHuman's assets (IN is then its base.obj).
  std::filesystem::path rig;
  std::filesystem::path weights;
  std::filesystem::path groups;
  std::optional<double> gender;
  std::string ethnic = "1/3,1/3,1/3";
  std::filesystem::path macro_targets;
  std::vector<std::string> targets;  // FILE or FILE:WEIGHT
};

bool rigged(const TemplateOptions& o) {
  return !o.rig.empty();
}

// "1/3" or "0.25": a share of the ethnic mix.
double parse_share(const std::string& text) {
  std::size_t used = 0;
  const std::size_t slash = text.find('/');
  try {
    if (slash == std::string::npos) {
      const double v = std::stod(text, &used);
      if (used == text.size()) return v;
    } else {
      const double a = std::stod(text.substr(0, slash), &used);
      if (used != slash) throw std::invalid_argument("trailing text");
      const double b = std::stod(text.substr(slash + 1), &used);
      if (used == text.size() - slash - 1 && b != 0.0) return a / b;
    }
  } catch (const std::exception&) {
  }
  throw CLI::ValidationError("--ethnic", "\"" + text + "\": not a number or a fraction A/B");
}

std::array<double, 3> parse_ethnic(const std::string& text) {
  std::array<double, 3> mix{};
  std::size_t start = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t comma = text.find(',', start);
    if ((k < 2) == (comma == std::string::npos)) {
      throw CLI::ValidationError("--ethnic",
                                 "\"" + text + "\": expected AFRICAN,ASIAN,CAUCASIAN shares");
    }
    mix[k] = parse_share(text.substr(start, comma == std::string::npos ? comma : comma - start));
    start = comma + 1;
  }
  return mix;
}

// "FILE" (weight 1) or "FILE:WEIGHT".
core::WeightedTarget parse_target(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) return {text, 1.0};
  std::size_t used = 0;
  try {
    const double w = std::stod(text.substr(colon + 1), &used);
    if (used == text.size() - colon - 1 && std::isfinite(w)) return {text.substr(0, colon), w};
  } catch (const std::exception&) {
  }
  throw CLI::ValidationError("--target", "\"" + text + "\": expected FILE or FILE:WEIGHT");
}

// The rig flags go together, and with a MakeHuman base mesh only.
void check_rig_flags(const TemplateOptions& o) {
  const bool any_body_flag = o.gender || !o.macro_targets.empty() || !o.targets.empty();
  if (!rigged(o)) {
    if (any_body_flag || !o.weights.empty() || !o.groups.empty()) {
      throw CLI::ValidationError("--weights, --groups, --gender, --macro-targets, --target",
                                 "need --rig: they make a rigged MakeHuman body");
    }
    return;
  }
  if (o.weights.empty() || o.groups.empty()) {
    throw CLI::ValidationError("--rig", "needs --weights and --groups as well");
  }
  if (o.gender.has_value() != !o.macro_targets.empty()) {
    throw CLI::ValidationError("--gender, --macro-targets", "give both or neither");
  }
  if (o.gender) {
    core::MacroBody macro;
    macro.gender = *o.gender;
    macro.ethnic = parse_ethnic(o.ethnic);
    static_cast<void>(core::macro_targets(macro));  // the gender and mix checked before the work
  }
  for (const std::string& t : o.targets) static_cast<void>(parse_target(t));
}

// The targets a rigged body is morphed by: the macro model's, then the technician's own.
std::vector<core::WeightedTarget> body_targets(const TemplateOptions& o) {
  std::vector<core::WeightedTarget> out;
  if (o.gender) {
    core::MacroBody macro;
    macro.gender = *o.gender;
    macro.ethnic = parse_ethnic(o.ethnic);
    macro.targets_dir = o.macro_targets;
    out = core::macro_targets(macro);
  }
  for (const std::string& t : o.targets) out.push_back(parse_target(t));
  return out;
}

std::vector<std::filesystem::path> rig_inputs(const TemplateOptions& o) {
  std::vector<std::filesystem::path> in = {o.input};
  if (!rigged(o)) return in;
  in.insert(in.end(), {o.rig, o.weights, o.groups});
  for (const core::WeightedTarget& t : body_targets(o)) in.push_back(t.file);
  return in;
}

config::HeadScaleRange parse_scale(const std::string& text) {
  const std::size_t comma = text.find(',');
  config::HeadScaleRange r;
  try {
    std::size_t a = 0;
    std::size_t b = 0;
    if (comma == std::string::npos) throw std::invalid_argument("no comma");
    r.min = std::stod(text.substr(0, comma), &a);
    r.max = std::stod(text.substr(comma + 1), &b);
    if (a != comma || b != text.size() - comma - 1) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw CLI::ValidationError("--head-scale", "\"" + text + "\": expected MIN,MAX");
  }
  if (!(r.min > 0.0 && r.min <= r.max && std::isfinite(r.max))) {
    throw CLI::ValidationError("--head-scale", "\"" + text + "\": must be 0 < MIN <= MAX");
  }
  return r;
}

// The fewest faces a whole body is made of here: a tetrahedron or a box is no body to fuse a head
// onto (the MakeHuman body has 26,756).
constexpr std::size_t kMinBodyFaces = 500;

// A template is cut from a whole body: a closed, clean (manifold, consistently oriented) mesh of
// at least kMinBodyFaces faces. Throws std::invalid_argument naming the file and what is missing.
void check_whole_body(const core::TriMesh& body, const std::filesystem::path& path) {
  const core::TopologyReport t = core::check_topology(body);
  std::string why;
  if (t.faces < kMinBodyFaces) {
    why = fmt::format("{} faces, fewer than a whole body's {}", t.faces, kMinBodyFaces);
  } else if (t.boundary_edges > 0) {
    why = fmt::format("not closed ({} boundary edges, {} loop{}): a whole body is closed",
                      t.boundary_edges, t.boundary_loops, t.boundary_loops == 1 ? "" : "s");
  } else if (!t.clean()) {
    why = "not a clean closed surface (" + t.summary() + "): repair it first (`booth clean`)";
  }
  if (!why.empty()) throw booth::InputError(path.string() + ": not a body: " + why);
}

// The body mesh `booth template` writes beside its TOML: <OUT's stem>.ply.
std::filesystem::path template_mesh_path(const std::filesystem::path& toml) {
  return toml.parent_path() / (toml.stem().string() + ".ply");
}

// With a rig, the body's own head beside it: <OUT's stem>-head.ply.
std::filesystem::path template_head_path(const std::filesystem::path& toml) {
  return toml.parent_path() / (toml.stem().string() + "-head.ply");
}

// What a rigged template carries beyond the body: the skeleton, the body's skin, its own head.
struct CutRig {
  core::Skeleton skeleton;
  core::SkinWeights body_skin;
  core::TriMesh head;
  core::SkinWeights head_skin;
  std::string name;
};

// The head above the cut plane of the uncut rigged body, and both parts' skins from its surface.
CutRig cut_rig(const core::RiggedBody& whole, const core::TriMesh& body, const core::Plane& plane) {
  CutRig r;
  r.skeleton = whole.skeleton;
  r.name = whole.rig_name;
  r.head = whole.mesh;
  core::Plane up_side = plane;
  up_side.normal = -plane.normal;
  core::cut_by_plane(r.head, up_side);  // keeps the largest part above: the head
  r.body_skin = core::transfer_skin(whole.mesh, whole.skin, body);
  r.head_skin = core::transfer_skin(whole.mesh, whole.skin, r.head);
  return r;
}

config::TemplateRig template_rig(const CutRig& r, const std::filesystem::path& head_path) {
  config::TemplateRig rig;
  rig.name = r.name;
  rig.head = head_path.filename().string();
  for (const core::Joint& j : r.skeleton.joints) {
    config::RigJointSpec spec;
    spec.name = j.name;
    if (j.parent >= 0) spec.parent = r.skeleton.joints[static_cast<std::size_t>(j.parent)].name;
    spec.position = {j.position.x(), j.position.y(), j.position.z()};
    rig.joints.push_back(std::move(spec));
  }
  return rig;
}

// The whole body to cut: IN as it is, or MakeHuman's base mesh morphed and rigged.
struct WholeBody {
  core::TriMesh mesh;
  std::optional<core::RiggedBody> rigged;
};

WholeBody read_whole_body(const TemplateOptions& o) {
  WholeBody w;
  if (rigged(o)) {
    const core::MakeHumanFiles files{o.input, o.groups, o.rig, o.weights};
    w.rigged = core::load_makehuman_body(files, body_targets(o));
    w.mesh = w.rigged->mesh;
  } else {
    w.mesh = core::read_mesh(o.input);
  }
  return w;
}

// What the flags say once checked: IN's frame, the head scale, and the cut plane when given.
struct TemplateFlags {
  config::LengthUnit units = config::LengthUnit::kMetre;
  config::Axis up;
  config::Axis front;
  config::HeadScaleRange scale;
  std::optional<core::Plane> given;
};

// Checks every flag, throwing at the first wrong one, and parses those the work needs.
TemplateFlags check_template_flags(const TemplateOptions& o) {
  if (o.cut_plane.empty() == !o.cut_height.has_value()) {
    throw CLI::ValidationError("--cut-plane, --cut-height",
                               "give exactly one: where to cut the head off");
  }
  if (!o.cut_height && o.search != 0.0) {
    throw CLI::ValidationError("--search", "applies to --cut-height only");
  }
  if (!(o.search >= 0.0)) throw CLI::ValidationError("--search", "must be at least 0");
  if (o.output.extension() != ".toml") {
    throw CLI::ValidationError("OUT", "\"" + o.output.string() + "\": must end in .toml");
  }
  TemplateFlags flags;
  flags.units = *config::parse_length_unit(o.units);
  flags.up = *config::parse_axis(o.up);
  flags.front = *config::parse_axis(o.front);
  if (flags.up.index == flags.front.index) {
    throw CLI::ValidationError(
        "--front", "\"" + o.front + "\": must be on another axis than --up \"" + o.up + "\"");
  }
  flags.scale = parse_scale(o.head_scale);
  if (!o.cut_plane.empty()) flags.given = parse_plane("--cut-plane", o.cut_plane);
  check_rig_flags(o);
  return flags;
}

// The inputs exist and the outputs can be written: the TOML and the meshes beside it.
void check_template_outputs(const TemplateOptions& o) {
  std::vector<OutputFile> outputs = {
      {"OUT", o.output, kTomlExtension},
      {"OUT's mesh", template_mesh_path(o.output), mesh_extensions()},
      {"--report", o.report, kJsonExtension}};
  if (rigged(o)) outputs.push_back({"OUT's head", template_head_path(o.output), {".ply"}});
  check_outputs(rig_inputs(o), outputs);
}

// Where the head comes off, and how the summary and the report say it.
struct CutChoice {
  core::Plane plane;
  std::string text;
  nlohmann::json json;
};

// --cut-plane: the plane as given.
CutChoice given_cut(const core::Plane& plane, const std::string& units) {
  CutChoice c;
  c.plane = plane;
  c.text = fmt::format("the plane through {} with normal {} ({} units)", vec_text(plane.point),
                       vec_text(plane.normal), units);
  c.json = {
      {"mode", "plane"}, {"point", vec_json(plane.point)}, {"normal", vec_json(plane.normal)}};
  return c;
}

// --cut-height: the section at that height or, with --search, the narrowest one near it.
CutChoice fitted_cut(const TemplateOptions& o, const config::Axis& up, const core::TriMesh& body) {
  core::SectionSearch s;
  s.up = core::axis_vector(up);
  s.height = *o.cut_height;
  s.search = o.search;
  const core::SectionFit fit = core::fit_narrowest_section(body, s);
  CutChoice c;
  c.plane = fit.plane;
  c.text = o.search > 0.0
               ? fmt::format(
                     "the narrowest section between heights {:.6g} and {:.6g} {} along {}: "
                     "at {:.6g}, perimeter {:.6g} {}, {} curve{}",
                     fit.window_min, fit.window_max, o.units, o.up, fit.height, fit.perimeter,
                     o.units, fit.curves, fit.curves == 1 ? "" : "s")
               : fmt::format(
                     "the section at height {:.6g} {} along {}: perimeter {:.6g} {}, {} "
                     "curve{}",
                     fit.height, o.units, o.up, fit.perimeter, o.units, fit.curves,
                     fit.curves == 1 ? "" : "s");
  c.json = {{"mode", "height"},
            {"height", fit.height},
            {"window_min", fit.window_min},
            {"window_max", fit.window_max},
            {"samples", fit.samples},
            {"section_perimeter", fit.perimeter},
            {"section_curves", fit.curves}};
  return c;
}

// The body with its head cut off, in the booth's frame, and what the cut left.
struct CutBody {
  core::CutReport cut;
  std::optional<CutRig> rig;
  core::TopologyReport topo;
  core::LoopShape neck;
};

// Cuts `body` in place, keeping the largest component; warns when there were others.
core::CutReport cut_keeping_largest(core::TriMesh& body, const core::Plane& plane) {
  const core::CutReport cut = core::cut_by_plane(body, plane);  // keeps the largest component
  if (cut.components_dropped > 0) {
    spdlog::warn(
        "template: the cut left {} parts on the kept side; kept the largest, dropped {} "
        "(the plane also crosses arms or hands?)",
        cut.components_found, cut.components_dropped);
  }
  return cut;
}

// Converts the body, and with a rig its head and skeleton, to the booth's frame.
void convert_to_booth_frame(core::TriMesh& body, std::optional<CutRig>& rig,
                            const TemplateFlags& flags) {
  const Eigen::Affine3d to_booth = core::to_booth_frame(body, flags.up, flags.front, flags.units);
  if (rig) {
    core::apply_transform(rig->head, to_booth);
    core::transform_skeleton(rig->skeleton, to_booth);
  }
}

// The neck loop's shape, tidied for the file.
core::LoopShape measure_neck(const core::TriMesh& body, const core::BoundaryLoop& loop) {
  core::LoopShape neck = core::measure_loop(body, loop);
  // Components below 1e-12 (metres, or of a unit normal) are rounding noise of a cut along an
  // axis, far below float resolution: written as 0 so the file reads as what it is.
  auto tidy = [](double v) { return std::abs(v) < 1e-12 ? 0.0 : v; };
  neck.centroid = neck.centroid.unaryExpr(tidy);
  neck.normal = neck.normal.unaryExpr(tidy).normalized();
  return neck;
}

// After the cut the body has one boundary loop, its neck; throws core::CutError otherwise.
void check_only_the_neck(const std::filesystem::path& input, const core::TopologyReport& topo) {
  if (topo.boundary_loops != 1) {
    // The cut made one loop; others are holes the input had: a template has only its neck.
    throw core::CutError(fmt::format(
        "{}: the body has {} boundary loops after the cut (the neck and {} hole{} it had "
        "before): fill them first (a template has exactly one, its neck)",
        input.string(), topo.boundary_loops, topo.boundary_loops - 1,
        topo.boundary_loops == 2 ? "" : "s"));
  }
}

// Cuts the head off `whole`'s mesh (in place) and brings the rest into the booth's frame.
CutBody cut_head_off(const std::filesystem::path& input, const TemplateFlags& flags,
                     WholeBody& whole, const core::Plane& plane) {
  core::TriMesh& body = whole.mesh;
  CutBody c;
  c.cut = cut_keeping_largest(body, plane);
  if (whole.rigged) c.rig = cut_rig(*whole.rigged, body, plane);
  convert_to_booth_frame(body, c.rig, flags);
  c.topo = core::check_topology(body);
  c.neck = measure_neck(body, c.cut.loop);
  check_only_the_neck(input, c.topo);
  return c;
}

// The files a template is made of besides its TOML.
struct TemplatePaths {
  std::filesystem::path mesh;
  std::filesystem::path head;  // with a rig only
};

// The template the TOML describes: the body in the booth's frame, its neck, and with a rig the rig.
config::BodyTemplate make_template(const TemplateOptions& o, const config::HeadScaleRange& scale,
                                   const CutBody& c, const TemplatePaths& paths) {
  config::BodyTemplate tpl;
  tpl.name = o.name.empty() ? o.input.stem().string() : o.name;
  tpl.licence = o.licence.empty() ? "unknown (no --licence given to booth template)" : o.licence;
  if (o.licence.empty()) spdlog::warn("template: no --licence given; the TOML says \"unknown\"");
  tpl.mesh = paths.mesh.filename().string();
  tpl.units = config::LengthUnit::kMetre;
  tpl.up = config::kPlusY;
  tpl.front = config::kPlusZ;
  tpl.neck.center = {c.neck.centroid.x(), c.neck.centroid.y(), c.neck.centroid.z()};
  tpl.neck.normal = {c.neck.normal.x(), c.neck.normal.y(), c.neck.normal.z()};
  tpl.neck.radius = c.neck.radius;
  tpl.head_scale = scale;
  if (c.rig) tpl.rig = template_rig(*c.rig, paths.head);
  return tpl;
}

// The TOML's comment: where the template came from and where it was cut.
std::string template_comment(const TemplateOptions& o, const std::string& cut_text) {
  std::string cut_lines = cut_text;  // "...: at ..." on two lines
  if (const std::size_t colon = cut_lines.find(": "); colon != std::string::npos) {
    cut_lines.replace(colon, 2, ":\n  ");
  }
  return fmt::format(
      "Made by `booth template` from {} ({}, up {}, front {}).\nCut at {}.\n"
      "Then converted to the booth's frame: metres, +Y up, facing +Z.",
      o.input.filename().string(), o.units, o.up, o.front, cut_lines);
}

// Writes the meshes and the TOML, and loads them back; on a failure removes what it wrote.
core::LoadedTemplate write_template(const std::filesystem::path& toml,
                                    const config::BodyTemplate& tpl, const std::string& comment,
                                    const core::TriMesh& body, const std::optional<CutRig>& rig,
                                    const TemplatePaths& paths) {
  // The meshes first: the TOML names whole files.
  if (rig) {
    core::write_skinned_mesh(paths.mesh, body, rig->body_skin);
    core::write_skinned_mesh(paths.head, rig->head, rig->head_skin);
  } else {
    core::write_mesh(paths.mesh, body);
  }
  try {
    config::write_body_template(toml, tpl, comment);
    // Read both back as the fusion will: the template is checked, not just written.
    return core::load_template(config::load_body_template(toml));
  } catch (...) {
    // Not a template after all: leave nothing that looks like one.
    std::error_code ec;
    std::filesystem::remove(toml, ec);
    std::filesystem::remove(paths.mesh, ec);
    if (rig) std::filesystem::remove(paths.head, ec);
    throw;
  }
}

// The summary on stdout: what was cut where, the neck, the frame, the rig, the time.
void print_template_summary(const TemplateOptions& o, const TemplatePaths& paths,
                            const std::string& cut_text, std::size_t input_faces, const CutBody& c,
                            const config::HeadScaleRange& scale, double total_ms) {
  fmt::print("{} -> {} + {}\n", o.input.string(), o.output.string(), paths.mesh.string());
  fmt::print("  cut:   {}\n", cut_text);
  fmt::print("  body:  {} -> {} faces ({} split, {} vertices added, {} snapped); {}\n", input_faces,
             c.cut.output_faces, c.cut.faces_split, c.cut.vertices_added, c.cut.vertices_snapped,
             c.topo.summary());
  fmt::print(
      "  neck:  {} loop vertices, centre {} m, normal {}, radius {:.6g} m, perimeter "
      "{:.6g} m\n",
      c.cut.loop.vertices.size(), vec_text(c.neck.centroid), vec_text(c.neck.normal), c.neck.radius,
      c.neck.perimeter);
  fmt::print("  frame: {} -> m, up {} -> +y, front {} -> +z; head scale [{:.6g}, {:.6g}]\n",
             o.units, o.up, o.front, scale.min, scale.max);
  if (c.rig) {
    fmt::print("  rig:   {}, {} joints; head {} faces -> {}\n", c.rig->name, c.rig->skeleton.size(),
               c.rig->head.face_count(), paths.head.string());
  } else {
    fmt::print("  rig:   none (a static body: give --rig to make one an engine can animate)\n");
  }
  fmt::print("  time:  {:.1f} ms, peak RSS {:.1f} MiB\n", total_ms, peak_rss_mb());
}

// --report: the summary and the counts behind it, as JSON.
void write_template_report(const TemplateOptions& o, const TemplatePaths& paths,
                           const nlohmann::json& cut_json, std::size_t input_faces,
                           const CutBody& c, const config::HeadScaleRange& scale,
                           std::size_t template_faces, double total_ms) {
  const core::CutReport& cut = c.cut;
  const core::TopologyReport& topo = c.topo;
  const core::LoopShape& neck = c.neck;
  nlohmann::json j = {
      {"input", o.input.string()},
      {"output", o.output.string()},
      {"mesh", paths.mesh.string()},
      {"cut", cut_json},
      {"input_faces", input_faces},
      {"output_faces", cut.output_faces},
      {"output_vertices", cut.output_vertices},
      {"faces_split", cut.faces_split},
      {"vertices_added", cut.vertices_added},
      {"vertices_snapped", cut.vertices_snapped},
      {"components_dropped", cut.components_dropped},
      {"boundary_loops", topo.boundary_loops},
      {"components", topo.components},
      {"clean", topo.clean()},
      {"neck",
       {{"center", vec_json(neck.centroid)},
        {"normal", vec_json(neck.normal)},
        {"radius", neck.radius},
        {"perimeter", neck.perimeter},
        {"loop_vertices", cut.loop.vertices.size()}}},
      {"head_scale", {scale.min, scale.max}},
      {"template_faces", template_faces},
      {"rig", c.rig ? nlohmann::json{{"name", c.rig->name},
                                     {"joints", c.rig->skeleton.size()},
                                     {"head", paths.head.string()},
                                     {"head_faces", c.rig->head.face_count()}}
                    : nlohmann::json(nullptr)},
      {"total_ms", total_ms},
      {"peak_rss_mb", peak_rss_mb()},
  };
  write_json_report(o.report, j);
}

void run_template(const TemplateOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  // Flags first: a typo should not cost a read and a cut.
  const TemplateFlags flags = check_template_flags(o);
  // Then the outputs: the TOML and the meshes beside it.
  check_template_outputs(o);

  WholeBody whole = read_whole_body(o);
  check_whole_body(whole.mesh, o.input);
  const std::size_t input_faces = whole.mesh.face_count();
  const CutChoice choice =
      flags.given ? given_cut(*flags.given, o.units) : fitted_cut(o, flags.up, whole.mesh);
  const CutBody c = cut_head_off(o.input, flags, whole, choice.plane);

  const TemplatePaths paths{template_mesh_path(o.output), template_head_path(o.output)};
  const config::BodyTemplate tpl = make_template(o, flags.scale, c, paths);
  const std::string comment = template_comment(o, choice.text);
  const core::LoadedTemplate loaded =
      write_template(o.output, tpl, comment, whole.mesh, c.rig, paths);
  const double total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  print_template_summary(o, paths, choice.text, input_faces, c, flags.scale, total_ms);
  if (!o.report.empty()) {
    write_template_report(o, paths, choice.json, input_faces, c, flags.scale,
                          loaded.mesh.face_count(), total_ms);
  }
}

}  // namespace

void add_template_command(CLI::App& app) {
  auto opt = std::make_shared<TemplateOptions>();
  CLI::App* sub = app.add_subcommand(
      "template",
      "Make a body template from a whole body: cut its head off at the neck (a plane, or the "
      "narrowest section near a height), keep the largest part, check it has exactly one "
      "boundary loop and is manifold, and write OUT.toml plus the body as OUT's name with .ply, "
      "in metres, +Y up, facing +Z.");
  sub->add_option("IN", opt->input, "whole body mesh (.ply, .obj or .off), closed and manifold")
      ->required()
      ->type_name("FILE");
  sub->add_option("OUT", opt->output, "template file to write (.toml); the mesh goes beside it")
      ->required()
      ->type_name("FILE.toml");
  auto* plane = sub->add_option("--cut-plane", opt->cut_plane,
                                "\"point:x,y,z normal:x,y,z\" in IN's units and axes; the normal "
                                "points at the part dropped (up, to drop the head)")
                    ->type_name("PLANE");
  auto* height = sub->add_option("--cut-height", opt->cut_height,
                                 "cut perpendicular to --up at this height (IN's units, along "
                                 "--up); with --search, at the narrowest section near it")
                     ->type_name("Y");
  plane->excludes(height);
  sub->add_option("--search", opt->search,
                  "with --cut-height: take the narrowest section within Y +- R (default 0: at Y)")
      ->type_name("R");
  auto check_units = [](const std::string& s) -> std::string {
    return config::parse_length_unit(s) ? "" : "must be m, dm, cm or mm";
  };
  auto check_axis = [](const std::string& s) -> std::string {
    return config::parse_axis(s) ? "" : "must be an axis: +x, -x, +y, -y, +z or -z";
  };
  sub->add_option("--units", opt->units, "IN's units: m, dm, cm or mm (default m)")
      ->check(check_units)
      ->type_name("UNIT");
  sub->add_option("--up", opt->up, "IN's up axis (default +y)")
      ->check(check_axis)
      ->type_name("AXIS");
  sub->add_option("--front", opt->front, "IN's front axis: where the body faces (default +z)")
      ->check(check_axis)
      ->type_name("AXIS");
  sub->add_option("--name", opt->name, "display name (default: IN's file name without extension)");
  sub->add_option("--licence", opt->licence, "the body mesh's licence line, written to the TOML");
  sub->add_option("--head-scale", opt->head_scale,
                  "the range a head in metres may be scaled by to meet the neck hole (default " +
                      opt->head_scale + ")")
      ->type_name("MIN,MAX");
  sub->add_option("--report", opt->report, "also write a JSON report to this file")
      ->type_name("FILE.json");
  sub->add_option("--rig", opt->rig,
                  "MakeHuman rig (rig.<name>.json): IN is then MakeHuman's base.obj, the body its "
                  "group \"body\", and the template carries the skeleton and skin weights")
      ->type_name("FILE.json");
  sub->add_option("--weights", opt->weights, "with --rig: its weights (weights.<name>.json)")
      ->type_name("FILE.json");
  sub->add_option("--groups", opt->groups,
                  "with --rig: the base mesh's vertex groups (basemesh_vertex_groups.json)")
      ->type_name("FILE.json");
  sub->add_option(
         "--gender", opt->gender,
         "with --rig: MakeHuman's macro gender, 0 female .. 1 male (needs --macro-targets)")
      ->type_name("G");
  sub->add_option("--ethnic", opt->ethnic,
                  "with --gender: the african, asian, caucasian shares (default 1/3,1/3,1/3)")
      ->type_name("A,B,C");
  sub->add_option("--macro-targets", opt->macro_targets,
                  "with --gender: the folder of the six <ethnic>-<male|female>-young.target files")
      ->type_name("DIR");
  sub->add_option("--target", opt->targets,
                  "with --rig: a further MakeHuman target (repeatable), with an optional weight")
      ->type_name("FILE[:W]");
  sub->callback([opt] { run_template(*opt); });
}

}  // namespace booth::firmware

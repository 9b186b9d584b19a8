// SPDX-License-Identifier: Apache-2.0
// `booth fuse HEAD TEMPLATE OUT`: a scanned head onto a body template (issue 3, section 3). The
// head is read, converted into the booth's frame, cut at its neck unless it already has exactly
// one boundary loop (its other holes filled), aligned to the template's neck hole and fused
// (core/fusion.hpp). Where the cut goes: a plane given in HEAD's own units and axes
// (--cut-plane "point:... normal:..."), the head frame's neck plane with the reconstruction's
// preparation (--cut-plane head-frame: what boothd does with a scan), or by default a plane at a
// fraction of the head's height (--neck-fraction). A mask of HEAD (--mask, in HEAD's units and
// axes) follows its vertices through the cut and the fusion and is written for the fused mesh
// (--mask-out), so that `booth lod --mask` keeps the face. The exit status is 5 when the fused
// mesh still has self-intersecting faces at the seam (written, reported, and said).

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/config/errors.hpp"
#include "booth/config/mask_file.hpp"
#include "booth/core/attributes.hpp"
#include "booth/core/avatar.hpp"
#include "booth/core/cut.hpp"
#include "booth/core/frame.hpp"
#include "booth/core/fusion.hpp"
#include "booth/core/head.hpp"
#include "booth/core/head_frame.hpp"
#include "booth/core/holes.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/skin.hpp"
#include "booth/core/topology.hpp"
#include "booth/storage/file_io.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"
#include "vector_options.hpp"

namespace booth::firmware {
namespace {

struct FuseOptions {
  std::filesystem::path head;
  std::filesystem::path tpl;
  std::filesystem::path output;
  std::string units = "m";
  std::string up = "+y";
  std::string front = "+z";
  std::optional<double> neck_fraction;  // default 0.2 (core::head_neck_plane)
  std::string cut_plane;                // "point:x,y,z normal:x,y,z" or "head-frame"
  std::filesystem::path mask;           // a mask of HEAD, kMesh frame
  std::filesystem::path mask_out;
  double height = 0.0;  // 0: keep the head's size
  std::size_t band_rings = core::FusionParams{}.band_rings;
  double band_width = core::FusionParams{}.band_width;
  std::string fusion = core::to_string(core::FusionParams{}.variant);
  std::filesystem::path report;
};

// Per vertex: 1 + the index of the region with the largest a that holds it, 0 for none. With
// shapes_only, "vertices" regions are skipped (positions that are not HEAD's own vertices).
std::vector<std::uint8_t> region_flags(const core::TriMesh& mesh, const config::MaskFile& mask,
                                       bool shapes_only) {
  std::vector<std::uint8_t> flags(mesh.vertex_count(), 0);
  std::vector<float> best(mesh.vertex_count(), -1.0f);
  for (std::size_t r = 0; r < mask.regions.size(); ++r) {
    if (shapes_only && mask.regions[r].shape == config::RegionShape::kVertices) continue;
    config::MaskFile one;
    one.regions = {mask.regions[r]};
    const std::vector<float> w = core::vertex_preserve_weights(mesh, one);
    for (std::size_t v = 0; v < w.size(); ++v) {
      if (w[v] >= 0.0f && w[v] > best[v]) {
        best[v] = w[v];
        flags[v] = static_cast<std::uint8_t>(r + 1);
      }
    }
  }
  return flags;
}

// The mask's regions on the prepared head: a vertex HEAD had (the same position as in
// `converted`, HEAD converted into the booth's frame, vertex for vertex) keeps its flag; one the
// cut or a hole's patch made is in a region when its position, taken back into HEAD's frame, is
// inside the region's shape.
std::vector<std::uint8_t> prepared_flags(const core::TriMesh& prepared,
                                         const core::TriMesh& converted,
                                         const std::vector<std::uint8_t>& converted_flags,
                                         const Eigen::Affine3d& to_out,
                                         const config::MaskFile& mask) {
  auto key = [](const core::Vec3f& p) {
    std::array<std::uint32_t, 3> k{};
    std::memcpy(k.data(), p.data(), sizeof k);
    return (std::uint64_t{k[0]} * 0x9e3779b97f4a7c15ULL) ^ (std::uint64_t{k[1]} << 21) ^
           (std::uint64_t{k[2]} * 0xbf58476d1ce4e5b9ULL);
  };
  std::unordered_multimap<std::uint64_t, std::uint32_t> at;
  at.reserve(converted.vertex_count());
  for (std::uint32_t v = 0; v < converted.vertex_count(); ++v) {
    at.emplace(key(converted.positions[v]), v);
  }
  std::vector<std::uint8_t> flags(prepared.vertex_count(), 0);
  core::TriMesh moved;  // the new vertices, in HEAD's frame
  std::vector<std::uint32_t> moved_index;
  const Eigen::Affine3d back = to_out.inverse();
  for (std::uint32_t v = 0; v < prepared.vertex_count(); ++v) {
    const core::Vec3f& p = prepared.positions[v];
    bool found = false;
    const auto [lo, hi] = at.equal_range(key(p));
    for (auto it = lo; it != hi && !found; ++it) {
      if (converted.positions[it->second] == p) {
        flags[v] = converted_flags[it->second];
        found = true;
      }
    }
    if (!found) {
      moved.positions.push_back((back * p.cast<double>()).cast<float>());
      moved_index.push_back(v);
    }
  }
  const std::vector<std::uint8_t> m = region_flags(moved, mask, true);
  for (std::size_t i = 0; i < m.size(); ++i) flags[moved_index[i]] = m[i];
  return flags;
}

// The fused mesh's mask: each region of `mask` as the output vertices flagged with it.
config::MaskFile fused_mask(const config::MaskFile& mask, const std::vector<std::uint8_t>& flags,
                            std::size_t& masked) {
  config::MaskFile out;
  masked = 0;
  for (std::size_t r = 0; r < mask.regions.size(); ++r) {
    config::MaskRegion region;
    region.name = mask.regions[r].name;
    region.shape = config::RegionShape::kVertices;
    region.a = mask.regions[r].a;
    for (std::uint32_t v = 0; v < flags.size(); ++v) {
      if (flags[v] == r + 1) region.vertices.push_back(v);
    }
    masked += region.vertices.size();
    if (!region.vertices.empty()) out.regions.push_back(std::move(region));
  }
  return out;
}

constexpr std::size_t kMaxBandRings = 100;

// The avatar chain's parameters for `booth fuse`: the head is in the booth's frame already (HEAD
// taken through `to_out`). Without --cut-plane a head with one boundary loop keeps it as its neck;
// a plane given is taken from HEAD's units and axes into that frame; head-frame looks for the
// frame with +Y up, from a viewpoint in front of the head's box.
core::AvatarParams avatar_params(const FuseOptions& o, const core::TriMesh& head,
                                 const std::optional<core::Plane>& given,
                                 const Eigen::Affine3d& to_out, double neck_fraction) {
  core::AvatarParams p;
  p.fusion.band_rings = o.band_rings;
  p.fusion.band_width = o.band_width;
  p.fusion.variant = core::parse_fusion_variant(o.fusion);
  p.neck_fraction = neck_fraction;
  if (o.cut_plane.empty()) {
    p.neck =
        core::boundary_loops(head).size() == 1 ? core::NeckCut::kOwnLoop : core::NeckCut::kFraction;
  } else if (given) {
    p.neck = core::NeckCut::kPlane;
    p.plane.point = to_out * given->point;
    p.plane.normal = (to_out.linear() * given->normal).normalized();
  } else {
    p.neck = core::NeckCut::kHeadFrame;
    p.head_frame.up_hint = core::Vec3d::UnitY();
    const core::Aabb box = core::bounding_box(head);
    p.head_frame.viewpoint = 0.5 * (box.min + box.max).cast<double>() + core::Vec3d(0.0, 0.0, 1.0);
  }
  return p;
}

// The avatar, with its skin where it is rigged and its colours where the head had them, when OUT
// is a PLY (the only format that holds them).
void write_avatar(const std::filesystem::path& out, const core::Avatar& avatar) {
  if (core::format_from_path(out) == core::MeshFormat::kPly) {
    core::write_attributed_mesh(
        out, {avatar.mesh, avatar.rig ? avatar.rig->skin : core::SkinWeights{}, avatar.colours});
    return;
  }
  if (avatar.rig || !avatar.colours.empty()) {
    spdlog::warn("fuse: {} holds no skin weights or colours: write a .ply to keep them",
                 out.string());
  }
  core::write_mesh(out, avatar.mesh);
}

// The flags as run_fuse uses them, each checked (a CLI::ValidationError naming it) before any
// file is read.
struct FuseFlags {
  double neck_fraction = 0.2;
  std::optional<core::Plane> given;  // --cut-plane as a plane; none for "head-frame" or none given
  config::LengthUnit units = config::LengthUnit::kMetre;
  config::Axis up = config::kPlusY, front = config::kPlusZ;
};

FuseFlags check_fuse_flags(const FuseOptions& o) {
  FuseFlags f;
  f.neck_fraction = o.neck_fraction.value_or(0.2);
  if (!(f.neck_fraction > 0.0 && f.neck_fraction < 1.0)) {
    throw CLI::ValidationError("--neck-fraction",
                               fmt::format("{}: must be in (0, 1)", f.neck_fraction));
  }
  if (o.neck_fraction && !o.cut_plane.empty()) {
    throw CLI::ValidationError("--neck-fraction, --cut-plane", "give one: where to cut the head");
  }
  if (o.mask.empty() != o.mask_out.empty()) {
    throw CLI::ValidationError("--mask, --mask-out", "give both or neither");
  }
  if (!o.cut_plane.empty() && o.cut_plane != "head-frame") {
    f.given = parse_plane("--cut-plane", o.cut_plane);
  }
  if (o.band_width == 0.0 && o.band_rings < 1) {
    throw CLI::ValidationError("--band-rings", "must be at least 1");
  }
  // A band is a few rings of faces beside its loop; a million rings runs for minutes.
  if (o.band_rings > kMaxBandRings) {
    throw CLI::ValidationError("--band-rings", std::to_string(o.band_rings) + ": at most " +
                                                   std::to_string(kMaxBandRings));
  }
  if (!(o.band_width >= 0.0)) throw CLI::ValidationError("--band-width", "must be at least 0");
  f.units = *config::parse_length_unit(o.units);
  f.up = *config::parse_axis(o.up);
  f.front = *config::parse_axis(o.front);
  if (f.up.index == f.front.index) {
    throw CLI::ValidationError(
        "--front", "\"" + o.front + "\": must be on another axis than --up \"" + o.up + "\"");
  }
  return f;
}

void run_fuse(const FuseOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const std::vector<OutputFile> outputs = {{"OUT", o.output, mesh_extensions()},
                                           {"--mask-out", o.mask_out, kTomlExtension},
                                           {"--report", o.report, kJsonExtension}};
  check_outputs({o.head, o.tpl, o.mask}, outputs);
  const FuseFlags flags = check_fuse_flags(o);
  // The template's own files (its body mesh, its rig's head) are inputs too.
  const config::BodyTemplate tpl = config::load_body_template(o.tpl);
  check_outputs({tpl.mesh_path, tpl.rig ? tpl.rig->head_path : std::filesystem::path()}, outputs);
  const core::LoadedTemplate body = core::load_template(tpl);
  core::AttributedMesh read = core::read_attributed_mesh(o.head);  // a head's skin is not used
  core::TriMesh head = std::move(read.mesh);
  // The mask's regions as per-vertex weights of HEAD as read, before anything moves it.
  config::MaskFile mask;
  std::vector<std::uint8_t> in_flags;  // per vertex of HEAD, see region_flags
  if (!o.mask.empty()) {
    mask = config::load_mask_file(o.mask);
    if (mask.frame != config::MaskFrame::kMesh) {
      throw config::ConfigError(o.mask.string() +
                                ": a preset (frame = \"head\"), not a mask of this head: "
                                "`booth masks` places a preset on a head");
    }
    if (mask.regions.size() > 255) {
      throw config::ConfigError(o.mask.string() + ": " + std::to_string(mask.regions.size()) +
                                " regions: booth fuse carries at most 255");
    }
    in_flags = region_flags(head, mask, false);
  }
  Eigen::Affine3d to_out = core::to_booth_frame(head, flags.up, flags.front, flags.units);
  if (o.height > 0.0) {
    // Scale to a chin-to-crown height along +Y (as booth synth --height), for heads that are
    // not in real units, such as a sculpture's scan.
    const core::Aabb box = core::bounding_box(head);
    const float extent = box.max.y() - box.min.y();
    if (!(extent > 0.0f)) throw booth::InputError(o.head.string() + ": --height: the head is flat");
    const float s = static_cast<float>(o.height) / extent;
    core::scale(head, s);
    to_out = Eigen::Scaling(static_cast<double>(s)) * to_out;
  }

  const core::TriMesh converted = o.mask.empty() ? core::TriMesh{} : head;
  core::AvatarParams params = avatar_params(o, head, flags.given, to_out, flags.neck_fraction);
  if (!o.mask.empty()) {
    // Before the alignment moves the head: the flags are found by position.
    params.head_flags = [&](const core::TriMesh& prepared) {
      return prepared_flags(prepared, converted, in_flags, to_out, mask);
    };
  }
  const core::Avatar fused = core::assemble_avatar(std::move(head), body, params, read.colours);
  write_avatar(o.output, fused);
  std::size_t masked = 0;
  if (!o.mask_out.empty()) {
    const config::MaskFile out = fused_mask(mask, fused.flags, masked);
    storage::write_file_atomically(
        o.mask_out, config::format_mask(out, "the mask " + o.mask.string() + " on " +
                                                 o.output.string() + ", written by booth fuse"));
  }
  const core::FusionReport& r = fused.report.fusion;
  const core::AlignReport& align = fused.report.align;
  const double total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  fmt::print("{} + {} -> {}\n", o.head.string(), o.tpl.string(), o.output.string());
  for (const std::string& line : fused.report.head.summary()) fmt::print("  {}\n", line);
  for (const std::string& line : fused.report.summary()) fmt::print("  {}\n", line);
  for (const std::string& line : fused.report.head.warnings()) spdlog::warn("fuse: {}", line);
  for (const std::string& line : fused.report.warnings()) spdlog::warn("fuse: {}", line);
  if (!o.mask_out.empty()) {
    fmt::print("  mask:   {} vertices of the fused mesh in the regions of {} -> {}\n", masked,
               o.mask.string(), o.mask_out.string());
  }
  fmt::print("  time:   fuse {:.1f} ms, total {:.1f} ms, peak RSS {:.1f} MiB\n", r.fuse_ms,
             total_ms, peak_rss_mb());
  if (!o.report.empty()) {
    const nlohmann::json j = {
        {"head", o.head.string()},
        {"template", o.tpl.string()},
        {"output", o.output.string()},
        {"scale", align.scale},
        {"scale_clamped", align.clamped},
        {"fusion", core::to_string(r.variant)},
        {"F1", {{"vertices", r.f1_vertices}, {"faces", r.f1_faces}, {"rings", r.head_rings}}},
        {"F2", {{"vertices", r.f2_vertices}, {"faces", r.f2_faces}, {"rings", r.body_rings}}},
        {"Fc",
         {{"vertices", r.fc_vertices},
          {"faces", r.fc_faces},
          {"inherited_f1", r.inherited_f1},
          {"inherited_f2", r.inherited_f2}}},
        {"vertices_added", r.vertices_added},
        {"vertex_change", r.vertex_change},
        {"rim_faces_split", r.rim_faces_split},
        {"fallback", r.fallback},
        {"rim_angle_deg", r.rim_angle_deg},
        {"input_rim_angle_deg", r.input_rim_angle_deg},
        {"cut",
         o.cut_plane.empty() ? fmt::format("neck-fraction {}", flags.neck_fraction) : o.cut_plane},
        {"mask", o.mask.string()},
        {"mask_out", o.mask_out.string()},
        {"masked_vertices", masked},
        {"seam_intersections", r.seam_intersections},
        {"seam_check_ms", r.seam_check_ms},
        {"seam_repair",
         {{"pairs_before", r.untangle.pairs_before},
          {"rounds", r.untangle.rounds},
          {"faces_removed", r.untangle.faces_removed},
          {"holes_filled", r.untangle.holes_filled}}},
        {"output_vertices", r.output_vertices},
        {"output_faces", r.output_faces},
        {"boundary_edges", fused.report.topology.boundary_edges},
        {"components", fused.report.topology.components},
        {"clean", fused.report.topology.clean()},
        {"fuse_ms", r.fuse_ms},
        {"total_ms", total_ms},
        {"peak_rss_mb", peak_rss_mb()},
    };
    write_json_report(o.report, j);
  }
  if (r.seam_intersections > 0) {
    spdlog::error("fuse: {}: {} self-intersecting face pair{} left at the seam after the repair",
                  o.output.string(), r.seam_intersections, r.seam_intersections == 1 ? "" : "s");
    throw CLI::RuntimeError(kExitTarget);
  }
}

}  // namespace

void add_fuse_command(CLI::App& app) {
  auto opt = std::make_shared<FuseOptions>();
  CLI::App* sub = app.add_subcommand(
      "fuse",
      "Fuse a scanned head onto a body template: cut the head at its neck (unless it has one "
      "boundary loop already), fill its other holes, align its neck loop to the template's neck "
      "hole, replace the bands next to both loops by their FCF fusion (the paper's 2.3, "
      "eq. 6) and write one closed manifold mesh in the booth's frame.");
  sub->add_option("HEAD", opt->head, "head mesh (.ply, .obj or .off)")
      ->required()
      ->type_name("FILE");
  sub->add_option("TEMPLATE", opt->tpl, "body template (.toml)")->required()->type_name("FILE");
  sub->add_option("OUT", opt->output, "fused mesh to write")->required()->type_name("FILE");
  auto check_units = [](const std::string& s) -> std::string {
    return config::parse_length_unit(s) ? "" : "must be m, dm, cm or mm";
  };
  auto check_axis = [](const std::string& s) -> std::string {
    return config::parse_axis(s) ? "" : "must be an axis: +x, -x, +y, -y, +z or -z";
  };
  sub->add_option("--units", opt->units, "HEAD's units: m, dm, cm or mm (default m)")
      ->check(check_units)
      ->type_name("UNIT");
  sub->add_option("--up", opt->up, "HEAD's up axis (default +y)")
      ->check(check_axis)
      ->type_name("AXIS");
  sub->add_option("--front", opt->front, "HEAD's front axis: where the face looks (default +z)")
      ->check(check_axis)
      ->type_name("AXIS");
  sub->add_option("--height", opt->height,
                  "scale HEAD to this chin-to-crown height along its up axis, metres (default: "
                  "keep its size; 0.23 is an adult head)")
      ->check(CLI::Range(0.0, 10.0));
  sub->add_option("--neck-fraction", opt->neck_fraction,
                  "cut a closed head at this fraction of its height from the bottom (default 0.2)")
      ->type_name("F");
  sub->add_option("--cut-plane", opt->cut_plane,
                  "cut the head here instead: \"point:x,y,z normal:x,y,z\" in HEAD's units and "
                  "axes, the normal pointing at the part dropped (down, to drop the shoulders); "
                  "or head-frame: the head frame's neck plane (as `booth masks` finds it; "
                  "the face toward +z after --up/--front) with the preparation boothd gives a "
                  "reconstruction. Also cuts a head that has one boundary loop already")
      ->type_name("PLANE");
  sub->add_option("--mask", opt->mask,
                  "a mask of HEAD (TOML, its units and axes, as `booth simplify --mask` takes): "
                  "its regions follow the head's vertices into the fused mesh")
      ->type_name("FILE");
  sub->add_option("--mask-out", opt->mask_out,
                  "with --mask: write the regions as vertices of OUT here (for `booth lod --mask`)")
      ->type_name("FILE.toml");
  sub->add_option("--fusion", opt->fusion,
                  "original (Kanai's overlay: every vertex of both bands and every edge "
                  "crossing) or improved (the head's band below the middle, the body's above: "
                  "crossings on one seam only); default improved")
      ->check(CLI::IsMember({"original", "improved"}))
      ->type_name("VARIANT");
  sub->add_option("--band-rings", opt->band_rings,
                  "with --band-width 0: width of each fusion band in rings of faces next to its "
                  "loop (default 2)")
      ->type_name("N")
      ->check(kUnsigned);
  sub->add_option("--band-width", opt->band_width,
                  "width of each fusion band in metres along the edges from its loop (default "
                  "0.03; 0: use --band-rings)")
      ->type_name("M");
  sub->add_option("--report", opt->report, "also write a JSON report to this file")
      ->type_name("FILE.json");
  sub->callback([opt] { run_fuse(*opt); });
}

}  // namespace booth::firmware

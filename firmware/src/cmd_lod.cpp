// SPDX-License-Identifier: Apache-2.0
// booth lod: a LOD set (the paper's section 3) from one mesh: the levels of a LOD ladder, each
// measured against LOD0, written as the files a crowd engine loads, optionally added to a library.

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "booth/config/body_template.hpp"
#include "booth/config/lod_ladder.hpp"
#include "booth/config/mask_file.hpp"
#include "booth/core/attributes.hpp"
#include "booth/core/head.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/skin.hpp"
#include "booth/ui/crowd.hpp"
#include "booth/ui/renderer.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "report.hpp"

namespace booth::firmware {
namespace {

namespace fs = std::filesystem;

struct LodOptions {
  std::string in, out, ladder, mask, report, id, template_name, library, rig;
  std::vector<std::string> formats{"glb"};
  std::uint64_t seed = core::LodParams{}.seed;
  std::size_t samples = core::SurfaceDistanceParams{}.samples;
  std::size_t memory_budget_mb = 0;
  int texture_size = core::LodParams{}.max_texture_size;
};

// SOURCE_DATE_EPOCH (reproducible-builds.org) pins the time written into manifests, so a replayed
// run writes the same bytes; otherwise the clock's.
std::string now_utc() {
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH"); epoch != nullptr && *epoch != '\0') {
    char* end = nullptr;
    const long long s = std::strtoll(epoch, &end, 10);
    if (*end == '\0' && s >= 0) return core::utc_timestamp(s);
    spdlog::warn("SOURCE_DATE_EPOCH={} is not a number of seconds; using the clock", epoch);
  }
  return core::utc_timestamp(std::chrono::duration_cast<std::chrono::seconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count());
}

nlohmann::json error_json(const core::LodError& e) {
  return {{"rms_m", e.rms_m},
          {"max_m", e.max_m},
          {"rms_percent_of_diagonal", e.rms_percent},
          {"max_percent_of_diagonal", e.max_percent},
          {"samples", e.samples}};
}

// The renderer the ladder's switch check draws with; null when the ladder has no check, or when
// there is no display (said once: the set is then built without the check).
std::unique_ptr<ui::Renderer> switch_check_renderer(const config::LodLadder& ladder,
                                                    const std::string& ladder_path) {
  if (!ladder.switch_ssim) return nullptr;
  try {
    return std::make_unique<ui::Renderer>();
  } catch (const ui::RenderError& e) {
    spdlog::warn("{}: no renderer ({}): the levels are built without the switch check", ladder_path,
                 e.what());
    return nullptr;
  }
}

// One line per checked switch: its SSIM and, when the check raised the level, from what.
void print_switches(const core::LodSet& set, const config::LodLadder& ladder) {
  for (std::size_t i = 1; i < set.levels.size(); ++i) {
    const core::LodLevel& l = set.levels[i];
    if (!l.switch_similarity) continue;
    std::printf("  switch LOD%zu->LOD%zu at %.0f m: SSIM %.4f (%s %.2f)", i - 1, i,
                l.switch_distance_m, *l.switch_similarity,
                *l.switch_similarity >= *ladder.switch_ssim ? ">=" : "<", *ladder.switch_ssim);
    if (l.raised_from_faces != 0) {
      std::printf(", %zu faces for the ladder's %zu", l.mesh.faces.size(), l.raised_from_faces);
    }
    std::printf("\n");
  }
}

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// When each step of a run ended, from its start.
struct LodTimes {
  Clock::time_point start;
  Clock::time_point read;
  Clock::time_point built;
  Clock::time_point written;
  Clock::time_point done;
};

// What the flags name, loaded and checked before any work: ladder, mask, formats, id.
struct LodInputs {
  config::LodLadder ladder;
  fs::path mask_path;
  std::optional<config::MaskFile> mask;
  core::LodFormats formats;
  fs::path out_dir;
  std::string set_id;
};

LodInputs load_lod_inputs(const LodOptions& o) {
  LodInputs in;
  in.ladder = o.ladder.empty() ? config::default_ladder() : config::load_lod_ladder(o.ladder);
  in.mask_path = !o.mask.empty() ? fs::path(o.mask) : in.ladder.mask;
  if (!in.mask_path.empty()) in.mask = config::load_mask_file(in.mask_path);
  for (const std::string& f : o.formats) {
    if (f == "obj") in.formats.obj = true;
    if (f == "ply") in.formats.ply = true;
  }
  in.out_dir = fs::path(o.out).lexically_normal();
  // "out/scan-7/" normalises to "out/scan-7/" with an empty filename: take the folder's name.
  const fs::path folder = in.out_dir.has_filename() ? in.out_dir : in.out_dir.parent_path();
  in.set_id = !o.id.empty() ? o.id : folder.filename().string();
  return in;
}

// --library: a folder (or none yet) where the set's copy, <library>/<set id>/, holds no input and
// is not OUTDIR's own folder, and the report is not the library's index.
void check_library_target(const LodOptions& o, const std::string& set_id,
                          const std::vector<OutputFile>& report) {
  check_output_folder({}, "--library", o.library);
  const fs::path place = fs::path(o.library) / set_id;
  check_outside(place, "the set's place in --library", "where the set is copied",
                {{"OUTDIR", o.out, {}}});
  check_output_folder({o.in, o.ladder, o.mask, o.rig}, "--library", place);
  check_outputs({fs::path(o.library) / "index.json"}, report);
}

// False, said, when the set id is not one a library takes.
bool check_set_id(const std::string& out, const std::string& set_id) {
  if (core::valid_set_id(set_id)) return true;
  spdlog::error(
      "{}: the set id \"{}\" (the folder's name unless --id gives one) must be 1-64 "
      "letters, digits, '.', '_' or '-', not starting with '.' or '-'",
      out, set_id);
  return false;
}

// --rig: the skeleton of the template the mesh was fused onto; none without --rig.
std::optional<core::TemplateRigging> load_rig(const std::string& rig_path) {
  if (rig_path.empty()) return std::nullopt;
  core::LoadedTemplate tpl = core::load_template(config::load_body_template(rig_path));
  if (!tpl.rig) {
    throw booth::InputError(rig_path + ": the template has no [rig]: nothing to rig the set with");
  }
  return std::move(tpl.rig);
}

// The mesh with its colours when it has them and, with --rig, its skin, checked against the
// rig's skeleton (a MeshIoError naming what is missing when it has none). A PLY that carries a
// skin without --rig is refused: its levels would silently lose the skeleton.
core::AttributedMesh read_lod_mesh(const std::string& path,
                                   const std::optional<core::TemplateRigging>& rig) {
  if (!rig && core::format_from_path(path) != core::MeshFormat::kPly) {
    core::ColouredMesh coloured = core::read_coloured_mesh(path);
    return {std::move(coloured.mesh), {}, std::move(coloured.colours)};
  }
  if (!rig) {
    core::AttributedMesh a = core::read_attributed_mesh(path);
    if (!a.skin.empty()) {
      throw booth::InputError(path +
                              ": carries skin weights (joint0..3, weight0..3) but no --rig was "
                              "given: pass --rig with the body template it was fused onto (e.g. "
                              "config/bodies/female/female.toml), or the set would have no "
                              "skeleton");
    }
    return {std::move(a.mesh), {}, std::move(a.colours)};
  }
  core::AttributedMesh a = core::read_attributed_mesh(path);
  if (a.skin.empty()) (void)core::read_skinned_mesh(path);  // throws, naming the property missing
  core::check_skin(a.skin, a.mesh.vertex_count(), rig->skeleton.size(), path);
  return a;
}

// The simplifier's parameters; they refer to `skinned` and `preserve`, which must outlive them.
core::LodParams lod_params(const LodOptions& o, const core::AttributedMesh& skinned,
                           const std::vector<float>& preserve, bool masked) {
  core::LodParams params;
  params.skin = skinned.skin;
  params.colours = skinned.colours;
  params.seed = o.seed;
  params.error.seed = o.seed;
  params.error.samples = o.samples;
  params.memory_budget_bytes = o.memory_budget_mb << 20;
  params.max_texture_size = o.texture_size;
  if (masked) params.preserve = preserve;
  return params;
}

// What the manifest says of the set besides its levels; it points at `rig`'s skeleton.
core::LodSetInfo set_info(const LodOptions& o, const LodInputs& in,
                          const std::optional<core::TemplateRigging>& rig) {
  core::LodSetInfo info;
  info.set_id = in.set_id;
  info.created_utc = now_utc();
  info.template_name = o.template_name;
  info.mask_preset = in.mask ? in.mask_path.stem().string() : std::string();
  info.source = fs::path(o.in).filename().string();
  info.ladder = in.ladder;
  if (rig) {
    info.skeleton = &rig->skeleton;
    info.rig_name = rig->name;
    if (info.template_name.empty()) info.template_name = fs::path(o.rig).stem().string();
  }
  return info;
}

bool any_stopped_early(const core::LodSet& set) {
  bool stopped_early = false;
  for (const core::LodLevel& l : set.levels) {
    stopped_early = stopped_early || l.simplify.stopped_early;
  }
  return stopped_early;
}

// A coloured set's textures: each level's size, charts, texel density and bake time.
void print_textures(const core::LodSet& set) {
  if (set.levels.empty() || set.levels[0].texture.empty()) return;
  std::printf("  textures (baked baseColorTexture, JPEG):\n");
  for (std::size_t i = 0; i < set.levels.size(); ++i) {
    const core::LodLevel& l = set.levels[i];
    std::printf("    lod%zu %4d px, %zu charts, %.0f%% of the texels, %.0f texels/m, %.1f ms\n", i,
                l.texture.width, l.atlas.charts, 100.0 * l.atlas.fill, l.atlas.texels_per_m,
                l.texture_ms);
  }
}

// The summary on stdout: one line per level, the checked switches, the times.
void print_lod_set(const LodOptions& o, const LodInputs& in, const core::LodSet& set,
                   const core::LodManifest& manifest, const LodTimes& t) {
  std::printf("%s: %zu faces -> LOD set %s in %s (%zu files)\n", o.in.c_str(), set.input_faces,
              in.set_id.c_str(), in.out_dir.c_str(), manifest.files.size() + 1);
  std::printf("  %-3s %-10s %8s %8s %10s %10s %8s %8s %9s\n", "lod", "name", "faces", "verts",
              "rms_mm", "max_mm", "rms_%", "from_m", "coverage");
  for (std::size_t i = 0; i < set.levels.size(); ++i) {
    const core::LodLevel& l = set.levels[i];
    std::printf("  %-3zu %-10s %8zu %8zu %10.4f %10.4f %8.4f %8.1f %9.5f\n", i, l.name.c_str(),
                l.mesh.faces.size(), l.mesh.positions.size(), 1000.0 * l.error.rms_m,
                1000.0 * l.error.max_m, l.error.rms_percent, l.switch_distance_m,
                l.screen_coverage);
  }
  print_switches(set, in.ladder);
  print_textures(set);
  std::printf("  built in %.1f ms (simplify + errors), written in %.1f ms, total %.1f ms\n",
              ms_between(t.read, t.built), ms_between(t.built, t.written),
              ms_between(t.start, t.done));
}

nlohmann::json levels_json(const core::LodSet& set) {
  nlohmann::json levels = nlohmann::json::array();
  for (const core::LodLevel& l : set.levels) {
    levels.push_back({{"name", l.name},
                      {"target_faces",
                       l.target_faces ? nlohmann::json(*l.target_faces) : nlohmann::json("full")},
                      {"faces", l.mesh.faces.size()},
                      {"vertices", l.mesh.positions.size()},
                      {"simplified", l.simplified},
                      {"stopped_early", l.simplify.stopped_early},
                      {"collapses", l.simplify.collapses},
                      {"preserved_vertices", l.preserved_vertices},
                      {"error", error_json(l.error)},
                      {"switch_distance_m", l.switch_distance_m},
                      {"screen_coverage", l.screen_coverage},
                      {"switch_ssim", l.switch_similarity ? nlohmann::json(*l.switch_similarity)
                                                          : nlohmann::json(nullptr)},
                      {"raised_from_faces", l.raised_from_faces},
                      {"build_ms", l.build_ms},
                      {"error_ms", l.error_ms},
                      {"texture_ms", l.texture_ms}});
  }
  return levels;
}

nlohmann::json files_json(const core::LodManifest& manifest) {
  nlohmann::json files = nlohmann::json::array();
  for (const core::SetFile& f : manifest.files) {
    files.push_back({{"path", f.path}, {"bytes", f.bytes}, {"sha256", f.sha256}});
  }
  return files;
}

// --report: the levels, the files and the times, as JSON.
void write_lod_report(const LodOptions& o, const LodInputs& in, const core::LodSet& set,
                      const core::LodManifest& manifest, const LodTimes& t) {
  const nlohmann::json j = {
      {"input", o.in},
      {"output", in.out_dir.string()},
      {"set_id", in.set_id},
      {"ladder", o.ladder.empty() ? nlohmann::json("(default)") : nlohmann::json(o.ladder)},
      {"mask", in.mask ? nlohmann::json(in.mask_path.string()) : nlohmann::json(nullptr)},
      {"input_faces", set.input_faces},
      {"input_vertices", set.input_vertices},
      {"levels", levels_json(set)},
      {"lod0_error_vs_input",
       set.lod0_vs_input ? error_json(*set.lod0_vs_input) : nlohmann::json(nullptr)},
      {"faces_decrease", set.faces_decrease},
      {"errors_rise", set.errors_rise},
      {"order_problems", set.order_problems},
      {"switches_hold", set.switches_hold},
      {"switch_problems", set.switch_problems},
      {"files", files_json(manifest)},
      {"manifest_sha256", manifest.manifest_sha256},
      {"library", o.library.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.library)},
      {"read_ms", ms_between(t.start, t.read)},
      {"build_ms", ms_between(t.read, t.built)},
      {"write_ms", ms_between(t.built, t.written)},
      {"library_ms", ms_between(t.written, t.done)},
      {"total_ms", ms_between(t.start, t.done)},
      {"peak_rss_mb", peak_rss_mb()},
      {"seed", o.seed},
  };
  write_json_report(o.report, j);
}

// The exit code: kExitTarget, said, when the levels are out of order, a switch shows or a level
// stopped early.
int lod_verdict(const std::string& input, const core::LodSet& set, bool stopped_early) {
  if (!set.faces_decrease || !set.errors_rise) {
    spdlog::warn("{}: the levels are out of order: {}", input, set.order_problems);
    return kExitTarget;
  }
  if (!set.switches_hold) {
    spdlog::warn("{}: a level switch shows: {}", input, set.switch_problems);
    return kExitTarget;
  }
  if (stopped_early) {
    spdlog::warn("{}: a level stopped early: no legal collapse was left before its target", input);
    return kExitTarget;
  }
  return kExitOk;
}

int run_lod(const LodOptions& o) {
  LodTimes t;
  t.start = Clock::now();
  const std::vector<OutputFile> report{{"--report", o.report, kJsonExtension}};
  check_outputs({o.in, o.ladder, o.mask, o.rig}, report);
  check_output_folder({o.in, o.ladder, o.mask, o.rig}, "OUTDIR", o.out);
  check_outside(o.out, "OUTDIR", "where the set's own files go", report);
  // Everything is validated before any work: ladder, mask, formats, id.
  const LodInputs in = load_lod_inputs(o);
  if (!check_set_id(o.out, in.set_id)) return kExitUsage;
  if (!o.library.empty()) check_library_target(o, in.set_id, report);

  // --rig: the skeleton of the template the mesh was fused onto, the skin from the mesh's PLY.
  const std::optional<core::TemplateRigging> rig = load_rig(o.rig);
  const core::AttributedMesh skinned = read_lod_mesh(o.in, rig);
  std::vector<float> preserve;
  if (in.mask) preserve = core::vertex_preserve_weights(skinned.mesh, *in.mask);
  core::LodParams params = lod_params(o, skinned, preserve, in.mask.has_value());
  const std::unique_ptr<ui::Renderer> renderer = switch_check_renderer(in.ladder, o.ladder);
  if (renderer) params.switch_similarity = ui::ladder_switch_check(*renderer, in.ladder);
  t.read = Clock::now();
  const core::LodSet set = core::build_lod_set(skinned.mesh, in.ladder, params);
  t.built = Clock::now();

  const core::LodSetInfo info = set_info(o, in, rig);
  const core::LodManifest manifest = core::write_lod_set(in.out_dir, set, info, in.formats);
  t.written = Clock::now();
  if (!o.library.empty()) core::add_set(o.library, in.out_dir, info.created_utc);
  t.done = Clock::now();

  print_lod_set(o, in, set, manifest, t);
  if (!o.report.empty()) write_lod_report(o, in, set, manifest, t);
  return lod_verdict(o.in, set, any_stopped_early(set));
}

}  // namespace

void add_lod_command(CLI::App& app) {
  auto o = std::make_shared<LodOptions>();
  CLI::App* cmd = app.add_subcommand(
      "lod",
      "Build a LOD set from a mesh (the paper's section 3): the levels of a LOD ladder, each made\n"
      "by the feature-preserving simplifier from the level before and measured against LOD0, "
      "written\n"
      "to OUTDIR as one .glb per level, lods.glb (all levels chained with MSFT_lod) and\n"
      "manifest.json (faces, errors, switch distances, screen coverage, SHA-256 of every file).\n"
      "The mesh is in metres, +Y up, and manifold (run `booth clean` first).");
  cmd->add_option("MESH", o->in, "input mesh (.ply, .obj, .off)")->required();
  cmd->add_option("OUTDIR", o->out,
                  "the set's folder; its name is the set id unless --id gives one")
      ->required();
  cmd->add_option("--ladder", o->ladder,
                  "LOD ladder, TOML (default: the paper's, config/ladders/default.toml; boothd's "
                  "is crowd.toml)");
  cmd->add_option("--mask", o->mask,
                  "preserved regions, TOML (see config/masks/); overrides the ladder's mask");
  cmd->add_option("--formats", o->formats,
                  "files per level besides .glb, which is always written: obj, ply")
      ->delimiter(',')
      ->check(CLI::IsMember({"glb", "obj", "ply"}))
      ->capture_default_str();
  cmd->add_option("--id", o->id, "set id (default: OUTDIR's name)");
  cmd->add_option("--template", o->template_name, "body template name, for the manifest");
  cmd->add_option("--rig", o->rig,
                  "the rigged body template MESH was fused onto (`booth fuse` writes the skin "
                  "into a .ply): every level gets its skeleton, skin, walk and idle")
      ->type_name("TEMPLATE.toml");
  cmd->add_option("--library", o->library,
                  "also add the set to this library folder (index.json replaced atomically)");
  cmd->add_option("--seed", o->seed, "seed of Algorithm 1's rand() and of the error samples")
      ->capture_default_str()
      ->check(kUnsigned);
  cmd->add_option("--samples", o->samples, "error samples per direction and level")
      ->check(CLI::Range(std::size_t{1}, std::size_t{10000000}))
      ->capture_default_str();
  cmd->add_option("--memory-budget-mb", o->memory_budget_mb,
                  "refuse a simplify step whose working set exceeds this (MiB; 0: no limit)")
      ->capture_default_str()
      ->check(kUnsigned);
  cmd->add_option("--texture-size", o->texture_size,
                  "a coloured mesh's levels get a baked baseColorTexture this many texels a side "
                  "at screen coverage 1, smaller further down (0: COLOR_0 instead)")
      ->capture_default_str()
      ->check(CLI::IsMember({0, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192}));
  cmd->add_option("--report", o->report, "write a JSON report here");
  cmd->callback([o] {
    const int rc = run_lod(*o);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
}

}  // namespace booth::firmware

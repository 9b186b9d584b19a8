// SPDX-License-Identifier: Apache-2.0
// bench_simplify: booth::core::simplify beside CGAL, OpenMesh and meshoptimizer on the same head
// scan, in the same run (STYLE.md habit 11). One table of time, memory, surface error and
// topology per method and rate, then the ratios the team's targets are stated in.
//
//   bench_simplify [HEAD.ply] [--mask MASK.toml] [--rates 0.8,0.9,0.95,0.98] [--repeat N]
//                  [--cgal-repeat N] [--only NAME,...] [--sweep] [--samples N] [--seed N]
//                  [--pin] [--markdown]
//   bench_simplify --self-test
//
// Every measurement runs in its own forked child (child_process.hpp): the same starting state for
// every row, and a peak resident set that is the row's own. Surface distances
// (surface_distance.hpp) are computed in the child after the timed call, against the input's AABB
// tree built once before.

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "booth/config/mask_file.hpp"
#include "booth/core/masks.hpp"
#include "booth/core/mesh.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/core/simplify.hpp"
#include "booth/core/topology.hpp"
#include "child_process.hpp"
#include "methods.hpp"
#include "self_test.hpp"
#include "surface_distance.hpp"

#ifndef BOOTH_SOURCE_DIR
#define BOOTH_SOURCE_DIR "."
#endif

namespace booth::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr double kMiB = 1024.0 * 1024.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- what to run ----------------------------------------------------------------------------

enum class Kind { kBooth, kCgalLt, kCgalGh, kOpenMesh, kMeshopt };

struct MethodSpec {
  const char* name;
  Kind kind;
  core::Placement placement = core::Placement::kHalfedge;
  bool mask = false;
  double curvature_weight = kNaN;  // NaN: SimplifyParams' default
  bool sweep = false;              // only with --sweep (or named in --only)
  core::Order order = core::Order::kBatched;
};

// The rows of each rate, in table order.
const std::vector<MethodSpec>& methods() {
  static const std::vector<MethodSpec> all = {
      {"booth", Kind::kBooth},
      {"booth+place", Kind::kBooth, core::Placement::kQuadric},
      {"booth+cand", Kind::kBooth, core::Placement::kCandidates},
      {"booth+cand-w0", Kind::kBooth, core::Placement::kCandidates, false, 0.0, true},
      {"booth+mask", Kind::kBooth, core::Placement::kHalfedge, true},
      {"booth-greedy", Kind::kBooth, core::Placement::kHalfedge, false, kNaN, false,
       core::Order::kGreedy},
      {"booth+cand-greedy", Kind::kBooth, core::Placement::kCandidates, false, kNaN, false,
       core::Order::kGreedy},
      {"booth-w0", Kind::kBooth, core::Placement::kHalfedge, false, 0.0, true},
      {"booth-w0.02", Kind::kBooth, core::Placement::kHalfedge, false, 0.02, true},
      {"booth-w0.1", Kind::kBooth, core::Placement::kHalfedge, false, 0.1, true},
      {"booth-w0.3", Kind::kBooth, core::Placement::kHalfedge, false, 0.3, true},
      {"booth-w1", Kind::kBooth, core::Placement::kHalfedge, false, 1.0, true},
      {"cgal-lt", Kind::kCgalLt},
      {"cgal-gh", Kind::kCgalGh},
      {"openmesh", Kind::kOpenMesh},
      {"meshopt", Kind::kMeshopt},
  };
  return all;
}

std::string method_names() {
  std::string names;
  for (const MethodSpec& m : methods()) names += (names.empty() ? "" : ", ") + std::string(m.name);
  return names;
}

struct Options {
  fs::path mesh = fs::path(BOOTH_SOURCE_DIR) / "tests/data/igea-head.ply";
  fs::path mask = fs::path(BOOTH_SOURCE_DIR) / "config/masks/igea-face.toml";
  bool mask_given = false;  // --mask was given
  bool mesh_given = false;  // a mesh was given (the default mask only fits the default mesh)
  std::vector<double> rates{0.8, 0.9, 0.95, 0.98};
  int repeat = 3;
  int cgal_repeat = 1;
  std::vector<std::string> only;
  bool sweep = false;
  std::size_t samples = 300000;
  std::uint64_t seed = 1;
  bool markdown = false;
  bool pin = false;
};

struct Row {
  const MethodSpec* method = nullptr;
  double rate = 0.0;
  std::size_t target_faces = 0;
  int repeats = 1;
};

// ---- the input, prepared once before any child is forked -----------------------------------

struct Input {
  core::TriMesh mesh;
  core::TopologyReport topology;
  double diagonal = 0.0;
  std::vector<float> preserve;      // empty without a mask
  std::size_t masked_faces = 0;     // faces with all three vertices preserved
  std::string mask_status;          // what happened to the mask, for the header
  std::vector<Vec3d> samples;       // area-weighted on the input
  std::vector<Vec3d> vertices;      // the input's referenced vertices
  std::vector<Vec3d> mask_samples;  // area-weighted on the masked faces
  std::unique_ptr<SurfaceDistance> surface;
};

// ---- one measurement, in the child ---------------------------------------------------------

// Sent from the child as raw bytes (trivially copyable), followed by the method's note.
struct Measurement {
  double prepare_ms = 0.0;
  double run_ms = 0.0;
  double result_ms = 0.0;
  double peak_bytes = 0.0;
  bool peak_exact = false;  // VmHWM was reset before the call; else VmHWM rise only
  bool has_metrics = false;
  std::size_t faces = 0;
  double hausdorff = kNaN;  // percent of the input's bounding-box diagonal
  double rms = kNaN;
  double mask_rms = kNaN;
  std::size_t non_manifold_edges = 0;
  std::size_t non_manifold_vertices = 0;
  std::size_t duplicate_faces = 0;
  std::size_t degenerate_faces = 0;
  std::size_t boundary_edges = 0;
  std::size_t boundary_loops = 0;
};
static_assert(std::is_trivially_copyable_v<Measurement>);

std::unique_ptr<PreparedRun> prepare(const Row& row, const Input& input) {
  switch (row.method->kind) {
    case Kind::kBooth: {
      core::SimplifyParams params;
      params.target_faces = row.target_faces;
      params.placement = row.method->placement;
      params.order = row.method->order;
      if (!std::isnan(row.method->curvature_weight)) {
        params.curvature_weight = row.method->curvature_weight;
      }
      if (row.method->mask) params.preserve = input.preserve;
      return prepare_booth(input.mesh, params);
    }
    case Kind::kCgalLt:
      return prepare_cgal(input.mesh, row.target_faces, CgalPolicy::kLindstromTurk);
    case Kind::kCgalGh:
      return prepare_cgal(input.mesh, row.target_faces, CgalPolicy::kGarlandHeckbert);
    case Kind::kOpenMesh:
      return prepare_openmesh(input.mesh, row.target_faces);
    case Kind::kMeshopt:
      return prepare_meshopt(input.mesh, row.target_faces);
  }
  throw std::logic_error("unknown method kind");
}

std::string measure(const Row& row, const Input& input, const Options& options, bool metrics) {
  Measurement m;
  Clock::time_point start = Clock::now();
  std::unique_ptr<PreparedRun> run = prepare(row, input);
  m.prepare_ms = ms_since(start);

  release_free_heap();
  m.peak_exact = reset_peak_resident();
  const std::size_t before = (m.peak_exact ? resident_bytes() : peak_resident_bytes()).value_or(0);
  {
    std::optional<CpuPin> pin;
    if (options.pin) pin.emplace();
    start = Clock::now();
    run->run();
    m.run_ms = ms_since(start);
  }
  const std::size_t after = peak_resident_bytes().value_or(0);
  m.peak_bytes = after > before ? static_cast<double>(after - before) : 0.0;

  if (metrics) {
    start = Clock::now();
    const core::TriMesh out = run->result();
    m.result_ms = ms_since(start);
    m.has_metrics = true;
    m.faces = out.face_count();
    const core::TopologyReport topology = core::check_topology(out);
    m.non_manifold_edges = topology.non_manifold_edges;
    m.non_manifold_vertices = topology.non_manifold_vertices;
    m.duplicate_faces = topology.duplicate_faces;
    m.degenerate_faces = topology.degenerate_faces;
    m.boundary_edges = topology.boundary_edges;
    m.boundary_loops = topology.boundary_loops;

    // Input -> output: the input's samples and vertices against the output's surface.
    const SurfaceDistance to_out(out);
    DistanceSum both = distances(input.samples, to_out);
    double hausdorff = std::max(both.max, distances(input.vertices, to_out).max);
    // Output -> input, with the output's own samples (seeded the same for every row).
    const std::vector<Vec3d> out_samples = sample_surface(out, options.samples, options.seed + 1);
    const DistanceSum back = distances(out_samples, *input.surface);
    hausdorff =
        std::max({hausdorff, back.max, distances(referenced_vertices(out), *input.surface).max});
    both.merge(back);
    const double percent = 100.0 / input.diagonal;
    m.hausdorff = hausdorff * percent;
    m.rms = both.rms() * percent;
    if (!input.mask_samples.empty()) {
      m.mask_rms = distances(input.mask_samples, to_out).rms() * percent;
    }
  }
  std::string bytes(sizeof m, '\0');
  std::memcpy(bytes.data(), &m, sizeof m);
  return bytes + run->note();
}

// ---- rows, as the parent collects them ----------------------------------------------------

struct RowResult {
  Row row;
  std::string error;          // empty when every repetition succeeded
  std::vector<double> times;  // ms, one per repetition
  Measurement first;          // repetition 0, with the metrics
  double peak_bytes = 0.0;    // the largest over the repetitions
  std::string note;

  [[nodiscard]] bool ok() const { return error.empty() && first.has_metrics; }
  [[nodiscard]] double median_ms() const {
    std::vector<double> t = times;
    std::sort(t.begin(), t.end());
    if (t.empty()) return kNaN;
    const std::size_t mid = t.size() / 2;
    return t.size() % 2 == 1 ? t[mid] : 0.5 * (t[mid - 1] + t[mid]);
  }
  [[nodiscard]] double mfaces_per_s(std::size_t input_faces) const {
    return static_cast<double>(input_faces) / (median_ms() * 1e-3) / 1e6;
  }
};

RowResult run_row(const Row& row, const Input& input, const Options& options) {
  RowResult result;
  result.row = row;
  for (int rep = 0; rep < row.repeats; ++rep) {
    const ChildOutcome outcome =
        run_in_child([&] { return measure(row, input, options, rep == 0); });
    if (!outcome.ok) {
      result.error = outcome.error;
      return result;
    }
    Measurement m;
    std::memcpy(&m, outcome.data.data(), sizeof m);
    if (rep == 0) {
      result.first = m;
      result.note = outcome.data.substr(sizeof m);
    }
    result.times.push_back(m.run_ms);
    result.peak_bytes = std::max(result.peak_bytes, m.peak_bytes);
  }
  return result;
}

// ---- printing -----------------------------------------------------------------------------

std::string format(const char* spec, double value) {
  if (std::isnan(value)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, spec, value);
  return text;
}

std::string rate_label(double rate) {
  return format("%g%%", rate * 100.0);
}

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  void print(std::ostream& out, bool markdown) const {
    std::vector<std::size_t> width(header.size(), 0);
    for (std::size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
    for (const auto& row : rows) {
      for (std::size_t c = 0; c < row.size() && c < width.size(); ++c) {
        width[c] = std::max(width[c], row[c].size());
      }
    }
    // First column left-aligned (names), the rest right-aligned (numbers).
    auto cell = [&](const std::string& text, std::size_t c) {
      const std::string pad(width[c] - std::min(width[c], text.size()), ' ');
      return c == 0 ? text + pad : pad + text;
    };
    auto line = [&](const std::vector<std::string>& cells) {
      std::string s = markdown ? "|" : "";
      for (std::size_t c = 0; c < header.size(); ++c) {
        const std::string text = c < cells.size() ? cells[c] : "";
        s += markdown ? " " + cell(text, c) + " |" : (c == 0 ? "" : "  ") + cell(text, c);
      }
      out << s << "\n";
    };
    line(header);
    if (markdown) {
      std::string s = "|";
      for (std::size_t c = 0; c < header.size(); ++c) {
        const std::string dashes(std::max<std::size_t>(width[c], 3) - 1, '-');
        s += " " + (c == 0 ? ":" + dashes : dashes + ":") + " |";
      }
      out << s << "\n";
    } else {
      std::size_t total = 0;
      for (std::size_t c = 0; c < width.size(); ++c) total += width[c] + (c == 0 ? 0 : 2);
      out << std::string(total, '-') << "\n";
    }
    for (const auto& row : rows) line(row);
  }
};

const RowResult* find(const std::vector<RowResult>& results, const char* name, double rate) {
  for (const RowResult& r : results) {
    if (r.row.rate == rate && std::strcmp(r.row.method->name, name) == 0 && r.ok()) return &r;
  }
  return nullptr;
}

void print_results(std::ostream& out, const std::vector<RowResult>& results, const Input& input,
                   const Options& options) {
  const bool md = options.markdown;
  const bool exact_peak = std::all_of(results.begin(), results.end(), [](const RowResult& r) {
    return !r.ok() || r.first.peak_exact;
  });
  const std::string peak_header = exact_peak ? "peak MiB" : "peak MiB*";

  Table table;
  table.header = {"method",    "rate",         "faces",  "ms",         "Mfaces/s",
                  peak_header, "Hausdorff %",  "RMS %",  "mask RMS %", "nm-edges",
                  "dup faces", "new boundary", "conv ms"};
  for (const RowResult& r : results) {
    std::vector<std::string> cells = {r.row.method->name, rate_label(r.row.rate)};
    if (!r.ok()) {
      cells.push_back("FAILED");  // the reason is in the notes
      table.rows.push_back(cells);
      continue;
    }
    const Measurement& m = r.first;
    cells.push_back(std::to_string(m.faces));
    cells.push_back(format(r.median_ms() < 100 ? "%.1f" : "%.0f", r.median_ms()));
    cells.push_back(format("%.2f", r.mfaces_per_s(input.mesh.face_count())));
    cells.push_back(format("%.1f", r.peak_bytes / kMiB));
    cells.push_back(format("%.4f", m.hausdorff));
    cells.push_back(format("%.5f", m.rms));
    cells.push_back(format("%.5f", m.mask_rms));
    cells.push_back(std::to_string(m.non_manifold_edges));
    cells.push_back(std::to_string(m.duplicate_faces));
    // Boundary edges beyond the input's: exact for a closed input (every boundary edge is new);
    // for an open input a lower bound, since simplifying a boundary also shortens it.
    const std::size_t in_boundary = input.topology.boundary_edges;
    cells.push_back(
        std::to_string(m.boundary_edges > in_boundary ? m.boundary_edges - in_boundary : 0));
    cells.push_back(format("%.0f", m.prepare_ms + m.result_ms));
    table.rows.push_back(cells);
  }
  table.print(out, md);

  const std::string bullet = md ? "- " : "  ";
  out << "\n";
  out << bullet << "ms: the simplification call alone, median of the repetitions (booth, "
      << "openmesh, meshopt: " << options.repeat << "; cgal: " << options.cgal_repeat
      << "), single thread" << (options.pin ? ", pinned to one CPU" : "")
      << "; Mfaces/s = input faces / ms.\n";
  out << bullet << peak_header << ": peak resident-set increase during the call, VmHWM after minus "
      << (exact_peak ? "VmRSS before (VmHWM reset through /proc/self/clear_refs)"
                     : "VmHWM before (*clear_refs refused: only the rise above earlier peaks)")
      << ", each repetition in its own forked child; the largest repetition.\n";
  out << bullet << "Hausdorff % / RMS %: symmetric, percent of the input's bounding-box diagonal ("
      << format("%.6g", input.diagonal) << "); " << options.samples
      << " area-weighted random samples per direction (seed " << options.seed
      << "), closest points through CGAL's AABB tree; RMS over both directions' samples, "
      << "Hausdorff also over every vertex of both meshes.\n";
  if (input.mask_samples.empty()) {
    out << bullet << "mask RMS %: not measured (no mask).\n";
  } else {
    out << bullet << "mask RMS %: one-sided, input->output: " << input.mask_samples.size()
        << " samples on the input's faces whose three vertices are all in the mask, to the output "
        << "surface (one-sided because the output's part of the region is not well defined once "
        << "vertices move).\n";
  }
  out << bullet << "nm-edges, dup faces, new boundary: booth::core::check_topology of the output; "
      << "new boundary = boundary edges beyond the input's " << input.topology.boundary_edges
      << ".\n";
  out << bullet << "conv ms: conversion into and out of the library's mesh type, untimed.\n";

  bool any_note = false;
  for (const RowResult& r : results) {
    const bool nonmanifold_vertices = r.ok() && r.first.non_manifold_vertices > 0;
    const bool degenerate = r.ok() && r.first.degenerate_faces > 0;
    if (r.ok() && r.note.empty() && !nonmanifold_vertices && !degenerate) continue;
    if (!any_note) out << "\nNotes per row:\n";
    any_note = true;
    out << bullet << r.row.method->name << " " << rate_label(r.row.rate) << ": "
        << (r.ok() ? r.note : "FAILED: " + r.error);
    if (nonmanifold_vertices)
      out << "; " << r.first.non_manifold_vertices << " non-manifold vertices";
    if (degenerate) out << "; " << r.first.degenerate_faces << " degenerate faces";
    out << "\n";
  }

  // ---- ratios against the targets ----
  struct Ratio {
    std::string what;
    std::string target;
    std::function<double(double)> value;  // NaN when a row is missing
    // (value, rate) -> met or not; nullopt (or no function) where the target does not apply.
    std::function<std::optional<bool>(double, double)> pass;
  };
  auto row = [&](const char* name, double rate) { return find(results, name, rate); };
  const std::size_t in_faces = input.mesh.face_count();
  auto rms_ratio = [&](const char* a, const char* b) {
    return [=, &row](double rate) {
      const RowResult* x = row(a, rate);
      const RowResult* y = row(b, rate);
      return x && y ? x->first.rms / y->first.rms : kNaN;
    };
  };
  auto time_ratio = [&](const char* a, const char* b) {  // a's median time over b's
    return [=, &row](double rate) {
      const RowResult* x = row(a, rate);
      const RowResult* y = row(b, rate);
      return x && y ? x->median_ms() / y->median_ms() : kNaN;
    };
  };
  auto mfaces = [&](const char* a) {
    return [=, &row](double rate) {
      const RowResult* x = row(a, rate);
      return x ? x->mfaces_per_s(in_faces) : kNaN;
    };
  };
  const std::vector<Ratio> ratios = {
      {"booth Mfaces/s", ">= 1.5", mfaces("booth"),
       [](double v, double) { return std::optional<bool>(v >= 1.5); }},
      {"booth speed / CGAL-LT speed (x)", "", time_ratio("cgal-lt", "booth"), {}},
      {"booth time / meshopt time", "", time_ratio("booth", "meshopt"), {}},
      {"booth-greedy Mfaces/s", "", mfaces("booth-greedy"), {}},
      {"booth-greedy time / meshopt time", "", time_ratio("booth-greedy", "meshopt"), {}},
      {"booth RMS / OpenMesh-ModQuadric RMS", "<= 1", rms_ratio("booth", "openmesh"),
       [](double v, double) { return std::optional<bool>(v <= 1.0); }},
      {"booth RMS / CGAL-LT RMS", "<= 1.25", rms_ratio("booth", "cgal-lt"),
       [](double v, double) { return std::optional<bool>(v <= 1.25); }},
      {"booth+place RMS / CGAL-LT RMS", "", rms_ratio("booth+place", "cgal-lt"), {}},
      {"booth+cand RMS / CGAL-LT RMS", "<= 1.25 (placement row)",
       rms_ratio("booth+cand", "cgal-lt"),
       [](double v, double) { return std::optional<bool>(v <= 1.25); }},
      {"booth-greedy RMS / OpenMesh-ModQuadric RMS", "", rms_ratio("booth-greedy", "openmesh"), {}},
      {"booth+cand-greedy RMS / CGAL-LT RMS", "", rms_ratio("booth+cand-greedy", "cgal-lt"), {}},
      {"booth+cand-w0 RMS / CGAL-LT RMS", "", rms_ratio("booth+cand-w0", "cgal-lt"), {}},
      {"mask RMS, booth+mask / booth", "<= 0.25 at 90%, 95%",
       [&](double rate) {
         const RowResult* m = row("booth+mask", rate);
         const RowResult* b = row("booth", rate);
         return m && b ? m->first.mask_rms / b->first.mask_rms : kNaN;
       },
       [](double v, double rate) {
         const bool applies = std::abs(rate - 0.9) < 1e-9 || std::abs(rate - 0.95) < 1e-9;
         return applies ? std::optional<bool>(v <= 0.25) : std::nullopt;
       }},
      {"whole RMS rise, booth+mask vs booth (%)",
       "",
       [&](double rate) {
         const RowResult* m = row("booth+mask", rate);
         const RowResult* b = row("booth", rate);
         return m && b ? 100.0 * (m->first.rms / b->first.rms - 1.0) : kNaN;
       },
       {}},
      {"booth peak MiB", "< 150",
       [&](double rate) {
         const RowResult* b = row("booth", rate);
         return b ? b->peak_bytes / kMiB : kNaN;
       },
       [](double v, double) { return std::optional<bool>(v < 150.0); }},
  };
  Table summary;
  summary.header = {"ratio", "target"};
  for (double rate : options.rates) summary.header.push_back(rate_label(rate));
  for (const Ratio& ratio : ratios) {
    std::vector<std::string> cells = {ratio.what, ratio.target.empty() ? "-" : ratio.target};
    for (double rate : options.rates) {
      const double v = ratio.value(rate);
      std::string text = format(std::abs(v) >= 100 ? "%.0f" : "%.2f", v);
      const std::optional<bool> met =
          !std::isnan(v) && ratio.pass ? ratio.pass(v, rate) : std::nullopt;
      if (met) text += *met ? " ok" : " MISS";
      cells.push_back(text);
    }
    summary.rows.push_back(cells);
  }
  out << "\n"
      << (md ? "**Against the targets** (per rate; '-': a row is missing)\n\n"
             : "Against the targets (per rate; '-': a row is missing):\n");
  summary.print(out, md);

  // ---- the curvature_weight sweep ----
  std::vector<const MethodSpec*> sweep;
  for (const MethodSpec& m : methods()) {
    // The sweep is the paper's halfedge collapse's; booth+cand-w0 (also run only on demand) is
    // a row of the main table.
    if (!m.sweep || m.placement != core::Placement::kHalfedge) continue;
    const bool ran = std::any_of(results.begin(), results.end(),
                                 [&](const RowResult& r) { return r.row.method == &m && r.ok(); });
    if (ran) sweep.push_back(&m);
  }
  if (sweep.empty()) return;
  Table sw;
  sw.header = {"curvature_weight"};
  for (double rate : options.rates) {
    sw.header.push_back("RMS % " + rate_label(rate));
    sw.header.push_back("Hd % " + rate_label(rate));
  }
  sw.header.push_back("RMS / best (geo-mean)");
  std::map<double, double> best;  // per rate, the lowest RMS of the sweep
  for (double rate : options.rates) {
    best[rate] = std::numeric_limits<double>::infinity();
    for (const MethodSpec* m : sweep) {
      if (const RowResult* r = row(m->name, rate)) best[rate] = std::min(best[rate], r->first.rms);
    }
  }
  const MethodSpec* winner = nullptr;
  double winner_score = std::numeric_limits<double>::infinity();
  for (const MethodSpec* m : sweep) {
    std::vector<std::string> cells = {format("%g", m->curvature_weight)};
    double log_sum = 0.0;
    int n = 0;
    for (double rate : options.rates) {
      const RowResult* r = row(m->name, rate);
      cells.push_back(r ? format("%.5f", r->first.rms) : "-");
      cells.push_back(r ? format("%.4f", r->first.hausdorff) : "-");
      if (r) {
        log_sum += std::log(r->first.rms / best[rate]);
        ++n;
      }
    }
    const double score = n > 0 ? std::exp(log_sum / n) : kNaN;
    cells.push_back(format("%.3f", score));
    if (n > 0 && score < winner_score) {
      winner_score = score;
      winner = m;
    }
    sw.rows.push_back(cells);
  }
  out << "\n"
      << (md ? "**curvature_weight sweep** (booth, halfedge placement, no mask)\n\n"
             : "curvature_weight sweep (booth, halfedge placement, no mask):\n");
  sw.print(out, md);
  if (winner) {
    out << "\n"
        << bullet << "lowest RMS over the rates (geometric mean of RMS / the sweep's best): "
        << "curvature_weight = " << format("%g", winner->curvature_weight)
        << " (SimplifyParams' default is " << format("%g", core::SimplifyParams{}.curvature_weight)
        << ").\n";
  }
}

// ---- setup ----------------------------------------------------------------------------------

// The 1-minute load average and the CPU count, for the header: timings mean little on a busy
// machine.
double load_average() {
  std::ifstream file("/proc/loadavg");
  double one_minute = kNaN;
  file >> one_minute;
  return file ? one_minute : kNaN;
}

std::string cpu_model() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown CPU";
}

void load_mask(Input& input, const Options& options) {
  std::error_code ignored;
  if (!options.mask_given && options.mesh_given &&
      !fs::equivalent(options.mesh, Options{}.mesh, ignored)) {
    input.mask_status = "none (another mesh than " + Options{}.mesh.filename().string() +
                        " and no --mask), so the booth+mask rows and the mask RMS column are "
                        "skipped";
    return;
  }
  if (!options.mask_given && !fs::exists(options.mask)) {
    input.mask_status =
        "none: " + options.mask.string() +
        " does not exist, so the booth+mask rows and the mask RMS column are skipped";
    return;
  }
  try {
    const config::MaskFile mask = config::load_mask_file(options.mask);
    input.preserve = core::vertex_preserve_weights(input.mesh, mask);
  } catch (const std::exception& e) {
    if (options.mask_given) throw;
    input.preserve.clear();
    input.mask_status =
        std::string("none: ") + e.what() + " (booth+mask rows and the mask RMS column are skipped)";
    return;
  }
  std::vector<std::uint8_t> face_mask(input.mesh.face_count(), 0);
  std::size_t preserved_vertices = 0;
  for (float a : input.preserve) preserved_vertices += a >= 0.0f ? 1 : 0;
  for (std::size_t f = 0; f < input.mesh.faces.size(); ++f) {
    const core::Face& t = input.mesh.faces[f];
    const bool in = input.preserve[t[0]] >= 0.0f && input.preserve[t[1]] >= 0.0f &&
                    input.preserve[t[2]] >= 0.0f;
    face_mask[f] = in ? 1 : 0;
    input.masked_faces += in ? 1 : 0;
  }
  input.mask_samples = sample_surface(input.mesh, options.samples / 2, options.seed + 2, face_mask);
  std::ostringstream status;
  status << options.mask.string() << ": " << preserved_vertices << " preserved vertices, "
         << input.masked_faces << " faces inside ("
         << format("%.1f", 100.0 * static_cast<double>(input.masked_faces) /
                               static_cast<double>(input.mesh.face_count()))
         << "% of the faces)";
  if (input.mask_samples.empty()) status << "; no face has all three vertices masked";
  input.mask_status = status.str();
}

std::vector<Row> plan(const Options& options, const Input& input) {
  std::set<std::string> only(options.only.begin(), options.only.end());
  std::vector<Row> rows;
  for (double rate : options.rates) {
    const auto target = static_cast<std::size_t>(
        std::llround(static_cast<double>(input.mesh.face_count()) * (1.0 - rate)));
    for (const MethodSpec& m : methods()) {
      if (only.empty() ? (m.sweep && !options.sweep) : only.count(m.name) == 0) continue;
      if (m.mask && input.preserve.empty()) continue;
      const bool cgal = m.kind == Kind::kCgalLt || m.kind == Kind::kCgalGh;
      rows.push_back(Row{&m, rate, target, cgal ? options.cgal_repeat : options.repeat});
    }
  }
  return rows;
}

int run(const Options& options) {
  std::ostream& out = std::cout;
  std::ostream& log = std::cerr;
  Input input;
  const double load_at_start = load_average();
  Clock::time_point start = Clock::now();
  input.mesh = core::read_mesh(options.mesh);
  input.topology = core::check_topology(input.mesh);
  input.diagonal = static_cast<double>(core::bounding_box(input.mesh).diagonal());
  load_mask(input, options);
  log << "mask: " << input.mask_status << "\n";
  input.samples = sample_surface(input.mesh, options.samples, options.seed);
  input.vertices = referenced_vertices(input.mesh);
  input.surface = std::make_unique<SurfaceDistance>(input.mesh);
  log << "input ready in " << format("%.0f", ms_since(start)) << " ms\n";

  const std::vector<Row> rows = plan(options, input);
  std::vector<RowResult> results;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& row = rows[i];
    log << "[" << i + 1 << "/" << rows.size() << "] " << row.method->name << " "
        << rate_label(row.rate) << " -> " << row.target_faces << " faces, x" << row.repeats
        << " ... " << std::flush;
    start = Clock::now();
    results.push_back(run_row(row, input, options));
    const RowResult& r = results.back();
    if (r.ok()) {
      log << format("%.1f", r.median_ms()) << " ms, RMS " << format("%.5f", r.first.rms) << "% ("
          << format("%.1f", ms_since(start) / 1000.0) << " s with the metrics)\n";
    } else {
      log << "FAILED: " << r.error << "\n";
    }
  }

  const std::string bullet = options.markdown ? "- " : "  ";
  out << (options.markdown ? "### " : "") << "bench_simplify: " << options.mesh.filename().string()
      << ", " << input.mesh.face_count() << " faces, " << input.mesh.vertex_count()
      << " vertices\n";
  if (options.markdown) out << "\n";
  out << bullet << "input topology: " << input.topology.summary() << "\n";
  out << bullet << "mask: " << input.mask_status << "\n";
  out << bullet << "machine: " << cpu_model() << ", " << __VERSION__
#ifdef NDEBUG
      << ", NDEBUG"
#else
      << ", assertions ON (not a release build)"
#endif
      << "\n";
  const unsigned cpus = std::thread::hardware_concurrency();
  out << bullet << "load average (1 min): " << format("%.2f", load_at_start) << " at the start, "
      << format("%.2f", load_average()) << " at the end, on " << cpus << " CPUs";
  if (load_at_start >= 0.5) {
    out << " -- the machine was busy before the benchmark started, so the times are inflated";
  }
  out << "\n\n";
  print_results(out, results, input, options);
  const bool all_ok =
      std::all_of(results.begin(), results.end(), [](const RowResult& r) { return r.ok(); });
  return all_ok ? 0 : 1;
}

int main_checked(int argc, char** argv) {
  Options options;
  bool self_test = false;
  CLI::App app{
      "Benchmarks booth::core::simplify against CGAL (Lindstrom-Turk, Garland-Heckbert), "
      "OpenMesh (ModQuadric) and meshoptimizer on one mesh, in one run, and prints one table."};
  app.add_option("mesh", options.mesh, "Input mesh (PLY, OBJ, OFF)")->capture_default_str();
  app.add_option("--mask", options.mask,
                 "Mask file for the booth+mask rows (the default is used with the default mesh "
                 "only, and skipped with a message if missing)")
      ->capture_default_str();
  app.add_option("--rates", options.rates, "Simplification rates, each in [0, 1)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 0.999999))
      ->capture_default_str();
  app.add_option("--repeat", options.repeat,
                 "Repetitions of the fast methods (booth*, openmesh, meshopt); the median is shown")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--cgal-repeat", options.cgal_repeat, "Repetitions of the CGAL methods")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--only", options.only, "Run only these methods: " + method_names())
      ->delimiter(',');
  app.add_flag(
      "--sweep", options.sweep,
      "Add booth rows sweeping curvature_weight over 0, 0.02, 0.1, 0.3, 1 (chooses the default), "
      "and booth+cand-w0 (candidate placement, curvature_weight 0)");
  app.add_option("--samples", options.samples, "Random surface samples per direction")
      ->check(CLI::Range(std::size_t{1000}, std::size_t{100000000}))
      ->capture_default_str();
  app.add_option("--seed", options.seed, "Seed of the surface samples")->capture_default_str();
  app.add_flag("--pin", options.pin,
               "Pin each timed call to one CPU (steadier on an idle machine, worse on a busy one)");
  app.add_flag("--markdown", options.markdown, "Print the tables as Markdown (for the README)");
  app.add_flag("--self-test", self_test, "Check the surface-distance code on known cases, exit");
  CLI11_PARSE(app, argc, argv);
  options.mask_given = app.count("--mask") > 0;
  options.mesh_given = app.count("mesh") > 0;

  if (self_test) return run_self_test(std::cout) == 0 ? 0 : 1;
  for (const std::string& name : options.only) {
    const auto& all = methods();
    if (std::none_of(all.begin(), all.end(), [&](const auto& m) { return name == m.name; })) {
      std::cerr << "bench_simplify: --only " << name << ": unknown method; the methods are "
                << method_names() << "\n";
      return 2;
    }
  }
  return run(options);
}

}  // namespace
}  // namespace booth::bench

int main(int argc, char** argv) {
  try {
    return booth::bench::main_checked(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "bench_simplify: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "bench_simplify: unknown exception\n";
  }
  return 2;
}

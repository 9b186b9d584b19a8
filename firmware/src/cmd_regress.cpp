// SPDX-License-Identifier: Apache-2.0
// booth regress DIR: replays every recording in a folder through `booth replay` (this binary, one
// child process per recording, several at once within the memory budget), compares what each
// produced with stored expectations, and writes a JUnit XML report. `--shard I/N` takes every
// N-th recording, so that an array job of an existing scheduler runs thousands (docs/regress.md).

#include <fcntl.h>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "booth/config/config_error.hpp"
#include "booth/config/errors.hpp"
#include "booth/core/gltf_writer.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/core/topology.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/storage/sha256.hpp"
#include "commands.hpp"
#include "daemon/settings.hpp"
#include "outputs.hpp"

namespace booth::firmware {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr const char* kExpectFormat = "booth-regress-expectations/1";
constexpr double kErrorRelative = 0.02;  // errors: within 2% of the expected ...
constexpr double kErrorAbsolute = 1e-6;  // ... or 1 micrometre
constexpr double kWallFactor = 3.0;      // timing is noisy: up to 3x the expected is a pass
constexpr double kMaxWallFactor = 1000.0;
constexpr std::size_t kMaxJobs = 1024;

struct RegressOptions {
  fs::path dir, expect, junit, config_file;
  std::vector<std::string> overrides;
  std::string shard;
  std::size_t jobs = 0;  // 0: the number of CPUs
  bool update = false;
  double wall_factor = kWallFactor;  // 0: wall times are not compared
};

struct Shard {
  std::size_t index = 1;  // 1-based
  std::size_t count = 1;
};

struct Level {
  std::string name;
  std::size_t faces = 0;
  double rms_m = 0.0, max_m = 0.0;
};

// What one replay produced (and what an expectation holds).
struct Observation {
  std::string build;
  int exit_code = 0;
  std::vector<Level> levels;  // empty: no set
  bool has_set = false;
  bool clean = false;              // LOD0's topology
  std::size_t boundary_edges = 0;  // of LOD0
  double wall_s = 0.0;
  std::string manifest_sha256;  // of the manifest with the run's identity left out
  std::string note;             // why a set could not be read, the replay's last error line
};

struct Outcome {
  std::string name;
  Observation seen;
  std::vector<std::string> mismatches;
  std::vector<std::string> notes;  // not failures: "not compared (other build)"
};

struct Child {
  std::size_t index = 0;
  fs::path work;
  Clock::time_point started;
};

// ---- flags and inputs, all checked before any work ----------------------------------------

[[noreturn]] void refuse_input(const std::string& why) {
  throw booth::InputError(why);
}

std::optional<std::size_t> parse_count(const std::string& s) {
  if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  return static_cast<std::size_t>(std::stoul(s));
}

Shard parse_shard(const std::string& text) {
  if (text.empty()) return {};
  const std::size_t slash = text.find('/');
  const auto i = parse_count(text.substr(0, slash));
  const auto n = slash == std::string::npos ? std::nullopt : parse_count(text.substr(slash + 1));
  if (!i || !n || *n == 0 || *i == 0 || *i > *n) {
    throw CLI::ValidationError("--shard", "must be I/N with 1 <= I <= N, not \"" + text + "\"");
  }
  return {*i, *n};
}

std::vector<fs::path> list_recordings(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) refuse_input("DIR " + dir.string() + ": not a folder");
  std::vector<fs::path> found;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".oni" && e.is_regular_file(ec)) found.push_back(e.path());
  }
  if (ec) refuse_input("DIR " + dir.string() + ": cannot list: " + ec.message());
  if (found.empty()) refuse_input("DIR " + dir.string() + ": no *.oni recordings in it");
  std::sort(found.begin(), found.end(),
            [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  return found;
}

std::vector<fs::path> take_shard(const std::vector<fs::path>& all, const Shard& shard) {
  std::vector<fs::path> mine;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (i % shard.count == shard.index - 1) mine.push_back(all[i]);
  }
  return mine;
}

void check_output_files(const RegressOptions& o) {
  std::vector<OutputFile> outs{{"--junit", o.junit, {".xml"}}};
  if (o.update) outs.push_back({"--expect", o.expect, kJsonExtension});
  check_outputs({}, outs);
}

config::BoothConfig effective_settings(const RegressOptions& o) {
  try {
    return load_settings(o.config_file, o.overrides);
  } catch (const config::ConfigError& e) {
    refuse_input(std::string("bad settings: ") + e.what());
  }
}

// ---- expectations (JSON) -------------------------------------------------------------------

json level_json(const Level& l) {
  return {{"name", l.name}, {"faces", l.faces}, {"rms_m", l.rms_m}, {"max_m", l.max_m}};
}

json observation_json(const Observation& s) {
  json levels = json::array();
  for (const Level& l : s.levels) levels.push_back(level_json(l));
  json j = {{"build", s.build},
            {"exit_code", s.exit_code},
            {"levels", levels},
            {"wall_s", std::round(s.wall_s * 1000.0) / 1000.0},
            {"manifest_sha256", s.manifest_sha256}};
  j["topology"] =
      s.has_set ? json{{"clean", s.clean}, {"boundary_edges", s.boundary_edges}} : json(nullptr);
  return j;
}

Observation observation_from_json(const json& j) {
  Observation s;
  s.build = j.at("build").get<std::string>();
  s.exit_code = j.at("exit_code").get<int>();
  for (const json& l : j.at("levels")) {
    s.levels.push_back({l.at("name").get<std::string>(), l.at("faces").get<std::size_t>(),
                        l.at("rms_m").get<double>(), l.at("max_m").get<double>()});
  }
  s.wall_s = j.at("wall_s").get<double>();
  s.manifest_sha256 = j.at("manifest_sha256").get<std::string>();
  const json& topo = j.at("topology");
  s.has_set = !topo.is_null();
  if (s.has_set) {
    s.clean = topo.at("clean").get<bool>();
    s.boundary_edges = topo.at("boundary_edges").get<std::size_t>();
  }
  return s;
}

// The expectations file, by recording name. Missing: empty with --update, else refused.
std::map<std::string, Observation> read_expectations(const fs::path& path, bool update) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    if (update) return {};
    refuse_input("--expect " + path.string() + ": no such file (make it with --update)");
  }
  std::map<std::string, Observation> out;
  std::string name;
  try {
    const json j = json::parse(storage::read_whole_file(path));
    if (j.at("format") != kExpectFormat)
      refuse_input("--expect " + path.string() + ": format is not " + kExpectFormat);
    for (const auto& [key, value] : j.at("recordings").items()) {
      name = key;
      out[key] = observation_from_json(value);
    }
  } catch (const json::exception& e) {
    refuse_input("--expect " + path.string() + (name.empty() ? "" : ": \"" + name + "\"") + ": " +
                 e.what());
  } catch (const storage::FileError& e) {
    refuse_input(std::string("--expect ") + e.what());
  }
  return out;
}

void write_expectations(const fs::path& path, const std::map<std::string, Observation>& all) {
  json recordings = json::object();
  for (const auto& [name, s] : all) recordings[name] = observation_json(s);
  const json j = {{"format", kExpectFormat}, {"recordings", recordings}};
  storage::write_file_atomically(path, j.dump(2) + "\n");
}

// ---- child processes -----------------------------------------------------------------------

// The program each recording is replayed by: this one, or the one BOOTH_SELF names when a
// wrapper runs the booth (the cross build's tests run it under qemu-user through a host script,
// tests/CMakeLists.txt, which sets BOOTH_SELF to itself: the host cannot exec the guest's binary).
fs::path self_exe() {
  if (const char* wrapper = std::getenv("BOOTH_SELF"); wrapper != nullptr && *wrapper != '\0') {
    return wrapper;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("/proc/self/exe") : exe;
}

// Starts `argv` with stdout and stderr into the two files; the child dies with this process
// (PR_SET_PDEATHSIG), so a cancelled array task leaves no replay running.
pid_t spawn(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  // The child: only async-signal-safe calls until exec.
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != parent) ::_exit(127);
  const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (o < 0 || e < 0 || ::dup2(o, 1) < 0 || ::dup2(e, 2) < 0) ::_exit(127);
  ::execv(args[0], args.data());
  ::_exit(127);
}

int exit_code_of(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 255;
}

std::pair<pid_t, int> wait_any() {
  int status = 0;
  pid_t pid = -1;
  do {
    pid = ::waitpid(-1, &status, 0);
  } while (pid < 0 && errno == EINTR);
  return {pid, exit_code_of(status)};
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

// `booth --version` as this binary prints it, plus the SHA-256 of the binary itself: the build
// identity (the project has no other; two builds of one source that differ get different ones).
std::string build_identity(const fs::path& work) {
  const fs::path exe = self_exe();
  const pid_t pid = spawn({exe.string(), "--version"}, work / "version.out", work / "version.err");
  (void)wait_any();
  std::string version = pid > 0 ? trimmed(storage::read_whole_file(work / "version.out")) : "";
  if (version.empty()) version = "booth (unknown version)";
  return version + ", binary sha256 " + storage::sha256_file(exe);
}

// ---- how many at once ----------------------------------------------------------------------

std::optional<std::size_t> mem_available_mb() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::size_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit) {
    if (key == "MemAvailable:") return kb / 1024;
  }
  return std::nullopt;
}

std::size_t parallel_children(const RegressOptions& o, const config::BoothConfig& cfg,
                              std::size_t recordings) {
  const std::size_t cpus = std::max(1U, std::thread::hardware_concurrency());
  const std::size_t asked = o.jobs != 0 ? o.jobs : cpus;
  std::string why = o.jobs != 0 ? fmt::format("--jobs {}", o.jobs) : fmt::format("{} CPUs", cpus);
  std::size_t n = asked;
  const auto avail = mem_available_mb();
  const auto budget = static_cast<std::size_t>(std::max(1, cfg.memory.budget_mb));
  if (avail) {
    const std::size_t fit = *avail / budget;
    why +=
        fmt::format("; memory: {} MiB available / memory.budget_mb {} = {}", *avail, budget, fit);
    if (fit == 0) why += " (less than one budget free: one at a time)";
    n = std::min(n, std::max<std::size_t>(fit, 1));
  } else {
    why += "; MemAvailable unknown: no memory limit";
  }
  if (recordings < n) why += fmt::format("; {} recording(s)", recordings);
  n = std::max<std::size_t>(1, std::min(n, recordings));
  fmt::print("booth regress: {} replay(s) at once ({})\n", n, why);
  return n;
}

// ---- observing one replay ------------------------------------------------------------------

// The run's identity (its set id, its time, and the contact sheet that prints the id) left out
// of the manifest's hash: the rest is the same bytes for the same build and recording.
std::string stable_manifest_sha256(const fs::path& set_dir) {
  json m = json::parse(storage::read_whole_file(set_dir / "manifest.json"));
  m["set_id"] = "";
  m["created_utc"] = "";
  for (json& f : m.at("files")) {
    if (f.value("path", "") == "sheet.png") f["sha256"] = f["bytes"] = "";
  }
  return storage::sha256_hex(m.dump());
}

std::optional<fs::path> find_set(const fs::path& stick) {
  std::error_code ec;
  std::vector<fs::path> sets;
  for (const fs::directory_entry& e : fs::directory_iterator(stick / "booth-avatars", ec)) {
    if (e.is_directory(ec)) sets.push_back(e.path());
  }
  if (sets.empty()) return std::nullopt;
  std::sort(sets.begin(), sets.end());
  return sets.front();
}

void read_set(const fs::path& set_dir, Observation& s) {
  const std::vector<core::ManifestLevel> levels = core::read_manifest_levels(set_dir);
  if (levels.empty()) throw core::LodLibraryError(set_dir.string() + ": no levels");
  for (const core::ManifestLevel& l : levels)
    s.levels.push_back({l.name, l.faces, l.rms_m, l.max_m});
  const std::string glb = levels.front().glb;
  const core::TopologyReport t =
      core::check_topology(core::decode_glb(storage::read_whole_file(set_dir / glb)));
  s.clean = t.clean();
  s.boundary_edges = t.boundary_edges;
  s.manifest_sha256 = stable_manifest_sha256(set_dir);
  s.has_set = true;
}

// The first line of `file` that contains `marker` ("" for the last non-empty line), or "".
std::string line_with(const fs::path& file, const std::string& marker) {
  std::ifstream in(file);
  std::string line, found;
  while (std::getline(in, line)) {
    line = trimmed(line);
    if (line.empty()) continue;
    if (marker.empty()) {
      found = line;
    } else if (line.find(marker) != std::string::npos) {
      found = line;
      break;
    }
  }
  return found.size() > 300 ? found.substr(0, 300) + "..." : found;
}

// Why a replay did not exit 0: its summary's "ended in Error" line, else its first error logged,
// else the last line it logged.
std::string replay_note(const fs::path& work) {
  std::string why = line_with(work / "replay.out", "booth: ended in");
  if (why.empty()) why = line_with(work / "replay.err", "[error]");
  if (why.empty()) why = line_with(work / "replay.err", "");
  return "replay: " + why;
}

Observation observe(const Child& c, int exit_code, const std::string& build) {
  Observation s;
  s.build = build;
  s.exit_code = exit_code;
  s.wall_s = std::chrono::duration<double>(Clock::now() - c.started).count();
  if (exit_code != 0) s.note = replay_note(c.work);
  const auto set = find_set(c.work / "stick");
  if (!set) return s;
  try {
    read_set(*set, s);
  } catch (const std::exception& e) {  // LodLibraryError, FileError, MeshIoError, json
    s.levels.clear();
    s.has_set = false;
    s.manifest_sha256.clear();
    s.note = std::string("cannot read the set: ") + e.what();
  }
  return s;
}

std::vector<std::string> replay_argv(const RegressOptions& o, const fs::path& rec,
                                     const fs::path& work) {
  std::vector<std::string> a{
      self_exe().string(),       "replay",  fs::absolute(rec).string(), "--media",
      (work / "stick").string(), "--spool", (work / "spool").string()};
  if (!o.config_file.empty()) a.insert(a.end(), {"--config", o.config_file.string()});
  for (const std::string& kv : o.overrides) a.insert(a.end(), {"--set", kv});
  return a;
}

void start_replay(const RegressOptions& o, const fs::path& rec, std::size_t index,
                  const fs::path& tmp, std::map<pid_t, Child>& running) {
  Child c{index, tmp / std::to_string(index), Clock::now()};
  fs::create_directories(c.work / "stick");
  const pid_t pid =
      spawn(replay_argv(o, rec, c.work), c.work / "replay.out", c.work / "replay.err");
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  running[pid] = c;
}

// Runs the replays, at most `parallel` at once; the observations in the recordings' order.
std::vector<Observation> run_replays(const RegressOptions& o, const std::vector<fs::path>& recs,
                                     std::size_t parallel, const fs::path& tmp,
                                     const std::string& build) {
  std::vector<Observation> seen(recs.size());
  std::map<pid_t, Child> running;
  std::size_t next = 0;
  while (next < recs.size() || !running.empty()) {
    while (running.size() < parallel && next < recs.size()) {
      start_replay(o, recs[next], next, tmp, running);
      ++next;
    }
    const auto [pid, code] = wait_any();
    if (pid < 0) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Child c = it->second;
    running.erase(it);
    seen[c.index] = observe(c, code, build);
    spdlog::info("booth regress: {}: exit {} in {:.1f} s", recs[c.index].filename().string(), code,
                 seen[c.index].wall_s);
    std::error_code ec;
    fs::remove_all(c.work, ec);
  }
  return seen;
}

// ---- comparing -----------------------------------------------------------------------------

bool within_tolerance(double got, double want) {
  return std::abs(got - want) <= std::max(kErrorAbsolute, kErrorRelative * std::abs(want));
}

void compare_levels(const Observation& got, const Observation& want, Outcome& r) {
  if (got.levels.size() != want.levels.size()) {
    r.mismatches.push_back(
        fmt::format("levels: {}, expected {}", got.levels.size(), want.levels.size()));
    return;
  }
  for (std::size_t i = 0; i < got.levels.size(); ++i) {
    const Level& g = got.levels[i];
    const Level& w = want.levels[i];
    if (g.faces != w.faces)
      r.mismatches.push_back(fmt::format("{} faces: {}, expected {}", w.name, g.faces, w.faces));
    if (!within_tolerance(g.rms_m, w.rms_m))
      r.mismatches.push_back(
          fmt::format("{} rms_m: {:.9g}, expected {:.9g}", w.name, g.rms_m, w.rms_m));
    if (!within_tolerance(g.max_m, w.max_m))
      r.mismatches.push_back(
          fmt::format("{} max_m: {:.9g}, expected {:.9g}", w.name, g.max_m, w.max_m));
  }
}

std::string topology_text(const Observation& s) {
  if (!s.has_set) return "no set";
  return fmt::format("{}, {} boundary edges", s.clean ? "clean" : "not clean", s.boundary_edges);
}

void compare_topology(const Observation& got, const Observation& want, Outcome& r) {
  if (got.has_set != want.has_set || got.clean != want.clean ||
      got.boundary_edges != want.boundary_edges) {
    r.mismatches.push_back("LOD0 topology: " + topology_text(got) + ", expected " +
                           topology_text(want));
  }
}

void compare_manifest(const Observation& got, const Observation& want, Outcome& r) {
  if (want.build != got.build) {
    r.notes.push_back("manifest SHA-256 not compared (other build)");
  } else if (got.manifest_sha256 != want.manifest_sha256) {
    r.mismatches.push_back("manifest SHA-256 " + got.manifest_sha256 + ", expected " +
                           want.manifest_sha256 + " (same build)");
  }
}

Outcome compare(const std::string& name, const Observation& got,
                const std::map<std::string, Observation>& expect, double wall_factor) {
  Outcome r{name, got, {}, {}};
  const auto it = expect.find(name);
  if (it == expect.end()) {
    r.mismatches.push_back("no expectation for " + name + " (record one with --update)");
    return r;
  }
  const Observation& want = it->second;
  if (got.exit_code != want.exit_code)
    r.mismatches.push_back(fmt::format("exit code {}, expected {}", got.exit_code, want.exit_code));
  compare_levels(got, want, r);
  compare_topology(got, want, r);
  if (wall_factor > 0.0 && got.wall_s > wall_factor * want.wall_s)
    r.mismatches.push_back(fmt::format("wall time {:.1f} s, over {:g}x the expected {:.1f} s",
                                       got.wall_s, wall_factor, want.wall_s));
  compare_manifest(got, want, r);
  if (!r.mismatches.empty() && !got.note.empty()) r.notes.push_back(got.note);
  return r;
}

// --wall-factor: 0 (off) or at least 1 (a factor under 1 would fail a replay as fast as before).
std::string wall_factor_check(const std::string& text) {
  double f = 0.0;
  try {
    f = std::stod(text);
  } catch (const std::exception&) {
    return "--wall-factor " + text + ": not a number";
  }
  return f == 0.0 || f >= 1.0 ? std::string() : "must be 0 (wall times not compared) or at least 1";
}

// ---- reports -------------------------------------------------------------------------------

std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      case '\n':
        out += "&#10;";
        break;
      default:
        // XML 1.0 allows no other control characters, not even as references.
        out += static_cast<unsigned char>(ch) < 0x20 && ch != '\t' ? '?' : ch;
    }
  }
  return out;
}

std::string joined(const std::vector<std::string>& parts, const char* sep) {
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : sep) + p;
  return out;
}

std::string junit_xml(const std::vector<Outcome>& results, double total_s, const std::string& shard,
                      const std::string& build) {
  std::size_t failures = 0;
  for (const Outcome& r : results) failures += r.mismatches.empty() ? 0 : 1;
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x += fmt::format(
      "<testsuite name=\"booth.regress\" tests=\"{}\" failures=\"{}\" errors=\"0\" "
      "time=\"{:.3f}\">\n",
      results.size(), failures, total_s);
  x += "  <properties>\n    <property name=\"shard\" value=\"" + xml_escape(shard) + "\"/>\n";
  x += "    <property name=\"build\" value=\"" + xml_escape(build) + "\"/>\n  </properties>\n";
  for (const Outcome& r : results) {
    x += fmt::format("  <testcase classname=\"booth.regress\" name=\"{}\" time=\"{:.3f}\"",
                     xml_escape(r.name), r.seen.wall_s);
    if (r.mismatches.empty()) {
      x += "/>\n";
      continue;
    }
    const std::string all = joined(r.mismatches, "; ");
    x += ">\n    <failure message=\"" + xml_escape(all) + "\">" +
         xml_escape(joined(r.mismatches, "\n") +
                    (r.notes.empty() ? "" : "\n" + joined(r.notes, "\n"))) +
         "</failure>\n  </testcase>\n";
  }
  return x + "</testsuite>\n";
}

std::string faces_text(const Observation& s) {
  std::vector<std::string> f;
  for (const Level& l : s.levels) f.push_back(std::to_string(l.faces));
  return f.empty() ? "-" : joined(f, "/");
}

void print_table(const std::vector<Outcome>& results, bool update) {
  std::size_t width = 9;
  for (const Outcome& r : results) width = std::max(width, r.name.size());
  fmt::print("{:<{}}  {:<7} {:>4} {:>9}  {:<20} {}\n", "recording", width, "result", "exit",
             "wall s", "faces", "notes");
  for (const Outcome& r : results) {
    const char* result = update ? "updated" : r.mismatches.empty() ? "pass" : "FAIL";
    std::vector<std::string> notes = r.mismatches;
    notes.insert(notes.end(), r.notes.begin(), r.notes.end());
    fmt::print("{:<{}}  {:<7} {:>4} {:>9.1f}  {:<20} {}\n", r.name, width, result, r.seen.exit_code,
               r.seen.wall_s, faces_text(r.seen), joined(notes, "; "));
  }
}

// ---- the command ---------------------------------------------------------------------------

fs::path make_work_folder() {
  const char* t = std::getenv("TMPDIR");
  std::string pattern =
      (fs::path(t != nullptr && *t != '\0' ? t : "/tmp") / "booth-regress-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr)
    refuse_input("cannot make a work folder " + pattern + ": " + std::strerror(errno));
  return pattern;
}

std::map<std::string, Observation> updated(std::map<std::string, Observation> expect,
                                           const std::vector<fs::path>& all,
                                           const std::vector<Outcome>& results) {
  std::map<std::string, Observation> kept;
  for (const fs::path& rec : all) {  // entries of recordings no longer in DIR are dropped
    const auto it = expect.find(rec.filename().string());
    if (it != expect.end()) kept.insert(*it);
  }
  for (const Outcome& r : results) kept[r.name] = r.seen;
  return kept;
}

int run_regress(RegressOptions o) {
  const Shard shard = parse_shard(o.shard);
  if (o.expect.empty()) o.expect = o.dir / "expectations.json";
  const std::vector<fs::path> all = list_recordings(o.dir);
  const std::vector<fs::path> mine = take_shard(all, shard);
  check_output_files(o);
  const config::BoothConfig cfg = effective_settings(o);
  const auto expect = read_expectations(o.expect, o.update);
  const std::string shard_text = fmt::format("{}/{}", shard.index, shard.count);
  fmt::print("booth regress: {} recording(s) in {}, shard {}: {} to replay\n", all.size(),
             o.dir.string(), shard_text, mine.size());
  const fs::path tmp = make_work_folder();
  const auto t0 = Clock::now();
  const std::string build = build_identity(tmp);
  std::vector<Observation> seen;
  if (!mine.empty())
    seen = run_replays(o, mine, parallel_children(o, cfg, mine.size()), tmp, build);
  std::error_code ec;
  fs::remove_all(tmp, ec);
  std::vector<Outcome> results;
  for (std::size_t i = 0; i < mine.size(); ++i) {
    const std::string name = mine[i].filename().string();
    results.push_back(o.update ? Outcome{name, seen[i], {}, {}}
                               : compare(name, seen[i], expect, o.wall_factor));
  }
  const double total_s = std::chrono::duration<double>(Clock::now() - t0).count();
  print_table(results, o.update);
  if (o.update) {
    write_expectations(o.expect, updated(expect, all, results));
    fmt::print("booth regress: wrote the expectations of {} recording(s) to {}\n", results.size(),
               o.expect.string());
  }
  if (!o.junit.empty())
    storage::write_file_atomically(o.junit, junit_xml(results, total_s, shard_text, build));
  std::size_t failed = 0;
  for (const Outcome& r : results) failed += r.mismatches.empty() ? 0 : 1;
  fmt::print("{} passed, {} failed\n", results.size() - failed, failed);
  return failed == 0 ? kExitOk : kExitTarget;
}

}  // namespace

void add_regress_command(CLI::App& app) {
  auto o = std::make_shared<RegressOptions>();
  CLI::App* cmd = app.add_subcommand(
      "regress",
      "Replay every recording (*.oni) in DIR through `booth replay`, several at once within the "
      "memory budget, and compare each one's exit code, face counts, errors, LOD0 topology, wall "
      "time and manifest with stored expectations. Prints a table and \"N passed, N failed\"; "
      "exit 5 when any failed (docs/regress.md).");
  cmd->add_option("DIR", o->dir, "the folder of recordings")->required()->type_name("DIR");
  cmd->add_option("--expect", o->expect, "the expectations (default DIR/expectations.json)")
      ->type_name("FILE.json");
  cmd->add_flag("--update", o->update, "write or refresh the expectations from this run; passes");
  cmd->add_option("--wall-factor", o->wall_factor,
                  "a replay slower than this many times its expected wall time fails (0: wall "
                  "times are not compared; default 3)")
      ->check(CLI::Range(0.0, kMaxWallFactor))
      ->check(wall_factor_check);
  cmd->add_option("--jobs", o->jobs,
                  "replays at once, at most (default: the number of CPUs; fewer when the memory "
                  "available holds fewer memory.budget_mb)")
      ->check(kUnsigned)
      ->check(CLI::Range(std::size_t{1}, kMaxJobs))
      ->type_name("N");
  cmd->add_option("--shard", o->shard,
                  "only the recordings whose index (sorted by name, from 0) modulo N is I-1")
      ->type_name("I/N");
  cmd->add_option("--junit", o->junit, "write a JUnit XML report here")->type_name("FILE.xml");
  cmd->add_option("--set", o->overrides, "a setting for every replay, KEY=VALUE (repeatable)")
      ->type_name("KEY=VALUE");
  cmd->add_option("--config", o->config_file, "a settings file for every replay")
      ->type_name("FILE");
  cmd->callback([o] {
    const int rc = run_regress(*o);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
}

}  // namespace booth::firmware

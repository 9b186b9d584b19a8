// SPDX-License-Identifier: Apache-2.0
#include "booth/core/lod_library.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <nlohmann/json.hpp>
#include <system_error>
#include <utility>

#include "booth/config/lod_ladder.hpp"
#include "booth/core/animation.hpp"
#include "booth/core/gltf_writer.hpp"
#include "booth/core/jpeg.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/storage/safe_dir.hpp"
#include "booth/storage/sha256.hpp"

namespace booth::core {
namespace {

// A level as its glTF holds it: with its texture (`jpeg`, its image) when it has one, else with
// its colours (COLOR_0) when the set has colour.
GltfLevel gltf_level(const LodLevel& l, const GltfRig* rig, const std::vector<std::uint8_t>& jpeg) {
  GltfLevel level{l.name, &l.mesh, rig != nullptr ? &l.skin : nullptr,
                  l.colours.empty() ? nullptr : &l.colours};
  if (!l.texture.empty()) {
    level.atlas = &l.atlas;
    level.base_colour_jpeg = &jpeg;
  }
  return level;
}

// The manifest's record of a level's texture, null without one.
nlohmann::json texture_json(const LodLevel& l, const std::vector<std::uint8_t>& jpeg) {
  if (l.texture.empty()) return nullptr;
  return {{"size", l.texture.width},
          {"format", "image/jpeg"},
          {"bytes", jpeg.size()},
          {"charts", l.atlas.charts},
          {"texels_per_m", l.atlas.texels_per_m},
          {"fill", l.atlas.fill}};
}

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kSetFormat = "booth-lod-set/1";
constexpr const char* kLibraryFormat = "booth-lod-library/1";
constexpr const char* kCoverageFormula =
    "min(1, avatar_height_m / (2 d tan(vertical_fov_deg / 2)))";
// A manifest or an index is a few kilobytes; anything this large is not one.
constexpr std::size_t kMaxJsonBytes = 64u << 20;
// The parse is bounded too, not just the file (a stick's index.json may be hostile): the booth's
// files nest 4 deep, and an index of kMaxLibrarySets sets has about 16 values a set. The DOM of
// kMaxJsonValues values is a few tens of MiB, inside boothd's budget.
constexpr int kMaxJsonDepth = 32;
constexpr std::size_t kMaxJsonValues = kMaxLibrarySets * 32;

[[noreturn]] void fail(const fs::path& path, std::string_view operation, const std::string& why) {
  throw LodLibraryError(path.string() + ": " + std::string(operation) + ": " + why);
}

std::string dump(const json& j) {
  // Invalid UTF-8 in a name (a file name from a stick) is replaced, not a throw.
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

SetFile write_file(const fs::path& dir, const std::string& name, std::string_view bytes) {
  storage::write_file_atomically(dir / name, bytes);
  return SetFile{name, bytes.size(), storage::sha256_hex(bytes)};
}

json file_json(const SetFile& f) {
  return {{"path", f.path}, {"bytes", f.bytes}, {"sha256", f.sha256}};
}

json error_json(const LodError& e) {
  return {{"rms_m", e.rms_m},
          {"max_m", e.max_m},
          {"rms_percent_of_diagonal", e.rms_percent},
          {"max_percent_of_diagonal", e.max_percent},
          {"samples", e.samples}};
}

json null_or(const std::string& s) {
  return s.empty() ? json(nullptr) : json(s);
}

// The parser's message quotes the bytes it stopped at: garbage is shown as \xNN, not sent raw to a
// terminal or a log.
std::string printable(std::string_view s) {
  std::string out;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      static constexpr char kHex[] = "0123456789ABCDEF";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0x0f];
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Reading JSON that may be anything: every access checked, every failure a message with a path.

// The parser's callback: refuses a document nested deeper than kMaxJsonDepth or holding more than
// kMaxJsonValues values, before it is built (the DOM of 63 MB of brackets took 2.5 GB).
class JsonBounds {
 public:
  JsonBounds(const fs::path& path, std::string_view operation) : path_(path), op_(operation) {}
  bool operator()(int depth, json::parse_event_t event, json& /*parsed*/) {
    if (depth > kMaxJsonDepth) {
      fail(
          path_, op_,
          "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels: not a booth JSON file");
    }
    if (event == json::parse_event_t::value || event == json::parse_event_t::object_end ||
        event == json::parse_event_t::array_end) {
      if (++values_ > kMaxJsonValues) {
        fail(
            path_, op_,
            "holds more than " + std::to_string(kMaxJsonValues) + " values: not a booth JSON file");
      }
    }
    return true;
  }

 private:
  const fs::path& path_;
  std::string_view op_;
  std::size_t values_ = 0;
};

json parse_json_text(const fs::path& path, std::string_view operation, const std::string& text) {
  if (text.empty()) fail(path, operation, "the file is empty");
  try {
    // nlohmann's parser keeps its own stack, so deep nesting is a parse error, not a crash. A
    // number too large for any type is out_of_range (406), not parse_error: hence the base class.
    return json::parse(text, JsonBounds(path, operation));
  } catch (const json::exception& e) {
    std::string what = e.what();
    if (const auto at = what.find("] "); at != std::string::npos) what = what.substr(at + 2);
    fail(path, operation, "not JSON (" + printable(what) + ")");
  }
}

// A booth JSON file's text, refused unread when it is over kMaxJsonBytes (a hostile stick's).
std::string read_json_text(const fs::path& path, std::string_view operation) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (!ec && size > kMaxJsonBytes) {
    fail(path, operation, "is " + std::to_string(size) + " bytes, not a booth JSON file");
  }
  try {
    return storage::read_whole_file(path);
  } catch (const storage::FileError& e) {
    fail(path, operation, e.what());
  }
}

json parse_json(const fs::path& path, std::string_view operation) {
  return parse_json_text(path, operation, read_json_text(path, operation));
}

class Reader {
 public:
  Reader(fs::path path, std::string operation)
      : path_(std::move(path)), op_(std::move(operation)) {}

  [[noreturn]] void bad(const std::string& where, const std::string& why) const {
    fail(path_, op_, where + ": " + why);
  }
  // `where` is the JSON path of `obj` ("" for the document, "sets[2]"); keys are joined to it.
  static std::string join(const std::string& where, const std::string& key) {
    return where.empty() ? key : where + "." + key;
  }
  const json& field(const json& obj, const std::string& key, const std::string& where) const {
    if (!obj.is_object()) bad(where.empty() ? "the document" : where, "must be an object");
    const auto it = obj.find(key);
    if (it == obj.end()) bad(join(where, key), "missing");
    return *it;
  }
  std::string string(const json& obj, const std::string& key, const std::string& where,
                     bool nullable = false) const {
    const json& v = field(obj, key, where);
    if (nullable && v.is_null()) return {};
    if (!v.is_string()) {
      bad(join(where, key), nullable ? "must be a string or null" : "must be a string");
    }
    return v.get<std::string>();
  }
  std::uint64_t count(const json& obj, const std::string& key, const std::string& where) const {
    const json& v = field(obj, key, where);
    if (!v.is_number_unsigned()) bad(join(where, key), "must be a non-negative integer");
    return v.get<std::uint64_t>();
  }
  double number(const json& obj, const std::string& key, const std::string& where) const {
    const json& v = field(obj, key, where);
    if (!v.is_number()) bad(join(where, key), "must be a number");
    return v.get<double>();
  }
  const json& array(const json& obj, const std::string& key, const std::string& where) const {
    const json& v = field(obj, key, where);
    if (!v.is_array()) bad(join(where, key), "must be an array");
    return v;
  }
  void format(const json& root, const char* expected) const {
    const std::string f = string(root, "format", "");
    if (f != expected) bad("format", "is \"" + f + "\", expected \"" + expected + "\"");
  }

 private:
  fs::path path_;
  std::string op_;
};

// The names a manifest may list: plain names (no folder, no "..", no control characters) other
// than the manifest's own.
std::string first_component(const std::string& relative) {
  return relative.substr(0, relative.find('/'));
}

bool plain_file_name(const std::string& name) {
  return storage::safe_name(name) && name != "manifest.json";
}

// An exclusive flock(2) on "<library>/.lock" for the life of the object.
class LibraryLock {
 public:
  explicit LibraryLock(const storage::SafeDir& library) : fd_(library.lock(".lock")) {}
  LibraryLock(const LibraryLock&) = delete;
  LibraryLock& operator=(const LibraryLock&) = delete;
  ~LibraryLock() { ::close(fd_); }  // closing releases the lock

 private:
  int fd_ = -1;
};

void write_index(const storage::SafeDir& library, const LibraryIndex& index) {
  json sets = json::array();
  for (const LibraryEntry& e : index.sets) {
    sets.push_back({{"set_id", e.set_id},
                    {"path", e.path},
                    {"created_utc", e.created_utc},
                    {"template", null_or(e.template_name)},
                    {"mask_preset", null_or(e.mask_preset)},
                    {"faces", e.faces},
                    {"manifest_sha256", e.manifest_sha256}});
  }
  const json root = {
      {"format", kLibraryFormat}, {"updated_utc", index.updated_utc}, {"sets", sets}};
  library.write_file_atomically("index.json", dump(root));
}

}  // namespace

std::string utc_timestamp(std::int64_t unix_seconds) {
  const auto t = static_cast<std::time_t>(unix_seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

bool valid_set_id(const std::string& id) {
  if (id.empty() || id.size() > 64 || id[0] == '.' || id[0] == '-') return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

std::vector<double> chain_screen_coverage(const LodSet& set) {
  std::vector<double> out;
  for (std::size_t i = 1; i < set.levels.size(); ++i) out.push_back(set.levels[i].screen_coverage);
  out.push_back(0.0);
  return out;
}

// The manifest's "rig": null for a static set, else the rig, its joints and the clips.
json rig_json(const LodSetInfo& info, const std::vector<AnimationClip>& clips) {
  if (info.skeleton == nullptr) return nullptr;
  json animations = json::array();
  for (const AnimationClip& c : clips) {
    animations.push_back(
        {{"name", c.name}, {"duration_s", c.duration_s}, {"loop", true}, {"stride_m", c.stride_m}});
  }
  json joints = json::array();
  for (const Joint& j : info.skeleton->joints) joints.push_back(j.name);
  return {{"name", info.rig_name},
          {"joints", joints},
          {"influences", kSkinInfluences},
          {"bind_pose", "the body template's"},
          {"animations", animations}};
}

LodManifest write_lod_set(const fs::path& set_dir, const LodSet& set, const LodSetInfo& info,
                          const LodFormats& formats) {
  if (!valid_set_id(info.set_id)) {
    fail(set_dir, "write LOD set",
         "set id \"" + info.set_id +
             "\" is not 1-64 letters, digits, '.', '_' or '-' (not starting with '.' or '-')");
  }
  if (set.levels.empty()) fail(set_dir, "write LOD set", "the set has no levels");
  std::error_code ec;
  fs::create_directories(set_dir, ec);
  if (ec) fail(set_dir, "write LOD set", "cannot create the folder: " + ec.message());

  LodManifest manifest;
  manifest.set_id = info.set_id;
  manifest.created_utc = info.created_utc;
  manifest.template_name = info.template_name;
  manifest.mask_preset = info.mask_preset;

  std::vector<AnimationClip> clips;
  GltfRig rig_storage;
  const GltfRig* rig = nullptr;
  if (info.skeleton != nullptr) {
    clips = {walk_cycle(*info.skeleton), idle_loop(*info.skeleton)};
    rig_storage = {info.skeleton, clips};
    rig = &rig_storage;
  }

  std::vector<std::vector<std::uint8_t>> jpegs;
  std::vector<GltfLevel> chain;
  for (const LodLevel& l : set.levels) {
    jpegs.push_back(l.texture.empty()
                        ? std::vector<std::uint8_t>{}
                        : encode_jpeg(l.texture.rgb, l.texture.width, l.texture.height));
  }
  for (std::size_t i = 0; i < set.levels.size(); ++i)
    chain.push_back(gltf_level(set.levels[i], rig, jpegs[i]));

  json levels = json::array();
  for (std::size_t i = 0; i < set.levels.size(); ++i) {
    const LodLevel& l = set.levels[i];
    const std::string stem = "lod" + std::to_string(i);
    json files = json::object();
    const GltfLevel& level = chain[i];
    const SetFile glb = write_file(set_dir, stem + ".glb", encode_glb(level, rig));
    manifest.files.push_back(glb);
    files["glb"] = file_json(glb);
    for (const auto& [wanted, ext] :
         {std::pair{formats.obj, ".obj"}, std::pair{formats.ply, ".ply"}}) {
      if (!wanted) continue;
      const std::string name = stem + ext;
      if (std::string_view(ext) == ".ply" && !l.colours.empty()) {
        write_coloured_mesh(set_dir / name, l.mesh, l.colours);
      } else {
        write_mesh(set_dir / name, l.mesh);
      }
      const fs::path p = set_dir / name;
      const SetFile f{name, fs::file_size(p), storage::sha256_file(p)};
      manifest.files.push_back(f);
      files[std::string(ext + 1)] = file_json(f);
    }
    const double until = i + 1 < set.levels.size() ? set.levels[i + 1].screen_coverage : 0.0;
    levels.push_back({
        {"level", i},
        {"name", l.name},
        {"target_faces", l.target_faces ? json(*l.target_faces) : json("full")},
        {"faces", l.mesh.faces.size()},
        {"vertices", l.mesh.positions.size()},
        {"simplified", l.simplified},
        {"stopped_early", l.simplify.stopped_early},
        {"a", l.a ? json(*l.a) : json(nullptr)},
        {"preserved_vertices", l.preserved_vertices},
        {"error", error_json(l.error)},
        {"switch_distance_m", l.switch_distance_m},
        {"screen_coverage", l.screen_coverage},
        {"screen_coverage_until", until},
        {"switch_ssim", l.switch_similarity ? json(*l.switch_similarity) : json(nullptr)},
        {"texture", texture_json(l, jpegs[i])},
        {"files", files},
    });
    manifest.faces.push_back(l.mesh.faces.size());
  }

  const std::vector<double> coverage = chain_screen_coverage(set);
  const SetFile chain_file =
      write_file(set_dir, "lods.glb", encode_glb_lod_chain(chain, coverage, rig));
  manifest.files.push_back(chain_file);

  json files = json::array();
  for (const SetFile& f : manifest.files) files.push_back(file_json(f));
  const json root = {
      {"format", kSetFormat},
      {"set_id", info.set_id},
      {"created_utc", info.created_utc},
      {"template", null_or(info.template_name)},
      {"mask_preset", null_or(info.mask_preset)},
      {"rig", rig_json(info, clips)},
      {"units", {{"length", "m"}, {"up", "+Y"}, {"switch_distance", "m"}}},
      {"ladder",
       {{"name", info.ladder.name},
        {"vertical_fov_deg", info.ladder.vertical_fov_deg},
        {"avatar_height_m", info.ladder.avatar_height_m},
        {"switch_ssim", info.ladder.switch_ssim ? json(*info.ladder.switch_ssim) : json(nullptr)},
        {"screen_coverage", kCoverageFormula}}},
      {"source",
       {{"file", info.source}, {"faces", set.input_faces}, {"vertices", set.input_vertices}}},
      {"lod0_bounding_box_diagonal_m", set.lod0_diagonal_m},
      {"lod0_error_vs_source", set.lod0_vs_input ? error_json(*set.lod0_vs_input) : json(nullptr)},
      {"levels", levels},
      {"chain", {{"file", file_json(chain_file)}, {"msft_screencoverage", coverage}}},
      {"order",
       {{"faces_decrease", set.faces_decrease},
        {"errors_rise", set.errors_rise},
        {"switches_hold", set.switches_hold}}},
      {"files", files},
  };
  const std::string text = dump(root);
  storage::write_file_atomically(set_dir / "manifest.json", text);
  manifest.manifest_sha256 = storage::sha256_hex(text);
  return manifest;
}

namespace {

// A manifest's text (read from the spool or a stick), checked. `path` is for messages.
LodManifest manifest_from_text(const fs::path& path, const std::string& text) {
  const std::string op = "read manifest";
  const json root = parse_json_text(path, op, text);
  const Reader r(path, op);
  r.format(root, kSetFormat);
  LodManifest m;
  m.set_id = r.string(root, "set_id", "");
  if (!valid_set_id(m.set_id)) r.bad("set_id", "\"" + m.set_id + "\" is not a valid set id");
  m.created_utc = r.string(root, "created_utc", "");
  m.template_name = r.string(root, "template", "", true);
  m.mask_preset = r.string(root, "mask_preset", "", true);
  const json& levels = r.array(root, "levels", "");
  if (levels.empty()) r.bad("levels", "must not be empty");
  for (std::size_t i = 0; i < levels.size(); ++i) {
    m.faces.push_back(r.count(levels[i], "faces", "levels[" + std::to_string(i) + "]"));
  }
  const json& files = r.array(root, "files", "");
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string where = "files[" + std::to_string(i) + "]";
    SetFile f{r.string(files[i], "path", where), r.count(files[i], "bytes", where),
              r.string(files[i], "sha256", where)};
    if (!plain_file_name(f.path)) r.bad(where + ".path", "\"" + f.path + "\" is not a file name");
    if (f.sha256.size() != 64 ||
        f.sha256.find_first_not_of("0123456789abcdef") != std::string::npos) {
      r.bad(where + ".sha256", "is not 64 lowercase hex digits");
    }
    m.files.push_back(std::move(f));
  }
  m.manifest_sha256 = storage::sha256_hex(text);
  return m;
}

// Every file the manifest lists, hashed where it is on the stick, without following links.
void verify_in(const storage::SafeDir& dir, const LodManifest& manifest) {
  for (const SetFile& f : manifest.files) {
    const fs::path p = dir.path() / f.path;
    if (dir.kind(f.path) != storage::EntryKind::kFile) {
      fail(p, "verify set", "listed in the manifest but missing (or not a plain file)");
    }
    const std::string sha = dir.sha256(f.path);
    if (sha != f.sha256) {
      fail(p, "verify set", "SHA-256 is " + sha + ", the manifest says " + f.sha256);
    }
  }
}

}  // namespace

LodManifest read_manifest(const fs::path& set_dir) {
  const fs::path path = set_dir / "manifest.json";
  return manifest_from_text(path, read_json_text(path, "read manifest"));
}

// A level's switch distance as a ladder has it: LOD0 from 0 m, each next one farther.
void check_switch_distance(const Reader& r, const std::string& where, double distance,
                           const std::vector<ManifestLevel>& before) {
  if (before.empty() && distance != 0.0) {
    r.bad(where + ".switch_distance_m", "must be 0 for the first level");
  }
  if (!before.empty() && !(distance > before.back().switch_distance_m && std::isfinite(distance))) {
    r.bad(where + ".switch_distance_m", "must be finite and farther than the level before it (" +
                                            std::to_string(before.back().switch_distance_m) +
                                            " m)");
  }
}

std::vector<ManifestLevel> read_manifest_levels(const fs::path& set_dir) {
  const fs::path path = set_dir / "manifest.json";
  const std::string op = "read manifest";
  const json root = parse_json(path, op);
  const Reader r(path, op);
  r.format(root, kSetFormat);
  const json& levels = r.array(root, "levels", "");
  if (levels.empty()) r.bad("levels", "must not be empty");
  // A set holds the levels of one ladder (config/lod_ladder.hpp): as many, distances as ordered.
  if (levels.size() > config::kMaxLadderLevels) {
    r.bad("levels", std::to_string(levels.size()) + " levels, more than a ladder has (" +
                        std::to_string(config::kMaxLadderLevels) + ")");
  }
  std::vector<ManifestLevel> out;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const std::string where = "levels[" + std::to_string(i) + "]";
    const json& l = levels[i];
    ManifestLevel level;
    level.name = r.string(l, "name", where);
    level.faces = r.count(l, "faces", where);
    level.vertices = r.count(l, "vertices", where);
    const json& error = r.field(l, "error", where);
    const std::string error_where = where + ".error";
    level.rms_m = r.number(error, "rms_m", error_where);
    level.max_m = r.number(error, "max_m", error_where);
    level.rms_percent = r.number(error, "rms_percent_of_diagonal", error_where);
    level.max_percent = r.number(error, "max_percent_of_diagonal", error_where);
    level.switch_distance_m = r.number(l, "switch_distance_m", where);
    check_switch_distance(r, where, level.switch_distance_m, out);
    const json& glb = r.field(r.field(l, "files", where), "glb", where + ".files");
    level.glb = r.string(glb, "path", where + ".files.glb");
    if (!plain_file_name(level.glb)) {
      r.bad(where + ".files.glb.path", "\"" + level.glb + "\" is not a file name");
    }
    for (const ManifestLevel& before : out) {
      if (before.glb == level.glb) {
        r.bad(where + ".files.glb.path", "\"" + level.glb + "\" is another level's file too");
      }
    }
    out.push_back(std::move(level));
  }
  return out;
}

LodManifest add_files_to_set(const fs::path& set_dir, const std::vector<SetExtraFile>& files) {
  const fs::path path = set_dir / "manifest.json";
  const std::string op = "add files to set";
  (void)read_manifest(set_dir);  // a valid set, or the reason it is not
  json root = parse_json(path, op);
  json& listed = root["files"];
  for (const SetExtraFile& extra : files) {
    if (!plain_file_name(extra.path)) {
      fail(set_dir, op, "\"" + extra.path + "\" is not a plain file name other than manifest.json");
    }
    const SetFile f = write_file(set_dir, extra.path, extra.bytes);
    const auto same = std::find_if(listed.begin(), listed.end(), [&](const json& j) {
      return j.is_object() && j.value("path", std::string()) == f.path;
    });
    if (same != listed.end()) {
      *same = file_json(f);
    } else {
      listed.push_back(file_json(f));
    }
  }
  storage::write_file_atomically(path, dump(root));
  return read_manifest(set_dir);
}

void verify_set(const fs::path& set_dir, const LodManifest& manifest) {
  for (const SetFile& f : manifest.files) {
    const fs::path p = set_dir / f.path;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) fail(p, "verify set", "listed in the manifest but missing");
    const std::string sha = storage::sha256_file(p);
    if (sha != f.sha256) {
      fail(p, "verify set", "SHA-256 is " + sha + ", the manifest says " + f.sha256);
    }
  }
}

namespace {

LibraryIndex index_from_text(const fs::path& path, const std::string& text) {
  LibraryIndex index;
  const std::string op = "read index";
  const json root = parse_json_text(path, op, text);
  const Reader r(path, op);
  r.format(root, kLibraryFormat);
  index.updated_utc = r.string(root, "updated_utc", "");
  const json& sets = r.array(root, "sets", "");
  if (sets.size() > kMaxLibrarySets) {
    r.bad("sets", "lists " + std::to_string(sets.size()) + " sets, more than a library holds (" +
                      std::to_string(kMaxLibrarySets) + ")");
  }
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const std::string where = "sets[" + std::to_string(i) + "]";
    const json& s = sets[i];
    LibraryEntry e;
    e.set_id = r.string(s, "set_id", where);
    if (!valid_set_id(e.set_id))
      r.bad(where + ".set_id", "\"" + e.set_id + "\" is not a valid set id");
    e.path = r.string(s, "path", where);
    // The booth names a set's folder by its id, and reads back only names it made.
    if (e.path != e.set_id) {
      r.bad(where + ".path",
            "\"" + e.path + "\" is not the set's folder (its id, \"" + e.set_id + "\")");
    }
    e.created_utc = r.string(s, "created_utc", where);
    e.template_name = r.string(s, "template", where, true);
    e.mask_preset = r.string(s, "mask_preset", where, true);
    const json& faces = r.array(s, "faces", where);
    for (std::size_t k = 0; k < faces.size(); ++k) {
      if (!faces[k].is_number_unsigned()) {
        r.bad(where + ".faces[" + std::to_string(k) + "]", "must be a non-negative integer");
      }
      e.faces.push_back(faces[k].get<std::size_t>());
    }
    e.manifest_sha256 = r.string(s, "manifest_sha256", where);
    index.sets.push_back(std::move(e));
  }
  return index;
}

LibraryIndex read_index_in(const storage::SafeDir& library) {
  const fs::path path = library.path() / "index.json";
  switch (library.kind("index.json")) {
    case storage::EntryKind::kMissing:
      return {};  // a new library
    case storage::EntryKind::kFile:
      break;
    case storage::EntryKind::kLink:
      fail(path, "read index", "is a symbolic link; the booth does not follow links on a stick");
    case storage::EntryKind::kFolder:
    case storage::EntryKind::kOther:
      fail(path, "read index", "is not a file");
  }
  return index_from_text(path, library.read_file("index.json", kMaxJsonBytes));
}

LibraryIndex add_set_in(const storage::SafeDir& library, const fs::path& set_dir,
                        const LodManifest& manifest, const std::string& now_utc) {
  const LibraryLock lock(library);
  LibraryIndex index = read_index_in(library);

  const auto same_id = [&](const LibraryEntry& e) { return e.set_id == manifest.set_id; };
  const auto it = std::find_if(index.sets.begin(), index.sets.end(), same_id);
  if (it != index.sets.end() && it->manifest_sha256 != manifest.manifest_sha256) {
    fail(library.path(), "add set",
         "set " + manifest.set_id + " is in the library already with another manifest (SHA-256 " +
             it->manifest_sha256 + "); sets are immutable: give the new one another id");
  }
  if (it == index.sets.end() && index.sets.size() >= kMaxLibrarySets) {
    fail(library.path(), "add set",
         "the library holds " + std::to_string(index.sets.size()) + " sets, the most one holds");
  }

  // The copy goes straight into "<library>/<set id>/": each file atomically (temp, fsync, rename),
  // manifest.json last, so that a folder without a manifest is an unfinished copy (a reader skips
  // it; the next add completes it). Not through a hidden folder renamed into place: the FUSE FAT
  // driver the tests mount sticks with (fusefat 1.0) loses a renamed folder's contents, and a
  // rename of a file is the one operation every FAT driver gets right.
  const std::string& id = manifest.set_id;  // valid_set_id: a storage::safe_name
  const fs::path dest_path = library.path() / id;
  if (!library.is_same_folder(id, set_dir)) {
    switch (library.kind(id)) {
      case storage::EntryKind::kMissing:
      case storage::EntryKind::kFolder:
        break;
      case storage::EntryKind::kLink:
        fail(dest_path, "add set",
             "is a symbolic link; the booth does not follow links on a stick: move it away");
      case storage::EntryKind::kFile:
      case storage::EntryKind::kOther:
        fail(dest_path, "add set", "exists and is not a folder; move it away first");
    }
    const storage::SafeDir dest = library.open_dir(id, true);
    std::optional<LodManifest> there;
    if (dest.kind("manifest.json") == storage::EntryKind::kFile) {
      try {
        there = manifest_from_text(dest_path / "manifest.json",
                                   dest.read_file("manifest.json", kMaxJsonBytes));
      } catch (const LodLibraryError&) {
        // Garbage where the manifest goes: this copy is redone below (a manifest cut short cannot
        // be one: it is written atomically).
      }
    }
    if (there && there->manifest_sha256 != manifest.manifest_sha256) {
      fail(dest_path, "add set", "the folder holds another set; move it away first");
    }
    bool whole = false;
    if (there) {
      try {
        verify_in(dest, *there);
        whole = true;
      } catch (const LodLibraryError&) {
        // A file damaged or missing: copy again.
      }
    }
    if (!whole) {
      dest.remove_file("manifest.json");  // incomplete until the manifest is back, last
      dest.sync();
      for (const SetFile& f : manifest.files) dest.copy_file_atomically(set_dir / f.path, f.path);
      verify_in(dest, manifest);  // read back from the stick (the written pages were dropped)
      dest.copy_file_atomically(set_dir / "manifest.json", "manifest.json");
      if (dest.sha256("manifest.json") != manifest.manifest_sha256) {
        fail(dest_path, "add set", "the copied manifest differs from the original");
      }
      library.sync();
    }
  }

  index.sets.erase(std::remove_if(index.sets.begin(), index.sets.end(), same_id), index.sets.end());
  index.sets.push_back(LibraryEntry{manifest.set_id, manifest.set_id, manifest.created_utc,
                                    manifest.template_name, manifest.mask_preset, manifest.faces,
                                    manifest.manifest_sha256});
  std::sort(index.sets.begin(), index.sets.end(),
            [](const LibraryEntry& a, const LibraryEntry& b) { return a.set_id < b.set_id; });
  index.updated_utc = !now_utc.empty()
                          ? now_utc
                          : utc_timestamp(std::chrono::duration_cast<std::chrono::seconds>(
                                              std::chrono::system_clock::now().time_since_epoch())
                                              .count());
  write_index(library, index);
  return index;
}

}  // namespace

LibraryIndex read_index(const fs::path& library_dir) {
  std::error_code ec;
  if (!fs::exists(library_dir, ec) && !ec) return {};  // a new library
  const storage::SafeDir library = storage::SafeDir::open_root(library_dir);
  return read_index_in(library);
}

LibraryIndex read_index_beneath(const fs::path& root, const std::string& library) {
  const storage::SafeDir top = storage::SafeDir::open_root(root);
  if (top.kind(first_component(library)) == storage::EntryKind::kMissing) return {};
  return read_index_in(top.open_dir(library, false));
}

LodManifest read_manifest_beneath(const fs::path& root, const std::string& library,
                                  const std::string& set_id) {
  if (!valid_set_id(set_id)) {
    fail(root / library / set_id, "read manifest", "\"" + set_id + "\" is not a valid set id");
  }
  const storage::SafeDir set =
      storage::SafeDir::open_root(root).open_dir(library, false).open_dir(set_id, false);
  return manifest_from_text(set.path() / "manifest.json",
                            set.read_file("manifest.json", kMaxJsonBytes));
}

LibraryIndex add_set(const fs::path& library_dir, const fs::path& set_dir,
                     const std::string& now_utc) {
  const LodManifest manifest = read_manifest(set_dir);
  verify_set(set_dir, manifest);
  std::error_code ec;
  fs::create_directories(library_dir, ec);
  if (ec) fail(library_dir, "add set", "cannot create the library folder: " + ec.message());
  return add_set_in(storage::SafeDir::open_root(library_dir), set_dir, manifest, now_utc);
}

LibraryIndex add_set_beneath(const fs::path& root, const std::string& library,
                             const fs::path& set_dir, const std::string& now_utc) {
  const LodManifest manifest = read_manifest(set_dir);
  verify_set(set_dir, manifest);
  if (!storage::safe_relative_path(library)) {
    fail(root, "add set",
         "the library folder \"" + library + "\" is not a relative path of plain names");
  }
  const storage::SafeDir top = storage::SafeDir::open_root(root);
  return add_set_in(top.open_dir(library, true), set_dir, manifest, now_utc);
}

}  // namespace booth::core

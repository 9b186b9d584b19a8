// SPDX-License-Identifier: Apache-2.0
#pragma once
// The files a crowd engine loads, and the library ("hierarchical database", the paper's section
// 3) that holds them on a stick.
//
// A LOD set is one folder:
//
//   lod0.glb lod1.glb ...   one glTF 2.0 binary per level (gltf_writer.hpp)
//   lods.glb                every level chained with MSFT_lod and MSFT_screencoverage hints
//   lod0.obj lod0.ply ...   optional, per level
//   manifest.json           written last: a folder without it is an unfinished set
//
// manifest.json (format "booth-lod-set/1") holds the set id, the time it was made (UTC), the
// template and mask preset (null when none), the ladder (name, field of view, avatar height, the
// coverage formula), the source mesh's counts, and per level: its name, target and achieved faces,
// vertices, error against LOD0 (RMS and max, metres and percent of LOD0's bounding-box diagonal),
// switch distance in metres, screen coverage at that distance, and its files; then "files", every
// file of the set with its size and SHA-256. Every file is written atomically (file_io.hpp).
//
// The library is a folder of sets, one sub-folder per set named by its id, plus index.json
// (format "booth-lod-library/1"): one entry per set (id, folder, time, template, mask preset,
// faces per level, SHA-256 of its manifest), sorted by id, replaced atomically (a new file renamed
// over the old) whenever a set is added, under an flock(2) on "<library>/.lock" so that two
// writers cannot lose each other's entry. A set is immutable once in the library: adding the same
// id again with the same manifest is a no-op, with another manifest an error.
//
// Everything in a library is untrusted (it is on a stick someone brought): every access inside the
// library folder goes through SafeDir (safe_dir.hpp), by descriptor, never following a link; the
// names read back (index entries, manifest file lists) must be names the booth makes (a valid set
// id, its folder named by it; plain file names), or the file is refused with the reason. A link
// where the booth reads or writes (the library folder, a set's folder, index.json, .lock) is
// refused, never followed; a link or a stale file where a set's file goes is replaced by the
// rename, never written through.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/skin.hpp"

namespace booth::core {

// A set or library is wrong or cannot be written. what() reads "<path>: <operation>: <reason>",
// for example "lib/index.json: read index: not JSON: syntax error at byte 17 ...".
class LodLibraryError : public booth::InputError {
 public:
  using booth::InputError::InputError;
};

struct LodSetInfo {
  std::string set_id;         // 1-64 of [A-Za-z0-9._-], not starting with '.' or '-'
  std::string created_utc;    // ISO 8601, "2024-05-01T12:00:00Z"
  std::string template_name;  // empty: none
  std::string mask_preset;    // empty: none
  std::string source;         // the input mesh's file name, for people
  config::LodLadder ladder;   // the ladder the set was built with (not its levels' meshes)
  // The avatar's rig (not owned), or null for a static set. With one, every level of the set must
  // carry a skin (LodLevel::skin), and every .glb gets the skin and the walk and idle clips
  // (animation.hpp); the manifest records the rig and the clips.
  const Skeleton* skeleton = nullptr;
  std::string rig_name;
};

struct LodFormats {
  bool obj = false;
  bool ply = false;
};

struct SetFile {
  std::string path;  // relative to the set folder
  std::uint64_t bytes = 0;
  std::string sha256;
};

// One level as the manifest describes it (what a viewer or a contact sheet needs).
struct ManifestLevel {
  std::string name;
  std::size_t faces = 0;
  std::size_t vertices = 0;
  double rms_m = 0.0;  // error against LOD0
  double max_m = 0.0;
  double rms_percent = 0.0;  // of LOD0's bounding-box diagonal
  double max_percent = 0.0;
  double switch_distance_m = 0.0;
  std::string glb;  // the level's .glb, relative to the set folder
};

// What write_lod_set wrote; read_manifest gives back the parts the library needs.
struct LodManifest {
  std::string set_id;
  std::string created_utc;
  std::string template_name;
  std::string mask_preset;
  std::vector<std::size_t> faces;     // per level
  std::vector<SetFile> files;         // every file but manifest.json
  std::string manifest_sha256;        // of manifest.json as on disk
  std::vector<ManifestLevel> levels;  // per level, finest first
};

// A file to add to a set (add_files_to_set): its name in the set folder and its bytes.
struct SetExtraFile {
  std::string path;  // a plain file name (no '/'), not manifest.json
  std::string bytes;
};

// True when `id` is a valid set id (see LodSetInfo).
[[nodiscard]] bool valid_set_id(const std::string& id);

// The MSFT_screencoverage values of a set: level i is shown down to the coverage at which level
// i+1 takes over; the last is 0 (never culled).
[[nodiscard]] std::vector<double> chain_screen_coverage(const LodSet& set);

// Writes the set's files into `set_dir` (created if missing; files there of an earlier run are
// replaced), manifest.json last. Throws LodLibraryError for an invalid id, FileError (file_io.hpp)
// when a file cannot be written.
LodManifest write_lod_set(const std::filesystem::path& set_dir, const LodSet& set,
                          const LodSetInfo& info, const LodFormats& formats = {});

// Reads and checks a set's manifest.json (format, id, levels, files). Throws LodLibraryError
// naming the file and the reason for a missing, unreadable, non-JSON or malformed manifest.
[[nodiscard]] LodManifest read_manifest(const std::filesystem::path& set_dir);

// The levels as the set's manifest.json describes them, finest first (for viewers; read_manifest
// reads only what the library needs). Throws LodLibraryError naming the file, the field and the
// reason for a missing or malformed manifest or level, more levels than a ladder has
// (config::kMaxLadderLevels), a first switch distance other than 0 or one not farther than the
// level before, or two levels naming one file.
[[nodiscard]] std::vector<ManifestLevel> read_manifest_levels(const std::filesystem::path& set_dir);

// Adds files to a finished set (previews: ui::write_set_thumbnails): writes each atomically, then
// rewrites manifest.json atomically with them in its "files" list (a file listed already, by
// path, is replaced), so that verify_set and add_set check and copy them like the levels. Call
// before the set goes into a library: a set in a library is immutable (add_set). Returns the new
// manifest as read_manifest reads it. Throws LodLibraryError for a set without a valid manifest or
// a bad file name, FileError when a file cannot be written.
LodManifest add_files_to_set(const std::filesystem::path& set_dir,
                             const std::vector<SetExtraFile>& files);

// Recomputes the SHA-256 of every file the manifest lists; throws LodLibraryError naming the first
// file that is missing or differs.
void verify_set(const std::filesystem::path& set_dir, const LodManifest& manifest);

struct LibraryEntry {
  std::string set_id;
  std::string path;  // the set's folder, relative to the library
  std::string created_utc;
  std::string template_name;
  std::string mask_preset;
  std::vector<std::size_t> faces;
  std::string manifest_sha256;
};

// The most sets one library holds: an index listing more is refused when read, and add_set refuses
// a set beyond it (the reader's bound on a hostile stick's index.json).
inline constexpr std::size_t kMaxLibrarySets = 10000;

struct LibraryIndex {
  std::string updated_utc;
  std::vector<LibraryEntry> sets;  // sorted by id
};

// The library's index. A library without index.json (a new one) has an empty index. Throws
// LodLibraryError "<library>/index.json: read index: <reason>" for an index that is not JSON
// (garbage, truncated, nested deeper than 32 levels, more values than kMaxLibrarySets sets have),
// not an index (wrong format, a missing or mistyped field, a set id that is not valid, a path that
// is not the set's id, more than kMaxLibrarySets sets) or a link, never crashing, its memory
// bounded whatever the file holds; FileError (file_io.hpp,
// with its errno) when it cannot be read.
[[nodiscard]] LibraryIndex read_index(const std::filesystem::path& library_dir);

// The same for the library `library` (a relative path of plain names, e.g. "booth-avatars")
// beneath the trusted folder `root` (the stick's mount point), no link followed on the way.
[[nodiscard]] LibraryIndex read_index_beneath(const std::filesystem::path& root,
                                              const std::string& library);

// The manifest of the set `set_id` in the library `library` beneath the trusted folder `root`,
// read as read_index_beneath reads the index: every folder opened by descriptor, no link
// followed. Throws what read_manifest throws, and FileError (ELOOP, ENOTDIR) for a link or a file
// on the way.
[[nodiscard]] LodManifest read_manifest_beneath(const std::filesystem::path& root,
                                                const std::string& library,
                                                const std::string& set_id);

// Adds the set in `set_dir` to the library (created if missing): verifies the set's hashes,
// copies it into "<library>/<set id>/" unless it is that folder already (each file atomically,
// read back and verified, manifest.json last: a folder without its manifest is an unfinished copy,
// which the next add_set of the same set completes; one holding a whole copy is left as it is),
// then replaces index.json atomically, its "updated_utc" set to `now_utc` (empty: the clock's
// time). Returns the new index. Throws LodLibraryError for an invalid or unverified set, a set id
// already in the library with another manifest, a library holding kMaxLibrarySets sets already,
// or an unreadable index (read_index); FileError
// when a file cannot be written.
LibraryIndex add_set(const std::filesystem::path& library_dir, const std::filesystem::path& set_dir,
                     const std::string& now_utc = {});

// add_set into the library `library` (a relative path of plain names) beneath the trusted folder
// `root` (the stick's mount point): the library folder is created or opened one name at a time
// from `root`, refusing a link anywhere. What the export uses. Throws as add_set; FileError carries
// the errno (ENOSPC full, EROFS read-only, ELOOP a link, ENOTCONN/EIO a stick gone).
LibraryIndex add_set_beneath(const std::filesystem::path& root, const std::string& library,
                             const std::filesystem::path& set_dir, const std::string& now_utc = {});

// "YYYY-MM-DDTHH:MM:SSZ" for a time in seconds since 1970 (UTC).
[[nodiscard]] std::string utc_timestamp(std::int64_t unix_seconds);

}  // namespace booth::core

// SPDX-License-Identifier: Apache-2.0
#pragma once
// The job journal: every scan is a folder in the spool on the board, and a small state file
// (state.json, format "booth-job/1") written atomically (storage::write_file_atomically: temp,
// fsync, rename, fsync the folder) at every finished step. Power may go at any moment: a job's
// state file names the last step that finished whole, and its outputs are written atomically before
// the state names them, so a restarted boothd resumes every job from its last finished step.
//
//   <spool>/<job id>/state.json       the journal entry
//   <spool>/<job id>/capture.oni      the raw recording (through OpenNI2's Recorder, or a replayed
//   file) <spool>/<job id>/head-raw.ply     reconstruction <spool>/<job id>/head.ply cleaned head
//   <spool>/<job id>/frame.json       the head frame (up, front, crown, chin, neck plane)
//   <spool>/<job id>/avatar.ply       the head fused with the body template, in the booth's frame
//   <spool>/<job id>/masks.toml       the preset masks placed on the avatar's face
//   <spool>/<job id>/set/             the LOD set (manifest.json last)
//   <spool>/quarantine/<job id>/      a job whose state file is unreadable: kept, reported, skipped
//
// A job is exported exactly once: its state becomes kExported only after the stick holds a
// verified copy, and the spool folder is removed only after that state is on disk.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>
#include "booth/config/errors.hpp"

namespace booth::firmware {

class JobError : public booth::InputError {
 public:
  using booth::InputError::InputError;
};

// The steps of a job, in order; a job's `done` is the last one that finished.
enum class Step {
  kNone,           // created, capture not finished
  kCaptured,       // capture.oni complete
  kReconstructed,  // head-raw.ply
  kCleaned,        // head.ply
  kFused,          // frame.json (the head frame) and avatar.ply (head + body, the booth's frame)
  kMasked,         // masks.toml: the preset masks placed on the avatar
  kBuilt,          // set/ with its manifest (and thumbnails)
  kExported,       // a verified copy is on a stick; the spool folder may go
};

[[nodiscard]] std::string_view step_name(Step step);
[[nodiscard]] std::optional<Step> parse_step(std::string_view name);

struct JobState {
  std::string id;           // "scan-YYYYMMDD-HHMMSS-N": a valid LOD set id
  std::string created_utc;  // ISO 8601
  std::string source;       // where the capture came from (device URI or recording path)
  Step done = Step::kNone;
  int attempts = 0;         // starts of the step after `done` (one failing or crashing again
                            // and again is given up: daemon.cpp)
  std::string error;        // the last failure, "" when none
  bool failed = false;      // given up: kept in the spool, not retried, reported
  std::string exported_to;  // the stick's library folder, once exported
  // The camera's up (opposite to gravity, from its accelerometer: DepthSourceInfo::up) as the
  // capture read it: a unit vector in the camera frame (x right, y down, z forward), which is the
  // reconstruction's frame too (the camera stands still while the person turns). The head frame's
  // up hint; nullopt when the camera has none (then camera -y). Journalled as "up": [x, y, z],
  // left out when absent (state files written before it have none: read as nullopt).
  std::optional<std::array<double, 3>> up;
  // The body of the library the visitor chose with the body button (pipeline.bodies), "" for the
  // settings' body. Journalled as "body" when chosen, so a resumed job keeps it.
  std::string body;
};

struct QuarantinedJob {
  std::string id;
  std::string reason;
};

class JobStore {
 public:
  // Creates the spool folder when missing. Throws JobError naming the folder when it cannot.
  explicit JobStore(std::filesystem::path spool);

  [[nodiscard]] const std::filesystem::path& spool() const { return spool_; }
  [[nodiscard]] std::filesystem::path job_dir(const std::string& id) const { return spool_ / id; }

  // A new job folder with its first state file (done = kNone). `unix_seconds` names it.
  JobState create(std::int64_t unix_seconds, const std::string& source);
  // Writes the state atomically. Throws storage::FileError when it cannot be written.
  void save(const JobState& state) const;
  // Reads one job's state. Throws storage::FileError (missing, unreadable) or JobError (not a
  // state).
  [[nodiscard]] JobState load(const std::string& id) const;
  // Every job in the spool, oldest first. A folder whose state file is missing, unreadable or not
  // a job state is moved to <spool>/quarantine/ and listed in `quarantined` with the reason.
  [[nodiscard]] std::vector<JobState> load_all(std::vector<QuarantinedJob>& quarantined) const;
  // Removes a job's folder (after its export is on disk).
  void remove(const std::string& id) const;
  // Free bytes on the spool's filesystem.
  [[nodiscard]] std::uint64_t free_bytes() const;

 private:
  std::filesystem::path spool_;
};

// The state file's text, and back (throws JobError naming the reason).
[[nodiscard]] std::string format_job_state(const JobState& state);
[[nodiscard]] JobState parse_job_state(std::string_view text);

}  // namespace booth::firmware

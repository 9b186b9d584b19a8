// SPDX-License-Identifier: Apache-2.0
#include "job_store.hpp"

#include <sys/statvfs.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <system_error>

#include "booth/core/lod_library.hpp"
#include "booth/storage/file_io.hpp"

namespace booth::firmware {
namespace {

constexpr std::string_view kFormat = "booth-job/1";
constexpr std::string_view kStateFile = "state.json";
constexpr std::string_view kQuarantine = "quarantine";

constexpr std::array<std::pair<Step, std::string_view>, 8> kSteps = {{
    {Step::kNone, "none"},
    {Step::kCaptured, "captured"},
    {Step::kReconstructed, "reconstructed"},
    {Step::kCleaned, "cleaned"},
    {Step::kFused, "fused"},
    {Step::kMasked, "masked"},
    {Step::kBuilt, "built"},
    {Step::kExported, "exported"},
}};

}  // namespace

std::string_view step_name(Step step) {
  for (const auto& [s, name] : kSteps) {
    if (s == step) return name;
  }
  return "?";
}

std::optional<Step> parse_step(std::string_view name) {
  for (const auto& [s, n] : kSteps) {
    if (n == name) return s;
  }
  return std::nullopt;
}

std::string format_job_state(const JobState& s) {
  nlohmann::json j = {
      {"format", kFormat},
      {"id", s.id},
      {"created_utc", s.created_utc},
      {"source", s.source},
      {"done", step_name(s.done)},
      {"attempts", s.attempts},
      {"error", s.error},
      {"failed", s.failed},
      {"exported_to", s.exported_to},
  };
  if (s.up) j["up"] = *s.up;
  if (!s.body.empty()) j["body"] = s.body;
  return j.dump(2) + "\n";
}

JobState parse_job_state(std::string_view text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range on a huge number
    throw JobError(std::string("not JSON: ") + e.what());
  }
  if (!j.is_object()) throw JobError("not a JSON object");
  auto str = [&](const char* key) -> std::string {
    if (!j.contains(key) || !j[key].is_string()) {
      throw JobError(std::string("\"") + key + "\" is missing or not a string");
    }
    return j[key].get<std::string>();
  };
  if (str("format") != kFormat) {
    throw JobError("format is \"" + str("format") + "\", expected \"" + std::string(kFormat) +
                   "\"");
  }
  JobState s;
  s.id = str("id");
  if (!core::valid_set_id(s.id)) throw JobError("id \"" + s.id + "\" is not a valid job id");
  s.created_utc = str("created_utc");
  s.source = str("source");
  const std::string done = str("done");
  const std::optional<Step> step = parse_step(done);
  if (!step) throw JobError("done = \"" + done + "\" is not a step");
  s.done = *step;
  if (!j.contains("attempts") || !j["attempts"].is_number_integer() ||
      j["attempts"].get<int>() < 0) {
    throw JobError("\"attempts\" is missing or not a count");
  }
  s.attempts = j["attempts"].get<int>();
  s.error = str("error");
  if (!j.contains("failed") || !j["failed"].is_boolean()) {
    throw JobError("\"failed\" is missing or not true/false");
  }
  s.failed = j["failed"].get<bool>();
  s.exported_to = str("exported_to");
  if (j.contains("up")) {
    const nlohmann::json& u = j["up"];
    bool ok = u.is_array() && u.size() == 3;
    std::array<double, 3> up{};
    double n2 = 0.0;
    for (std::size_t i = 0; ok && i < 3; ++i) {
      ok = u[i].is_number() && std::isfinite(u[i].get<double>());
      if (ok) up[i] = u[i].get<double>();
      n2 += up[i] * up[i];
    }
    // A unit vector as written; a hand-edited one need only be a direction (head_frame takes any
    // length > 0).
    if (!ok || !(n2 > 1e-12)) {
      throw JobError("\"up\" = " + u.dump() + " is not a direction [x, y, z]");
    }
    s.up = up;
  }
  if (j.contains("body")) {
    if (!j["body"].is_string() || j["body"].get<std::string>().empty()) {
      throw JobError("\"body\" = " + j["body"].dump() + " is not a body's name");
    }
    s.body = j["body"].get<std::string>();
  }
  return s;
}

JobStore::JobStore(std::filesystem::path spool) : spool_(std::move(spool)) {
  std::error_code ec;
  std::filesystem::create_directories(spool_, ec);
  if (ec || !std::filesystem::is_directory(spool_)) {
    throw JobError(spool_.string() +
                   ": spool: cannot create: " + (ec ? ec.message() : "not a folder"));
  }
}

JobState JobStore::create(std::int64_t unix_seconds, const std::string& source) {
  const std::string stamp = core::utc_timestamp(unix_seconds);  // 2024-05-01T12:00:00Z
  std::string compact;
  for (char c : stamp) {
    if (c >= '0' && c <= '9') compact += c;
  }
  const std::string base = "scan-" + compact.substr(0, 8) + "-" + compact.substr(8, 6);
  for (int n = 1;; ++n) {
    const std::string id = base + "-" + std::to_string(n);
    std::error_code ec;
    if (std::filesystem::create_directory(spool_ / id, ec)) {
      JobState s;
      s.id = id;
      s.created_utc = stamp;
      s.source = source;
      save(s);
      storage::sync_directory(spool_);
      return s;
    }
    if (ec) throw JobError((spool_ / id).string() + ": create job: " + ec.message());
  }
}

void JobStore::save(const JobState& state) const {
  storage::write_file_atomically(job_dir(state.id) / kStateFile, format_job_state(state));
}

JobState JobStore::load(const std::string& id) const {
  return parse_job_state(storage::read_whole_file(job_dir(id) / kStateFile));
}

std::vector<JobState> JobStore::load_all(std::vector<QuarantinedJob>& quarantined) const {
  std::vector<JobState> jobs;
  std::vector<std::filesystem::path> dirs;
  for (const auto& entry : std::filesystem::directory_iterator(spool_)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name == kQuarantine || name.empty() || name[0] == '.') continue;
    dirs.push_back(entry.path());
  }
  std::sort(dirs.begin(), dirs.end());
  for (const auto& dir : dirs) {
    const std::string id = dir.filename().string();
    std::string reason;
    try {
      JobState s = parse_job_state(storage::read_whole_file(dir / kStateFile));
      if (s.id != id) {
        reason = "state.json names job \"" + s.id + "\"";
      } else {
        jobs.push_back(std::move(s));
        continue;
      }
    } catch (const std::exception& e) {  // JobError, storage::FileError
      reason = e.what();
    }
    const std::filesystem::path qdir = spool_ / kQuarantine;
    std::error_code ec;
    std::filesystem::create_directories(qdir, ec);
    std::filesystem::path target = qdir / id;
    for (int n = 2; std::filesystem::exists(target); ++n)
      target = qdir / (id + "." + std::to_string(n));
    std::filesystem::rename(dir, target, ec);
    quarantined.push_back({id, (dir / kStateFile).string() + ": " + reason +
                                   (ec ? " (could not move it: " + ec.message() + ")"
                                       : "; moved to " + target.string())});
  }
  if (!quarantined.empty()) storage::sync_directory(spool_);
  return jobs;
}

void JobStore::remove(const std::string& id) const {
  std::error_code ec;
  std::filesystem::remove_all(job_dir(id), ec);
  if (ec) throw JobError(job_dir(id).string() + ": remove job: " + ec.message());
  storage::sync_directory(spool_);
}

std::uint64_t JobStore::free_bytes() const {
  struct statvfs st {};
  if (::statvfs(spool_.c_str(), &st) != 0) return 0;
  return static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize;
}

}  // namespace booth::firmware

// SPDX-License-Identifier: Apache-2.0
// The job journal in the spool (firmware/src/daemon/job_store.hpp): state files written whole,
// read back the same, and a job whose state file is damaged quarantined and reported, not dropped.
// A job's camera up (JobState::up) survives the journal and is the head frame's hint when the
// job's fuse step runs (pipeline.hpp run_next_step).

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>

#include "booth/config/booth_config.hpp"
#include "booth/core/mesh_io.hpp"
#include "booth/storage/file_io.hpp"
#include "daemon/job_store.hpp"
#include "daemon/pipeline.hpp"
#include "test_support.hpp"

namespace booth::firmware {
namespace {

namespace fs = std::filesystem;

class Spool : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("booth-spool-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(Spool, ANewJobHasAFolderAndAStateFileThatReadsBack) {
  JobStore store(dir_);
  const JobState a = store.create(1765584000, "rec.oni");  // 2025-12-13T00:00:00Z
  EXPECT_EQ(a.id, "scan-20251213-000000-1");
  EXPECT_EQ(a.created_utc, "2025-12-13T00:00:00Z");
  EXPECT_EQ(a.done, Step::kNone);
  const JobState b = store.create(1765584000, "rec.oni");  // same second: the next number
  EXPECT_EQ(b.id, "scan-20251213-000000-2");
  JobState s = a;
  s.done = Step::kFused;
  s.attempts = 2;
  s.error = "a \"quoted\" reason";
  store.save(s);
  std::vector<QuarantinedJob> q;
  const std::vector<JobState> all = store.load_all(q);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(all[0].id, a.id);
  EXPECT_EQ(all[0].done, Step::kFused);
  EXPECT_EQ(all[0].attempts, 2);
  EXPECT_EQ(all[0].error, "a \"quoted\" reason");
  EXPECT_FALSE(fs::exists(store.job_dir(a.id) / "state.json.tmp"));
}

TEST_F(Spool, StepsHaveNamesInOrder) {
  for (Step s : {Step::kNone, Step::kCaptured, Step::kReconstructed, Step::kCleaned, Step::kFused,
                 Step::kMasked, Step::kBuilt, Step::kExported}) {
    EXPECT_EQ(parse_step(step_name(s)), s);
  }
  EXPECT_LT(Step::kCaptured, Step::kBuilt);
  EXPECT_FALSE(parse_step("finished"));
}

TEST_F(Spool, DamagedStateFilesAreQuarantinedWithTheReasonAndTheOthersGoOn) {
  JobStore store(dir_);
  const JobState good = store.create(1765584000, "a");
  const JobState truncated = store.create(1765584001, "b");
  const JobState garbage = store.create(1765584002, "c");
  const JobState missing = store.create(1765584003, "d");
  const std::string text = format_job_state(truncated);
  std::ofstream(store.job_dir(truncated.id) / "state.json", std::ios::trunc)
      << text.substr(0, text.size() / 2);
  std::ofstream(store.job_dir(garbage.id) / "state.json", std::ios::trunc) << "\x01\x02 not json";
  fs::remove(store.job_dir(missing.id) / "state.json");
  std::vector<QuarantinedJob> q;
  const std::vector<JobState> all = store.load_all(q);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].id, good.id);
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q[0].id, truncated.id);
  EXPECT_NE(q[0].reason.find("not JSON"), std::string::npos) << q[0].reason;
  EXPECT_NE(q[2].reason.find("no such file"), std::string::npos) << q[2].reason;
  // Kept, not deleted: the frames of a scan are still there for a technician.
  EXPECT_TRUE(fs::is_directory(dir_ / "quarantine" / truncated.id));
  EXPECT_FALSE(fs::exists(store.job_dir(truncated.id)));
}

TEST(JobState, ParseNamesWhatIsWrong) {
  JobState s;
  s.id = "scan-1";
  s.created_utc = "2025-12-13T00:00:00Z";
  std::string text = format_job_state(s);
  EXPECT_EQ(parse_job_state(text).id, "scan-1");
  auto error = [](const std::string& t) {
    try {
      (void)parse_job_state(t);
    } catch (const JobError& e) {
      return std::string(e.what());
    }
    return std::string("(none)");
  };
  EXPECT_EQ(error("[]"), "not a JSON object");
  EXPECT_EQ(error(R"({"format":"booth-job/9"})"),
            "format is \"booth-job/9\", expected \"booth-job/1\"");
  std::string bad_step = text;
  bad_step.replace(bad_step.find("\"none\""), 6, "\"later\"");
  EXPECT_EQ(error(bad_step), "done = \"later\" is not a step");
  std::string bad_id = text;
  bad_id.replace(bad_id.find("\"scan-1\""), 8, "\"../x\"");
  EXPECT_EQ(error(bad_id), "id \"../x\" is not a valid job id");
  // A number too large for any type is nlohmann's out_of_range, not its parse_error: found by
  // fuzz_lod_index in the library's reader, which shares the mistake.
  EXPECT_EQ(error("{\"created\": 1" + std::string(400, '8') + "}").substr(0, 8), "not JSON");
}

TEST(JobState, TheCamerasUpIsJournalledAndOptional) {
  JobState s;
  s.id = "scan-1";
  s.created_utc = "2025-12-13T00:00:00Z";
  const std::string without = format_job_state(s);
  EXPECT_EQ(without.find("\"up\""), std::string::npos);  // as state files were before it
  EXPECT_FALSE(parse_job_state(without).up.has_value());
  s.up = std::array<double, 3>{0.0, -0.8, -0.6};
  const JobState back = parse_job_state(format_job_state(s));
  ASSERT_TRUE(back.up.has_value());
  EXPECT_EQ(*back.up, *s.up);
  auto error = [&](const std::string& up) {
    nlohmann::json j = nlohmann::json::parse(without);
    j["up"] = nlohmann::json::parse(up);
    try {
      (void)parse_job_state(j.dump());
    } catch (const JobError& e) {
      return std::string(e.what());
    }
    return std::string("(none)");
  };
  EXPECT_EQ(error("[0, 0, 0]"), "\"up\" = [0,0,0] is not a direction [x, y, z]");
  EXPECT_EQ(error("[0, -1]"), "\"up\" = [0,-1] is not a direction [x, y, z]");
  EXPECT_EQ(error("\"down\""), "\"up\" = \"down\" is not a direction [x, y, z]");
}

// The fuse step of a job holding the cleaned reconstruction of the bundled head
// (tests/data/igea-recon-30k.ply, first camera frame, the person upright: true up about camera
// -y). Without an up the head frame starts from camera -y. A Kinect pitched 12 degrees sees the
// same upright head turned by that pitch R (about the camera's x axis, through its centre), and
// its accelerometer gives up = R (0, -1, 0); with that up in the job the head frame starts from it,
// and the symmetry keeps the nod (it only fixes the turn and the sideways tilt), so the up found in
// the camera frame is the tilted one. frame.json says which and where. Measured: 1.25 degrees
// from camera -y without a hint, 1.25 from the hint (and 12.0 from -y) with it.
TEST_F(Spool, TheJobsUpIsTheHeadFramesHint) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const config::BoothConfig cfg =
      config::default_booth_config(fs::path(BOOTH_TEST_DATA_DIR) / ".." / ".." / "config");
  const core::TriMesh upright = core::read_mesh(test::data_path("igea-recon-30k.ply"));
  JobStore store(dir_);
  auto fused_frame = [&](const Eigen::Matrix3d& pitch,
                         const std::optional<std::array<double, 3>>& up) {
    JobState s = store.create(1765584000, "rec.oni");
    s.done = Step::kCleaned;
    s.up = up;
    store.save(s);
    s = store.load(s.id);  // as a resumed job reads it
    const fs::path dir = store.job_dir(s.id);
    core::TriMesh head = upright;
    for (core::Vec3f& p : head.positions) p = (pitch * p.cast<double>()).cast<float>();
    core::write_mesh(dir / "head.ply", head);
    const std::atomic<bool> cancel{false};
    EXPECT_EQ(run_next_step(
                  s, dir, cfg, cancel, [](std::string_view, double) {}, nullptr),
              Step::kFused);
    return nlohmann::json::parse(storage::read_whole_file(dir / "frame.json"));
  };
  auto angle_deg = [](const nlohmann::json& a, const core::Vec3d& b) {
    const core::Vec3d v(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
    return std::atan2(v.cross(b).norm(), v.dot(b)) / kDeg;
  };
  const core::Vec3d camera_minus_y(0.0, -1.0, 0.0);

  const nlohmann::json plain = fused_frame(Eigen::Matrix3d::Identity(), std::nullopt);
  EXPECT_EQ(plain["up_source"], "camera -y");
  EXPECT_LT(angle_deg(plain["camera_up"], camera_minus_y), 3.0) << plain["camera_up"];

  const Eigen::Matrix3d pitch = Eigen::AngleAxisd(12.0 * kDeg, core::Vec3d::UnitX()).matrix();
  const core::Vec3d up = pitch * camera_minus_y;  // (0, -cos 12, -sin 12)
  const nlohmann::json tilted = fused_frame(pitch, std::array<double, 3>{up.x(), up.y(), up.z()});
  std::printf(
      "camera -y: up %.2f deg from -y; pitched 12 deg: up %.2f deg from the hint, %.2f from -y\n",
      angle_deg(plain["camera_up"], camera_minus_y), angle_deg(tilted["camera_up"], up),
      angle_deg(tilted["camera_up"], camera_minus_y));
  EXPECT_EQ(tilted["up_source"], "accelerometer");
  EXPECT_LT(angle_deg(tilted["camera_up"], up), 3.0) << tilted["camera_up"];
  EXPECT_GT(angle_deg(tilted["camera_up"], camera_minus_y), 9.0) << tilted["camera_up"];
  // In the booth's frame up is +y either way.
  EXPECT_NEAR(tilted["up"][1].get<double>(), 1.0, 1e-9);
}

TEST_F(Spool, ASpoolThatCannotBeMadeIsAnErrorThatNamesIt) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "file") << "x";
  try {
    JobStore store(dir_ / "file" / "spool");
    FAIL();
  } catch (const JobError& e) {
    EXPECT_NE(std::string(e.what()).find("spool: cannot create"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace booth::firmware

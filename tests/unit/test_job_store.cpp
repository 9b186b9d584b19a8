// The job journal in the spool (firmware/src/daemon/job_store.hpp): state files written whole,
// read back the same, and a job whose state file is damaged quarantined and reported, not dropped.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "booth/core/file_io.hpp"
#include "daemon/job_store.hpp"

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

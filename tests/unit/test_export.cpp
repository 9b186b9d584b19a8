// SPDX-License-Identifier: Apache-2.0
// The export step (firmware/src/daemon/pipeline.hpp, export_set) on a folder standing in for the
// stick: the reason each bad stick is refused with, as the LEDs show it, and the spool's set left
// as it was. The real file systems (FAT through fusefat, pulled, full, read-only, corrupt) are in
// tests/fault/stick.sh.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "booth/config/lod_ladder.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/storage/sha256.hpp"
#include "daemon/pipeline.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
namespace core = booth::core;
namespace storage = booth::storage;
using booth::firmware::export_set;
using booth::firmware::PipelineError;
using booth::ui::ErrorCode;

class Export : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "booth-export-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    root_ = tmpl;
    booth::config::LodLadder l;
    l.levels = {{"all", std::nullopt, 0.0, std::nullopt}, {"less", 320, 10.0, std::nullopt}};
    core::LodSetInfo info;
    info.set_id = "scan-1";
    info.created_utc = "2024-05-01T12:00:00Z";
    info.ladder = l;
    (void)core::write_lod_set(set_dir(), core::build_lod_set(booth::test::icosphere(3), l), info);
    manifest_sha_ = storage::sha256_file(set_dir() / "manifest.json");
    fs::create_directories(stick());
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  [[nodiscard]] fs::path set_dir() const { return root_ / "spool/scan-1/set"; }
  [[nodiscard]] fs::path stick() const { return root_ / "stick"; }
  [[nodiscard]] booth::device::StickOptions folder() const {
    booth::device::StickOptions o;
    o.media_root = stick();
    o.folder = true;
    return o;
  }
  // The code export_set refuses with, kNone when it exported.
  ErrorCode refusal(const booth::device::StickOptions& o, std::string* what = nullptr) {
    try {
      (void)export_set(set_dir(), o, "booth-avatars");
    } catch (const PipelineError& e) {
      if (what != nullptr) *what = e.what();
      return e.code();
    }
    return ErrorCode::kNone;
  }
  // The spool's set is never changed by a refused export.
  void expect_spool_intact() {
    EXPECT_EQ(storage::sha256_file(set_dir() / "manifest.json"), manifest_sha_);
    EXPECT_NO_THROW(core::verify_set(set_dir(), core::read_manifest(set_dir())));
  }

  fs::path root_;
  std::string manifest_sha_;
};

TEST_F(Export, AGoodStickTakesTheSet) {
  EXPECT_EQ(refusal(folder()), ErrorCode::kNone);
  const fs::path copy = stick() / "booth-avatars/scan-1";
  EXPECT_NO_THROW(core::verify_set(copy, core::read_manifest(copy)));
  EXPECT_EQ(core::read_index(stick() / "booth-avatars").sets.size(), 1u);
}

TEST_F(Export, NoStickIsStickMissing) {
  booth::device::StickOptions o = folder();
  o.media_root = root_ / "nowhere";
  EXPECT_EQ(refusal(o), ErrorCode::kStickMissing);
  expect_spool_intact();
}

TEST_F(Export, LinksAndGarbageAreStickUnusable) {
  fs::create_directories(root_ / "outside");
  fs::create_directory_symlink(root_ / "outside", stick() / "booth-avatars");
  std::string what;
  EXPECT_EQ(refusal(folder(), &what), ErrorCode::kStickUnusable);
  EXPECT_NE(what.find("is a symbolic link; the booth does not follow links on a stick"),
            std::string::npos)
      << what;
  EXPECT_TRUE(fs::is_empty(root_ / "outside"));
  fs::remove(stick() / "booth-avatars");

  fs::create_directories(stick() / "booth-avatars");
  std::ofstream(stick() / "booth-avatars/index.json") << "\x7f"
                                                      << "ELF garbage";
  EXPECT_EQ(refusal(folder(), &what), ErrorCode::kStickUnusable);
  EXPECT_NE(what.find("index.json: read index: not JSON"), std::string::npos) << what;
  EXPECT_FALSE(fs::exists(stick() / "booth-avatars/scan-1/manifest.json"));
  expect_spool_intact();

  // A file where the set's folder goes.
  fs::remove(stick() / "booth-avatars/index.json");
  std::ofstream(stick() / "booth-avatars/scan-1") << "a person's file";
  EXPECT_EQ(refusal(folder(), &what), ErrorCode::kStickUnusable);
  EXPECT_NE(what.find("exists and is not a folder"), std::string::npos) << what;
  fs::remove(stick() / "booth-avatars/scan-1");
  EXPECT_EQ(refusal(folder()), ErrorCode::kNone);  // the same stick, cleaned: exported
}

TEST_F(Export, ATamperedSpoolSetIsInternalNotTheSticksFault) {
  {
    std::fstream f(set_dir() / "lod1.glb", std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(100);
    const char c = static_cast<char>(f.get());
    f.seekp(100);
    f.put(static_cast<char>(c ^ 1));  // one bit flipped after the manifest was written
  }
  EXPECT_EQ(refusal(folder()), ErrorCode::kInternal);
  EXPECT_FALSE(fs::exists(stick() / "booth-avatars/scan-1/manifest.json"));
}

}  // namespace

// SPDX-License-Identifier: Apache-2.0
// The stick is a mount under the media root, found in the kernel's mount table
// (device/include/booth/device/storage.hpp).

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "booth/device/storage.hpp"

namespace booth::device {
namespace {

// Lines in proc(5)'s format: a root fs, an autofs trigger waiting for a stick, a FAT stick with
// a space in its label, a read-only stick and a mount elsewhere.
constexpr const char* kMountinfo =
    "22 1 8:2 / / rw,relatime shared:1 - ext4 /dev/sda2 rw\n"
    "40 22 0:35 / /media/booth rw,relatime shared:20 - autofs systemd-1 rw,fd=48\n"
    "41 40 8:17 / /media/booth/MY\\040STICK rw,nosuid,nodev shared:21 - vfat /dev/sdb1 "
    "rw,uid=998,gid=998\n"
    "42 40 8:33 / /media/booth/OLD ro,nosuid shared:22 - vfat /dev/sdc1 ro\n"
    "43 22 0:50 / /mnt/other rw - tmpfs tmpfs rw\n"
    "garbage line\n";

TEST(Storage, ParsesMountinfoAndDecodesEscapes) {
  const std::vector<MountEntry> m = parse_mountinfo(kMountinfo);
  ASSERT_EQ(m.size(), 5u);
  EXPECT_EQ(m[2].mount_point, "/media/booth/MY STICK");
  EXPECT_EQ(m[2].fs_type, "vfat");
  EXPECT_EQ(m[2].source, "/dev/sdb1");
  EXPECT_FALSE(m[2].read_only);
  EXPECT_TRUE(m[3].read_only);
}

class StickTable : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("booth-storage-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  StickOptions table(const std::string& text) {
    std::ofstream(dir_ / "mountinfo") << text;
    StickOptions o;
    o.media_root = "/media/booth";
    o.mountinfo = dir_ / "mountinfo";
    return o;
  }
  std::filesystem::path dir_;
};

TEST_F(StickTable, TheWritableStickUnderTheRootWinsAndAutofsIsNoStick) {
  const auto stick = find_stick(table(kMountinfo));
  ASSERT_TRUE(stick);
  EXPECT_EQ(stick->root, "/media/booth/MY STICK");
  EXPECT_FALSE(stick->read_only);
}

TEST_F(StickTable, OnlyTheAutomountTriggerMeansNoStick) {
  EXPECT_FALSE(
      find_stick(table("22 1 8:2 / / rw - ext4 /dev/sda2 rw\n"
                       "40 22 0:35 / /media/booth rw - autofs systemd-1 rw\n")));
}

TEST_F(StickTable, AReadOnlyStickIsReportedAsSuch) {
  const auto stick = find_stick(table("42 40 8:33 / /media/booth/OLD ro - vfat /dev/sdc1 ro\n"));
  ASSERT_TRUE(stick);
  EXPECT_TRUE(stick->read_only);
}

TEST_F(StickTable, APrefixIsNotAFolder) {
  EXPECT_FALSE(find_stick(table("41 40 8:17 / /media/boothX rw - vfat /dev/sdb1 rw\n")));
}

TEST_F(StickTable, AMissingTableIsAnErrorThatNamesIt) {
  StickOptions o;
  o.mountinfo = dir_ / "nope";
  try {
    (void)find_stick(o);
    FAIL();
  } catch (const StorageError& e) {
    EXPECT_NE(std::string(e.what()).find("nope: read mount table: No such file"),
              std::string::npos);
  }
}

TEST_F(StickTable, AFolderCanStandInForTheStick) {
  StickOptions o;
  o.media_root = dir_;
  o.folder = true;
  const auto stick = find_stick(o);
  ASSERT_TRUE(stick);
  EXPECT_EQ(stick->fs_type, "folder");
  EXPECT_GT(stick->total_bytes, 0u);
  o.media_root = dir_ / "absent";
  EXPECT_FALSE(find_stick(o));
}

}  // namespace
}  // namespace booth::device

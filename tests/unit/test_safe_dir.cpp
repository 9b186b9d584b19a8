// SPDX-License-Identifier: Apache-2.0
// The stick is untrusted (core/safe_dir.hpp, core/lod_library.hpp): the names the booth accepts,
// and links planted where the booth reads or writes, refused or replaced, never followed, with
// nothing outside the library changed.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "booth/config/lod_ladder.hpp"
#include "booth/core/lod.hpp"
#include "booth/core/lod_library.hpp"
#include "booth/storage/file_io.hpp"
#include "booth/storage/safe_dir.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
namespace core = booth::core;
namespace storage = booth::storage;
using storage::EntryKind;
using storage::SafeDir;

class Scratch {
 public:
  Scratch() {
    std::string tmpl = (fs::temp_directory_path() / "booth-safe-dir-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    root_ = tmpl;
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  [[nodiscard]] const fs::path& path() const { return root_; }

 private:
  fs::path root_;
};

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A small set (an icosphere, two levels) in `dir` under `id`.
void make_set(const fs::path& dir, const std::string& id) {
  booth::config::LodLadder l;
  l.levels = {{"all", std::nullopt, 0.0, std::nullopt}, {"less", 320, 10.0, std::nullopt}};
  const core::LodSet set = core::build_lod_set(booth::test::icosphere(3), l);
  core::LodSetInfo info;
  info.set_id = id;
  info.created_utc = "2024-05-01T12:00:00Z";
  info.ladder = l;
  (void)core::write_lod_set(dir, set, info);
}

// The errno of the FileError `f` throws, -1 for none, -2 for another exception.
template <typename F>
int file_errno(F&& f) {
  try {
    f();
  } catch (const storage::FileError& e) {
    return e.error_number();
  } catch (...) {
    return -2;
  }
  return -1;
}

template <typename F>
std::string error_text(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

TEST(SafeName, TheBoothsOwnNamesPass) {
  for (const char* name :
       {"booth-avatars", "scan-20261213-083100-1", "lod0.glb", "lods.glb", "manifest.json",
        "index.json", ".lock", "index.json.tmp", "thumb-0.png"}) {
    EXPECT_TRUE(storage::safe_name(name)) << name;
  }
  EXPECT_TRUE(storage::safe_name(std::string(255, 'a')));
}

TEST(SafeName, HostileNamesAreRefused) {
  for (const std::string& name :
       {std::string(), std::string("."), std::string(".."), std::string("../x"), std::string("a/b"),
        std::string("/etc"), std::string("line\nbreak"), std::string("tab\there"),
        std::string("esc\x1b[31m"), std::string("del\x7f"), std::string("nul\0x", 5),
        std::string(256, 'a')}) {
    EXPECT_FALSE(storage::safe_name(name)) << name;
  }
  EXPECT_TRUE(storage::safe_relative_path("booth-avatars"));
  EXPECT_TRUE(storage::safe_relative_path("booth/avatars"));
  for (const char* rel : {"", "/booth", "booth/../..", "booth//x", "booth/", "./booth", ".."}) {
    EXPECT_FALSE(storage::safe_relative_path(rel)) << rel;
  }
}

TEST(SafeDir, LinksAreRefusedNotFollowed) {
  const Scratch s;
  const fs::path stick = s.path() / "stick";
  const fs::path outside = s.path() / "outside";
  fs::create_directories(stick / "real");
  fs::create_directories(outside);
  write(outside / "secret", "outside the stick");
  fs::create_directory_symlink(outside, stick / "dirlink");
  fs::create_symlink(outside / "secret", stick / "filelink");

  const SafeDir root = SafeDir::open_root(stick);
  EXPECT_EQ(root.kind("dirlink"), EntryKind::kLink);
  EXPECT_EQ(root.kind("filelink"), EntryKind::kLink);
  EXPECT_EQ(root.kind("real"), EntryKind::kFolder);
  EXPECT_EQ(root.kind("nothing"), EntryKind::kMissing);

  // A link to a folder is not opened, not as the last name, not on the way, not created through.
  EXPECT_EQ(file_errno([&] { (void)root.open_dir("dirlink", false); }), ELOOP);
  EXPECT_EQ(file_errno([&] { (void)root.open_dir("dirlink", true); }), ELOOP);
  EXPECT_EQ(file_errno([&] { (void)root.open_dir("dirlink/sub", true); }), ELOOP);
  EXPECT_FALSE(fs::exists(outside / "sub"));
  EXPECT_TRUE(contains(error_text([&] { (void)root.open_dir("dirlink", false); }),
                       "is a symbolic link; the booth does not follow links on a stick"));
  // ".." and other names the booth does not use never reach the kernel.
  EXPECT_EQ(file_errno([&] { (void)root.open_dir("..", false); }), EINVAL);
  EXPECT_EQ(file_errno([&] { (void)root.open_dir("real/../..", false); }), EINVAL);
  EXPECT_EQ(file_errno([&] { (void)root.read_file("../outside/secret", 100); }), EINVAL);

  // A link to a file is not read or hashed.
  EXPECT_EQ(file_errno([&] { (void)root.read_file("filelink", 100); }), ELOOP);
  EXPECT_EQ(file_errno([&] { (void)root.sha256("filelink"); }), ELOOP);
  // Nor is a FIFO (which would hang a reader) or a folder.
  ASSERT_EQ(::mkfifo((stick / "fifo").c_str(), 0644), 0);
  EXPECT_EQ(file_errno([&] { (void)root.read_file("fifo", 100); }), 0);
  EXPECT_EQ(file_errno([&] { (void)root.read_file("real", 100); }), 0);

  // A write at a link's name replaces the link and leaves its target alone.
  root.write_file_atomically("filelink", "the booth's");
  EXPECT_EQ(root.kind("filelink"), EntryKind::kFile);
  EXPECT_EQ(read(stick / "filelink"), "the booth's");
  EXPECT_EQ(read(outside / "secret"), "outside the stick");
  // So does one at the temporary's name (a link planted at "<name>.tmp").
  fs::create_symlink(outside / "secret", stick / "a.tmp");
  root.write_file_atomically("a", "A");
  EXPECT_EQ(read(stick / "a"), "A");
  EXPECT_FALSE(fs::exists(stick / "a.tmp"));
  EXPECT_EQ(read(outside / "secret"), "outside the stick");
  // A hard link at the name: replaced, the other name keeps its bytes.
  write(stick / "hard-target", "keep me");
  fs::create_hard_link(stick / "hard-target", stick / "hard");
  write(s.path() / "spool-file", "copied");
  (void)root.copy_file_atomically(s.path() / "spool-file", "hard");
  EXPECT_EQ(read(stick / "hard"), "copied");
  EXPECT_EQ(read(stick / "hard-target"), "keep me");
  // The lock file is never followed either.
  fs::create_symlink(outside / "lock", stick / ".lock");
  EXPECT_EQ(file_errno([&] { (void)root.lock(".lock"); }), ELOOP);
  EXPECT_FALSE(fs::exists(outside / "lock"));
  // remove_file removes a link, never its target.
  root.remove_file("dirlink");
  EXPECT_FALSE(fs::exists(stick / "dirlink"));
  EXPECT_TRUE(fs::exists(outside / "secret"));
  root.remove_file("never-there");  // not an error
}

TEST(SafeDir, AFolderSwappedForALinkAfterItWasOpenedIsNotFollowed) {
  const Scratch s;
  const fs::path stick = s.path() / "stick";
  fs::create_directories(stick / "lib");
  fs::create_directories(s.path() / "outside");
  const SafeDir lib = SafeDir::open_root(stick).open_dir("lib", false);
  fs::rename(stick / "lib", stick / "moved");
  fs::create_directory_symlink(s.path() / "outside", stick / "lib");
  lib.write_file_atomically("x", "x");  // into the folder that was opened
  EXPECT_TRUE(fs::exists(stick / "moved/x"));
  EXPECT_TRUE(fs::is_empty(s.path() / "outside"));
}

// add_set_beneath on a stick where someone planted links and hostile names.
class HostileStick : public ::testing::Test {
 protected:
  void SetUp() override {
    stick_ = scratch_.path() / "stick";
    outside_ = scratch_.path() / "outside";
    fs::create_directories(stick_);
    fs::create_directories(outside_);
    make_set(scratch_.path() / "spool/set", "scan-1");
  }
  std::string add() {
    return error_text([&] {
      (void)core::add_set_beneath(stick_, "booth-avatars", scratch_.path() / "spool/set");
    });
  }
  int add_errno() {
    return file_errno([&] {
      (void)core::add_set_beneath(stick_, "booth-avatars", scratch_.path() / "spool/set");
    });
  }
  [[nodiscard]] bool outside_untouched() const { return fs::is_empty(outside_); }

  Scratch scratch_;
  fs::path stick_;
  fs::path outside_;
};

TEST_F(HostileStick, ACleanStickTakesTheSet) {
  EXPECT_EQ(add(), "(no error)");
  const core::LibraryIndex index = core::read_index_beneath(stick_, "booth-avatars");
  ASSERT_EQ(index.sets.size(), 1u);
  EXPECT_EQ(index.sets[0].path, "scan-1");
  EXPECT_NO_THROW(core::verify_set(stick_ / "booth-avatars/scan-1",
                                   core::read_manifest(stick_ / "booth-avatars/scan-1")));
  EXPECT_EQ(add(), "(no error)");  // again: a no-op
}

// The summary reads a set's manifest back as the export wrote it: beneath the stick's root.
TEST_F(HostileStick, TheManifestIsReadBackBeneathTheRoot) {
  EXPECT_EQ(add(), "(no error)");
  const core::LodManifest m = core::read_manifest_beneath(stick_, "booth-avatars", "scan-1");
  EXPECT_EQ(m.set_id, "scan-1");
  // A set folder swapped for a link to a copy elsewhere is refused, not followed.
  fs::rename(stick_ / "booth-avatars/scan-1", outside_ / "scan-1");
  fs::create_directory_symlink(outside_ / "scan-1", stick_ / "booth-avatars/scan-1");
  EXPECT_EQ(
      file_errno([&] { (void)core::read_manifest_beneath(stick_, "booth-avatars", "scan-1"); }),
      ELOOP);
  EXPECT_THROW((void)core::read_manifest_beneath(stick_, "booth-avatars", "../x"),
               core::LodLibraryError);
}

TEST_F(HostileStick, TheLibraryFolderALink) {
  fs::create_directory_symlink(outside_, stick_ / "booth-avatars");
  EXPECT_EQ(add_errno(), ELOOP);
  EXPECT_TRUE(outside_untouched());
  EXPECT_TRUE(contains(add(), "booth-avatars: open folder: is a symbolic link"));
  EXPECT_EQ(file_errno([&] { (void)core::read_index_beneath(stick_, "booth-avatars"); }), ELOOP);
}

TEST_F(HostileStick, TheSetFolderALink) {
  fs::create_directories(stick_ / "booth-avatars");
  fs::create_directory_symlink(outside_, stick_ / "booth-avatars/scan-1");
  EXPECT_TRUE(contains(add(), "booth-avatars/scan-1: add set: is a symbolic link"));
  EXPECT_TRUE(outside_untouched());
  EXPECT_FALSE(fs::exists(stick_ / "booth-avatars/index.json"));
}

TEST_F(HostileStick, TheIndexALink) {
  write(outside_ / "index.json", "{}");
  fs::create_directories(stick_ / "booth-avatars");
  fs::create_symlink(outside_ / "index.json", stick_ / "booth-avatars/index.json");
  EXPECT_TRUE(contains(add(), "index.json: read index: is a symbolic link"));
  EXPECT_EQ(read(outside_ / "index.json"), "{}");
  EXPECT_TRUE(fs::is_symlink(stick_ / "booth-avatars/index.json"));  // left as it was
}

TEST_F(HostileStick, FilesOfTheSetAreLinksOrHardLinks) {
  // A half-copied set whose files are links out of the stick: replaced, never written through.
  const fs::path set = stick_ / "booth-avatars/scan-1";
  fs::create_directories(set);
  write(outside_ / "victim", "victim");
  fs::create_symlink(outside_ / "victim", set / "lod0.glb");
  fs::create_symlink(outside_ / "victim", set / "lods.glb.tmp");
  fs::create_symlink(outside_ / "victim", set / "manifest.json");
  EXPECT_EQ(add(), "(no error)");
  EXPECT_EQ(read(outside_ / "victim"), "victim");
  EXPECT_FALSE(fs::is_symlink(set / "lod0.glb"));
  EXPECT_FALSE(fs::is_symlink(set / "manifest.json"));
  EXPECT_NO_THROW(core::verify_set(set, core::read_manifest(set)));
}

TEST_F(HostileStick, AnIndexNamingFoldersTheBoothNeverMakes) {
  fs::create_directories(stick_ / "booth-avatars");
  const std::string head = R"({"format": "booth-lod-library/1", "updated_utc": "x", "sets": [)";
  const std::string entry = R"({"set_id": "a", "path": "PATH", "created_utc": "t",
      "template": null, "mask_preset": null, "faces": [10], "manifest_sha256": "x"}]})";
  for (const std::string& path :
       {std::string("../../etc"), std::string("/etc"), std::string("b"), std::string("a\\nb")}) {
    std::string text = head + entry;
    text.replace(text.find("PATH"), 4, path);
    write(stick_ / "booth-avatars/index.json", text);
    const std::string what = add();
    EXPECT_TRUE(contains(what, "read index: sets[0].path: ")) << what;
    EXPECT_TRUE(contains(what, "is not the set's folder")) << what;
    EXPECT_EQ(read(stick_ / "booth-avatars/index.json"), text);  // not rewritten
  }
  EXPECT_FALSE(fs::exists(stick_ / "booth-avatars/scan-1/manifest.json"));
}

// "[0,0,...,0]" of `n` values.
std::string many_values(int n) {
  std::string text = "[";
  for (int i = 1; i < n; ++i) text += "0,";
  text += "0]";
  return text;
}

// A hostile index.json is refused by its parse's bounds, not by the memory it takes: 63 MB of
// brackets took boothd to 2.5 GB before the bounds (here 8 MB of them, and of an array of numbers).
TEST_F(HostileStick, AnIndexOfNestedBracketsOrCountlessValuesIsRefused) {
  fs::create_directories(stick_ / "booth-avatars");
  const std::pair<std::string, std::string> cases[] = {
      {std::string(8u << 20, '['), "nested deeper than 32 levels"},
      {R"({"format": "booth-lod-library/1", "sets": [)" + std::string(4u << 20, '0') + "]}",
       "not JSON"},
      {many_values(400000), "holds more than 320000 values"}};
  for (const auto& [text, reason] : cases) {
    write(stick_ / "booth-avatars/index.json", text);
    const std::string what = add();
    EXPECT_TRUE(contains(what, "index.json: read index: " + reason)) << what.substr(0, 200);
    EXPECT_EQ(fs::file_size(stick_ / "booth-avatars/index.json"), text.size());  // not rewritten
  }
  EXPECT_FALSE(fs::exists(stick_ / "booth-avatars/scan-1/manifest.json"));
}

// An index listing more sets than a library holds is refused when read (its entries valid).
TEST_F(HostileStick, AnIndexOfMoreSetsThanALibraryHoldsIsRefused) {
  fs::create_directories(stick_ / "booth-avatars");
  std::string text = R"({"format": "booth-lod-library/1", "updated_utc": "x", "sets": [)";
  for (std::size_t i = 0; i <= core::kMaxLibrarySets; ++i) {
    std::string id = "s";
    id += std::to_string(i);  // (not "s" + to_string: g++ 12's -Wrestrict false positive)
    if (i > 0) text += ",";
    text += R"({"set_id": ")";
    text += id;
    text += R"(", "path": ")";
    text += id;
    text += R"(", "created_utc": "t", "template": null, "mask_preset": null, "faces": [10],
            "manifest_sha256": "x"})";
  }
  text += "]}";
  write(stick_ / "booth-avatars/index.json", text);
  const std::string what = add();
  EXPECT_TRUE(contains(what, "read index: sets: lists 10001 sets, more than a library holds"))
      << what;
}

TEST_F(HostileStick, AManifestListingHostileNamesIsNotTheBooths) {
  // A stick's copy whose manifest lists a name outside the folder: not a whole copy; redone.
  const fs::path set = stick_ / "booth-avatars/scan-1";
  fs::create_directories(set);
  write(set / "manifest.json",
        R"({"format": "booth-lod-set/1", "set_id": "scan-1", "created_utc": "t",
            "template": null, "mask_preset": null, "levels": [{"faces": 1}],
            "files": [{"path": "../../outside/x", "bytes": 1, "sha256": ")" +
            std::string(64, 'a') + R"("}]})");
  EXPECT_EQ(add(), "(no error)");
  EXPECT_TRUE(outside_untouched());
  EXPECT_NO_THROW(core::verify_set(set, core::read_manifest(set)));
}

TEST_F(HostileStick, ALibraryFolderNameOutsideTheStickIsRefused) {
  for (const char* library : {"../outside", "/tmp", "a/../../outside", "", "line\nbreak"}) {
    const std::string what = error_text(
        [&] { (void)core::add_set_beneath(stick_, library, scratch_.path() / "spool/set"); });
    EXPECT_TRUE(contains(what, "is not a relative path of plain names")) << what;
  }
  EXPECT_TRUE(outside_untouched());
}

// A temporary registered for removal on a signal, and a signal while termination is deferred
// (storage::DeferredTermination): the process lives on until the guard goes, then the temporary is
// removed and the process ends by the signal. In a child, which the signal ends.
TEST(DeferredTermination, ASignalWaitsForTheGuardThenRemovesTheTemporary) {
  const booth::test::ScratchDir scratch("deferred-termination-");
  const fs::path& dir = scratch.path;
  const fs::path temp = dir / "partial.tmp";
  const fs::path reached = dir / "reached";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const storage::TemporaryFile remove_temp(temp);
    std::ofstream(temp) << "partial";
    {
      const storage::DeferredTermination hold;
      ::raise(SIGTERM);
      // Still alive, and the temporary still there: the guard holds the signal.
      if (fs::exists(temp)) std::ofstream(reached) << "held";
    }
    ::_exit(0);  // not reached: the guard's end acts on the signal
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child exited " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_TRUE(fs::exists(reached)) << "the signal was not held";
  EXPECT_FALSE(fs::exists(temp)) << "the temporary outlived the signal";
}

}  // namespace

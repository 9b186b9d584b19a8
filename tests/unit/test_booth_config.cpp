// SPDX-License-Identifier: Apache-2.0
// The booth's settings (config/include/booth/config/booth_config.hpp): defaults, the file, the
// overrides, and the messages a technician reads when a value is wrong.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "booth/config/booth_config.hpp"

namespace booth::config {
namespace {

const std::filesystem::path kData =
    std::filesystem::path(BOOTH_TEST_DATA_DIR) / ".." / ".." / "config";

std::string error_of(const std::string& text) {
  BoothConfig c = default_booth_config(kData);
  try {
    apply_booth_config_text(c, text, "booth.toml", "/etc/booth");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(BoothConfig, DefaultsResolvePresetsInTheDataFolder) {
  const BoothConfig c = default_booth_config(kData);
  EXPECT_EQ(c.pipeline.ladder, (kData / "ladders/crowd.toml").lexically_normal());
  EXPECT_EQ(c.camera.width, 640);
  EXPECT_EQ(c.storage.spool, "/var/lib/booth/spool");
  EXPECT_NO_THROW(check_booth_config(c));  // the shipped presets exist
}

TEST(BoothConfig, FileOverridesOnlyWhatItSets) {
  BoothConfig c = default_booth_config(kData);
  apply_booth_config_text(c,
                          "log_level = \"debug\"\n[camera]\nwidth = 320\nheight = 240\n"
                          "[gpio]\nbutton = 27\nleds = [\"GPIO5\", 6, \"GPIO13\"]\n"
                          "[storage]\nspool = \"spool\"\n",
                          "booth.toml", "/etc/booth");
  EXPECT_EQ(c.log_level, "debug");
  EXPECT_EQ(c.camera.width, 320);
  EXPECT_EQ(c.camera.capture_seconds, 12.0);  // untouched
  EXPECT_EQ(c.gpio.button, "27");
  EXPECT_EQ(c.gpio.leds, (std::vector<std::string>{"GPIO5", "6", "GPIO13"}));
  EXPECT_EQ(c.storage.spool, "/etc/booth/spool");  // relative to the file's folder
}

TEST(BoothConfig, ErrorsNamePlaceKeyValueAndReason) {
  EXPECT_EQ(error_of("[camera]\nwidth = 500\n"),
            "booth.toml:2:9: camera.width = 500: must be one of 320, 640");
  EXPECT_EQ(error_of("[pipeline]\ntexture_size = 300\n"),
            "booth.toml:2:16: pipeline.texture_size = 300: must be one of 0, 256, 512, 1024, "
            "2048, 4096");
  EXPECT_EQ(error_of("[camera]\nwidht = 320\n"),
            "booth.toml:2:1: camera.widht = 320: unknown key (accepted in [camera]: backend, uri, "
            "width, height, capture_seconds, frame_timeout_ms, restarts)");
  EXPECT_EQ(error_of("[memory]\nbudget_mb = \"lots\"\n"),
            "booth.toml:2:13: memory.budget_mb = \"lots\": must be an integer");
  EXPECT_EQ(error_of("[gpio]\nleds = [1, 2]\n"),
            "booth.toml:2:8: gpio.leds = [1, 2]: must be an array of 3 lines");
  EXPECT_EQ(error_of("[recon]\nvoxel_mm = 0.1\n"),
            "booth.toml:2:12: recon.voxel_mm = 0.1: must be from 0.5 to 20.0");
  EXPECT_NE(error_of("[cameras]\nwidth = 320\n").find("booth.toml:1:2: cameras = "),
            std::string::npos);
  EXPECT_NE(error_of("[camera\n").find("booth.toml:1:"), std::string::npos);
  EXPECT_NE(error_of("camera = 3\n").find("camera = 3: must be a table"), std::string::npos);
}

// A line given as a string of digits is an offset, as boothd reads it: the same range as an integer
// (the fuzzer's "11111105" was accepted, then written back as an integer the file refuses, and
// boothd's std::stoi would have thrown on a longer one), and "007" is kept as "7".
TEST(BoothConfig, ALineOfDigitsIsAnOffsetInRange) {
  EXPECT_EQ(error_of("[gpio]\nbutton = \"11111105\"\n"),
            "booth.toml:2:10: gpio.button = \"11111105\": an offset must be 0 to 1023");
  EXPECT_EQ(error_of("[gpio]\nbutton = \"99999999999999999999999\"\n"),
            "booth.toml:2:10: gpio.button = \"99999999999999999999999\": an offset must be 0 to "
            "1023");
  BoothConfig c = default_booth_config(kData);
  apply_booth_config_text(c, "[gpio]\nbutton = \"007\"\nleds = [\"5\", 6, \"GPIO13\"]\n", "b.toml",
                          "/");
  EXPECT_EQ(c.gpio.button, "7");
  EXPECT_EQ(c.gpio.leds, (std::vector<std::string>{"5", "6", "GPIO13"}));
  BoothConfig back = default_booth_config(kData);
  apply_booth_config_text(back, to_toml(c), "again.toml", "/");
  EXPECT_TRUE(back == c);
}

// storage.library is a folder below the stick's root, refused at start with its place in the file
// (it was accepted and failed only after a whole scan, on every stick).
TEST(BoothConfig, TheLibraryFolderStaysOnTheStick) {
  for (const std::string bad : {"../escape", "/abs", "a/../b", ".", "a//b", "./a", ""}) {
    EXPECT_EQ(error_of("[storage]\nlibrary = \"" + bad + "\"\n"),
              "booth.toml:2:11: storage.library = \"" + bad + "\": \"" + bad +
                  "\" must be a folder below the stick's root: plain names joined by '/' (no '.', "
                  "'..', empty or absolute part, no control character)");
  }
  BoothConfig c = default_booth_config(kData);
  apply_booth_config_text(c, "[storage]\nlibrary = \"scans/booth-avatars\"\n", "b.toml", "/");
  EXPECT_EQ(c.storage.library, "scans/booth-avatars");
  EXPECT_THROW(apply_booth_override(c, "storage.library=../escape", "/"), ConfigError);
}

// The spool and the media root apart: the same folder, a spool on the stick, the media root in the
// spool are refused (the next start moved the stick's library into the spool's quarantine/).
TEST(BoothConfig, TheSpoolAndTheMediaRootAreApart) {
  const std::pair<std::string, std::string> overlapping[] = {
      {"/srv/booth", "/srv/booth"},
      {"/media/booth/stick/spool", "/media/booth"},
      {"/var/spool/booth", "/var/spool/booth/media"},
      {"/srv/booth/", "/srv/booth"},
      {"/srv/a/../booth", "/srv/booth/m"}};
  for (const auto& [spool, media] : overlapping) {
    BoothConfig c = default_booth_config(kData);
    c.storage.spool = spool;
    c.storage.media_root = media;
    try {
      check_booth_config(c);
      ADD_FAILURE() << spool << " and " << media << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("must not be the same folder or one inside the other"),
                std::string::npos)
          << e.what();
    }
  }
  BoothConfig c = default_booth_config(kData);
  c.storage.spool = "/var/spool/booth";
  c.storage.media_root = "/media/booth";
  EXPECT_NO_THROW(check_booth_config(c));
  c.storage.spool = "/srv/booth-spool";  // a sibling whose name starts with the other's
  c.storage.media_root = "/srv/booth";
  EXPECT_NO_THROW(check_booth_config(c));
}

TEST(BoothConfig, ABadFileChangesNothing) {
  BoothConfig c = default_booth_config(kData);
  const BoothConfig before = c;
  EXPECT_THROW(apply_booth_config_text(c, "[camera]\nwidth = 320\nheight = 7\n", "b.toml", "/"),
               ConfigError);
  EXPECT_EQ(c, before);
}

TEST(BoothConfig, OverridesTakeTomlOrAPlainString) {
  BoothConfig c = default_booth_config(kData);
  apply_booth_override(c, "camera.width=320", "/work");
  apply_booth_override(c, "storage.spool=spool-here", "/work");
  apply_booth_override(c, "camera.uri=booth-virtual-kinect:/tmp/vk.conf", "/work");
  apply_booth_override(c, "gpio.active_low=false", "/work");
  EXPECT_EQ(c.gpio.button_bias, "pull-up");
  apply_booth_override(c, "gpio.button_bias=as-is", "/work");
  EXPECT_EQ(c.gpio.button_bias, "as-is");
  EXPECT_THROW(apply_booth_override(c, "gpio.button_bias=up", "/work"), ConfigError);
  EXPECT_EQ(c.camera.width, 320);
  EXPECT_EQ(c.storage.spool, "/work/spool-here");
  EXPECT_EQ(c.camera.uri, "booth-virtual-kinect:/tmp/vk.conf");
  EXPECT_FALSE(c.gpio.active_low);
  try {
    apply_booth_override(c, "camera.colour=1", "/");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--set camera.colour=1: unknown key \"camera.colour\""),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(apply_booth_override(c, "camera.width", "/"), ConfigError);
  EXPECT_THROW(apply_booth_override(c, "camera.width=99", "/"), ConfigError);
}

TEST(BoothConfig, RelationsAndPresetFilesAreChecked) {
  BoothConfig c = default_booth_config(kData);
  c.recon.crop_near_m = 2.0;
  c.recon.crop_far_m = 1.0;
  EXPECT_THROW(check_booth_config(c), ConfigError);
  c = default_booth_config(kData);
  c.camera.width = 320;  // height still 480
  EXPECT_THROW(check_booth_config(c), ConfigError);
  c = default_booth_config(kData);
  c.pipeline.ladder = "/nonexistent/ladder.toml";
  try {
    check_booth_config(c);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "pipeline.ladder = \"/nonexistent/ladder.toml\": no such file");
  }
}

TEST(BoothConfig, DisplayIsAutoByDefaultAndChecked) {
  BoothConfig c = default_booth_config(kData);
  EXPECT_EQ(c.display.enabled, "auto");
  EXPECT_EQ(c.display.device, "");
  apply_booth_config_text(c, "[display]\nenabled = \"on\"\ndevice = \"/dev/dri/card1\"\n",
                          "booth.toml", "/etc/booth");
  EXPECT_EQ(c.display.enabled, "on");
  EXPECT_EQ(c.display.device, "/dev/dri/card1");
  EXPECT_NO_THROW(check_booth_config(c));
  apply_booth_override(c, "display.enabled=off", "/");
  EXPECT_EQ(c.display.enabled, "off");
  EXPECT_EQ(error_of("[display]\nenabled = true\n"),
            "booth.toml:2:11: display.enabled = true: must be a string");
  EXPECT_EQ(error_of("[display]\nenabled = \"yes\"\n"),
            "booth.toml:2:11: display.enabled = \"yes\": must be one of auto, on, off");
  c.display.device = "/dev/fb0";
  try {
    check_booth_config(c);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "display.device = \"/dev/fb0\": must be a DRM card, /dev/dri/cardN, or empty for "
                 "the first connected one");
  }
}

TEST(BoothConfig, PrintedSettingsReadBackToTheSame) {
  BoothConfig c = default_booth_config(kData);
  apply_booth_override(c, "camera.width=320", "/");
  apply_booth_override(c, "camera.height=240", "/");
  apply_booth_override(c, "gpio.button=17", "/");
  apply_booth_override(c, "display.device=/dev/dri/card2", "/");
  // A body of the library reads back as the same name, found in the reading booth's library.
  BoothConfig back = default_booth_config("/elsewhere");
  apply_booth_config_text(back, to_toml(c), "printed.toml", "/");
  EXPECT_EQ(back.pipeline.body, "female");
  EXPECT_EQ(back.pipeline.body_template, "/elsewhere/bodies/female/female.toml");
  // Everything else, a template of one's own included, reads back to the same (the library folder
  // is the installation's, not a setting).
  apply_booth_override(c, "pipeline.body_template=/etc/booth/bodies/mine/mine.toml", "/");
  EXPECT_EQ(c.pipeline.body, "");
  const std::string text = to_toml(c);
  back = default_booth_config("/elsewhere");
  apply_booth_config_text(back, text, "printed.toml", "/");
  back.pipeline.body_library = c.pipeline.body_library;
  EXPECT_EQ(back, c) << text;
}

TEST(BoothConfig, TheShippedFileIsValid) {
  BoothConfig c = default_booth_config(kData);
  apply_booth_config_file(c, kData / "booth.toml");
  EXPECT_NO_THROW(check_booth_config(c));
}

}  // namespace
}  // namespace booth::config

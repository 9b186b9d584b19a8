// SPDX-License-Identifier: Apache-2.0
// The attached display (ui/display.hpp): the choices that need no screen (mode, card, placement,
// the depth preview's picture, the probe of a folder without cards), and, where a /dev/dri card
// has a connected screen, a picture shown on it.

#include "booth/ui/display.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

namespace {

using booth::ui::CardInfo;
using booth::ui::DisplayMode;

TEST(Display, PreferredModeFirstThenLargestThenFastest) {
  const std::vector<DisplayMode> modes = {
      {1280, 720, 60, false, "1280x720"},
      {1920, 1080, 30, false, "1920x1080"},
      {1920, 1080, 60, false, "1920x1080"},
      {1024, 600, 60, true, "1024x600"},  // the panel's native mode
  };
  EXPECT_EQ(booth::ui::choose_mode(modes), 3u);
  const std::vector<DisplayMode> no_preferred(modes.begin(), modes.begin() + 3);
  EXPECT_EQ(booth::ui::choose_mode(no_preferred), 2u);  // 1920x1080 at 60 beats it at 30
  EXPECT_EQ(booth::ui::choose_mode({}), std::nullopt);
}

TEST(Display, CardIsTheConfiguredOneOrTheFirstConnected) {
  std::vector<CardInfo> cards(3);
  cards[0].path = "/dev/dri/card0";  // a render-only GPU: no connector connected
  cards[1].path = "/dev/dri/card1";
  cards[1].connected = true;
  cards[1].connector = "HDMI-A-1";
  cards[1].modes = {{1920, 1080, 60, true, "1920x1080"}};
  cards[2].path = "/dev/dri/card2";
  cards[2].connected = true;
  cards[2].connector = "DSI-1";
  EXPECT_EQ(booth::ui::choose_card(cards, ""), 1u);
  EXPECT_EQ(booth::ui::choose_card(cards, "/dev/dri/card2"), 2u);
  EXPECT_EQ(booth::ui::choose_card(cards, "/dev/dri/card0"), std::nullopt);  // nothing on it
  EXPECT_EQ(booth::ui::choose_card(cards, "/dev/dri/card7"), std::nullopt);
  EXPECT_EQ(booth::ui::describe_cards(cards), "/dev/dri/card1 HDMI-A-1 (1 mode)");
  cards[1].connected = cards[2].connected = false;
  cards[2].error = "not a KMS device: Operation not supported";
  EXPECT_EQ(booth::ui::describe_cards(cards),
            "no /dev/dri card with a connected connector (card0: no connector connected; card1: "
            "no connector connected; card2: not a KMS device: Operation not supported)");
  EXPECT_EQ(booth::ui::describe_cards({}), "no /dev/dri card with a connected connector (no card)");
}

TEST(Display, PictureFitsCentredWithItsAspect) {
  // A 16:9 frame on a 4:3 screen: full width, bars above and below.
  const auto a = booth::ui::fit_picture(960, 540, 1024, 768);
  EXPECT_EQ(a.x, 0);
  EXPECT_EQ(a.width, 1024);
  EXPECT_EQ(a.height, 576);  // 540 * 1024 / 960
  EXPECT_EQ(a.y, 96);        // (768 - 576) / 2
  // A 640x480 depth frame on a 1920x1080 screen: full height, bars left and right.
  const auto b = booth::ui::fit_picture(640, 480, 1920, 1080);
  EXPECT_EQ(b.height, 1080);
  EXPECT_EQ(b.width, 1440);
  EXPECT_EQ(b.x, 240);
  EXPECT_EQ(b.y, 0);
  EXPECT_THROW((void)booth::ui::fit_picture(0, 10, 100, 100), std::invalid_argument);
}

TEST(Display, DepthPreviewNearIsBrightFarAndMissingAreBlack) {
  // One row: no reading, nearer than near, near, half way, far, beyond far.
  const std::vector<std::uint16_t> depth = {0, 300, 400, 950, 1500, 2500};
  const booth::ui::Image img = booth::ui::depth_preview(depth, 6, 1, 400, 1500);
  const int expected[] = {0, 255, 255, 152, 48, 0};  // 255 - 207 * t; t = 0.5 gives 151.5 -> 152
  for (int x = 0; x < 6; ++x) {
    EXPECT_EQ(img.pixel(x, 0)[0], expected[x]) << "x " << x;
    EXPECT_EQ(img.pixel(x, 0)[1], img.pixel(x, 0)[0]);
    EXPECT_EQ(img.pixel(x, 0)[3], 255);
  }
  EXPECT_THROW((void)booth::ui::depth_preview(depth, 5, 1, 400, 1500), std::invalid_argument);
  EXPECT_THROW((void)booth::ui::depth_preview(depth, 6, 1, 1500, 400), std::invalid_argument);
}

TEST(Display, ProbeOfAFolderWithoutKmsCards) {
  EXPECT_TRUE(booth::ui::probe_cards("/nonexistent/dri").empty());
  // A file called card0 that is no DRM device: listed, not connected, with the reason.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("booth-dri-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "card0") << "not a device";
  std::ofstream(dir / "renderD128") << "not a card";
  const std::vector<CardInfo> cards = booth::ui::probe_cards(dir);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(cards.size(), 1u);
  EXPECT_EQ(cards[0].path.filename(), "card0");
  EXPECT_FALSE(cards[0].connected);
  EXPECT_NE(cards[0].error.find("not a KMS device"), std::string::npos) << cards[0].error;
  EXPECT_EQ(booth::ui::choose_card(cards, ""), std::nullopt);
  CardInfo none;
  none.path = "/dev/dri/card9";
  EXPECT_THROW(booth::ui::Display{none}, booth::ui::DisplayError);
}

// The hardware: a picture on the first connected screen, then black. Skips where there is none.
TEST(DisplayHardware, ShowsPicturesOnTheConnectedScreen) {
  const std::vector<CardInfo> cards = booth::ui::probe_cards();
  const auto card = booth::ui::choose_card(cards, "");
  if (!card) GTEST_SKIP() << booth::ui::describe_cards(cards);
  booth::ui::Display display(cards[*card]);
  EXPECT_GT(display.width(), 0);
  EXPECT_GT(display.height(), 0);
  booth::ui::Image picture(320, 240, 40, 120, 200);
  display.show(picture);
  display.wait_shown();
  display.show(booth::ui::Image(640, 480, 200, 60, 40));
  display.wait_shown();
  EXPECT_GE(display.shown(), 2u);  // black first, then the pictures (a replaced one is skipped)
  std::printf("shown on %s\n", display.description().c_str());
}

}  // namespace

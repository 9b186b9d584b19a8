// SPDX-License-Identifier: Apache-2.0
#pragma once
// An attached screen, optional (issue 6 section 2): where the board has a display, boothd shows
// the live depth preview while capturing and the contact sheet when done, through KMS; absent a
// display it does nothing.
//
// The screen: the first /dev/dri/card* (or display.device) with a connected connector, at the
// connector's preferred mode (else its largest, then fastest), driven by KMS (libdrm) with a GBM
// surface and an OpenGL ES context on it (EGL's GBM platform): each picture is a texture drawn
// scaled to fit (aspect kept, centred on black), then page-flipped. One thread of its own owns the
// card, the surface and the context; show() from any thread hands the latest picture over and
// returns (a picture still waiting is replaced: the screen never falls behind the camera). The CRTC
// is set back as it was when the Display ends. src/display_kms.cpp is the one libdrm and GBM user.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/errors.hpp"
#include "booth/ui/image.hpp"

namespace booth::ui {

// A connected display that cannot be driven: what() names the card, the step and the reason,
// e.g. "display /dev/dri/card0: drmModeSetCrtc: Permission denied".
class DisplayError : public booth::DeviceError {
 public:
  using booth::DeviceError::DeviceError;
};

// One mode a connector offers.
struct DisplayMode {
  int width = 0, height = 0;  // pixels
  int refresh_hz = 0;
  bool preferred = false;  // the monitor's native mode (EDID)
  std::string name;        // "1920x1080"
};

// The mode to drive: the first preferred one; without one the largest area, then the highest
// refresh rate. nullopt for no modes.
[[nodiscard]] std::optional<std::size_t> choose_mode(std::span<const DisplayMode> modes);

// What a card offers: its first connected connector that has modes, if any.
struct CardInfo {
  std::filesystem::path path;  // /dev/dri/card0
  bool connected = false;      // a connector with a screen and at least one mode
  std::uint32_t connector_id = 0;
  std::string connector;           // "HDMI-A-1"
  std::vector<DisplayMode> modes;  // the connected connector's
  std::string error;               // why the card could not be read (then connected is false)
};

// The card to use: `device` when it is set (and connected), else the first connected card in
// `cards` (which probe_cards sorts by name). nullopt when there is none.
[[nodiscard]] std::optional<std::size_t> choose_card(std::span<const CardInfo> cards,
                                                     std::string_view device);

// Reads every card*  in `dri_dir` (sorted by name) through libdrm: its connectors' state and the
// connected one's modes. A missing folder gives no cards; a card that cannot be opened or is not a
// KMS device is listed with `error` set. Never throws for the cards' state.
[[nodiscard]] std::vector<CardInfo> probe_cards(const std::filesystem::path& dri_dir = "/dev/dri");

// One line for the log: "no /dev/dri card with a connected connector (card0: no connector
// connected; card1: not a KMS device: ...)" or "/dev/dri/card0 HDMI-A-1 (3 modes)".
[[nodiscard]] std::string describe_cards(std::span<const CardInfo> cards);

// Where a width x height picture goes on a screen: scaled to fit, aspect ratio kept, centred;
// pixels, origin at the screen's top left. Sizes must be positive.
struct Placement {
  int x = 0, y = 0, width = 0, height = 0;
};
[[nodiscard]] Placement fit_picture(int width, int height, int screen_width, int screen_height);

// The live depth preview's picture of one depth frame (millimetres, row-major, top row first, 0 =
// no reading): near_mm white fading to far_mm dark grey, nearer than near_mm white, no reading and
// farther than far_mm black, so the subject stands out in front of the room. Throws
// std::invalid_argument when depth_mm.size() != width * height or near_mm >= far_mm.
[[nodiscard]] Image depth_preview(std::span<const std::uint16_t> depth_mm, int width, int height,
                                  int near_mm, int far_mm);

class Display {
 public:
  // Opens `card` (which probe_cards found connected), sets its chosen mode on a CRTC the
  // connector can use, and makes a GBM surface and a GLES context on it, all on the display's own
  // thread. Throws DisplayError naming the step that failed.
  explicit Display(const CardInfo& card);
  // Shows black, sets the CRTC back as it was, and releases the card.
  ~Display();
  Display(const Display&) = delete;
  Display& operator=(const Display&) = delete;

  // Queues `picture` to be shown (scaled to fit, centred on black) and returns; a picture not yet
  // shown is replaced. An empty picture shows black. Thread-safe.
  void show(Image picture);
  // Waits until every queued picture is on the screen (page flip done). Rethrows the first
  // DisplayError the display thread met.
  void wait_shown();
  // Pictures page-flipped so far.
  [[nodiscard]] std::size_t shown() const;

  [[nodiscard]] int width() const;
  [[nodiscard]] int height() const;
  [[nodiscard]] const std::string& description()
      const;  // "/dev/dri/card0 HDMI-A-1 1920x1080 60 Hz"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace booth::ui

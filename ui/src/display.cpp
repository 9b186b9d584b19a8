// SPDX-License-Identifier: Apache-2.0
// The attached display's choices that need no display: the mode, the card, the picture's place
// and the depth preview's colours. See display.hpp.

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "booth/ui/display.hpp"

namespace booth::ui {

std::optional<std::size_t> choose_mode(std::span<const DisplayMode> modes) {
  for (std::size_t i = 0; i < modes.size(); ++i) {
    if (modes[i].preferred) return i;
  }
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < modes.size(); ++i) {
    if (!best) {
      best = i;
      continue;
    }
    const DisplayMode& a = modes[i];
    const DisplayMode& b = modes[*best];
    const long area_a = long(a.width) * a.height, area_b = long(b.width) * b.height;
    if (area_a > area_b || (area_a == area_b && a.refresh_hz > b.refresh_hz)) best = i;
  }
  return best;
}

std::optional<std::size_t> choose_card(std::span<const CardInfo> cards, std::string_view device) {
  for (std::size_t i = 0; i < cards.size(); ++i) {
    if (!cards[i].connected) continue;
    if (device.empty() || cards[i].path == std::filesystem::path(device)) return i;
  }
  return std::nullopt;
}

std::string describe_cards(std::span<const CardInfo> cards) {
  for (const CardInfo& c : cards) {
    if (c.connected) {
      return c.path.string() + " " + c.connector + " (" + std::to_string(c.modes.size()) + " mode" +
             (c.modes.size() == 1 ? "" : "s") + ")";
    }
  }
  std::string out = "no /dev/dri card with a connected connector";
  if (cards.empty()) return out + " (no card)";
  out += " (";
  for (std::size_t i = 0; i < cards.size(); ++i) {
    out += (i ? "; " : "") + cards[i].path.filename().string() + ": " +
           (cards[i].error.empty() ? "no connector connected" : cards[i].error);
  }
  return out + ")";
}

Placement fit_picture(int width, int height, int screen_width, int screen_height) {
  if (width <= 0 || height <= 0 || screen_width <= 0 || screen_height <= 0) {
    throw std::invalid_argument("fit picture: sizes must be positive: " + std::to_string(width) +
                                "x" + std::to_string(height) + " on " +
                                std::to_string(screen_width) + "x" + std::to_string(screen_height));
  }
  // The larger scale that keeps both sides inside, compared exactly in integers.
  Placement p;
  if (std::int64_t(width) * screen_height >= std::int64_t(height) * screen_width) {
    p.width = screen_width;
    p.height = static_cast<int>(
        std::max<std::int64_t>(1, (std::int64_t(height) * screen_width + width / 2) / width));
  } else {
    p.height = screen_height;
    p.width = static_cast<int>(
        std::max<std::int64_t>(1, (std::int64_t(width) * screen_height + height / 2) / height));
  }
  p.x = (screen_width - p.width) / 2;
  p.y = (screen_height - p.height) / 2;
  return p;
}

Image depth_preview(std::span<const std::uint16_t> depth_mm, int width, int height, int near_mm,
                    int far_mm) {
  if (width <= 0 || height <= 0 || depth_mm.size() != std::size_t(width) * std::size_t(height)) {
    throw std::invalid_argument("depth preview: " + std::to_string(depth_mm.size()) +
                                " depths for a " + std::to_string(width) + "x" +
                                std::to_string(height) + " frame");
  }
  if (near_mm < 0 || near_mm >= far_mm) {
    throw std::invalid_argument("depth preview: near " + std::to_string(near_mm) + " mm, far " +
                                std::to_string(far_mm) + " mm: near must be below far");
  }
  Image out(width, height, 0, 0, 0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const int d = depth_mm[std::size_t(y) * std::size_t(width) + std::size_t(x)];
      if (d == 0 || d > far_mm) continue;  // no reading, or the room behind: black
      // 255 at near_mm and nearer, falling linearly to 48 at far_mm.
      const double t = d <= near_mm ? 0.0 : double(d - near_mm) / double(far_mm - near_mm);
      const auto v = static_cast<std::uint8_t>(std::lround(255.0 - 207.0 * t));
      std::uint8_t* p = out.pixel(x, y);
      p[0] = p[1] = p[2] = v;
    }
  }
  return out;
}

}  // namespace booth::ui

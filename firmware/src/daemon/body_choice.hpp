// SPDX-License-Identifier: Apache-2.0
#pragma once
// The visitor's choice of body at the booth (ui/README.md, "Choosing a body"): the bodies of
// pipeline.bodies in order, the default (pipeline.body) each visitor starts from, the body chosen
// for the next scan with the body button, and when it was chosen. Pure state: the daemon feeds it
// presses, scan starts and the time, and shows and logs what it returns.

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "booth/config/booth_config.hpp"

namespace booth::firmware {

class BodyChoice {
 public:
  using Clock = std::chrono::steady_clock;

  // The choices and the default from the settings (check_booth_config made sure the default is
  // one of them); no choices: nothing to choose, the settings' body for every scan.
  explicit BodyChoice(const config::PipelineSettings& pipeline);

  // A press of the body button at `now`: the next body, round. Its place in the list (1 = the
  // first) is what the ready LED blinks. nullopt with fewer than two bodies.
  std::optional<std::size_t> next(Clock::time_point now);

  // A scan starts: the body chosen for it ("" without choices), and the default again for the
  // next visitor.
  std::string take_for_scan();

  // A choice nobody started a scan with goes back to the default `timeout` after it was made.
  // True when it did just now.
  bool forget_if_stale(Clock::time_point now, std::chrono::seconds timeout);

  [[nodiscard]] const std::string& current() const;
  [[nodiscard]] std::size_t count() const { return bodies_.size(); }

 private:
  std::vector<std::string> bodies_;
  std::size_t default_ = 0;
  std::size_t current_ = 0;
  Clock::time_point chosen_at_{};
};

}  // namespace booth::firmware

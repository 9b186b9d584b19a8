// SPDX-License-Identifier: Apache-2.0
#include "body_choice.hpp"

#include <algorithm>

namespace booth::firmware {

BodyChoice::BodyChoice(const config::PipelineSettings& pipeline) : bodies_(pipeline.bodies) {
  const auto it = std::find(bodies_.begin(), bodies_.end(), pipeline.body);
  default_ = it == bodies_.end() ? 0 : static_cast<std::size_t>(it - bodies_.begin());
  current_ = default_;
}

std::optional<std::size_t> BodyChoice::next(Clock::time_point now) {
  if (bodies_.size() < 2) return std::nullopt;
  current_ = (current_ + 1) % bodies_.size();
  chosen_at_ = now;
  return current_ + 1;
}

std::string BodyChoice::take_for_scan() {
  if (bodies_.empty()) return {};
  std::string body = bodies_[current_];
  current_ = default_;
  return body;
}

bool BodyChoice::forget_if_stale(Clock::time_point now, std::chrono::seconds timeout) {
  if (current_ == default_ || now - chosen_at_ < timeout) return false;
  current_ = default_;
  return true;
}

const std::string& BodyChoice::current() const {
  static const std::string kNone;
  return bodies_.empty() ? kNone : bodies_[current_];
}

}  // namespace booth::firmware

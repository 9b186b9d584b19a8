// SPDX-License-Identifier: Apache-2.0
// The visitor's choice of body at the booth (firmware/src/daemon/body_choice.hpp).

#include <gtest/gtest.h>

#include <chrono>

#include "daemon/body_choice.hpp"

namespace booth::firmware {
namespace {

using std::chrono::seconds;

config::PipelineSettings offered(std::vector<std::string> bodies, std::string body) {
  config::PipelineSettings p;
  p.bodies = std::move(bodies);
  p.body = std::move(body);
  return p;
}

TEST(BodyChoice, PressesStepRoundFromTheDefaultAndAScanTakesTheChoice) {
  BodyChoice c(offered({"female", "male", "makehuman"}, "male"));
  const auto t0 = BodyChoice::Clock::now();
  EXPECT_EQ(c.current(), "male");
  EXPECT_EQ(c.next(t0), 3u);  // makehuman, third in the list: three blinks
  EXPECT_EQ(c.next(t0), 1u);  // round to female
  EXPECT_EQ(c.current(), "female");
  EXPECT_EQ(c.take_for_scan(), "female");
  EXPECT_EQ(c.current(), "male");  // the next visitor starts from the default
  EXPECT_EQ(c.take_for_scan(), "male");
}

TEST(BodyChoice, AChoiceLeftStandingGoesBackToTheDefault) {
  BodyChoice c(offered({"female", "male"}, "female"));
  const auto t0 = BodyChoice::Clock::now();
  ASSERT_EQ(c.next(t0), 2u);
  EXPECT_FALSE(c.forget_if_stale(t0 + seconds(59), seconds(60)));
  EXPECT_EQ(c.current(), "male");
  EXPECT_TRUE(c.forget_if_stale(t0 + seconds(60), seconds(60)));
  EXPECT_EQ(c.current(), "female");
  EXPECT_FALSE(c.forget_if_stale(t0 + seconds(600), seconds(60)));  // nothing left to forget
}

TEST(BodyChoice, WithoutChoicesThereIsNothingToChoose) {
  BodyChoice none(offered({}, "female"));
  EXPECT_FALSE(none.next(BodyChoice::Clock::now()).has_value());
  EXPECT_EQ(none.take_for_scan(), "");  // the settings' body
  BodyChoice one(offered({"male"}, "male"));
  EXPECT_FALSE(one.next(BodyChoice::Clock::now()).has_value());
  EXPECT_EQ(one.take_for_scan(), "male");
}

}  // namespace
}  // namespace booth::firmware

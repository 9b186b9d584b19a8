// SPDX-License-Identifier: Apache-2.0
// GPIO: the simulated twin exactly (script parsing, edge times, LED records and log), the gpiod
// backend's errors without hardware, and the gpiod backend on the kernel's gpio-sim chip where
// configfs offers one (skipped visibly otherwise: containers and most CI machines have none).

#include "booth/device/gpio.hpp"

#include "booth/device/debounce.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <thread>
#include <utility>

namespace booth::device {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

std::string error_of(std::string_view script) {
  try {
    (void)parse_press_script(script, 2);
  } catch (const GpioError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(GpioScript, EmptyScriptHasNoEdges) {
  EXPECT_TRUE(parse_press_script("").empty());
  EXPECT_TRUE(parse_press_script("  ").empty());
}

TEST(GpioScript, ShortPressIsDownThenUp100msLater) {
  const auto e = parse_press_script("start@0.5s");
  ASSERT_EQ(e.size(), 2U);
  EXPECT_EQ(e[0].button, 0U);
  EXPECT_TRUE(e[0].pressed);
  EXPECT_EQ(e[0].time, milliseconds(500));
  EXPECT_FALSE(e[1].pressed);
  EXPECT_EQ(e[1].time, milliseconds(600));
}

TEST(GpioScript, SynonymsLongPressRawEdgesAndButtons) {
  // cancel/press are short presses like start; long holds 2.5 s; b1: addresses button 1.
  const auto e = parse_press_script("cancel@250ms, press@2s,long@3s,down@6s,up@6.2s,b1:press@7s");
  ASSERT_EQ(e.size(), 10U);
  const std::vector<std::tuple<std::size_t, bool, milliseconds>> want = {
      {0, true, milliseconds(250)},  {0, false, milliseconds(350)},
      {0, true, milliseconds(2000)}, {0, false, milliseconds(2100)},
      {0, true, milliseconds(3000)}, {0, false, milliseconds(5500)},
      {0, true, milliseconds(6000)}, {0, false, milliseconds(6200)},
      {1, true, milliseconds(7000)}, {1, false, milliseconds(7100)}};
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(e[i].button, std::get<0>(want[i])) << i;
    EXPECT_EQ(e[i].pressed, std::get<1>(want[i])) << i;
    EXPECT_EQ(e[i].time, std::get<2>(want[i])) << i;
  }
}

TEST(GpioScript, ReleasesAreSortedAmongOtherButtonsEvents) {
  // b0 is released at 110 ms, after b1 went down at 50 ms.
  const auto e = parse_press_script("start@10ms,b1:press@50ms");
  ASSERT_EQ(e.size(), 4U);
  EXPECT_EQ(e[0].time, milliseconds(10));
  EXPECT_EQ(e[1].button, 1U);
  EXPECT_EQ(e[1].time, milliseconds(50));
  EXPECT_EQ(e[2].button, 0U);
  EXPECT_FALSE(e[2].pressed);
  EXPECT_EQ(e[2].time, milliseconds(110));
  EXPECT_EQ(e[3].time, milliseconds(150));
}

TEST(GpioScript, MalformedScriptsNameTheScriptTheEventAndTheReason) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"start@1s,,press@2s", "gpio-sim script \"start@1s,,press@2s\": event 2 \"\": empty event"},
      {"start@1s,", "event 2 \"\": empty event"},
      {"start", "event 1 \"start\": expected ACTION@TIME"},
      {"start@5", "time \"5\" needs a unit (ms or s)"},
      {"start@fives", "time \"fives\" is not a number followed by ms or s"},
      {"start@-1s", "time \"-1s\" is out of range"},
      {"jump@1s", "unknown action \"jump\" (expected start, cancel, press, long, down or up)"},
      {"start@2s,start@1s",
       "event 2 \"start@1s\": at 1.000 s, before the previous event at 2.000 s (events must be in "
       "time order)"},
      {"start@1s,press@1.05s", "event 2 \"press@1.05s\": button 0 is still held until 1.100 s"},
      {"down@1s,down@2s", "button 0 is already down"},
      {"up@1s", "event 1 \"up@1s\": button 0 is not down"},
      {"b2:start@1s", "button 2 does not exist (2 buttons)"},
      {"bx:start@1s", "button \"x\" is not a number"},
      {"b1start@1s", "expected \"bN:\" before the action"},
  };
  for (const auto& [script, reason] : cases) {
    const std::string what = error_of(script);
    EXPECT_NE(what.find("gpio-sim script \"" + script + "\""), std::string::npos) << what;
    EXPECT_NE(what.find(reason), std::string::npos) << script << " -> " << what;
  }
}

TEST(GpioSim, ButtonsDeliverTheScriptedEdgesAtTheirTimes) {
  ButtonOptions o;
  o.script = "start@20ms,b1:down@60ms,b1:up@90ms";
  auto buttons = open_buttons("sim", o);
  std::vector<ButtonEdge> got;
  while (auto e = buttons->wait_edge(milliseconds(1000))) {
    EXPECT_GE(buttons->now(), e->time);  // delivered no earlier than its time
    got.push_back(*e);
    if (got.size() == 4) break;
  }
  ASSERT_EQ(got.size(), 4U);
  EXPECT_EQ(got[0].time, milliseconds(20));
  EXPECT_EQ(got[1].time, milliseconds(60));
  EXPECT_EQ(got[1].button, 1U);
  EXPECT_EQ(got[2].time, milliseconds(90));
  EXPECT_EQ(got[3].time, milliseconds(120));
  const auto before = buttons->now();
  EXPECT_FALSE(buttons->wait_edge(milliseconds(30)).has_value());  // script over: timeouts
  EXPECT_GE(buttons->now() - before, milliseconds(30));
}

TEST(GpioSim, TimeoutBeforeTheNextEdgeReturnsNothing) {
  ButtonOptions o;
  o.script = "press@150ms";
  auto buttons = open_buttons("sim", o);
  EXPECT_FALSE(buttons->wait_edge(milliseconds(40)).has_value());
  const auto e = buttons->wait_edge(milliseconds(1000));
  ASSERT_TRUE(e.has_value());
  EXPECT_TRUE(e->pressed);
  EXPECT_EQ(e->time, milliseconds(150));
}

TEST(GpioSim, ButtonIndicesAreCheckedAgainstTheConfiguredLines) {
  ButtonOptions o;
  o.lines = {GpioLine{}};  // one button
  o.script = "b1:press@1s";
  try {
    (void)open_buttons("sim", o);
    FAIL() << "no error";
  } catch (const GpioError& e) {
    EXPECT_NE(std::string(e.what()).find("button 1 does not exist (1 buttons)"), std::string::npos)
        << e.what();
  }
}

TEST(GpioSim, LedsRecordEveryChangeAndSkipNoOps) {
  const fs::path log = fs::path(testing::TempDir()) / ("booth-leds-" + std::to_string(getpid()));
  LedOptions o;
  o.count = 2;
  o.log_path = log.string();
  {
    auto leds = open_leds("sim", o);
    EXPECT_EQ(leds->count(), 2U);
    leds->set(0, false);  // already off: no change
    leds->set(0, true);
    leds->set(0, true);  // no change
    std::this_thread::sleep_for(milliseconds(20));
    leds->set(1, true);
    leds->set(0, false);
    EXPECT_THROW(leds->set(2, true), std::out_of_range);
    const auto c = recorded_changes(*leds);
    ASSERT_EQ(c.size(), 3U);
    EXPECT_EQ(c[0].index, 0U);
    EXPECT_TRUE(c[0].on);
    EXPECT_EQ(c[1].index, 1U);
    EXPECT_TRUE(c[1].on);
    EXPECT_EQ(c[2].index, 0U);
    EXPECT_FALSE(c[2].on);
    EXPECT_GE(c[1].time - c[0].time, milliseconds(20));
    EXPECT_LE(c[1].time, c[2].time);
  }
  std::ifstream in(log);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3U);
  const std::regex format(R"(\d+\.\d{3} \d+ [01])");
  for (const auto& l : lines) EXPECT_TRUE(std::regex_match(l, format)) << l;
  EXPECT_EQ(lines[0].substr(lines[0].size() - 4), " 0 1");
  EXPECT_EQ(lines[1].substr(lines[1].size() - 4), " 1 1");
  EXPECT_EQ(lines[2].substr(lines[2].size() - 4), " 0 0");
  fs::remove(log);
}

TEST(GpioSim, UnwritableLogIsAGpioError) {
  LedOptions o;
  o.log_path = "/nonexistent-dir/leds.log";
  EXPECT_THROW((void)open_leds("sim", o), GpioError);
}

TEST(Gpio, UnknownBackendListsTheNames) {
  try {
    (void)open_buttons("wiringpi", {});
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "gpio buttons 'wiringpi': unknown backend (available: gpiod, sim)");
  }
  EXPECT_THROW((void)open_leds("wiringpi", {}), std::invalid_argument);
  EXPECT_TRUE(recorded_changes(*open_leds("sim", {})).empty());
}

// The debounce that the gpiod backend runs per line, on exact times (30 ms window).
TEST(Debounce, FirstEdgeAtOnceBounceSwallowedLevelReadWhenTheWindowCloses) {
  Debouncer d(false, milliseconds(30));
  EXPECT_FALSE(d.settle_at().has_value());
  EXPECT_EQ(d.edge(true, milliseconds(100)), true);            // the press, reported at once
  EXPECT_FALSE(d.settle_at().has_value());                     // no bounce yet: nothing to read
  EXPECT_FALSE(d.edge(false, milliseconds(102)).has_value());  // contact bounce
  EXPECT_FALSE(d.edge(true, milliseconds(105)).has_value());
  EXPECT_EQ(d.settle_at(), milliseconds(130));
  EXPECT_FALSE(d.settle(true, milliseconds(130)).has_value());  // still pressed: no change
  EXPECT_FALSE(d.settle_at().has_value());
  EXPECT_EQ(d.edge(false, milliseconds(400)), false);  // the release
  EXPECT_FALSE(d.level());
}

TEST(Debounce, AShortPressHiddenInTheBounceIsReportedWhenTheWindowCloses) {
  Debouncer d(false, milliseconds(30));
  EXPECT_EQ(d.edge(true, milliseconds(0)), true);
  EXPECT_FALSE(d.edge(false, milliseconds(20)).has_value());  // released within the window
  EXPECT_EQ(d.settle_at(), milliseconds(30));
  EXPECT_EQ(d.settle(false, milliseconds(31)), false);  // the release, at the time it was read
  // The settle opened a new window: bounce of the release is swallowed too.
  EXPECT_FALSE(d.edge(true, milliseconds(40)).has_value());
  EXPECT_EQ(d.settle_at(), milliseconds(61));
  EXPECT_FALSE(d.settle(false, milliseconds(61)).has_value());
}

TEST(Debounce, EdgesThatRepeatTheLevelAndAZeroWindow) {
  Debouncer d(true, milliseconds(30));                      // opened while pressed
  EXPECT_FALSE(d.edge(true, milliseconds(5)).has_value());  // no change, no window
  EXPECT_EQ(d.edge(false, milliseconds(6)), false);
  Debouncer z(false, milliseconds(0));  // no debounce: every change passes
  EXPECT_EQ(z.edge(true, milliseconds(1)), true);
  EXPECT_EQ(z.edge(false, milliseconds(1)), false);
  EXPECT_FALSE(z.settle_at().has_value());
}

TEST(Gpiod, MissingChipIsAGpioErrorNamingChipLineAndReason) {
  ButtonOptions o;
  o.lines = {GpioLine{"booth-no-such-chip", "GPIO17", -1, true}};
  try {
    (void)open_buttons("gpiod", o);
    FAIL() << "no error";
  } catch (const GpioError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("booth-no-such-chip/GPIO17: open chip: ", 0), 0U) << what;
    EXPECT_NE(what.find("see gpiodetect"), std::string::npos) << what;
  }
  LedOptions l;
  l.lines = {GpioLine{"/dev/booth-no-such-chip", "", 4, true}};
  try {
    (void)open_leds("gpiod", l);
    FAIL() << "no error";
  } catch (const GpioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/dev/booth-no-such-chip/4: open chip: ", 0), 0U)
        << e.what();
  }
}

TEST(Gpiod, NoLinesIsAGpioError) {
  EXPECT_THROW((void)open_buttons("gpiod", {}), GpioError);
  EXPECT_THROW((void)open_leds("gpiod", {}), GpioError);
}

// The kernel's gpio-sim (configfs): one chip with a button line pulled from user space and an LED
// line whose output level sysfs shows.
class GpioSimChip {
 public:
  static constexpr const char* kRoot = "/sys/kernel/config/gpio-sim";
  GpioSimChip() {
    dir_ = fs::path(kRoot) / ("booth-test-" + std::to_string(getpid()));
    fs::create_directories(dir_ / "bank0" / "line0");
    fs::create_directories(dir_ / "bank0" / "line1");
    write(dir_ / "bank0" / "num_lines", "2");
    write(dir_ / "bank0" / "line0" / "name", "booth-button");
    write(dir_ / "bank0" / "line1" / "name", "booth-led");
    write(dir_ / "live", "1");
    chip = read(dir_ / "bank0" / "chip_name");
    sysfs_ = fs::path("/sys/devices/platform") / read(dir_ / "dev_name") / chip;
  }
  ~GpioSimChip() {
    std::error_code ec;
    std::ofstream(dir_ / "live") << "0";
    fs::remove(dir_ / "bank0" / "line0", ec);
    fs::remove(dir_ / "bank0" / "line1", ec);
    fs::remove(dir_ / "bank0", ec);
    fs::remove(dir_, ec);
  }
  void pull(int line, bool up) const {
    write(sysfs_ / ("sim_gpio" + std::to_string(line)) / "pull", up ? "pull-up" : "pull-down");
  }
  [[nodiscard]] int value(int line) const {
    return std::stoi(read(sysfs_ / ("sim_gpio" + std::to_string(line)) / "value"));
  }
  std::string chip;

 private:
  static void write(const fs::path& p, const std::string& v) {
    std::ofstream out(p);
    out << v;
    out.close();
    if (!out) throw std::runtime_error("write " + p.string());
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::string s;
    std::getline(in, s);
    return s;
  }
  fs::path dir_;
  fs::path sysfs_;
};

TEST(Gpiod, ButtonsAndLedsOnTheKernelGpioSim) {
  if (!fs::is_directory(GpioSimChip::kRoot)) {
    GTEST_SKIP() << "no " << GpioSimChip::kRoot
                 << " (configfs with the gpio-sim module is needed: modprobe gpio-sim)";
  }
  if (::access(GpioSimChip::kRoot, W_OK) != 0) {
    GTEST_SKIP() << GpioSimChip::kRoot << " is not writable: making a gpio-sim chip needs root";
  }
  GpioSimChip sim;
  sim.pull(0, true);  // an active-low button at rest
  ButtonOptions bo;
  bo.lines = {GpioLine{sim.chip, "booth-button", -1, true}};
  bo.debounce = milliseconds(30);
  auto buttons = open_buttons("gpiod", bo);
  EXPECT_FALSE(buttons->wait_edge(milliseconds(50)).has_value());
  sim.pull(0, false);  // pressed
  const auto down = buttons->wait_edge(milliseconds(1000));
  ASSERT_TRUE(down.has_value());
  EXPECT_TRUE(down->pressed);
  // A bounce inside the debounce window is swallowed; the level after it is reported.
  sim.pull(0, true);
  sim.pull(0, false);
  sim.pull(0, true);
  const auto up = buttons->wait_edge(milliseconds(1000));
  ASSERT_TRUE(up.has_value());
  EXPECT_FALSE(up->pressed);
  EXPECT_GE(up->time - down->time, milliseconds(30));
  EXPECT_FALSE(buttons->wait_edge(milliseconds(100)).has_value());

  LedOptions lo;
  lo.lines = {GpioLine{sim.chip, "", 1, true}};
  auto leds = open_leds("gpiod", lo);
  EXPECT_EQ(sim.value(1), 1);  // active-low: off drives the line high
  leds->set(0, true);
  EXPECT_EQ(sim.value(1), 0);
}

// The bias reaches the kernel: gpio-sim applies a requested pull to the simulated line's level,
// so a button line that nothing outside pulls reads as the bias made it.
TEST(Gpiod, ButtonBiasIsRequestedFromTheKernel) {
  if (!fs::is_directory(GpioSimChip::kRoot) || ::access(GpioSimChip::kRoot, W_OK) != 0) {
    GTEST_SKIP() << "no writable " << GpioSimChip::kRoot << " (gpio-sim in configfs, as root)";
  }
  GpioSimChip sim;
  const std::pair<GpioBias, int> cases[] = {{GpioBias::kPullUp, 1}, {GpioBias::kPullDown, 0}};
  for (const auto& [bias, level] : cases) {
    ButtonOptions bo;
    bo.lines = {GpioLine{sim.chip, "booth-button", -1, true, bias}};
    auto buttons = open_buttons("gpiod", bo);
    EXPECT_EQ(sim.value(0), level);
  }
}

TEST(Gpio, BiasNamesAreTheConfigsChoices) {
  EXPECT_EQ(parse_gpio_bias("pull-up"), GpioBias::kPullUp);
  EXPECT_EQ(parse_gpio_bias("pull-down"), GpioBias::kPullDown);
  EXPECT_EQ(parse_gpio_bias("disable"), GpioBias::kDisable);
  EXPECT_EQ(parse_gpio_bias("as-is"), GpioBias::kAsIs);
  EXPECT_FALSE(parse_gpio_bias("up").has_value());
  EXPECT_FALSE(parse_gpio_bias("").has_value());
}

// On the booth's board: BOOTH_TEST_GPIO_BUTTON="CHIP:LINE" (a line name, or an offset) names the
// real start button; the test opens it (input only: nothing is driven) and waits 10 s for a press.
TEST(Gpiod, RealButtonOnTheBoard) {
  bool any_chip = false;
  for (const auto& e : fs::directory_iterator("/dev")) {
    any_chip = any_chip || e.path().filename().string().starts_with("gpiochip");
  }
  if (!any_chip) GTEST_SKIP() << "no /dev/gpiochip* on this machine: no GPIO hardware to open";
  const char* env = std::getenv("BOOTH_TEST_GPIO_BUTTON");
  if (env == nullptr || std::string_view(env).find(':') == std::string_view::npos) {
    GTEST_SKIP() << "set BOOTH_TEST_GPIO_BUTTON=CHIP:LINE to test a real button (press it once)";
  }
  const std::string spec(env);
  const std::string chip = spec.substr(0, spec.find(':'));
  const std::string line = spec.substr(spec.find(':') + 1);
  GpioLine l{chip, line, -1, true};
  if (!line.empty() && line.find_first_not_of("0123456789") == std::string::npos) {
    l.name.clear();
    l.offset = std::stoi(line);
  }
  ButtonOptions o;
  o.lines = {l};
  auto buttons = open_buttons("gpiod", o);
  std::cerr << "press the button on " << spec << " within 10 s\n";
  const auto e = buttons->wait_edge(milliseconds(10000));
  ASSERT_TRUE(e.has_value()) << "no edge on " << spec << " in 10 s";
  EXPECT_TRUE(e->pressed);
}

}  // namespace
}  // namespace booth::device

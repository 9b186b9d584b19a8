// SPDX-License-Identifier: Apache-2.0
#include "cli.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <mutex>

#include "booth/config/config_error.hpp"
#include "booth/device/camera_watch.hpp"
#include "booth/device/gpio.hpp"
#include "booth/device/notify.hpp"
#include "settings.hpp"

namespace booth::firmware {
namespace {

// journald reads a "<N>" prefix on each line of a service's stderr as its syslog priority
// (sd-daemon(3)): so the journal gets priorities without linking the journal API.
class JournalStderrSink final : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    int prio = 6;
    switch (msg.level) {
      case spdlog::level::critical:
        prio = 2;
        break;
      case spdlog::level::err:
        prio = 3;
        break;
      case spdlog::level::warn:
        prio = 4;
        break;
      case spdlog::level::info:
        prio = 6;
        break;
      default:
        prio = 7;
    }
    std::fprintf(stderr, "<%d>%.*s\n", prio, static_cast<int>(msg.payload.size()),
                 msg.payload.data());
  }
  void flush_() override { std::fflush(stderr); }
};

}  // namespace

void add_common_daemon_options(CLI::App& app, DaemonCli& cli) {
  app.add_option("--config", cli.config_file,
                 "settings file (default /etc/booth/booth.toml when it exists, else the code's "
                 "defaults)")
      ->type_name("FILE");
  app.add_option("--set", cli.overrides,
                 "override one setting, KEY=VALUE (repeatable), e.g. --set camera.width=320")
      ->type_name("KEY=VALUE");
  app.add_flag("--print-config", cli.print_config, "print the effective settings and exit");
  app.add_option("--spool", cli.spool, "the job spool folder (= --set storage.spool=DIR)")
      ->type_name("DIR");
  app.add_option("--media", cli.media,
                 "this folder is the USB stick (replays and tests; no mount needed)")
      ->type_name("DIR");
  app.add_option("--camera-sim", cli.camera_script,
                 "a simulated camera hotplug watch: \"absent@0s,present@5s\" (the camera is "
                 "plugged in before the first event; plug/unplug are synonyms)")
      ->type_name("SCRIPT");
  app.add_option("--led-log", cli.led_log,
                 "with simulated GPIO: append every LED change to this file")
      ->type_name("FILE");
}

void set_up_daemon_logging(const std::string& level, bool verbose) {
  std::shared_ptr<spdlog::logger> logger;
  if (device::stderr_is_journal()) {
    logger = std::make_shared<spdlog::logger>("boothd", std::make_shared<JournalStderrSink>());
  } else {
    logger = spdlog::stderr_color_mt("boothd");
  }
  spdlog::set_default_logger(logger);
  spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::from_str(level));
  spdlog::flush_on(spdlog::level::info);
}

int run_daemon_cli(const DaemonCli& cli) {
  DaemonOptions o;
  try {
    std::vector<std::string> overrides = cli.overrides;
    if (!cli.spool.empty()) overrides.push_back("storage.spool=" + cli.spool.string());
    if (!cli.replay.empty()) {
      overrides.insert(overrides.begin(), "camera.backend=oni");
      overrides.insert(overrides.begin() + 1, "camera.uri=" + cli.replay.string());
    }
    if (!cli.gpio_script.empty()) overrides.insert(overrides.begin(), "gpio.backend=sim");
    const std::filesystem::path file =
        cli.config_file.empty() ? default_config_file() : cli.config_file;
    o.config = load_settings(file, overrides);
    // --media stands in for storage.media_root: the same rule.
    if (!cli.media.empty()) {
      config::check_folders_apart("storage.spool", o.config.storage.spool, "--media", cli.media);
    }
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "boothd: bad settings: %s\n", e.what());
    return kExitInput;
  }
  try {
    (void)device::parse_camera_script(cli.camera_script);
    (void)device::parse_press_script(cli.gpio_script);
  } catch (const std::runtime_error& e) {  // CameraWatchError, GpioError
    std::fprintf(stderr, "boothd: bad settings: %s\n", e.what());
    return kExitInput;
  }
  if (cli.print_config) {
    std::fputs(config::to_toml(o.config).c_str(), stdout);
    return kExitOk;
  }
  set_up_daemon_logging(o.config.log_level, cli.verbose);
  if (!cli.replay.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(cli.replay, ec)) {
      spdlog::error("boothd: --replay {}: no such file", cli.replay.string());
      return kExitInput;
    }
  }
  o.replay = cli.replay;
  o.gpio_script = cli.gpio_script;
  o.camera_script = cli.camera_script;
  o.media = cli.media;
  o.led_log = cli.led_log;
  o.exit_when_idle = cli.exit_when_idle;
  o.summary = cli.summary;
  try {
    return run_daemon(o);
  } catch (...) {  // a device that cannot be opened (6), a spool that cannot be made (3)
    return exit_code_for_current_exception("boothd", "");
  }
}

}  // namespace booth::firmware

// SPDX-License-Identifier: Apache-2.0
#pragma once
// The command line boothd and `booth replay` share: the options that build DaemonOptions, and the
// logging set-up (the journal when systemd runs boothd, the terminal otherwise).

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "daemon.hpp"

namespace booth::firmware {

struct DaemonCli {
  std::filesystem::path config_file;  // empty: /etc/booth/booth.toml when it exists
  std::vector<std::string> overrides;
  bool print_config = false;
  std::filesystem::path replay;
  std::string gpio_script;
  std::string camera_script;  // non-empty: the sim camera watch with this script
  std::filesystem::path media;
  std::filesystem::path spool;  // shorthand for --set storage.spool=DIR
  std::filesystem::path led_log;
  bool exit_when_idle = false;
  bool summary = false;
  bool verbose = false;
};

// Adds --config, --set, --print-config, --spool, --media, --led-log, --camera-sim to `app`.
void add_common_daemon_options(CLI::App& app, DaemonCli& cli);

// Logs through spdlog to stderr: with journald's "<priority>" prefixes when stderr is the journal,
// coloured when it is a terminal. The level comes from the settings (or -v).
void set_up_daemon_logging(const std::string& level, bool verbose);

// Loads and checks the settings, prints them for --print-config, runs the daemon. Returns the
// exit code (kExitInput for bad settings, before any device is opened).
int run_daemon_cli(const DaemonCli& cli);

}  // namespace booth::firmware

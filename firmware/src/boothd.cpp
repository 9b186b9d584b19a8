// SPDX-License-Identifier: Apache-2.0
// boothd: the scanning booth's daemon (daemon/daemon.hpp). Run by systemd (systemd/boothd.service)
// on the board, or by hand with --replay / --gpio-sim / --media to replay a recording.

#include <CLI/CLI.hpp>

#include "daemon/cli.hpp"
#include "guard.hpp"

int main(int argc, char** argv) {
  booth::firmware::DaemonCli cli;
  CLI::App app{"boothd: the push-button 3D scanning booth's daemon", "boothd"};
  app.set_version_flag("--version", "boothd 0.1.0");
  booth::firmware::add_common_daemon_options(app, cli);
  app.add_option("--replay", cli.replay,
                 "the camera is this .oni recording (same code as the live booth)")
      ->type_name("REC.oni");
  app.add_option("--gpio-sim", cli.gpio_script,
                 "simulated button: a script of presses, e.g. \"start@0.5s\" or "
                 "\"start@0.5s,press@3s\" (cancel), \"long@20s\" (eject)")
      ->type_name("SCRIPT");
  app.add_flag("--exit-when-idle", cli.exit_when_idle,
               "exit once the button script is over and nothing is left to do");
  app.add_flag("--summary", cli.summary, "print what was exported at the end");
  app.add_flag("-v,--verbose", cli.verbose, "log debug detail");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return booth::firmware::exit_code_for_parse_error(app, e);
  }
  return booth::firmware::run_daemon_cli(cli);
}

// SPDX-License-Identifier: Apache-2.0
// booth replay: the whole booth on a recording, the short form of
//   boothd --replay REC.oni --gpio-sim "start@0.5s" --media DIR --exit-when-idle --summary

#include <cstdlib>
#include <memory>

#include "commands.hpp"
#include "daemon/cli.hpp"

namespace booth::firmware {

void add_replay_command(CLI::App& app) {
  auto cli = std::make_shared<DaemonCli>();
  CLI::App* sub = app.add_subcommand(
      "replay",
      "Replay a recording through the whole booth: the same code as boothd, with the recording as "
      "the camera, a simulated press of the button and a folder as the USB stick. Prints the LOD "
      "table, the timings and where the files are.");
  sub->add_option("REC", cli->replay, "the .oni recording")->required()->type_name("REC.oni");
  add_common_daemon_options(*sub, *cli);
  sub->add_option("--gpio-sim", cli->gpio_script, "the button script (default \"start@0.5s\")")
      ->type_name("SCRIPT");
  sub->callback([cli] {
    DaemonCli c = *cli;
    if (c.gpio_script.empty()) c.gpio_script = "start@0.5s";
    if (c.media.empty() && c.print_config == false) {
      throw CLI::ValidationError("--media", "required: the folder that stands in for the stick");
    }
    if (c.spool.empty()) {
      const char* state = std::getenv("XDG_STATE_HOME");
      const char* home = std::getenv("HOME");
      c.spool = state != nullptr && *state != '\0'
                    ? std::filesystem::path(state) / "booth" / "replay-spool"
                    : std::filesystem::path(home != nullptr ? home : "/tmp") / ".local" / "state" /
                          "booth" / "replay-spool";
    }
    c.exit_when_idle = true;
    c.summary = true;
    const int rc = run_daemon_cli(c);
    // Ended in Error: ran, but no avatar (5); bad settings, a device: the daemon's own code.
    if (rc != kExitOk) throw CLI::RuntimeError(rc == kExitFailed ? kExitTarget : rc);
  });
}

}  // namespace booth::firmware

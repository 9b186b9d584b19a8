// SPDX-License-Identifier: Apache-2.0
#pragma once
// boothd: the appliance. One process, one state machine (session.cpp's transition table), threads
// that post typed events to one queue (GPIO, camera/processing worker, stick watch), and a main
// loop that runs the table, drives the LEDs and pings the systemd watchdog.
//
// The same code runs the booth on the board and replays it anywhere: `--replay REC.oni` makes the
// camera the recording, `--gpio-sim SCRIPT` the button a script of presses, `--media DIR` a plain
// folder the stick. `booth replay` is the short form.

#include <filesystem>
#include <string>
#include <vector>

#include "booth/config/booth_config.hpp"
#include "guard.hpp"  // the exit codes: kExitOk, kExitFailed (ended in Error), kExitInput

namespace booth::firmware {

struct DaemonOptions {
  config::BoothConfig config;     // effective settings, already checked
  std::filesystem::path replay;   // non-empty: the camera is this recording ("oni" backend)
  std::string gpio_script;        // non-empty: the "sim" buttons with this script
  std::string camera_script;      // non-empty: a "sim" camera watch driven by this script
  std::filesystem::path media;    // non-empty: this folder is the stick
  std::filesystem::path led_log;  // non-empty: sim LEDs log every change here
  // Exit once the button script is over and the booth has nothing left to do (replays, tests).
  bool exit_when_idle = false;
  // Print a summary of what was exported (the LOD table, timings, paths) on stdout at the end.
  bool summary = false;
};

// Runs the booth until SIGTERM/SIGINT (or, with exit_when_idle, until it is idle). SIGUSR1 is a
// short press of the button (a remote start, or a cancel while busy: `systemctl kill -s USR1
// boothd`; the soak test presses it so). Before a capture the memory budget is checked against
// what the scan will need (the reconstruction's volume and frame maps, the simplifiers' working
// sets): a budget too small is Error "over memory budget" with the figures, and no job is made.
// The camera: a USB camera is watched through libusb (camera_script: the sim watch); no camera
// shows Error "no camera" at once, and the booth returns to Idle when one is plugged in. Returns
// the process exit code: kExitOk, or kExitFailed when a replay ended in Error.
int run_daemon(const DaemonOptions& options);

// The last time mentioned in a button script, in seconds ("start@0.5s,long@3s" -> 3.0); 0 when
// it names none.
[[nodiscard]] double script_end_seconds(const std::string& script);

}  // namespace booth::firmware

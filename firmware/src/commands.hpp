// SPDX-License-Identifier: Apache-2.0
#pragma once
// The `booth` tool's subcommands: each file cmd_<name>.cpp registers one on the app.

#include <CLI/CLI.hpp>
#include <string>

namespace booth::firmware {

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 2;      // bad flags (CLI11 prints the message)
inline constexpr int kExitInput = 3;      // bad input file or settings: message names it
inline constexpr int kExitBudget = 4;     // over the memory budget
inline constexpr int kExitTarget = 5;     // ran, but did not reach the target (report says so)
inline constexpr int kExitDevice = 6;     // a device or its driver failed: message says which
inline constexpr int kExitNoDisplay = 7;  // no EGL display to render with (ui::NoDisplayError)

// The check of every unsigned flag (counts, seeds, sizes, levels): CLI11 reads "-5" into an
// unsigned variable as 2^64 - 5, so `--faces -5` would mean "no limit". A leading minus sign is
// refused as a usage error (exit 2) naming the flag.
inline const CLI::Validator kUnsigned(
    [](const std::string& value) {
      const std::size_t first = value.find_first_not_of(" \t");
      return first != std::string::npos && value[first] == '-'
                 ? std::string("must not be negative, not ") + value
                 : std::string();
    },
    "UINT", "unsigned");

void add_clean_command(CLI::App& app);
void add_simplify_command(CLI::App& app);
void add_lod_command(CLI::App& app);
void add_synth_command(CLI::App& app);
void add_template_command(CLI::App& app);
void add_fuse_command(CLI::App& app);
void add_masks_command(CLI::App& app);
void add_reconstruct_command(CLI::App& app);
void add_replay_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_crowd_command(CLI::App& app);
void add_regress_command(CLI::App& app);

}  // namespace booth::firmware

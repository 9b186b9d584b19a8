// SPDX-License-Identifier: Apache-2.0
#pragma once
// The `booth` tool's subcommands: each file cmd_<name>.cpp registers one on the app. A subcommand's
// body returns its result (kExitOk, kExitTarget, kExitUsage; CLI::RuntimeError(code) carries a
// non-zero one out of its callback) and throws on failure: main()'s one guard (guard.hpp) logs
// the error once and maps its kind to the exit code. A body catches an error only to add what it
// alone knows.

#include <CLI/CLI.hpp>
#include <string>

#include "guard.hpp"

namespace booth::firmware {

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
void add_paint_command(CLI::App& app);
void add_reconstruct_command(CLI::App& app);
void add_replay_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_crowd_command(CLI::App& app);
void add_regress_command(CLI::App& app);

}  // namespace booth::firmware

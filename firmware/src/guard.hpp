// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one exit convention of `booth` and `boothd`, and the one guard that maps the error taxonomy
// (booth/config/errors.hpp) to it. docs/commands.md lists the codes for users.

#include <CLI/CLI.hpp>
#include <string>
#include <string_view>

namespace booth::firmware {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;  // boothd: a replay ended in Error (log and LEDs say which)
inline constexpr int kExitUsage = 2;   // bad flags (CLI11 prints the message)
inline constexpr int kExitInput = 3;   // bad input file or settings: the message names it
inline constexpr int kExitBudget = 4;  // over the memory budget
inline constexpr int kExitTarget = 5;  // ran, but did not reach the target (report says so)
inline constexpr int kExitDevice = 6;  // a device or its driver failed: message says which
inline constexpr int kExitNoDisplay = 7;  // no EGL display to render with (ui::NoDisplayError)
inline constexpr int kExitInternal = 70;  // a bug (sysexits' EX_SOFTWARE): please report it

// Call only inside a catch block. Logs the exception being handled once, as
// "<command>: <reason>", or "<command>: <input>: <reason>" for the kinds whose message cannot name
// the file (DataError, BudgetError, a plain std::invalid_argument), and returns its exit code:
// InputError 3, BudgetError and std::bad_alloc 4, ui::NoDisplayError 7, DeviceError 6, anything
// else 70. `input` is what the command was working on (its first argument); empty: none.
[[nodiscard]] int exit_code_for_current_exception(std::string_view command, std::string_view input);

// The subcommand `app` ran (empty when none was parsed) and its first positional argument's
// value (empty when it has none): the names exit_code_for_current_exception() logs with.
[[nodiscard]] std::string parsed_subcommand(const CLI::App& app);
[[nodiscard]] std::string first_argument(const CLI::App& app);

// A flag parse failure, printed by CLI11 as it prints them: --help and --version exit 0, every
// other parse error kExitUsage (CLI11's own codes, 105-115, are not part of the convention).
[[nodiscard]] int exit_code_for_parse_error(const CLI::App& app, const CLI::ParseError& e);

}  // namespace booth::firmware

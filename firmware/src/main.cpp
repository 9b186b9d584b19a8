// SPDX-License-Identifier: Apache-2.0
// booth: the scanning booth's command-line tool. Each subcommand lives in cmd_<name>.cpp.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "commands.hpp"

int main(int argc, char** argv) {
  // Logs go to stderr; stdout carries only the subcommands' results.
  spdlog::set_default_logger(spdlog::stderr_color_st("booth"));
  CLI::App app{"booth: the push-button 3D scanning booth's tool (clean, simplify, ...)", "booth"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "booth 0.1.0");
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log debug detail to stderr");
  app.parse_complete_callback(
      [&] { spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info); });
  booth::firmware::add_clean_command(app);
  booth::firmware::add_simplify_command(app);
  booth::firmware::add_lod_command(app);
  booth::firmware::add_synth_command(app);
  booth::firmware::add_template_command(app);
  booth::firmware::add_fuse_command(app);
  booth::firmware::add_masks_command(app);
  booth::firmware::add_paint_command(app);
  booth::firmware::add_reconstruct_command(app);
  booth::firmware::add_replay_command(app);
  booth::firmware::add_render_command(app);
  booth::firmware::add_crowd_command(app);
  booth::firmware::add_regress_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {  // a subcommand's own result, its message logged
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    return booth::firmware::exit_code_for_parse_error(app, e);
  } catch (...) {  // the one guard: the error taxonomy to the exit codes
    return booth::firmware::exit_code_for_current_exception(booth::firmware::parsed_subcommand(app),
                                                            booth::firmware::first_argument(app));
  }
  return booth::firmware::kExitOk;
}

// SPDX-License-Identifier: Apache-2.0
#include "guard.hpp"

#include <spdlog/spdlog.h>

#include <exception>
#include <new>
#include <stdexcept>

#include "booth/config/errors.hpp"
#include "booth/ui/renderer.hpp"

namespace booth::firmware {
namespace {

void log_failure(std::string_view command, std::string_view reason) {
  spdlog::error("{}: {}", command, reason);
}

// The kinds whose message says why but not which file: the command's input is named first.
void log_about_input(std::string_view command, std::string_view input, std::string_view reason) {
  if (input.empty()) {
    log_failure(command, reason);
  } else {
    spdlog::error("{}: {}: {}", command, input, reason);
  }
}

}  // namespace

int exit_code_for_current_exception(std::string_view command, std::string_view input) {
  try {
    throw;
  } catch (const DataError& e) {
    log_about_input(command, input, e.what());
    return kExitInput;
  } catch (const InputError& e) {
    log_failure(command, e.what());
    return kExitInput;
  } catch (const std::invalid_argument& e) {  // a precondition's own, as a DataError
    log_about_input(command, input, e.what());
    return kExitInput;
  } catch (const BudgetError& e) {
    log_about_input(command, input, e.what());
    return kExitBudget;
  } catch (const std::bad_alloc&) {
    log_about_input(command, input, "out of memory (raise memory.budget_mb or free some)");
    return kExitBudget;
  } catch (const ui::NoDisplayError& e) {
    log_failure(command, std::string("no EGL display: ") + e.what());
    return kExitNoDisplay;
  } catch (const DeviceError& e) {
    log_failure(command, e.what());
    return kExitDevice;
  } catch (const std::exception& e) {  // InternalError, a std::logic_error, anything unforeseen
    log_failure(command, std::string("internal error (please report it): ") + e.what());
    return kExitInternal;
  } catch (...) {
    log_failure(command, "internal error (please report it): an unknown exception");
    return kExitInternal;
  }
}

std::string parsed_subcommand(const CLI::App& app) {
  const std::vector<CLI::App*> parsed = app.get_subcommands();
  return parsed.empty() ? app.get_name() : parsed.front()->get_name();
}

std::string first_argument(const CLI::App& app) {
  const std::vector<CLI::App*> parsed = app.get_subcommands();
  const CLI::App& which = parsed.empty() ? app : *parsed.front();
  for (const CLI::Option* opt :
       which.get_options([](const CLI::Option* o) { return o->get_positional(); })) {
    if (!opt->results().empty()) return opt->results().front();
  }
  return {};
}

int exit_code_for_parse_error(const CLI::App& app, const CLI::ParseError& e) {
  return app.exit(e) == 0 ? kExitOk : kExitUsage;
}

}  // namespace booth::firmware

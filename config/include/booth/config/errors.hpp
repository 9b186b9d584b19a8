// SPDX-License-Identifier: Apache-2.0
#pragma once
// The booth's error taxonomy: the few kinds of failure every module's errors derive from, so that
// a caller catches a kind and not a list of classes, and one guard in each program maps a kind to
// its exit code (firmware/src/guard.hpp; the codes are in docs/commands.md). It lives in config,
// the leaf layer, so that every layer can use it.
//
//   InputError     a file, a setting or a flag that cannot be used (exit 3); what() names it and
//                  says why: "head.ply: read: face 12 references vertex 9001, ..."
//     DataError    data handed to an algorithm does not meet its precondition (a mesh that is
//                  not closed, a plane that misses it); what() says why, not which file: the
//                  guard names the command's input
//   BudgetError    the work would not fit the memory budget (exit 4); what() says how much
//   DeviceError    a device or its driver failed: a camera, a display, the GPU, GPIO, the
//                  stick's mount (exit 6); what() names the device and the operation
//   InternalError  a broken promise inside the booth: a bug to report (exit 70)
//
// A plain std::invalid_argument from a function's precondition counts as a DataError, and
// std::bad_alloc as a BudgetError. A module's own class (config::ConfigError, core::MeshIoError,
// ui::RenderError, ...) derives from one of these and adds what its callers need (an errno, an
// LED code).

#include <stdexcept>

namespace booth {

class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class DataError : public InputError {
 public:
  using InputError::InputError;
};

class BudgetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

}  // namespace booth

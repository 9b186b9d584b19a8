// SPDX-License-Identifier: Apache-2.0
#pragma once
// The error every settings loader of config/ throws.

#include <stdexcept>
#include "booth/config/errors.hpp"

namespace booth::config {

// A settings file is wrong. what() reads "<file>:<line>:<column>: <key> = <value>: <reason>",
// for example "mask.toml:4:10: region[0].radius = -1: must be greater than 0".
class ConfigError : public booth::InputError {
 public:
  using booth::InputError::InputError;
};

}  // namespace booth::config

// SPDX-License-Identifier: Apache-2.0
#pragma once
// The error every settings loader of config/ throws.

#include <stdexcept>

namespace booth::config {

// A settings file is wrong. what() reads "<file>:<line>:<column>: <key> = <value>: <reason>",
// for example "mask.toml:4:10: region[0].radius = -1: must be greater than 0".
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace booth::config

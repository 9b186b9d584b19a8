// SPDX-License-Identifier: Apache-2.0
#pragma once
// Number and vector formatting for the messages of core's stages (private to core/src).

#include <cstdio>
#include <string>

#include "booth/core/mesh.hpp"

namespace booth::core::detail {

inline std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Appended piece by piece: `"(" + std::string&&` trips GCC 12's -Wrestrict false positive.
inline std::string vec(const Vec3d& v) {
  std::string s = "(";
  s += num(v.x());
  s += ", ";
  s += num(v.y());
  s += ", ";
  s += num(v.z());
  s += ")";
  return s;
}

}  // namespace booth::core::detail

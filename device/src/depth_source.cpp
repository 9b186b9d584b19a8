// SPDX-License-Identifier: Apache-2.0
// The one factory of depth sources: a backend by name (depth_source.hpp lists them).

#include "booth/device/depth_source.hpp"

#include <stdexcept>

#include "backends.hpp"

namespace booth::device {

std::vector<std::string> depth_source_names() {
  return {"oni", "openni2", "freenect"};
}

std::unique_ptr<DepthSource> open_depth_source(std::string_view name,
                                               const DepthSourceOptions& options) {
  if (name == "oni") {
    return oni::open_source(options);
  }
  if (name == "openni2") {
    return openni2::open_source(options);
  }
  if (name == "freenect") {
    return freenect::open_source(options);
  }
  std::string names;
  for (const auto& n : depth_source_names()) {
    names += (names.empty() ? "" : ", ") + n;
  }
  throw std::invalid_argument("depth source '" + std::string(name) +
                              "': unknown backend (available: " + names + ")");
}

}  // namespace booth::device

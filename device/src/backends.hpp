// SPDX-License-Identifier: Apache-2.0
#pragma once
// The backends behind open_depth_source (private to device/). Each is in its own file so that a
// vendor library is included by exactly one source: oni_reader.cpp (none), openni2_source.cpp,
// freenect_source.cpp.

#include <memory>

#include "booth/device/depth_source.hpp"

namespace booth::device {

namespace oni {
[[nodiscard]] std::unique_ptr<DepthSource> open_source(const DepthSourceOptions& options);
}

namespace freenect {
[[nodiscard]] std::unique_ptr<DepthSource> open_source(const DepthSourceOptions& options);
}

namespace openni2 {
[[nodiscard]] std::unique_ptr<DepthSource> open_source(const DepthSourceOptions& options);
}

}  // namespace booth::device

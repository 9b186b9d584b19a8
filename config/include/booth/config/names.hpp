// SPDX-License-Identifier: Apache-2.0
#pragma once
// The names the booth may use on a USB stick, in the leaf layer so that the settings loader
// (storage.library) and the stick's storage (core/safe_dir.hpp) apply one rule.

#include <string_view>

namespace booth::config {

// True when `name` is one plain path component the booth may use on a stick: 1-255 bytes, not "."
// or "..", no '/', no NUL, no control character (a newline in a name breaks every log and list),
// no byte 0x7f. The booth's own names (set ids, lod0.glb, index.json) all pass; the check is for
// names read back from the stick (index.json, manifests) and for the configured library folder.
[[nodiscard]] bool safe_name(std::string_view name);

// True when every component of `relative` (split at '/') is a safe_name; false for an empty or
// absolute path ("a/../b", "./a" and "a//b" fail: "..", "." and "" are no safe names).
[[nodiscard]] bool safe_relative_path(std::string_view relative);

}  // namespace booth::config

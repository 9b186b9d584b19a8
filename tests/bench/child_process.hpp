// SPDX-License-Identifier: Apache-2.0
#pragma once
// Running one measurement in a forked child, so that every row starts from the same process state
// and its peak memory is its own: Linux's VmHWM (peak resident set) is per process, and it can be
// reset to the current resident set (/proc/self/clear_refs, "5", Linux 4.0 and later).

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace booth::bench {

// VmRSS and VmHWM of this process from /proc/self/status, in bytes; nullopt if unreadable.
[[nodiscard]] std::optional<std::size_t> resident_bytes();
[[nodiscard]] std::optional<std::size_t> peak_resident_bytes();

// Gives this process's free heap back to the kernel (malloc_trim), so that later allocations show
// up in the resident set instead of reusing pages that are already resident.
void release_free_heap();

// Resets this process's VmHWM to its current VmRSS. False when the kernel refuses.
bool reset_peak_resident();

struct ChildOutcome {
  bool ok = false;
  std::string data;   // what the child's function returned, when ok
  std::string error;  // the exception it threw, or how it died, when not ok
};

// Pins the calling thread to one CPU (the last one it may use) while in scope, so that a timed call
// is not migrated between cores; restores the previous affinity on destruction. Best effort: if
// the kernel refuses, nothing changes.
class CpuPin {
 public:
  CpuPin();
  ~CpuPin();
  CpuPin(const CpuPin&) = delete;
  CpuPin& operator=(const CpuPin&) = delete;

 private:
  std::vector<unsigned char> saved_;  // the cpu_set_t before pinning, empty if none was taken
};

// Forks; the child runs `work` and sends back its result through a pipe, then _exits. The
// parent first gives its free heap back to the kernel (malloc_trim), so that the child cannot
// reuse resident pages freed before the fork and hide part of its peak. Throws std::system_error
// when fork or pipe fail.
ChildOutcome run_in_child(const std::function<std::string()>& work);

}  // namespace booth::bench

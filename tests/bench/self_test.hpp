// SPDX-License-Identifier: Apache-2.0
#pragma once
// bench_simplify --self-test: checks the surface-distance code on cases whose answers are known in
// closed form, so that the benchmark's error columns can be trusted.

#include <iosfwd>

namespace booth::bench {

// Runs every case, prints one line per case (expected, measured, PASS/FAIL) and returns the number
// of failures.
int run_self_test(std::ostream& out);

}  // namespace booth::bench

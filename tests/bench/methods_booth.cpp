// SPDX-License-Identifier: Apache-2.0
#include <cstdio>
#include <utility>

#include "methods.hpp"

namespace booth::bench {
namespace {

class BoothRun final : public PreparedRun {
 public:
  BoothRun(const core::TriMesh& input, const core::SimplifyParams& params)
      : mesh_(input), params_(params) {}

  void run() override { report_ = core::simplify(mesh_, params_); }
  core::TriMesh result() override { return std::move(mesh_); }

  [[nodiscard]] std::string note() const override {
    char text[160];
    std::snprintf(text, sizeof text, "working set %.1f MiB%s; own timer %.1f + %.1f ms setup",
                  static_cast<double>(report_.working_set_bytes) / (1024.0 * 1024.0),
                  report_.stopped_early ? "; STOPPED EARLY" : "", report_.simplify_ms,
                  report_.setup_ms);
    std::string out = text;
    if (report_.preserved_vertices_in > 0) {
      std::snprintf(text, sizeof text, "; preserved vertices kept %zu of %zu",
                    report_.preserved_vertices_kept, report_.preserved_vertices_in);
      out += text;
    }
    return out;
  }

 private:
  core::TriMesh mesh_;
  core::SimplifyParams params_;
  core::SimplifyReport report_;
};

}  // namespace

std::unique_ptr<PreparedRun> prepare_booth(const core::TriMesh& input,
                                           const core::SimplifyParams& params) {
  return std::make_unique<BoothRun>(input, params);
}

}  // namespace booth::bench

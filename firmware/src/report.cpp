// SPDX-License-Identifier: Apache-2.0
#include "report.hpp"

#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "booth/config/errors.hpp"

namespace booth::firmware {

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

void write_json_report(const std::filesystem::path& path, const nlohmann::json& report) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) {
      throw booth::InputError(path.string() + ": write report: " + std::strerror(errno));
    }
    out << report.dump(2) << '\n';
    out.flush();
    if (!out) throw booth::InputError(path.string() + ": write report: write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw booth::InputError(path.string() + ": write report: " + ec.message());
}

}  // namespace booth::firmware

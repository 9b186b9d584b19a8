// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the booth's .oni reader (device/src/oni_reader.cpp): any file must either
// open and play every frame, or fail with DepthSourceError (at open, or at the frame that is
// damaged, after which the source is at its end); anything else (a crash, a hang, another
// exception, a frame of the wrong size) is a finding. The first input byte also drives the
// decoders directly.
// Built and run by firmware/scripts/fuzz (tests/fuzz/README.md); its corpus and crash inputs
// are replayed in every build by the ctest fuzz.fuzz_oni.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "backends.hpp"
#include "oni_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace booth::device;
  // The decoders on their own: codec and frame size from the first two bytes.
  if (size >= 2) {
    const auto codec = static_cast<oni::Codec>(data[0] % 3);
    std::vector<std::uint16_t> out(1 + data[1] * 16u);
    try {
      oni::decode_depth(codec, std::span(data + 2, size - 2), out);
    } catch (const std::runtime_error&) {
    }
  }
  // The whole reader, through a file.
  static const std::string path = "/dev/shm/fuzz-oni-" + std::to_string(::getpid()) + ".oni";
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    auto source = oni::open_source(DepthSourceOptions{path});
    DepthFrame frame;
    std::int64_t n = 0;
    try {
      while (source->next_frame(frame, std::chrono::milliseconds(0)) == FrameStatus::kFrame) {
        if (frame.depth_mm.size() !=
                static_cast<std::size_t>(frame.width) * static_cast<std::size_t>(frame.height) ||
            frame.index != n++) {
          std::abort();
        }
      }
    } catch (const DepthSourceError&) {
      if (source->next_frame(frame, std::chrono::milliseconds(0)) != FrameStatus::kEnd)
        std::abort();
    }
    if (n > *source->info().frame_count) std::abort();
  } catch (const DepthSourceError&) {
  }
  return 0;
}

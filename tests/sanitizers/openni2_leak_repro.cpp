// SPDX-License-Identifier: Apache-2.0
// Does OpenNI2 itself leak when a recording is opened and closed by the book? (tests/sanitizers/
// README, "Found" 5; not built by CMake.) From the project root, after a normal build, with
// R=build/device/openni2-runtime:
//   clang++ -g -fsanitize=address -I/usr/include/openni2 -o repro \
//     tests/sanitizers/openni2_leak_repro.cpp tests/sanitizers/keep_plugins_loaded.cpp \
//     $R/libOpenNI2.so.0
//   LD_LIBRARY_PATH=$R ./repro tests/fuzz/corpus/fuzz_oni/igea-2-frames.oni
//   LD_LIBRARY_PATH=$R ./repro x booth-virtual-kinect:/nonexistent.toml
// The first leaks 772 + 16 + 16 bytes inside libOniFile.so.0, the second (a refused open) 8
// bytes inside libOpenNI2.so.0: the same blocks at the same offsets as in test_depth_source.
#include <OpenNI.h>
#include <cstdio>
int main(int argc, char** argv) {
  if (openni::OpenNI::initialize() != openni::STATUS_OK) {
    std::puts("init failed");
    return 1;
  }
  {
    openni::Device d;
    if (argc > 2) {  // a refused open
      openni::Status s = d.open(argv[2]);
      std::printf("bad open: %d %s\n", s, openni::OpenNI::getExtendedError());
    } else {
      if (d.open(argv[1]) != openni::STATUS_OK) {
        std::puts(openni::OpenNI::getExtendedError());
        return 1;
      }
      openni::VideoStream s;
      s.create(d, openni::SENSOR_DEPTH);
      s.destroy();
      d.close();
      std::puts("opened and closed");
    }
  }
  openni::OpenNI::shutdown();
  return 0;
}

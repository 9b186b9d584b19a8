// Does OpenNI2 itself leak when a recording is opened and closed by the book?
#include <OpenNI.h>
#include <cstdio>
int main(int argc, char** argv) {
  if (openni::OpenNI::initialize() != openni::STATUS_OK) { std::puts("init failed"); return 1; }
  {
    openni::Device d;
    if (argc > 2) {  // a refused open
      openni::Status s = d.open(argv[2]);
      std::printf("bad open: %d %s\n", s, openni::OpenNI::getExtendedError());
    } else {
      if (d.open(argv[1]) != openni::STATUS_OK) { std::puts(openni::OpenNI::getExtendedError()); return 1; }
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

// SPDX-License-Identifier: Apache-2.0
// Linked into every target of an AddressSanitizer build, beside keep_plugins_loaded.cpp
// (CMakeLists.txt, BOOTH_SANITIZE). OpenNI2 gives every thread that waits for a stream an event of
// its own and never frees it: OniContext::getThreadEvent creates it (xnOSCreateEvent, a 104-byte
// object) the first time a thread calls oniWaitForAnyStream and keeps it in a hash by thread id;
// neither OpenNI::shutdown nor the end of the thread closes it, and OpenNI2 has no call that
// would. At exit the hash is gone, and LeakSanitizer reports the event as a direct leak from
// every boothd whose capture thread has ended (cli.fault_camera; tests/sanitizers/README,
// "Found" 4). The report's stack stops inside libOpenNI2 (no frame pointers), so a suppression
// line could only name the whole library, which would hide a frame or a device list the booth
// forgot to release as well. This wrapper of that one call keeps LeakSanitizer from tracking what
// OpenNI2 allocates on the calling thread during the call, and nothing else.
#include <OniCAPI.h>
#include <dlfcn.h>
#include <sanitizer/lsan_interface.h>

extern "C" OniStatus oniWaitForAnyStream(OniStreamHandle* streams, int count, int* ready,
                                         int timeout) {
  using Wait = OniStatus (*)(OniStreamHandle*, int, int*, int);
  static const auto real = reinterpret_cast<Wait>(dlsym(RTLD_NEXT, "oniWaitForAnyStream"));
  if (real == nullptr) return ONI_STATUS_ERROR;
  __lsan::ScopedDisabler not_tracked;
  return real(streams, count, ready, timeout);
}

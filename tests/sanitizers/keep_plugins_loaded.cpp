// SPDX-License-Identifier: Apache-2.0
// Linked into every target of an AddressSanitizer build (CMakeLists.txt, BOOTH_SANITIZE): dlclose
// does nothing, so the plugins that vendor libraries load and unload themselves (OpenNI2's
// drivers at OpenNI::shutdown, Mesa's DRI driver at eglTerminate) stay mapped until the process
// exits. LeakSanitizer runs at exit: with the plugin unmapped, the heap blocks its globals still
// point to look unreachable and are reported as leaks from an "<unknown module>", which no
// suppression can name. Mapped, they are reachable, and any leak still reported names its module
// (tests/sanitizers/README).
extern "C" int dlclose(void*) {
  return 0;
}

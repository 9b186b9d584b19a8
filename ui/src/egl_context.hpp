// SPDX-License-Identifier: Apache-2.0
#pragma once
// An EGL display and a current OpenGL ES 3 context without any surface (render targets are
// framebuffer objects). Private to ui: the EGL types stay inside egl_context.cpp, the one file
// that includes <EGL/egl.h>.

#include <memory>
#include <string>

namespace booth::ui {

class EglContext {
 public:
  // Opens the display (surfaceless Mesa; then EGL_EXT_platform_device's devices), creates a GLES
  // 3.0+ context and makes it current on the calling thread. Throws RenderError naming every
  // platform tried and why it failed.
  EglContext();
  // Releases the context from the thread, destroys it, and terminates the display when it was the
  // last context on it. Call on the thread that created it.
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  [[nodiscard]] const std::string& platform() const { return platform_; }  // "surfaceless Mesa"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string platform_;
};

// An EGL window surface on a GBM surface (a KMS scan-out buffer chain) with a current OpenGL ES
// 3 context: what the attached display (display.hpp) draws into. The GBM handles are passed as
// void* so that <gbm.h> stays in display_kms.cpp and <EGL/egl.h> here.
class EglWindow {
 public:
  // `gbm_device` a struct gbm_device*, `gbm_surface` a struct gbm_surface* of `gbm_format`
  // (GBM_FORMAT_XRGB8888): opens the GBM platform display, picks a config whose native visual is
  // that format, creates the window surface and a GLES 3.0 context and makes them current on the
  // calling thread. Throws RenderError naming the step.
  EglWindow(void* gbm_device, void* gbm_surface, int gbm_format);
  // Call on the thread that created it.
  ~EglWindow();
  EglWindow(const EglWindow&) = delete;
  EglWindow& operator=(const EglWindow&) = delete;

  // eglSwapBuffers: the frame drawn becomes the GBM surface's front buffer. Throws RenderError.
  void swap();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace booth::ui

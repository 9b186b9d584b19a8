// SPDX-License-Identifier: Apache-2.0
// EGL: the one <EGL/egl.h> user (docs/architecture.md). Surfaceless Mesa first: it needs no window
// system, takes the GPU's DRM render node where there is one and falls back to llvmpipe where
// there is none; then any EGL device (EGL_EXT_platform_device), for a driver stack without the
// Mesa platform.

#include "egl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "booth/ui/renderer.hpp"

namespace booth::ui {
namespace {

std::string egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return "EGL error 0x" + [&] {
        char buf[16];
        std::snprintf(buf, sizeof buf, "%x", static_cast<unsigned>(e));
        return std::string(buf);
      }();
  }
}

bool has_extension(const char* list, const std::string& name) {
  if (list == nullptr) return false;
  const std::string all = std::string(" ") + list + " ";
  return all.find(" " + name + " ") != std::string::npos;
}

// EGL displays are per process and per native display: two Renderers get the same EGLDisplay.
// eglTerminate would pull it from under the other, so the last context out terminates it.
std::mutex g_displays_mutex;
std::vector<std::pair<EGLDisplay, int>> g_displays;

void retain(EGLDisplay d) {
  const std::lock_guard lock(g_displays_mutex);
  for (auto& [display, count] : g_displays) {
    if (display == d) {
      ++count;
      return;
    }
  }
  g_displays.emplace_back(d, 1);
}

bool release(EGLDisplay d) {
  const std::lock_guard lock(g_displays_mutex);
  for (auto it = g_displays.begin(); it != g_displays.end(); ++it) {
    if (it->first == d && --it->second == 0) {
      g_displays.erase(it);
      return true;
    }
  }
  return false;
}

}  // namespace

struct EglContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

EglContext::EglContext() : impl_(std::make_unique<Impl>()) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr || !has_extension(client, "EGL_EXT_platform_base")) {
    throw NoDisplayError("open EGL display: libEGL has no EGL_EXT_platform_base");
  }

  // The candidates, in order: (name, platform, native display).
  std::vector<std::pair<std::string, std::pair<EGLenum, void*>>> candidates;
  if (has_extension(client, "EGL_MESA_platform_surfaceless")) {
    candidates.push_back(
        {"surfaceless Mesa", {EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY}});
  }
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (query_devices != nullptr && has_extension(client, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[8];
    EGLint n = 0;
    if (query_devices(8, devices, &n) == EGL_TRUE) {
      for (EGLint i = 0; i < n; ++i) {
        candidates.push_back(
            {"EGL device " + std::to_string(i), {EGL_PLATFORM_DEVICE_EXT, devices[i]}});
      }
    }
  }
  if (candidates.empty()) {
    throw NoDisplayError(
        "open EGL display: libEGL offers neither EGL_MESA_platform_surfaceless nor "
        "EGL_EXT_platform_device");
  }

  std::string tried;
  for (const auto& candidate : candidates) {
    // Not a structured binding: clang 14 (Debian 12) cannot capture one in a lambda.
    const auto& name = candidate.first;
    const auto& platform = candidate.second;
    const auto note = [&](const std::string& why) {
      tried += (tried.empty() ? "" : "; ") + name + ": " + why;
    };
    EGLDisplay d = get_platform_display(platform.first, platform.second, nullptr);
    if (d == EGL_NO_DISPLAY) {
      note("no display (" + egl_error_name(eglGetError()) + ")");
      continue;
    }
    EGLint major = 0, minor = 0;
    if (eglInitialize(d, &major, &minor) != EGL_TRUE) {
      note("eglInitialize failed: " + egl_error_name(eglGetError()));
      continue;
    }
    retain(d);
    const char* ext = eglQueryString(d, EGL_EXTENSIONS);
    if (!has_extension(ext, "EGL_KHR_surfaceless_context") ||
        !has_extension(ext, "EGL_KHR_no_config_context")) {
      note("no EGL_KHR_surfaceless_context or EGL_KHR_no_config_context");
      if (release(d)) eglTerminate(d);
      continue;
    }
    if (eglBindAPI(EGL_OPENGL_ES_API) != EGL_TRUE) {
      note("no OpenGL ES API: " + egl_error_name(eglGetError()));
      if (release(d)) eglTerminate(d);
      continue;
    }
    const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0,
                                 EGL_NONE};
    EGLContext c = eglCreateContext(d, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes);
    if (c == EGL_NO_CONTEXT) {
      note("no OpenGL ES 3.0 context: " + egl_error_name(eglGetError()));
      if (release(d)) eglTerminate(d);
      continue;
    }
    if (eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, c) != EGL_TRUE) {
      note("eglMakeCurrent failed: " + egl_error_name(eglGetError()));
      eglDestroyContext(d, c);
      if (release(d)) eglTerminate(d);
      continue;
    }
    impl_->display = d;
    impl_->context = c;
    platform_ = name + " (EGL " + std::to_string(major) + "." + std::to_string(minor) + ")";
    return;
  }
  throw NoDisplayError("open EGL display: " + tried);
}

EglContext::~EglContext() {
  eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(impl_->display, impl_->context);
  if (release(impl_->display)) eglTerminate(impl_->display);
  eglReleaseThread();
}

struct EglWindow::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface surface = EGL_NO_SURFACE;
};

EglWindow::EglWindow(void* gbm_device, void* gbm_surface, int gbm_format)
    : impl_(std::make_unique<Impl>()) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr || !has_extension(client, "EGL_KHR_platform_gbm")) {
    throw RenderError("open EGL display on GBM: libEGL has no EGL_KHR_platform_gbm");
  }
  EGLDisplay d = get_platform_display(EGL_PLATFORM_GBM_KHR, gbm_device, nullptr);
  EGLint major = 0, minor = 0;
  if (d == EGL_NO_DISPLAY || eglInitialize(d, &major, &minor) != EGL_TRUE) {
    throw RenderError("open EGL display on GBM: " + egl_error_name(eglGetError()));
  }
  retain(d);
  impl_->display = d;
  const auto fail = [&](const std::string& what) {
    const std::string why = egl_error_name(eglGetError());
    if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(d, impl_->context);
    if (impl_->surface != EGL_NO_SURFACE) eglDestroySurface(d, impl_->surface);
    if (release(d)) eglTerminate(d);
    throw RenderError("EGL on GBM: " + what + ": " + why);
  };
  if (eglBindAPI(EGL_OPENGL_ES_API) != EGL_TRUE) fail("eglBindAPI");
  const EGLint config_attributes[] = {
      EGL_SURFACE_TYPE,    EGL_WINDOW_BIT,     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
      EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_NONE};
  EGLint count = 0;
  if (eglChooseConfig(d, config_attributes, nullptr, 0, &count) != EGL_TRUE || count <= 0) {
    fail("no window config");
  }
  std::vector<EGLConfig> configs(static_cast<std::size_t>(count));
  eglChooseConfig(d, config_attributes, configs.data(), count, &count);
  // The config must render in the surface's format: its native visual is the GBM format.
  EGLConfig config = nullptr;
  for (EGLint i = 0; i < count && config == nullptr; ++i) {
    EGLint visual = 0;
    if (eglGetConfigAttrib(d, configs[std::size_t(i)], EGL_NATIVE_VISUAL_ID, &visual) == EGL_TRUE &&
        visual == gbm_format) {
      config = configs[std::size_t(i)];
    }
  }
  if (config == nullptr) fail("no config whose native visual is the scan-out format");
  impl_->surface = eglCreateWindowSurface(
      d, config, reinterpret_cast<EGLNativeWindowType>(gbm_surface), nullptr);
  if (impl_->surface == EGL_NO_SURFACE) fail("eglCreateWindowSurface");
  const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0,
                                       EGL_NONE};
  impl_->context = eglCreateContext(d, config, EGL_NO_CONTEXT, context_attributes);
  if (impl_->context == EGL_NO_CONTEXT) fail("no OpenGL ES 3.0 context");
  if (eglMakeCurrent(d, impl_->surface, impl_->surface, impl_->context) != EGL_TRUE) {
    fail("eglMakeCurrent");
  }
}

EglWindow::~EglWindow() {
  eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(impl_->display, impl_->context);
  eglDestroySurface(impl_->display, impl_->surface);
  if (release(impl_->display)) eglTerminate(impl_->display);
  eglReleaseThread();
}

void EglWindow::swap() {
  if (eglSwapBuffers(impl_->display, impl_->surface) != EGL_TRUE) {
    throw RenderError("EGL on GBM: eglSwapBuffers: " + egl_error_name(eglGetError()));
  }
}

}  // namespace booth::ui

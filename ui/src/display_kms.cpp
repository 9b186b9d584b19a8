// SPDX-License-Identifier: Apache-2.0
// The attached display through KMS: the one libdrm (<xf86drm.h>, <xf86drmMode.h>) and GBM
// (<gbm.h>) user. Modeset once, then every picture is drawn into the GBM surface through EGL
// (egl_context.cpp) and page-flipped; the display thread owns every handle. See display.hpp.

#include <fcntl.h>
#include <gbm.h>
#include <poll.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>

#include "booth/ui/display.hpp"
#include "booth/ui/renderer.hpp"
#include "egl_context.hpp"
#include "gl_objects.hpp"

namespace booth::ui {
namespace {

// RAII for the libdrm and GBM handles.
class UniqueFd {
 public:
  explicit UniqueFd(int fd = -1) : fd_(fd) {}
  ~UniqueFd() {
    if (fd_ >= 0) ::close(fd_);
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_;
};

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const {
    if (p != nullptr) Free(p);
  }
};
using Resources = std::unique_ptr<drmModeRes, Deleter<drmModeRes, drmModeFreeResources>>;
using Connector =
    std::unique_ptr<drmModeConnector, Deleter<drmModeConnector, drmModeFreeConnector>>;
using Encoder = std::unique_ptr<drmModeEncoder, Deleter<drmModeEncoder, drmModeFreeEncoder>>;
using Crtc = std::unique_ptr<drmModeCrtc, Deleter<drmModeCrtc, drmModeFreeCrtc>>;
using GbmDevice = std::unique_ptr<gbm_device, Deleter<gbm_device, gbm_device_destroy>>;
using GbmSurface = std::unique_ptr<gbm_surface, Deleter<gbm_surface, gbm_surface_destroy>>;

std::string errno_text(int e) {
  return std::strerror(e);
}

const char* connector_type_name(std::uint32_t type) {
  switch (type) {
    case DRM_MODE_CONNECTOR_HDMIA:
      return "HDMI-A";
    case DRM_MODE_CONNECTOR_HDMIB:
      return "HDMI-B";
    case DRM_MODE_CONNECTOR_DisplayPort:
      return "DP";
    case DRM_MODE_CONNECTOR_eDP:
      return "eDP";
    case DRM_MODE_CONNECTOR_DSI:
      return "DSI";
    case DRM_MODE_CONNECTOR_DPI:
      return "DPI";
    case DRM_MODE_CONNECTOR_VGA:
      return "VGA";
    case DRM_MODE_CONNECTOR_DVID:
      return "DVI-D";
    case DRM_MODE_CONNECTOR_Composite:
      return "Composite";
    case DRM_MODE_CONNECTOR_LVDS:
      return "LVDS";
    default:
      return "Unknown";
  }
}

// The connected connector's modes, and the drmModeModeInfo each came from.
struct ConnectedConnector {
  std::uint32_t id = 0;
  std::string name;
  std::vector<DisplayMode> modes;
  std::vector<drmModeModeInfo> infos;
};

std::optional<ConnectedConnector> first_connected(int fd, drmModeRes& res) {
  for (int i = 0; i < res.count_connectors; ++i) {
    const Connector c(drmModeGetConnector(fd, res.connectors[i]));
    if (!c || c->connection != DRM_MODE_CONNECTED || c->count_modes <= 0) continue;
    ConnectedConnector out;
    out.id = c->connector_id;
    out.name = std::string(connector_type_name(c->connector_type)) + "-" +
               std::to_string(c->connector_type_id);
    for (int m = 0; m < c->count_modes; ++m) {
      const drmModeModeInfo& info = c->modes[m];
      DisplayMode mode;
      mode.width = info.hdisplay;
      mode.height = info.vdisplay;
      mode.refresh_hz = static_cast<int>(info.vrefresh);
      mode.preferred = (info.type & DRM_MODE_TYPE_PREFERRED) != 0;
      mode.name = info.name;
      out.modes.push_back(mode);
      out.infos.push_back(info);
    }
    return out;
  }
  return std::nullopt;
}

// A CRTC the connector can drive: its current encoder's, else the first one any of its encoders
// may use.
std::uint32_t crtc_for(int fd, drmModeRes& res, std::uint32_t connector_id) {
  const Connector c(drmModeGetConnector(fd, connector_id));
  if (!c) return 0;
  if (c->encoder_id != 0) {
    const Encoder e(drmModeGetEncoder(fd, c->encoder_id));
    if (e && e->crtc_id != 0) return e->crtc_id;
  }
  for (int i = 0; i < c->count_encoders; ++i) {
    const Encoder e(drmModeGetEncoder(fd, c->encoders[i]));
    if (!e) continue;
    for (int k = 0; k < res.count_crtcs; ++k) {
      if ((e->possible_crtcs & (1u << k)) != 0) return res.crtcs[k];
    }
  }
  return 0;
}

constexpr const char* kQuadVertex = R"(#version 300 es
out vec2 v_uv;
const vec2 corners[6] = vec2[6](vec2(0.0, 0.0), vec2(1.0, 0.0), vec2(1.0, 1.0), vec2(0.0, 0.0),
                                vec2(1.0, 1.0), vec2(0.0, 1.0));
void main() {
  // Two triangles over the viewport from the vertex number alone; the picture's top row on top.
  vec2 p = corners[gl_VertexID];
  v_uv = vec2(p.x, 1.0 - p.y);
  gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}
)";
constexpr const char* kQuadFragment = R"(#version 300 es
precision mediump float;
in vec2 v_uv;
uniform sampler2D u_picture;
out vec4 o_colour;
void main() { o_colour = vec4(texture(u_picture, v_uv).rgb, 1.0); }
)";

}  // namespace

std::vector<CardInfo> probe_cards(const std::filesystem::path& dri_dir) {
  std::vector<CardInfo> cards;
  std::error_code ec;
  if (!std::filesystem::is_directory(dri_dir, ec)) return cards;
  for (const auto& entry : std::filesystem::directory_iterator(dri_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("card", 0) != 0) continue;
    CardInfo card;
    card.path = entry.path();
    const UniqueFd fd(::open(card.path.c_str(), O_RDWR | O_CLOEXEC));
    if (fd.get() < 0) {
      card.error = "cannot open: " + errno_text(errno);
    } else if (const Resources res{drmModeGetResources(fd.get())}; !res) {
      card.error = "not a KMS device: " + errno_text(errno);
    } else if (const auto c = first_connected(fd.get(), *res)) {
      card.connected = true;
      card.connector_id = c->id;
      card.connector = c->name;
      card.modes = c->modes;
    }
    cards.push_back(std::move(card));
  }
  std::sort(cards.begin(), cards.end(),
            [](const CardInfo& a, const CardInfo& b) { return a.path < b.path; });
  return cards;
}

struct Display::Impl {
  CardInfo card;
  DisplayMode mode;
  std::string description;

  std::mutex mutex;
  std::condition_variable wake, done;
  std::optional<Image> pending;
  bool stop = false;
  bool busy = false;
  std::size_t shown = 0;
  std::exception_ptr failure;
  std::exception_ptr start_failure;
  bool started = false;
  std::thread thread;

  // The display thread: open, modeset, then show pictures until stopped.
  void run();
};

namespace {

// Everything the display thread holds, destroyed in reverse order of making.
struct Scanout {
  UniqueFd fd;
  drmModeModeInfo mode{};
  std::uint32_t connector = 0, crtc = 0;
  Crtc saved;  // the CRTC's state before, to set back
  GbmDevice device;
  GbmSurface surface;
  std::unique_ptr<EglWindow> egl;
  gl::Program program;
  gl::VertexArray vao;
  gl::Texture texture;
  gbm_bo* front = nullptr;  // on the screen now
  bool modeset = false;

  explicit Scanout(int f) : fd(f) {}
  ~Scanout() {
    texture.reset();
    vao.reset();
    program.reset();
    egl.reset();
    if (saved && saved->buffer_id != 0 && saved->mode_valid) {
      std::uint32_t c = connector;
      drmModeSetCrtc(fd.get(), saved->crtc_id, saved->buffer_id, saved->x, saved->y, &c, 1,
                     &saved->mode);
    } else if (modeset) {
      drmModeSetCrtc(fd.get(), crtc, 0, 0, 0, nullptr, 0, nullptr);  // it was off: off again
    }
    if (front != nullptr) gbm_surface_release_buffer(surface.get(), front);
  }
  Scanout(const Scanout&) = delete;
  Scanout& operator=(const Scanout&) = delete;
};

// The framebuffer of a GBM buffer, made once and kept with it (removed when GBM frees it).
std::uint32_t framebuffer_of(int fd, gbm_bo* bo, const std::string& where) {
  if (void* data = gbm_bo_get_user_data(bo)) {
    return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(data));
  }
  std::uint32_t fb = 0;
  const std::uint32_t width = gbm_bo_get_width(bo), height = gbm_bo_get_height(bo);
  const std::uint32_t handles[4] = {gbm_bo_get_handle(bo).u32, 0, 0, 0};
  const std::uint32_t strides[4] = {gbm_bo_get_stride(bo), 0, 0, 0};
  const std::uint32_t offsets[4] = {0, 0, 0, 0};
  if (drmModeAddFB2(fd, width, height, gbm_bo_get_format(bo), handles, strides, offsets, &fb, 0) !=
      0) {
    throw DisplayError(where + ": drmModeAddFB2: " + errno_text(errno));
  }
  // The destroy callback gets the bo; the fd is recovered from its device.
  gbm_bo_set_user_data(
      bo, reinterpret_cast<void*>(static_cast<std::uintptr_t>(fb)), [](gbm_bo* b, void* data) {
        const int f = gbm_device_get_fd(gbm_bo_get_device(b));
        drmModeRmFB(f, static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(data)));
      });
  return fb;
}

// Waits for the page flip drmModePageFlip asked for with &flipped as its user data.
void wait_for_flip(int fd, bool& flipped, const std::string& where) {
  drmEventContext events{};
  events.version = 2;
  events.page_flip_handler = [](int, unsigned, unsigned, unsigned, void* data) {
    *static_cast<bool*>(data) = true;
  };
  while (!flipped) {
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, 1000);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) throw DisplayError(where + ": no page flip within 1 s");
    if (drmHandleEvent(fd, &events) != 0) {
      throw DisplayError(where + ": drmHandleEvent: " + errno_text(errno));
    }
  }
}

}  // namespace

void Display::Impl::run() {
  const std::string where = "display " + card.path.string();
  std::unique_ptr<Scanout> s;
  try {
    s = std::make_unique<Scanout>(::open(card.path.c_str(), O_RDWR | O_CLOEXEC));
    if (s->fd.get() < 0) throw DisplayError(where + ": open: " + errno_text(errno));
    const Resources res(drmModeGetResources(s->fd.get()));
    if (!res) throw DisplayError(where + ": not a KMS device: " + errno_text(errno));
    const auto c = first_connected(s->fd.get(), *res);
    if (!c || c->id != card.connector_id) {
      throw DisplayError(where + ": connector " + card.connector + " is no longer connected");
    }
    const std::optional<std::size_t> m = choose_mode(c->modes);
    if (!m) throw DisplayError(where + ": " + card.connector + " offers no mode");
    s->mode = c->infos[*m];
    mode = c->modes[*m];
    s->connector = c->id;
    s->crtc = crtc_for(s->fd.get(), *res, c->id);
    if (s->crtc == 0) throw DisplayError(where + ": no CRTC can drive " + card.connector);
    s->saved = Crtc(drmModeGetCrtc(s->fd.get(), s->crtc));
    s->device = GbmDevice(gbm_create_device(s->fd.get()));
    if (!s->device) throw DisplayError(where + ": gbm_create_device failed");
    s->surface = GbmSurface(gbm_surface_create(s->device.get(), std::uint32_t(mode.width),
                                               std::uint32_t(mode.height), GBM_FORMAT_XRGB8888,
                                               GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING));
    if (!s->surface) throw DisplayError(where + ": gbm_surface_create failed");
    try {
      s->egl = std::make_unique<EglWindow>(s->device.get(), s->surface.get(),
                                           static_cast<int>(GBM_FORMAT_XRGB8888));
      s->program = gl::build_program(kQuadVertex, kQuadFragment);
    } catch (const RenderError& e) {
      throw DisplayError(where + ": " + e.what());
    }
    s->vao = gl::make_vertex_array();
    s->texture = gl::make_texture();
    description = card.path.string() + " " + card.connector + " " + std::to_string(mode.width) +
                  "x" + std::to_string(mode.height) + " " + std::to_string(mode.refresh_hz) + " Hz";
  } catch (...) {
    const std::lock_guard lock(mutex);
    start_failure = std::current_exception();
    started = true;
    done.notify_all();
    return;
  }
  {
    const std::lock_guard lock(mutex);
    started = true;
    pending = Image();  // black until the first picture
  }
  done.notify_all();

  for (;;) {
    Image picture;
    {
      std::unique_lock lock(mutex);
      wake.wait(lock, [&] { return stop || pending.has_value(); });
      if (!pending) break;  // stopping with nothing left to show
      picture = std::move(*pending);
      pending.reset();
      busy = true;
    }
    try {
      glBindFramebuffer(GL_FRAMEBUFFER, 0);
      glViewport(0, 0, mode.width, mode.height);
      glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      if (picture.width > 0 && picture.height > 0) {
        const Placement p = fit_picture(picture.width, picture.height, mode.width, mode.height);
        glBindTexture(GL_TEXTURE_2D, s->texture.get());
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, picture.width, picture.height, 0, GL_RGBA,
                     GL_UNSIGNED_BYTE, picture.rgba.data());
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        // GL's viewport origin is the bottom left; the placement's the top left.
        glViewport(p.x, mode.height - p.y - p.height, p.width, p.height);
        glUseProgram(s->program.get());
        glBindVertexArray(s->vao.get());
        glDrawArrays(GL_TRIANGLES, 0, 6);
        glBindVertexArray(0);
      }
      gl::check("display: draw the picture");
      s->egl->swap();
      gbm_bo* next = gbm_surface_lock_front_buffer(s->surface.get());
      if (next == nullptr) throw DisplayError(where + ": gbm_surface_lock_front_buffer failed");
      const std::uint32_t fb = framebuffer_of(s->fd.get(), next, where);
      if (!s->modeset) {
        std::uint32_t connector = s->connector;
        if (drmModeSetCrtc(s->fd.get(), s->crtc, fb, 0, 0, &connector, 1, &s->mode) != 0) {
          const int e = errno;
          gbm_surface_release_buffer(s->surface.get(), next);
          throw DisplayError(where + ": drmModeSetCrtc: " + errno_text(e));
        }
        s->modeset = true;
      } else {
        bool flipped = false;
        if (drmModePageFlip(s->fd.get(), s->crtc, fb, DRM_MODE_PAGE_FLIP_EVENT, &flipped) != 0) {
          const int e = errno;
          gbm_surface_release_buffer(s->surface.get(), next);
          throw DisplayError(where + ": drmModePageFlip: " + errno_text(e));
        }
        wait_for_flip(s->fd.get(), flipped, where);
      }
      if (s->front != nullptr) gbm_surface_release_buffer(s->surface.get(), s->front);
      s->front = next;
    } catch (const std::exception& e) {
      const std::lock_guard lock(mutex);
      if (!failure) {
        failure = std::make_exception_ptr(DisplayError(
            dynamic_cast<const DisplayError*>(&e) != nullptr ? e.what() : where + ": " + e.what()));
      }
    }
    {
      const std::lock_guard lock(mutex);
      busy = false;
      ++shown;
    }
    done.notify_all();
  }
  s.reset();  // the CRTC as it was, every handle released, on this thread
}

Display::Display(const CardInfo& card) : impl_(std::make_unique<Impl>()) {
  if (!card.connected) {
    throw DisplayError("display " + card.path.string() + ": no connected connector" +
                       (card.error.empty() ? "" : " (" + card.error + ")"));
  }
  impl_->card = card;
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
  std::unique_lock lock(impl_->mutex);
  impl_->done.wait(lock, [&] { return impl_->started; });
  if (impl_->start_failure) {
    lock.unlock();
    impl_->thread.join();
    std::rethrow_exception(impl_->start_failure);
  }
}

Display::~Display() {
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->pending = Image();  // black last
    impl_->stop = true;
  }
  impl_->wake.notify_all();
  impl_->thread.join();
}

void Display::show(Image picture) {
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->pending = std::move(picture);
  }
  impl_->wake.notify_all();
}

void Display::wait_shown() {
  std::unique_lock lock(impl_->mutex);
  impl_->done.wait(lock, [&] { return !impl_->pending && !impl_->busy; });
  if (impl_->failure) std::rethrow_exception(impl_->failure);
}

std::size_t Display::shown() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->shown;
}

int Display::width() const {
  return impl_->mode.width;
}
int Display::height() const {
  return impl_->mode.height;
}
const std::string& Display::description() const {
  return impl_->description;
}

}  // namespace booth::ui

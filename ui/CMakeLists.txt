# SPDX-License-Identifier: Apache-2.0
# ui: what a person sees and touches: LED patterns as data, button gestures, the EGL renderer
# (thumbnails, contact sheets). Links config and core only, never device or firmware.
#
# Each vendor C library is included by one source file:
#   src/egl_context.cpp   <EGL/egl.h>   (libEGL: surfaceless Mesa, llvmpipe where there is no GPU)
#   src/png_io.cpp        <png.h>       (libpng)
#   src/text.cpp          <ft2build.h>  (FreeType, with the DejaVu Sans font of fonts-dejavu-core)
#   src/display_kms.cpp   <xf86drm.h>, <xf86drmMode.h>, <gbm.h>  (libdrm's KMS and Mesa's GBM: the
#                         attached display; its EGL window surface is in src/egl_context.cpp)
# GLES 3 (<GLES3/gl3.h>) is used by the files that draw, on the render thread only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BOOTH_EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(BOOTH_GLES REQUIRED IMPORTED_TARGET glesv2)
pkg_check_modules(BOOTH_DRM REQUIRED IMPORTED_TARGET libdrm)
pkg_check_modules(BOOTH_GBM REQUIRED IMPORTED_TARGET gbm)
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)

set(BOOTH_FONT "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf" CACHE FILEPATH
  "The TrueType font of contact sheet captions (Debian: fonts-dejavu-core)")

add_library(booth_ui
  src/indicators.cpp
  src/gestures.cpp
  src/image.cpp
  src/png_io.cpp
  src/text.cpp
  src/egl_context.cpp
  src/render_thread.cpp
  src/renderer.cpp
  src/draw_order.cpp
  src/contact_sheet.cpp
  src/crowd.cpp
  src/display.cpp
  src/display_kms.cpp
)
add_library(booth::ui ALIAS booth_ui)
target_include_directories(booth_ui PUBLIC include)
target_link_libraries(booth_ui
  PUBLIC booth::config booth::core
  PRIVATE booth_warnings PkgConfig::BOOTH_EGL PkgConfig::BOOTH_GLES PkgConfig::BOOTH_DRM
    PkgConfig::BOOTH_GBM PNG::PNG Freetype::Freetype
    nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(booth_ui PRIVATE BOOTH_FONT="${BOOTH_FONT}")

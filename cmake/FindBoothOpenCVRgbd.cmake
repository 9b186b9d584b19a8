# SPDX-License-Identifier: Apache-2.0
# FindBoothOpenCVRgbd: OpenCV's rgbd module (libopencv-contrib-dev) for bench_recon's peer, as the
# imported target BoothOpenCVRgbd::rgbd; sets BoothOpenCVRgbd_FOUND and BoothOpenCVRgbd_VERSION.
#
# OpenCV's own CMake config (OpenCVConfig.cmake) is tried first. Debian ships it in libopencv-dev,
# the metapackage of every module, which libopencv-contrib-dev does not pull in (this machine has
# the module packages without it), so without the config the headers and libraries of the three
# modules the peer uses are looked for directly. In a cross build the libraries are searched for the
# target's architecture only (the toolchain's find-root rules), so an amd64-only OpenCV is not found
# for arm64 and the peer is left out.

find_package(OpenCV CONFIG QUIET COMPONENTS core imgproc rgbd)
if(OpenCV_FOUND)
  add_library(BoothOpenCVRgbd::rgbd INTERFACE IMPORTED)
  target_link_libraries(BoothOpenCVRgbd::rgbd INTERFACE ${OpenCV_LIBS})
  set(BoothOpenCVRgbd_VERSION ${OpenCV_VERSION})
  set(BoothOpenCVRgbd_FOUND TRUE)
  return()
endif()

find_path(BoothOpenCVRgbd_INCLUDE_DIR opencv2/rgbd.hpp PATH_SUFFIXES opencv4)
find_library(BoothOpenCVRgbd_RGBD_LIBRARY opencv_rgbd)
find_library(BoothOpenCVRgbd_IMGPROC_LIBRARY opencv_imgproc)
find_library(BoothOpenCVRgbd_CORE_LIBRARY opencv_core)
if(BoothOpenCVRgbd_INCLUDE_DIR AND EXISTS "${BoothOpenCVRgbd_INCLUDE_DIR}/opencv2/core/version.hpp")
  file(STRINGS "${BoothOpenCVRgbd_INCLUDE_DIR}/opencv2/core/version.hpp" _ocv_version
       REGEX "#define CV_VERSION_(MAJOR|MINOR|REVISION) ")
  string(REGEX REPLACE ".*MAJOR +([0-9]+).*MINOR +([0-9]+).*REVISION +([0-9]+).*" "\\1.\\2.\\3"
         BoothOpenCVRgbd_VERSION "${_ocv_version}")
endif()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(BoothOpenCVRgbd
  REQUIRED_VARS BoothOpenCVRgbd_RGBD_LIBRARY BoothOpenCVRgbd_IMGPROC_LIBRARY
                BoothOpenCVRgbd_CORE_LIBRARY BoothOpenCVRgbd_INCLUDE_DIR
  VERSION_VAR BoothOpenCVRgbd_VERSION)
if(BoothOpenCVRgbd_FOUND AND NOT TARGET BoothOpenCVRgbd::rgbd)
  add_library(BoothOpenCVRgbd::rgbd INTERFACE IMPORTED)
  set_target_properties(BoothOpenCVRgbd::rgbd PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${BoothOpenCVRgbd_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES
      "${BoothOpenCVRgbd_RGBD_LIBRARY};${BoothOpenCVRgbd_IMGPROC_LIBRARY};${BoothOpenCVRgbd_CORE_LIBRARY}")
endif()
mark_as_advanced(BoothOpenCVRgbd_INCLUDE_DIR BoothOpenCVRgbd_RGBD_LIBRARY
                 BoothOpenCVRgbd_IMGPROC_LIBRARY BoothOpenCVRgbd_CORE_LIBRARY)

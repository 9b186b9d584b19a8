# SPDX-License-Identifier: Apache-2.0
# device: one adapter per piece of hardware, each behind a small interface with a twin.
#
#   booth_device_sim      the virtual Kinect's settings, scene geometry and renderer (plain C++),
#                         position-independent: linked into the driver below and into booth_device
#   booth_device          DepthSource and its backends: the .oni reader and writer, OpenNI2 (live
#                         devices, and recording the virtual Kinect), libfreenect (recorded by the
#                         writer); openni2_source.cpp is the one <OpenNI.h> user
#   booth_virtual_kinect  libBoothVirtualKinect.so, the OpenNI2 driver (virtual_kinect_driver.cpp is
#                         the one <Driver/OniDriverAPI.h> user)
#
# OpenNI2 loads the drivers in OpenNI2/Drivers/ beside the libOpenNI2.so it was loaded from. The build
# tree gets its own such folder, <build>/device/openni2-runtime/, holding a copy of the system's
# libOpenNI2.so.0, and OpenNI2/Drivers/ with the system's libOniFile.so.0 and our driver. booth_device
# links that copy, so the build tree's programs find it through their build RPATH (and any program
# can be pointed at it with LD_LIBRARY_PATH=<build>/device/openni2-runtime) without touching the
# system; installed programs lose the build RPATH and use the system's libOpenNI2, whose driver folder
# the install rule below puts our driver in.

# Cross builds (cmake/toolchains/): the runtime folder must hold the target's libOpenNI2 and
# libOniFile (/usr/lib/aarch64-linux-gnu/... from libopenni2-dev:arm64), not the build machine's:
# the library is looked for in the target's multiarch folder first, and a find that lands anywhere
# else is an error here rather than a "wrong ELF class" when the tests run.
find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2 REQUIRED)
if(CMAKE_LIBRARY_ARCHITECTURE)
  set(BOOTH_OPENNI2_HINTS "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}")
endif()
find_library(OPENNI2_LIBRARY NAMES OpenNI2 HINTS ${BOOTH_OPENNI2_HINTS} REQUIRED)
get_filename_component(OPENNI2_LIBRARY_REAL "${OPENNI2_LIBRARY}" REALPATH)
get_filename_component(OPENNI2_LIBDIR "${OPENNI2_LIBRARY_REAL}" DIRECTORY)
if(CMAKE_CROSSCOMPILING AND CMAKE_LIBRARY_ARCHITECTURE
   AND NOT OPENNI2_LIBDIR MATCHES "/${CMAKE_LIBRARY_ARCHITECTURE}$")
  message(FATAL_ERROR "OpenNI2: found ${OPENNI2_LIBRARY_REAL}, which is not in a "
    "${CMAKE_LIBRARY_ARCHITECTURE} folder: install the target's libopenni2-dev "
    "(arm64: firmware/scripts/cross-arm64 does) or set OPENNI2_LIBRARY")
endif()
set(BOOTH_OPENNI2_DRIVER_DIR "${OPENNI2_LIBDIR}/OpenNI2/Drivers" CACHE PATH
  "The system's OpenNI2 driver folder: where `install` puts libBoothVirtualKinect.so (taken relative to /usr under the install prefix)")
find_file(OPENNI2_ONIFILE_DRIVER libOniFile.so.0 PATHS "${BOOTH_OPENNI2_DRIVER_DIR}" NO_DEFAULT_PATH
  REQUIRED)

set(BOOTH_OPENNI2_RUNTIME_DIR "${CMAKE_CURRENT_BINARY_DIR}/openni2-runtime")
set(BOOTH_OPENNI2_RUNTIME_DRIVERS "${BOOTH_OPENNI2_RUNTIME_DIR}/OpenNI2/Drivers")
add_custom_command(
  OUTPUT "${BOOTH_OPENNI2_RUNTIME_DIR}/libOpenNI2.so.0" "${BOOTH_OPENNI2_RUNTIME_DRIVERS}/libOniFile.so.0"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${BOOTH_OPENNI2_RUNTIME_DRIVERS}"
  COMMAND ${CMAKE_COMMAND} -E copy "${OPENNI2_LIBRARY_REAL}" "${BOOTH_OPENNI2_RUNTIME_DIR}/libOpenNI2.so.0"
  COMMAND ${CMAKE_COMMAND} -E copy "${OPENNI2_ONIFILE_DRIVER}" "${BOOTH_OPENNI2_RUNTIME_DRIVERS}/libOniFile.so.0"
  DEPENDS "${OPENNI2_LIBRARY_REAL}" "${OPENNI2_ONIFILE_DRIVER}"
  COMMENT "OpenNI2 runtime folder for the build tree: ${BOOTH_OPENNI2_RUNTIME_DIR}")
add_custom_target(booth_openni2_runtime
  DEPENDS "${BOOTH_OPENNI2_RUNTIME_DIR}/libOpenNI2.so.0" "${BOOTH_OPENNI2_RUNTIME_DRIVERS}/libOniFile.so.0")

add_library(booth_openni2 SHARED IMPORTED GLOBAL)
set_target_properties(booth_openni2 PROPERTIES
  IMPORTED_LOCATION "${BOOTH_OPENNI2_RUNTIME_DIR}/libOpenNI2.so.0"
  IMPORTED_SONAME libOpenNI2.so.0
  INTERFACE_INCLUDE_DIRECTORIES "${OPENNI2_INCLUDE_DIR}"
  INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${OPENNI2_INCLUDE_DIR}")

# The driver links booth::core into a shared object: core, storage and config must be
# position-independent.
set_property(TARGET booth_core booth_storage booth_config PROPERTY POSITION_INDEPENDENT_CODE ON)

add_library(booth_device_sim STATIC
  src/virtual_kinect.cpp
  src/virtual_kinect_scene.cpp
)
target_include_directories(booth_device_sim PUBLIC include)
target_link_libraries(booth_device_sim PUBLIC booth::config booth::core PRIVATE booth_warnings)
set_property(TARGET booth_device_sim PROPERTY POSITION_INDEPENDENT_CODE ON)

# The appliance's other devices, each vendor C library in one source: libgpiod's v1.6 C++ bindings
# (gpio_gpiod.cpp), libsystemd's sd-daemon (notify.cpp), libusb-1.0 (camera_watch.cpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx>=1.6)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(booth_device STATIC
  src/depth_source.cpp
  src/oni_reader.cpp
  src/oni_colour.cpp
  src/oni_writer.cpp
  src/openni2_source.cpp
  src/storage.cpp
  src/gpio.cpp
  src/gpio_gpiod.cpp
  src/notify.cpp
  src/camera_watch.cpp
  src/freenect_source.cpp
)
add_library(booth::device ALIAS booth_device)
target_include_directories(booth_device PUBLIC include)
target_link_libraries(booth_device
  PUBLIC booth::config booth::core booth_device_sim
  PRIVATE booth_warnings booth_openni2 ${CMAKE_DL_LIBS} Threads::Threads spdlog::spdlog
    PkgConfig::GPIODCXX PkgConfig::LIBUSB PkgConfig::LIBSYSTEMD
    nlohmann_json::nlohmann_json)
add_dependencies(booth_device booth_openni2_runtime booth_virtual_kinect)

# libfreenect (the Xbox Kinect v1; freenect_source.cpp is the one <libfreenect.h> user) and the
# folder of its replay library fakenect, which the tests load in its place via LD_LIBRARY_PATH.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FREENECT REQUIRED IMPORTED_TARGET libfreenect)
target_link_libraries(booth_device PRIVATE PkgConfig::FREENECT)
list(GET FREENECT_LINK_LIBRARIES 0 BOOTH_FREENECT_LIBRARY)
get_filename_component(BOOTH_FAKENECT_DIR "${BOOTH_FREENECT_LIBRARY}" DIRECTORY)
set(BOOTH_FAKENECT_DIR "${BOOTH_FAKENECT_DIR}/fakenect" PARENT_SCOPE)

# The driver: libBoothVirtualKinect.so.0 (+ the .so link) straight into the runtime folder. Only the
# oniDriver* entry points are exported; the booth code linked into it stays private to it.
add_library(booth_virtual_kinect SHARED src/virtual_kinect_driver.cpp)
target_link_libraries(booth_virtual_kinect PRIVATE booth_warnings booth_device_sim Threads::Threads)
target_include_directories(booth_virtual_kinect SYSTEM PRIVATE "${OPENNI2_INCLUDE_DIR}")
target_link_options(booth_virtual_kinect PRIVATE "LINKER:--exclude-libs,ALL")
# Every symbol resolved at link time, except under clang's sanitizers (BOOTH_SANITIZE, BOOTH_FUZZ):
# clang links their runtime into the executable only, which provides it to the driver when
# OpenNI2 loads it (g++ links libasan/libtsan.so into the shared object itself).
if(NOT (BOOTH_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang"))
  target_link_options(booth_virtual_kinect PRIVATE "LINKER:--no-undefined")
endif()
set_target_properties(booth_virtual_kinect PROPERTIES
  OUTPUT_NAME BoothVirtualKinect
  VERSION 0
  SOVERSION 0
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY "${BOOTH_OPENNI2_RUNTIME_DRIVERS}")
add_dependencies(booth_virtual_kinect booth_openni2_runtime)
# Relative to the install prefix (lib/<multiarch>/OpenNI2/Drivers for the system's /usr one), so that
# a staged install (--prefix or DESTDIR) or a package never writes into the build machine's /usr.
file(RELATIVE_PATH BOOTH_OPENNI2_DRIVER_INSTALL_DIR /usr "${BOOTH_OPENNI2_DRIVER_DIR}")
if(BOOTH_OPENNI2_DRIVER_INSTALL_DIR MATCHES "^\\.\\.")
  set(BOOTH_OPENNI2_DRIVER_INSTALL_DIR "${BOOTH_OPENNI2_DRIVER_DIR}")  # outside /usr: as it is
endif()
install(TARGETS booth_virtual_kinect LIBRARY DESTINATION "${BOOTH_OPENNI2_DRIVER_INSTALL_DIR}"
  NAMELINK_SKIP)

# For the tests: where the runtime folder is.
set(BOOTH_OPENNI2_RUNTIME_DIR "${BOOTH_OPENNI2_RUNTIME_DIR}" PARENT_SCOPE)

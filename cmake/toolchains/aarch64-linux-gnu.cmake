# SPDX-License-Identifier: Apache-2.0
# Cross-compiling the booth for 64-bit ARM (Raspberry Pi 4/5, Rock Pi, Jetson) on a Debian 12 x86
# machine, with Debian's multiarch: the compilers of crossbuild-essential-arm64 and the project's
# -dev packages installed as :arm64 (firmware/scripts/cross-arm64 installs both and explains the
# exceptions). Use:
#
#   cmake -S . -B build-arm64 -G Ninja \
#     -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake
#
# The target's libraries live beside the host's in /usr/lib/aarch64-linux-gnu, its arch-specific
# headers in /usr/include/aarch64-linux-gnu, so the "sysroot" is the host's / and what keeps the
# x86 ones out is the library architecture below (find_* look in lib/aarch64-linux-gnu, never in
# lib/x86_64-linux-gnu) and pkg-config's libdir. Programs the build runs (gtest_discover_tests) and
# ctest's tests run under qemu-user through CMAKE_CROSSCOMPILING_EMULATOR.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(BOOTH_CROSS_TRIPLET aarch64-linux-gnu)
set(CMAKE_C_COMPILER ${BOOTH_CROSS_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${BOOTH_CROSS_TRIPLET}-g++)
set(CMAKE_AR ${BOOTH_CROSS_TRIPLET}-ar CACHE FILEPATH "")
set(CMAKE_RANLIB ${BOOTH_CROSS_TRIPLET}-ranlib CACHE FILEPATH "")
set(CMAKE_STRIP ${BOOTH_CROSS_TRIPLET}-strip CACHE FILEPATH "")

# Where find_library/find_path/find_package look: the cross toolchain's own folder, then the host's
# / (multiarch). Programs (compilers, pkg-config, node) are always the host's.
set(CMAKE_FIND_ROOT_PATH /usr/${BOOTH_CROSS_TRIPLET} /)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# Debian's CMake package configs of multiarch libraries are in lib/<triplet>/cmake.
list(APPEND CMAKE_PREFIX_PATH /usr/lib/${BOOTH_CROSS_TRIPLET}/cmake)

# pkg-config (FindPkgConfig) must read the arm64 .pc files only: LIBDIR replaces its default
# search path (which holds the x86 ones), /usr/share/pkgconfig keeps the arch-independent ones.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/${BOOTH_CROSS_TRIPLET}/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "")

# Test programs and the programs the build runs, under user-mode emulation. -L is the prefix qemu
# (and the guest's dynamic loader) try first for absolute paths; see BOOTH_QEMU_LD_PREFIX.
find_program(BOOTH_QEMU_AARCH64 NAMES qemu-aarch64-static qemu-aarch64)
set(BOOTH_QEMU_LD_PREFIX "" CACHE PATH
  "qemu-aarch64 -L prefix; empty: the host's / (the multiarch libc6:arm64), which matches the libraries of the :arm64 packages")
if(BOOTH_QEMU_AARCH64)
  if(BOOTH_QEMU_LD_PREFIX)
    set(CMAKE_CROSSCOMPILING_EMULATOR "${BOOTH_QEMU_AARCH64};-L;${BOOTH_QEMU_LD_PREFIX}")
  else()
    set(CMAKE_CROSSCOMPILING_EMULATOR "${BOOTH_QEMU_AARCH64}")
  endif()
endif()

# GCC's note that the arm64 passing of some std::pair arguments changed in GCC 10.1 concerns only
# linking with code built by GCC 9 or older, which a Debian 12 build never does.
set(CMAKE_CXX_FLAGS_INIT "-Wno-psabi")

# SPDX-License-Identifier: Apache-2.0
# systemd/: data only (docs/architecture.md). The install rules of the appliance live here, after
# every target exists: `cmake --install build` (prefix /usr) gives the layout a Debian system
# expects, `DESTDIR=stage cmake --install build --prefix /usr` or `--prefix stage` stage it, and
# `cpack -G DEB` (from the build dir) packs it. Relative destinations land under the prefix;
# /etc/booth is /etc for the /usr prefix, <prefix>/etc otherwise.
include(GNUInstallDirs)

set(BOOTH_UNIT_DIR lib/systemd/system CACHE STRING "systemd system units, relative to the prefix")
set(BOOTH_SYSUSERS_DIR lib/sysusers.d CACHE STRING "sysusers.d, relative to the prefix")
set(BOOTH_TMPFILES_DIR lib/tmpfiles.d CACHE STRING "tmpfiles.d, relative to the prefix")
set(BOOTH_UDEV_RULES_DIR lib/udev/rules.d CACHE STRING "udev rules, relative to the prefix")
set(BOOTH_PRESET_DIR "${CMAKE_INSTALL_DATADIR}/booth")

# Binaries: the booth tool has its rule in firmware/, the daemon here with its units.
install(TARGETS boothd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS booth-eject DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/booth)

# Units and system integration.
install(FILES boothd.service booth-eject.service booth-eject.path DESTINATION ${BOOTH_UNIT_DIR})
install(FILES booth.sysusers DESTINATION ${BOOTH_SYSUSERS_DIR} RENAME booth.conf)
install(FILES booth.tmpfiles DESTINATION ${BOOTH_TMPFILES_DIR} RENAME booth.conf)
install(FILES 59-booth.rules DESTINATION ${BOOTH_UDEV_RULES_DIR})

# Config: the default booth.toml (written in config/, installed once it exists) in /etc/booth; the
# presets (feature masks, body templates, LOD ladders) read-only in /usr/share/booth.
# GNUInstallDirs' rule (prefix /usr -> /etc), applied when installing rather than when configuring,
# so that `--prefix /usr`, cpack and `--prefix /tmp/stage` (-> /tmp/stage/etc) are all right.
install(CODE "
  set(booth_toml \"${PROJECT_SOURCE_DIR}/config/booth.toml\")
  if(EXISTS \"\${booth_toml}\")
    if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
      set(booth_etc /etc)
    else()
      set(booth_etc \"\${CMAKE_INSTALL_PREFIX}/etc\")
    endif()
    file(INSTALL DESTINATION \"\${booth_etc}/booth\" TYPE FILE FILES \"\${booth_toml}\")
  endif()")
foreach(preset masks bodies ladders profiles)
  install(DIRECTORY "${PROJECT_SOURCE_DIR}/config/${preset}" DESTINATION "${BOOTH_PRESET_DIR}"
    PATTERN "README.md" EXCLUDE)
endforeach()
install(FILES "${PROJECT_SOURCE_DIR}/README.md" DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The licence, where Debian keeps a package's (the bundled data's own licences: README.md).
install(FILES "${PROJECT_SOURCE_DIR}/LICENSE" DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME copyright)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME systemd.md)

# `cpack -G DEB` in the build folder: booth_<version>_<arch>.deb. The maintainer scripts create
# the user, the folders and start the units (debian/); Depends come from dpkg-shlibdeps.
set(CPACK_PACKAGE_NAME booth)
set(CPACK_PACKAGE_VENDOR "booth")
set(CPACK_PACKAGE_CONTACT "booth maintainers <booth@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "push-button 3D scanning booth: boothd, the booth tool and their systemd units")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# A cross build's package is for the target, not for the machine cpack runs on (dpkg's answer).
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
endif()
# systemd-mount, systemd-sysusers, systemd-tmpfiles; udev for the rules; findmnt and umount for
# booth-eject. The shared libraries come from dpkg-shlibdeps (SHLIBDEPS above), which names only
# libEGL's dispatcher (libegl1): Mesa's EGL and its DRI drivers (llvmpipe where there is no GPU)
# are what makes a display for the thumbnails and contact sheet on a board without another GL
# driver, and the captions are drawn in DejaVu Sans (ui/src/text.cpp).
set(CPACK_DEBIAN_PACKAGE_DEPENDS
  "systemd (>= 252), udev, util-linux, mount, libegl-mesa0, libgl1-mesa-dri, fonts-dejavu-core")
set(BOOTH_DEB_CONTROL "${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst"
  "${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm" "${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm")
if(EXISTS "${PROJECT_SOURCE_DIR}/config/booth.toml")
  # dpkg keeps a local edit of /etc/booth/booth.toml across upgrades.
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/conffiles" "/etc/booth/booth.toml\n")
  list(APPEND BOOTH_DEB_CONTROL "${CMAKE_CURRENT_BINARY_DIR}/conffiles")
endif()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${BOOTH_DEB_CONTROL}")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)

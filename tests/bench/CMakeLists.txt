# SPDX-License-Identifier: Apache-2.0
# Benchmarks: programs that print tables beside the peer libraries, never timed tests.

# bench_recon: the reconstruction (core/recon.hpp) on synthetic turns of the bundled head through
# the virtual Kinect; needs nothing beyond the main build. Its peers are optional, each in its own
# source (one per vendor library) compiled into this program only, never into the product:
# OpenCV's rgbd module (libopencv-contrib-dev; cmake/FindBoothOpenCVRgbd.cmake) and Open3D
# (libopen3d-dev, its CMake config, with OpenMP to set its thread count). Debian packages both for
# amd64 only, so the arm64 cross build finds neither and builds bench_recon without them; the
# program prints which peers it was built with.
add_executable(bench_recon bench_recon.cpp child_process.cpp)
cmake_path(ABSOLUTE_PATH CMAKE_CURRENT_SOURCE_DIR NORMALIZE OUTPUT_VARIABLE _recon_bench_dir)
cmake_path(GET _recon_bench_dir PARENT_PATH _recon_tests_dir)
cmake_path(GET _recon_tests_dir PARENT_PATH _recon_root)
target_compile_definitions(bench_recon PRIVATE BOOTH_SOURCE_DIR="${_recon_root}")
target_link_libraries(bench_recon PRIVATE booth_warnings booth::core booth::device)
list(APPEND CMAKE_MODULE_PATH "${_recon_root}/cmake")
find_package(BoothOpenCVRgbd QUIET)
if(BoothOpenCVRgbd_FOUND)
  message(STATUS "bench_recon: OpenCV rgbd ${BoothOpenCVRgbd_VERSION} found: OpenCV peer built")
  target_sources(bench_recon PRIVATE peer_opencv_rgbd.cpp)
  target_compile_definitions(bench_recon PRIVATE BOOTH_BENCH_OPENCV_RGBD=1)
  target_link_libraries(bench_recon PRIVATE BoothOpenCVRgbd::rgbd)
else()
  message(STATUS "bench_recon: OpenCV rgbd (libopencv-contrib-dev) not found: no OpenCV peer")
endif()
find_package(Open3D QUIET)
find_package(OpenMP QUIET COMPONENTS CXX)
if(Open3D_FOUND AND OpenMP_CXX_FOUND)
  message(STATUS "bench_recon: Open3D ${Open3D_VERSION} found: Open3D peer built")
  target_sources(bench_recon PRIVATE peer_open3d.cpp)
  target_compile_definitions(bench_recon PRIVATE BOOTH_BENCH_OPEN3D=1)
  target_link_libraries(bench_recon PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
  # bench_colour_open3d: the colour benchmark's Open3D peer (bench_colour.sh runs it when built).
  add_executable(bench_colour_open3d bench_colour_open3d.cpp)
  target_link_libraries(bench_colour_open3d PRIVATE booth_warnings booth::config booth::core
    booth::device booth_firmware Open3D::Open3D OpenMP::OpenMP_CXX)
else()
  message(STATUS "bench_recon: Open3D (libopen3d-dev) or OpenMP not found: no Open3D peer")
endif()

find_package(CGAL QUIET)
find_package(meshoptimizer QUIET)
if(NOT CGAL_FOUND OR NOT meshoptimizer_FOUND)
  message(STATUS "bench: CGAL or meshoptimizer not found, benchmarks not built")
  return()
endif()
# CGAL's Garland-Heckbert policies solve their quadrics with Eigen (CGAL_EIGEN3_ENABLED).
include(CGAL_Eigen3_support)
if(NOT TARGET CGAL::Eigen3_support)
  message(STATUS "bench: CGAL found no Eigen 3 (needed by its Garland-Heckbert policies), benchmarks not built")
  return()
endif()

# bench_simplify: booth::core::simplify against CGAL (Lindstrom-Turk, Garland-Heckbert), OpenMesh's
# Decimater (ModQuadric) and meshoptimizer, on tests/data/igea-head.ply; see bench_simplify.cpp.
#
# Warnings: the bench is the project's own code and gets booth_warnings like the rest (so -Werror in
# CI applies to it). The vendor headers do not trip them: CGAL, Boost, OpenMesh, meshoptimizer and
# CLI11 all come from /usr/include, which the compiler treats as a system directory, and every
# imported target's include directories are SYSTEM in CMake anyway. One exception: GCC 12 reports a
# -Wmaybe-uninitialized from Eigen inside CGAL's Garland-Heckbert quadrics after inlining them into
# methods_cgal.cpp (a middle-end warning, which the system-header rule does not catch), so that one
# warning is off for that one file.
set_source_files_properties(methods_cgal.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
add_executable(bench_simplify
  bench_simplify.cpp
  child_process.cpp
  methods_booth.cpp
  methods_cgal.cpp
  methods_meshopt.cpp
  methods_openmesh.cpp
  self_test.cpp
  surface_distance.cpp
)
# Where the default input (tests/data/igea-head.ply) and mask (config/masks/igea-face.toml) live.
cmake_path(ABSOLUTE_PATH CMAKE_CURRENT_SOURCE_DIR NORMALIZE OUTPUT_VARIABLE _bench_dir)
cmake_path(GET _bench_dir PARENT_PATH _tests_dir)
cmake_path(GET _tests_dir PARENT_PATH BOOTH_BENCH_SOURCE_ROOT)
target_compile_definitions(bench_simplify PRIVATE BOOTH_SOURCE_DIR="${BOOTH_BENCH_SOURCE_ROOT}")
target_link_libraries(bench_simplify PRIVATE
  booth_warnings booth::config booth::core
  CGAL::CGAL CGAL::Eigen3_support meshoptimizer::meshoptimizer OpenMeshCore OpenMeshTools
  CLI11::CLI11 Threads::Threads)

# bench_colour_simplify: the simplifier's colour term on the painted head, beside meshoptimizer
# and OpenMesh (their survivors keep their colours too); see bench_colour_simplify.cpp.
add_executable(bench_colour_simplify
  bench_colour_simplify.cpp
  methods_booth.cpp
  methods_meshopt.cpp
  methods_openmesh.cpp
)
target_compile_definitions(bench_colour_simplify PRIVATE BOOTH_SOURCE_DIR="${BOOTH_BENCH_SOURCE_ROOT}")
target_link_libraries(bench_colour_simplify PRIVATE
  booth_warnings booth::config booth::core meshoptimizer::meshoptimizer OpenMeshCore OpenMeshTools
  CLI11::CLI11)

# bench_texture: the LOD levels' baked textures against their vertex colours (COLOR_0), on the
# painted head or a coloured PLY; see bench_texture.cpp.
add_executable(bench_texture bench_texture.cpp)
target_compile_definitions(bench_texture PRIVATE BOOTH_SOURCE_DIR="${BOOTH_BENCH_SOURCE_ROOT}")
target_link_libraries(bench_texture PRIVATE booth_warnings booth::config booth::core CLI11::CLI11)

# The benchmark's own check of its surface-distance code on known cases, as a test.
add_test(NAME bench.simplify_self_test COMMAND bench_simplify --self-test)
set_tests_properties(bench.simplify_self_test PROPERTIES LABELS bench)

# bench_fusion: the paper's Table 1 (original and improved FCF fusion) on the bundled head and the
# default template, the fusion time and a whole LOD set's time; see bench_fusion.cpp.
add_executable(bench_fusion bench_fusion.cpp)
target_compile_definitions(bench_fusion PRIVATE BOOTH_SOURCE_DIR="${BOOTH_BENCH_SOURCE_ROOT}")
target_link_libraries(bench_fusion PRIVATE booth_warnings booth::config booth::core CGAL::CGAL
  CLI11::CLI11 spdlog::spdlog)

# Benchmarks: programs that print tables beside the peer libraries, never timed tests.

# bench_recon: the reconstruction (core/recon.hpp) on synthetic turns of the bundled head through
# the virtual Kinect; needs nothing beyond the main build. Its peers (OpenCV rgbd from
# libopencv-contrib-dev, Open3D from libopen3d-dev) are optional and not wired in yet; they are
# looked for here only to say so.
add_executable(bench_recon bench_recon.cpp)
cmake_path(ABSOLUTE_PATH CMAKE_CURRENT_SOURCE_DIR NORMALIZE OUTPUT_VARIABLE _recon_bench_dir)
cmake_path(GET _recon_bench_dir PARENT_PATH _recon_tests_dir)
cmake_path(GET _recon_tests_dir PARENT_PATH _recon_root)
target_compile_definitions(bench_recon PRIVATE BOOTH_SOURCE_DIR="${_recon_root}")
target_link_libraries(bench_recon PRIVATE booth_warnings booth::core booth::device)
find_package(OpenCV QUIET COMPONENTS rgbd)
find_package(Open3D QUIET)
if(NOT OpenCV_FOUND)
  message(STATUS "bench_recon: OpenCV rgbd (libopencv-contrib-dev) not found: no OpenCV peer")
endif()
if(NOT Open3D_FOUND)
  message(STATUS "bench_recon: Open3D (libopen3d-dev) not found: no Open3D peer")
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

# bench_fusion: the paper's Table 1 (original and improved FCF fusion) on the bundled head and the
# default template, the fusion time and a whole LOD set's time; see bench_fusion.cpp.
add_executable(bench_fusion bench_fusion.cpp)
target_compile_definitions(bench_fusion PRIVATE BOOTH_SOURCE_DIR="${BOOTH_BENCH_SOURCE_ROOT}")
target_link_libraries(bench_fusion PRIVATE booth_warnings booth::config booth::core CGAL::CGAL
  CLI11::CLI11 spdlog::spdlog)

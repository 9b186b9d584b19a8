# SPDX-License-Identifier: Apache-2.0
# core: the algorithms. Pure computation: no threads of its own, no devices, no GL.
add_library(booth_core
  src/mesh.cpp
  src/mesh_io.cpp
  src/mesh_io/ply.cpp
  src/mesh_io/obj.cpp
  src/mesh_io/off.cpp
  src/clean.cpp
  src/simplify.cpp
  src/masks.cpp
  src/head_frame.cpp
  src/topology.cpp
  src/cut.cpp
  src/holes.cpp
  src/frame.cpp
  src/head.cpp
  src/fusion.cpp
  src/fusion/band.cpp
  src/fusion/strip.cpp
  src/fusion/overlay.cpp
  src/fusion_zipper.cpp
  src/avatar/assemble.cpp
  src/intersect.cpp
  src/untangle.cpp
  src/surface_distance.cpp
  src/lod.cpp
  src/lod_library.cpp
  src/gltf_writer.cpp
  src/sha256.cpp
  src/file_io.cpp
  src/safe_dir.cpp
  src/recon.cpp
  src/recon/marching_cubes.cpp
)
add_library(booth::core ALIAS booth_core)
target_include_directories(booth_core PUBLIC include)
target_link_libraries(booth_core
  PUBLIC booth::config Eigen3::Eigen
  PRIVATE booth_warnings OpenMeshCore fmt::fmt)

# The LOD set's files: glTF through Debian's tinygltf (a shared library; only src/gltf_writer.cpp
# includes it), SHA-256 through OpenSSL's libcrypto (only src/sha256.cpp), manifests and the
# library index through nlohmann/json (only src/lod_library.cpp).
find_package(TinyGLTF REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
target_link_libraries(booth_core PRIVATE TinyGLTF::TinyGLTF OpenSSL::Crypto
  nlohmann_json::nlohmann_json)

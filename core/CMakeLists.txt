# SPDX-License-Identifier: Apache-2.0
# storage/: a module of its own, below the algorithms (booth::storage): files written atomically,
# folders opened beneath a mount without following links, SHA-256, owned file descriptors. Every
# file the booth writes goes through it; it knows nothing of meshes.
add_subdirectory(storage)

# core: the algorithms. Pure computation: no threads of its own, no devices, no GL.
# The sources follow the paper: mesh/ (the mesh, its files, topology and distances), preprocess/
# (2.1: cleaning, cuts, holes), simplify/ (2.2 and its preserved regions), avatar/ (2.3: the head
# frame, the head's preparation, FCF fusion and the chain that assembles them), rig/ (skeletons,
# skin weights and MakeHuman's rigged bodies), colour/ (per-vertex colour, CIELAB, the painted
# head), recon/ (the scan's reconstruction) and lod/ (3: the
# levels, their glTF and the LOD library they are kept in, on a stick or in a folder). Files are
# read and written through storage/.
add_library(booth_core
  src/mesh/mesh.cpp
  src/mesh/mesh_io.cpp
  src/mesh/mesh_io/ply.cpp
  src/mesh/mesh_io/obj.cpp
  src/mesh/mesh_io/off.cpp
  src/mesh/attributes.cpp
  src/mesh/topology.cpp
  src/mesh/intersect.cpp
  src/mesh/surface_distance.cpp
  src/preprocess/clean.cpp
  src/preprocess/cut.cpp
  src/preprocess/holes.cpp
  src/preprocess/untangle.cpp
  src/simplify/simplify.cpp
  src/simplify/params.cpp
  src/simplify/masks.cpp
  src/avatar/head_frame.cpp
  src/avatar/frame.cpp
  src/avatar/head.cpp
  src/avatar/fusion.cpp
  src/avatar/fusion/band.cpp
  src/avatar/fusion/strip.cpp
  src/avatar/fusion/overlay.cpp
  src/avatar/fusion_zipper.cpp
  src/avatar/assemble.cpp
  src/avatar/avatar_colour.cpp
  src/rig/skin.cpp
  src/rig/makehuman.cpp
  src/rig/animation.cpp
  src/colour/colour.cpp
  src/colour/paint.cpp
  src/colour/texture.cpp
  src/colour/jpeg.cpp
  src/recon/recon.cpp
  src/recon/marching_cubes.cpp
  src/recon/colour_volume.cpp
  src/recon/settings.cpp
  src/lod/lod.cpp
  src/lod/gltf_writer.cpp
  src/lod/texture_bake.cpp
  src/lod/library.cpp
)
add_library(booth::core ALIAS booth_core)
target_include_directories(booth_core PUBLIC include PRIVATE src)
target_link_libraries(booth_core
  PUBLIC booth::config booth::storage Eigen3::Eigen
  PRIVATE booth_warnings OpenMeshCore fmt::fmt)

# The LOD set's files: glTF through Debian's tinygltf (a shared library; only
# src/lod/gltf_writer.cpp includes it), manifests and the library index through nlohmann/json (and
# MakeHuman's rig and weights files, src/rig/makehuman.cpp).
find_package(TinyGLTF REQUIRED)
target_link_libraries(booth_core PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
# The images of textured meshes (src/colour/texture.cpp): PNG; and JPEG (src/colour/jpeg.cpp: the
# .oni colour frames and the LOD levels' baked textures too).
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CORE_TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
target_link_libraries(booth_core PRIVATE PNG::PNG PkgConfig::CORE_TURBOJPEG)

# core: the algorithms. Pure computation: no threads of its own, no devices, no GL.
add_library(booth_core
  src/mesh.cpp
  src/mesh_io.cpp
  src/clean.cpp
  src/simplify.cpp
  src/masks.cpp
  src/topology.cpp
)
add_library(booth::core ALIAS booth_core)
target_include_directories(booth_core PUBLIC include)
target_link_libraries(booth_core
  PUBLIC booth::config Eigen3::Eigen
  PRIVATE booth_warnings OpenMeshCore)

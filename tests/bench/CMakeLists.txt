# Benchmarks: programs that print tables beside the peer libraries, never timed tests.
find_package(CGAL QUIET)
find_package(meshoptimizer QUIET)
if(NOT CGAL_FOUND OR NOT meshoptimizer_FOUND)
  message(STATUS "bench: CGAL or meshoptimizer not found, benchmarks not built")
  return()
endif()

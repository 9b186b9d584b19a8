# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.25)
project(booth VERSION 0.1.0 LANGUAGES CXX)

# The booth, a push-button 3D scanning booth. Layering (docs/architecture.md) is enforced by the
# link graph: a module sees another's headers only when its target links it.
#   config   <- nothing
#   core     <- config
#   device   <- config, core (plain types)
#   ui       <- config, core
#   firmware <- everything
#   tests    <- everything

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(BOOTH_WERROR "Treat warnings as errors" OFF)
option(BOOTH_BUILD_TESTS "Build the tests" ON)
option(BOOTH_BUILD_BENCH "Build the benchmarks (needs CGAL and meshoptimizer)" ON)

# Sanitizers (firmware/scripts/sanitize, tests/fuzz/README.md): BOOTH_SANITIZE instruments every
# target of the project, ours and the tests, with -fsanitize=<list>; the vendor libraries stay as
# Debian built them (uninstrumented), which is why the asan and tsan runs carry suppression files.
# BOOTH_FUZZ builds the libFuzzer targets in tests/fuzz/ (clang only: g++ has no libFuzzer) with
# every target instrumented for coverage, address and undefined behaviour.
set(BOOTH_SANITIZE "" CACHE STRING "Sanitizers for every target: empty, address,undefined or thread")
set_property(CACHE BOOTH_SANITIZE PROPERTY STRINGS "" "address,undefined" "thread")
option(BOOTH_FUZZ "Build the libFuzzer targets in tests/fuzz/ (clang only)" OFF)
if(BOOTH_SANITIZE AND NOT BOOTH_SANITIZE MATCHES "^(address|undefined|address,undefined|thread)$")
  message(FATAL_ERROR "BOOTH_SANITIZE=${BOOTH_SANITIZE}: must be empty, address,undefined or thread")
endif()
if(BOOTH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "BOOTH_FUZZ=ON needs clang (libFuzzer is part of clang's runtime; this is "
      "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER}): configure with -DCMAKE_CXX_COMPILER=clang++ "
      "(Debian: clang and libclang-rt-14-dev), as firmware/scripts/fuzz does")
  endif()
  if(BOOTH_SANITIZE AND NOT BOOTH_SANITIZE STREQUAL "address,undefined")
    message(FATAL_ERROR "BOOTH_FUZZ=ON builds with address,undefined; BOOTH_SANITIZE=${BOOTH_SANITIZE} cannot be added")
  endif()
  # Coverage instrumentation everywhere; -fsanitize=fuzzer (libFuzzer's main) only on the fuzz
  # targets (tests/fuzz/CMakeLists.txt).
  set(BOOTH_SANITIZE "address,undefined")
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(BOOTH_SANITIZE)
  # Every undefined-behaviour report is an error (no recovery: the test fails at the first one).
  set(booth_sanitize_flags -fsanitize=${BOOTH_SANITIZE} -fno-omit-frame-pointer)
  if(BOOTH_SANITIZE MATCHES "undefined")
    list(APPEND booth_sanitize_flags -fno-sanitize-recover=undefined)
  endif()
  add_compile_options(${booth_sanitize_flags})
  add_link_options(-fsanitize=${BOOTH_SANITIZE})
endif()

# Warnings on for the project's own code (not for vendor headers, which come in as SYSTEM).
add_library(booth_warnings INTERFACE)
target_compile_options(booth_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)
if(BOOTH_WERROR)
  target_compile_options(booth_warnings INTERFACE -Werror)
endif()
if(BOOTH_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # g++ 12's flow analysis sees the sanitizers' instrumentation: -fsanitize=address,undefined gives
  # -Wmaybe-uninitialized in code that warns nowhere else (OpenMesh's PropertyT::push_back copying
  # a default VectorT, inlined into core/src/preprocess/holes.cpp). The normal build keeps the warning, with
  # -Werror in CI; the sanitizer builds are there for the runtime checks.
  target_compile_options(booth_warnings INTERFACE -Wno-maybe-uninitialized)
endif()

# Floating point: a*b+c is never contracted into a fused multiply-add. arm64 has FMA in its base
# instruction set and GCC fuses by default there (x86-64's baseline has none), so without this the
# same code gives results that differ in the last bit between the two (a body template's neck
# radius did: tests/cli/template.sh remakes it byte for byte). With it, the booth's outputs are the
# same bytes on a Raspberry Pi as on a laptop.
add_compile_options($<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)  # libspdlog-dev's own dependency; core formats its reports with it
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# OpenMesh's exported targets carry no include directory in Debian's package.
foreach(t OpenMeshCore OpenMeshTools)
  set_property(TARGET ${t} APPEND PROPERTY INTERFACE_COMPILE_DEFINITIONS _USE_MATH_DEFINES)
endforeach()

# An AddressSanitizer build keeps the plugins vendor libraries dlopen mapped until exit, so that
# LeakSanitizer sees what their globals hold (tests/sanitizers/keep_plugins_loaded.cpp), and does
# not track the event OpenNI2 allocates for each waiting thread and never frees
# (tests/sanitizers/openni2_thread_event.cpp). Linked into every target below; dlclose exported so
# that libOpenNI2 and libEGL call it, not libc's.
if(BOOTH_SANITIZE MATCHES "address" AND NOT BOOTH_FUZZ)
  find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2 REQUIRED)
  add_library(booth_keep_plugins_loaded OBJECT tests/sanitizers/keep_plugins_loaded.cpp
    tests/sanitizers/openni2_thread_event.cpp)
  target_include_directories(booth_keep_plugins_loaded SYSTEM PRIVATE "${OPENNI2_INCLUDE_DIR}")
  set_target_properties(booth_keep_plugins_loaded PROPERTIES POSITION_INDEPENDENT_CODE ON)
  link_libraries(booth_keep_plugins_loaded)
  add_link_options(LINKER:--export-dynamic-symbol=dlclose)
endif()

add_subdirectory(config)
add_subdirectory(core)
add_subdirectory(device)
add_subdirectory(ui)
add_subdirectory(firmware)
add_subdirectory(systemd)  # install rules and packaging: after every target exists

if(BOOTH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# SPDX-License-Identifier: Apache-2.0
# The fuzz targets (tests/fuzz/README.md). Each fuzz_<name>.cpp defines LLVMFuzzerTestOneInput and
# is built two ways:
#   BOOTH_FUZZ=ON (clang, firmware/scripts/fuzz): a libFuzzer program (-fsanitize=fuzzer, with the
#     whole project instrumented, see the top-level CMakeLists.txt);
#   otherwise (every build, g++ or clang, with or without BOOTH_SANITIZE): the same source with
#     fuzz_replay.cpp's main, which runs the committed seed corpus (corpus/<target>/) and every
#     crash found so far (crashes/<target>/) through the target once: the ctest fuzz.<target>,
#     the regression test of everything the fuzzers have found.
set(BOOTH_FUZZ_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

function(booth_fuzz_target name source)
  cmake_parse_arguments(arg "" "" "LIBS;DEFINES;INCLUDES" ${ARGN})
  if(BOOTH_FUZZ)
    add_executable(${name} ${source})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name} ${source} fuzz_replay.cpp)
  endif()
  target_link_libraries(${name} PRIVATE booth_warnings ${arg_LIBS})
  target_compile_definitions(${name} PRIVATE ${arg_DEFINES})
  target_include_directories(${name} PRIVATE ${arg_INCLUDES})
  if(BOOTH_FUZZ)
    # libFuzzer's own replay: -runs=0 runs the corpus (and the crashes) once and stops. It
    # refuses a missing folder: crashes/<target>/ is given when it exists at configure time.
    set(crashes)
    if(EXISTS "${BOOTH_FUZZ_DIR}/crashes/${name}")
      set(crashes "${BOOTH_FUZZ_DIR}/crashes/${name}")
    endif()
    add_test(NAME fuzz.${name} COMMAND ${name} -runs=0 "${BOOTH_FUZZ_DIR}/corpus/${name}" ${crashes})
  else()
    add_test(NAME fuzz.${name} COMMAND ${name} "${BOOTH_FUZZ_DIR}/corpus/${name}"
      "${BOOTH_FUZZ_DIR}/crashes/${name}")
  endif()
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz)
endfunction()

foreach(ext ply obj off)
  booth_fuzz_target(fuzz_mesh_${ext} fuzz_mesh.cpp LIBS booth::core
    DEFINES BOOTH_FUZZ_MESH_EXT=".${ext}")
endforeach()
booth_fuzz_target(fuzz_mask fuzz_mask.cpp LIBS booth::config)
booth_fuzz_target(fuzz_body_template fuzz_body_template.cpp LIBS booth::config)
booth_fuzz_target(fuzz_lod_ladder fuzz_lod_ladder.cpp LIBS booth::config)
booth_fuzz_target(fuzz_config fuzz_config.cpp LIBS booth::config
  DEFINES BOOTH_FUZZ_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
# The .oni reader is internal to booth_device: its header sits in device/src.
booth_fuzz_target(fuzz_oni fuzz_oni.cpp LIBS booth::device
  INCLUDES "${PROJECT_SOURCE_DIR}/device/src")
booth_fuzz_target(fuzz_lod_index fuzz_lod_index.cpp LIBS booth::core)
booth_fuzz_target(fuzz_simplify fuzz_simplify.cpp LIBS booth::core)
booth_fuzz_target(fuzz_fusion fuzz_fusion.cpp LIBS booth::core)

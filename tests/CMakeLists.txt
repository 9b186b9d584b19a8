# SPDX-License-Identifier: Apache-2.0
find_package(GTest REQUIRED)
include(GoogleTest)

# Where the tests find their bundled data and the booth binary.
set(BOOTH_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")
# Where `firmware/scripts/dev deps` installs the Khronos glTF-Validator (npm) that the LOD tests
# run through tests/support/gltf_validate.js; they skip visibly when it is not there.
set(BOOTH_NPM_DIR "${CMAKE_BINARY_DIR}/npm")

# The booth binary as the tests run it. In a cross build (cmake/toolchains/) ctest puts the
# emulator in front of the test programs, but not in front of the scripts' and the tests' own
# calls of the booth tool, and there is no binfmt_misc to do it: the scripts get a host shell script in
# <build>/emulated/ (so that <dir>/.. is still the build tree) that runs the booth under
# CMAKE_CROSSCOMPILING_EMULATOR. A guest program exec()ing it works too: qemu-user passes execve
# to the host kernel, which runs the host's shell.
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR "\" \"" BOOTH_EMULATOR_WORDS)
  # (CONTENT before FILE_PERMISSIONS: the other order makes CMake 3.25 throw std::bad_alloc.)
  # boothd beside it: the replay tests run $(dirname booth)/boothd.
  foreach(program booth boothd)
    file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/emulated/${program}"
      CONTENT "#!/bin/sh\n# The cross-built ${program} under emulation (tests/CMakeLists.txt); BOOTH_SELF: what\n# booth regress runs again for each recording (the host cannot exec the guest's binary).\nBOOTH_SELF=\"$0\" exec \"${BOOTH_EMULATOR_WORDS}\" \"$<TARGET_FILE:${program}>\" \"$@\"\n"
      FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
        WORLD_EXECUTE)
  endforeach()
  set(BOOTH_TEST_CLI "${CMAKE_BINARY_DIR}/emulated/booth")
else()
  set(BOOTH_TEST_CLI "$<TARGET_FILE:booth>")
endif()

# One test program per tests/unit/test_*.cpp, each linking every module (tests may see everything).
file(GLOB BOOTH_UNIT_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp")
foreach(src ${BOOTH_UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/support")
  target_link_libraries(${name} PRIVATE booth_warnings booth::config booth::core booth::device
    booth::ui booth_firmware GTest::gtest GTest::gtest_main OpenMeshCore)
  target_compile_definitions(${name} PRIVATE
    BOOTH_TEST_DATA_DIR="${BOOTH_TEST_DATA_DIR}"
    BOOTH_NPM_DIR="${BOOTH_NPM_DIR}"
    BOOTH_CLI="$<TARGET_FILE:booth>")
  if(name STREQUAL "test_depth_source" OR name STREQUAL "test_colour_capture"
      OR name STREQUAL "test_freenect_source")
    # The .oni writer is internal to booth_device: its header sits in device/src.
    target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}/device/src")
  endif()
  if(name STREQUAL "test_colour_capture")
    # OpenNI2's own player reads the booth's colour recordings there.
    target_link_libraries(${name} PRIVATE booth_openni2)
  endif()
  if(name STREQUAL "test_freenect_source")
    # fakenect's libfreenect.so.0.5 in place of the real one (device/CMakeLists.txt finds it).
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit
      ENVIRONMENT "LD_LIBRARY_PATH=${BOOTH_FAKENECT_DIR}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  endif()
endforeach()

# test_fusion checks the fused meshes for self-intersections with CGAL's Polygon Mesh Processing
# (header-only; libcgal-dev), as the issue allows the tests to. A cross build does without it
# (cross-arm64 installs no benchmark peer for the target): the check then says it did not run.
if(CMAKE_CROSSCOMPILING)
  find_package(CGAL QUIET)
else()
  find_package(CGAL REQUIRED)
endif()
if(CGAL_FOUND)
  target_link_libraries(test_fusion PRIVATE CGAL::CGAL)
  target_compile_definitions(test_fusion PRIVATE BOOTH_TEST_HAVE_CGAL=1)
endif()

# The fault matrix's long repeats of the same daemon code run as a sample (3 of fault.stick's 10
# pulls, every fifth of cli.fault_kill's kill points, 3 of cli.replay_fat's 6 kills) unless
# BOOTH_REPEATS=full is in ctest's environment, as `firmware/scripts/dev full` puts it; each test
# prints which it ran (repeats_sampled, tests/support/cli.sh; docs/ci.md). A sanitizer build
# always samples them, soak.ci too (3 of its 15 scans; tests/sanitizers/README), and says so
# itself: these tests get BOOTH_SANITIZER in their environment and ".reduced" in their names.
set(BOOTH_REDUCED_TESTS fault.stick cli.fault_kill cli.replay_fat soak.ci)
set(BOOTH_SANITIZER_KIND "")
if(BOOTH_SANITIZE MATCHES "thread")
  set(BOOTH_SANITIZER_KIND thread)
elseif(BOOTH_SANITIZE)
  set(BOOTH_SANITIZER_KIND address)
endif()
# The ctest name of the test `base` in this build.
function(booth_test_name base out)
  if(BOOTH_SANITIZER_KIND AND base IN_LIST BOOTH_REDUCED_TESTS)
    set(${out} "${base}.reduced" PARENT_SCOPE)
  else()
    set(${out} "${base}" PARENT_SCOPE)
  endif()
endfunction()
# The environment of the test `base`: `env` plus BOOTH_SANITIZER where the test is reduced.
function(booth_test_env base env out)
  if(BOOTH_SANITIZER_KIND AND base IN_LIST BOOTH_REDUCED_TESTS)
    list(APPEND env "BOOTH_SANITIZER=${BOOTH_SANITIZER_KIND}")
  endif()
  set(${out} "${env}" PARENT_SCOPE)
endfunction()

# Command-line end-to-end checks (tests/cli/*.sh), run against the built booth binary.
file(GLOB BOOTH_CLI_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh")
foreach(script ${BOOTH_CLI_TESTS})
  get_filename_component(name ${script} NAME_WE)
  booth_test_name(cli.${name} test)
  booth_test_env(cli.${name} "BOOTH_NPM_DIR=${BOOTH_NPM_DIR}" env)
  add_test(NAME ${test} COMMAND bash ${script} ${BOOTH_TEST_CLI} ${BOOTH_TEST_DATA_DIR})
  # tests/cli/fault_*.sh are issue 7's fault matrix: `ctest -L fault` runs them alone.
  set(labels cli)
  if(name MATCHES "^fault_")
    set(labels "cli;fault")
  endif()
  set_tests_properties(${test} PROPERTIES LABELS "${labels}" SKIP_RETURN_CODE 77
    ENVIRONMENT "${env}")
endforeach()

# Fault injection (issue 7): shell tests that break a real booth on purpose (tests/fault/*.sh, run
# like the CLI tests), labelled "fault": `ctest -L fault`.
file(GLOB BOOTH_FAULT_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fault/*.sh")
foreach(script ${BOOTH_FAULT_TESTS})
  get_filename_component(name ${script} NAME_WE)
  booth_test_name(fault.${name} test)
  booth_test_env(fault.${name} "BOOTH_NPM_DIR=${BOOTH_NPM_DIR}" env)
  add_test(NAME ${test} COMMAND bash ${script} ${BOOTH_TEST_CLI} ${BOOTH_TEST_DATA_DIR})
  set_tests_properties(${test} PROPERTIES LABELS fault SKIP_RETURN_CODE 77 TIMEOUT 1800
    ENVIRONMENT "${env}")
endforeach()

# The soak (tests/soak/run N: N scans through one boothd, RSS and descriptors flat). CI runs 15
# scans (about 15 s each on an idle 2-core machine); `tests/soak/run 200` is the issue's soak.
booth_test_name(soak.ci test)
booth_test_env(soak.ci "" env)
add_test(NAME ${test} COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/soak/run" 15 --build "${CMAKE_BINARY_DIR}")
set_tests_properties(${test} PROPERTIES LABELS "soak;fault" SKIP_RETURN_CODE 77 TIMEOUT 1800)
if(env)
  set_tests_properties(${test} PROPERTIES ENVIRONMENT "${env}")
endif()

# The fault matrix's long repeats of the same daemon code: under a sanitizer (BOOTH_SANITIZER,
# firmware/scripts/sanitize) they run fewer times; `sanitize asan-ci` leaves them out. Why, and
# what they cost: tests/sanitizers/README.
foreach(slow fault.stick cli.fault_kill soak.ci)
  booth_test_name(${slow} test)
  set_property(TEST ${test} APPEND PROPERTY LABELS asan-slow)
endforeach()

# The long tests first. Without timings of its own (a fresh build tree, as in CI) CTest starts
# tests in descending COST and the rest in the order they are defined, which puts these (defined
# last) one after another at the end of `ctest -j2`, with the other CPU idle. The costs are their
# seconds in the normal build on this 2-core machine (24 December), rounded: only their order
# matters, and CTest replaces them with the measured times after the first run of a tree. The
# whole normal suite: 1,009 s of tests in 566 s on two CPUs without them (the last four alone
# took the end).
set(booth_test_costs soak.ci 100 fault.stick 90 cli.fault_kill 60 cli.replay_fat 60 cli.replay 60
  cli.regress 60 cli.fault_camera 42 cli.fault_spool 28 cli.colour 35 cli.fault_inputs 16 cli.fuse 22)
while(booth_test_costs)
  list(POP_FRONT booth_test_costs base cost)
  booth_test_name(${base} test)
  set_tests_properties(${test} PROPERTIES COST ${cost})
endwhile()

# The repository's own promises (tests/repo/): every program the tests and scripts call comes from
# a package that firmware/scripts/debian-packages.txt declares or a minimal Debian root has, so
# that a fresh machine's `dev test` runs what CI runs; and the checker itself finds what it should.
# No source file is over 1,000 lines.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME repo.declared_tools
    COMMAND ${Python3_EXECUTABLE} "${CMAKE_CURRENT_SOURCE_DIR}/repo/declared_tools.py" "${PROJECT_SOURCE_DIR}")
  add_test(NAME repo.declared_tools_self_test
    COMMAND ${Python3_EXECUTABLE} "${CMAKE_CURRENT_SOURCE_DIR}/repo/declared_tools.py" --self-test)
  # No source file over 1,000 lines (issue 18).
  add_test(NAME repo.file_lengths
    COMMAND ${Python3_EXECUTABLE} "${CMAKE_CURRENT_SOURCE_DIR}/repo/file_lengths.py" "${PROJECT_SOURCE_DIR}")
  # The shell tests' Python checks are asserts: tests/support/cli.sh keeps PYTHONOPTIMIZE from
  # voiding them. With it set, an assert that fails must still fail.
  add_test(NAME repo.python_asserts_hold COMMAND bash -c
    "source '${CMAKE_CURRENT_SOURCE_DIR}/support/cli.sh' && ! python3 -c 'assert False' 2>/dev/null")
  set_tests_properties(repo.python_asserts_hold PROPERTIES ENVIRONMENT "PYTHONOPTIMIZE=1")
  set_tests_properties(repo.declared_tools repo.declared_tools_self_test repo.file_lengths
    repo.python_asserts_hold
    PROPERTIES LABELS repo)
endif()

# The fuzz targets: libFuzzer programs with BOOTH_FUZZ=ON, else replays of their corpus and crash
# inputs as the ctests fuzz.* (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)

if(BOOTH_BUILD_BENCH)
  add_subdirectory(bench)
endif()

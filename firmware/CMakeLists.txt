# SPDX-License-Identifier: Apache-2.0
# firmware: the appliance and its command-line tool.
#
#   booth_firmware  the daemon (src/daemon/): session state machine, job journal, pipeline,
#                   export; the composition root of every other module
#   boothd          the daemon's executable (systemd/boothd.service runs it)
#   booth           the command-line tool; `booth replay` runs the same daemon code
add_library(booth_firmware STATIC
  src/daemon/body_choice.cpp
  src/daemon/job_store.cpp
  src/daemon/live_recon.cpp
  src/daemon/pipeline.cpp
  src/daemon/daemon.cpp
  src/daemon/settings.cpp
  src/daemon/cli.cpp
  src/guard.cpp
)
target_include_directories(booth_firmware PUBLIC src)
target_compile_definitions(booth_firmware PRIVATE
  BOOTH_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
target_link_libraries(booth_firmware
  PUBLIC booth::config booth::core booth::device booth::ui CLI11::CLI11 spdlog::spdlog
  PRIVATE booth_warnings nlohmann_json::nlohmann_json Threads::Threads)

add_executable(boothd src/boothd.cpp)
target_link_libraries(boothd PRIVATE booth_warnings booth_firmware)

add_executable(booth
  src/main.cpp
  src/cmd_clean.cpp
  src/cmd_simplify.cpp
  src/cmd_lod.cpp
  src/cmd_synth.cpp
  src/cmd_template.cpp
  src/cmd_fuse.cpp
  src/cmd_masks.cpp
  src/cmd_paint.cpp
  src/cmd_reconstruct.cpp
  src/cmd_render.cpp
  src/cmd_replay.cpp
  src/cmd_crowd.cpp
  src/cmd_regress.cpp
  src/report.cpp
  src/outputs.cpp
  src/vector_options.cpp
)
target_include_directories(booth PRIVATE src)
target_link_libraries(booth PRIVATE booth_warnings booth_firmware booth::config booth::core booth::device booth::ui
  CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
install(TARGETS booth RUNTIME DESTINATION bin)

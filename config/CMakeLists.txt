# SPDX-License-Identifier: Apache-2.0
# config: settings structs with defaults and units, the TOML loaders and validators, presets.
# Depends on nothing else in the project. toml++ is used only here.
add_library(booth_config
  src/mask_file.cpp
  src/body_template.cpp
  src/lod_ladder.cpp
  src/booth_config.cpp
  src/names.cpp
)
add_library(booth::config ALIAS booth_config)
target_include_directories(booth_config PUBLIC include)
target_link_libraries(booth_config PRIVATE booth_warnings tomlplusplus::tomlplusplus)

// SPDX-License-Identifier: Apache-2.0
#pragma once
// The booth's settings: /etc/booth/booth.toml. Defaults in code (BoothConfig below), then the file,
// then `--set key=value` on the command line, each overriding the one before; every value is
// checked before any device is opened. config/booth.toml is the commented default file; `boothd
// --print-config` prints the effective settings in the same form.
//
//   log_level = "info"                 # trace, debug, info, warn, error
//   [camera]   backend, uri, width, height, capture_seconds, frame_timeout_ms, restarts
//   [gpio]     backend, chip, button, body_button, leds, active_low, button_bias, debounce_ms,
//              long_press_ms
//   [storage]  spool, media_root, library, min_spool_free_mb, formats
//   [recon]    voxel_mm, volume_m, crop_radius_m, crop_near_m, crop_far_m, threads, colour
//   [pipeline] mask_preset, body, body_template, bodies, ladder, head_height_m, head_faces,
//              done_timeout_s, fusion, require_rig, texture_size
//   [memory]   budget_mb
//   [display]  enabled, device
//
// Units are in the key names (_mm, _m, _ms, _s, _mb). Relative paths in the file are taken
// relative to the file's folder, in code defaults relative to the booth's data folder (data_dir
// below), in an override relative to the folder apply_booth_override is given (boothd: the current
// folder). A GPIO line is a name ("GPIO17") or an offset (17).
//
// Errors: ConfigError "<file>:<line>:<column>: <key> = <value>: <reason>", for example
// "booth.toml:14:9: camera.width = 500: must be one of 320, 640", or for an override
// "--set camera.width=500:1:1: camera.width = 500: ...". Unknown keys and sections are errors that
// list the accepted ones.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "booth/config/config_error.hpp"

namespace booth::config {

struct CameraSettings {
  std::string backend = "openni2";  // openni2 | freenect | oni
  std::string uri;                  // openni2: device URI (empty: the first); oni: the recording
  int width = 640;                  // 320 or 640 (height follows: 240 or 480)
  int height = 480;
  double capture_seconds = 12.0;  // one turn of the subject
  int frame_timeout_ms = 2000;    // a live camera silent this long: the stream has stopped
  int restarts = 1;               // stream restarts (then a USB reset) before "camera lost"
  bool operator==(const CameraSettings&) const = default;
};

struct GpioSettings {
  std::string backend = "gpiod";  // gpiod | sim
  std::string chip = "gpiochip0";
  std::string button = "GPIO17";  // the start / cancel / eject button
  // The body button, "" for none: in Idle and Done a press picks the next of pipeline.bodies for
  // the next scan (ui/README.md, "Choosing a body"). Same chip, polarity and bias.
  std::string body_button;
  std::vector<std::string> leds = {"GPIO22", "GPIO23", "GPIO24"};  // ready, busy, error
  bool active_low = true;
  // The button line's bias when boothd requests it: pull-up | pull-down | disable | as-is. The
  // default wiring (a button from the line to ground) needs the pull-up; as-is keeps what the
  // device tree or an external resistor gives (device/gpio.hpp, GpioBias).
  std::string button_bias = "pull-up";
  int debounce_ms = 30;
  int long_press_ms = 2000;  // held this long: eject
  bool operator==(const GpioSettings&) const = default;
};

struct StorageSettings {
  std::filesystem::path spool = "/var/lib/booth/spool";
  std::filesystem::path media_root = "/media/booth";  // sticks are mounted below it
  std::string library = "booth-avatars";              // the folder on the stick
  int min_spool_free_mb = 512;  // below this, new scans are refused ("spool full")
  bool obj = true;              // also write .obj per level
  bool ply = false;             // also write .ply per level
  bool operator==(const StorageSettings&) const = default;
};

struct ReconSettings {
  double voxel_mm = 1.25;       // 240^3 voxels of 1.25 mm: a 0.3 m cube, 53 MiB
  double volume_m = 0.3;        // edge of the cubic volume around the turntable axis
  double crop_radius_m = 0.18;  // subject crop: a vertical cylinder this wide ...
  double crop_near_m = 0.4;     // ... between these depths in front of the camera
  double crop_far_m = 1.5;
  int threads = 2;
  bool colour = true;  // fuse the camera's colour stream (when it has one) into the avatar
  bool operator==(const ReconSettings&) const = default;
};

struct PipelineSettings {
  std::filesystem::path mask_preset = "masks/presets/default-face.toml";
  // The body the head is fused onto: a name in the body library (the booth's bodies/ folder:
  // bodies/NAME/NAME.toml), or a template file of the technician's own (body_template). Setting
  // either sets the other: body_template to the library's file, or body to "" (not from the
  // library); the last one set wins, so `--set pipeline.body=male` overrides the file's choice.
  std::string body = "female";
  std::filesystem::path body_template = "bodies/female/female.toml";
  std::filesystem::path body_library = "bodies";  // not a key: the installed library
  // The bodies a visitor steps through with gpio.body_button, in order; `body` is the one each
  // scan starts from and must be one of them. Empty: only `body` (no choice at the booth).
  std::vector<std::string> bodies;
  // The appliance's ladder: the paper's distances with 1,200 / 800 faces for the coarse levels,
  // chosen by `booth crowd` for crowds drawn in software (config/ladders/crowd.toml says why).
  // `booth lod`'s default is the paper's own ladder (config::default_ladder(), default.toml).
  std::filesystem::path ladder = "ladders/crowd.toml";
  double head_height_m = 0.0;  // 0: keep the reconstructed size
  // The cleaned head is simplified to at most this many faces before the head frame, fusion and
  // the LOD set: the 1.25 mm volume gives ~700k faces, 5x what LOD0 (43k for the whole avatar)
  // can show, and every later step is linear or worse in it. 50k, not 150k: on a replay's head
  // the fusion took 0.18 of the time and the LOD set 0.46, and LOD0 (43k faces either way) came
  // out as close to the reconstruction (RMS 2.07 / 0.61 mm both ways against 2.60 / 1.69 mm from
  // 150k, tests/bench/README.md "The fusion"): the 150k head gives LOD0 no detail it keeps.
  int head_faces = 50000;
  int done_timeout_s = 60;  // Done returns to Idle after this long (or when the stick goes)
  // The FCF fusion's variant (core/fusion.hpp): "improved" (the paper's) or "original" (Kanai's).
  std::string fusion = "improved";
  // True: a body template without a [rig] is refused at start (every avatar must be animatable);
  // false: such a body gives a static avatar, which the log and the report say.
  bool require_rig = false;
  // A coloured avatar's LOD levels each get a baked baseColorTexture this many texels a side at
  // screen coverage 1, smaller down the ladder (core::LodParams::max_texture_size); 0: COLOR_0.
  int texture_size = 1024;
  bool operator==(const PipelineSettings&) const = default;
};

struct MemorySettings {
  int budget_mb = 200;  // the whole chain's working memory
  bool operator==(const MemorySettings&) const = default;
};

// An attached screen (ui/display.hpp), optional: the live depth preview while capturing and the
// contact sheet when done, through KMS.
struct DisplaySettings {
  // auto: use a display when a /dev/dri card has a connected connector, else nothing (logged
  // once); on: the same, but no display is logged as an error; off: never open one.
  std::string enabled = "auto";
  // A DRM card ("/dev/dri/card1"); empty: the first /dev/dri/card* with a connected connector.
  std::string device;
  bool operator==(const DisplaySettings&) const = default;
};

struct BoothConfig {
  std::string log_level = "info";
  CameraSettings camera;
  GpioSettings gpio;
  StorageSettings storage;
  ReconSettings recon;
  PipelineSettings pipeline;
  MemorySettings memory;
  DisplaySettings display;
  bool operator==(const BoothConfig&) const = default;
};

// Code defaults with relative paths resolved against `data_dir` (the folder holding masks/,
// bodies/ and ladders/: config/ in the source tree, /usr/share/booth when installed).
[[nodiscard]] BoothConfig default_booth_config(const std::filesystem::path& data_dir);

// Applies a TOML file over `base`: only the keys it sets change. Throws ConfigError (see above)
// for a missing or unreadable file, a syntax error, an unknown key, a wrong type or a bad value.
void apply_booth_config_file(BoothConfig& base, const std::filesystem::path& file);

// Applies TOML text over `base`, as if read from a file called `source_name` in `base_dir`.
void apply_booth_config_text(BoothConfig& base, std::string_view text, std::string_view source_name,
                             const std::filesystem::path& base_dir);

// Applies one "key=value" override ("camera.width=320", "storage.spool=/tmp/spool",
// "gpio.leds=[\"GPIO5\", \"GPIO6\", \"GPIO13\"]"); a value that is not TOML is taken as a string.
// Relative paths are taken relative to `base_dir`.
void apply_booth_override(BoothConfig& base, std::string_view assignment,
                          const std::filesystem::path& base_dir);

// Checks what no single key can: the relations between keys (crop_near < crop_far, the spool and
// the media root apart, ...) and that the preset files exist. Throws ConfigError "<key>: <reason>".
void check_booth_config(const BoothConfig& config);

// Throws ConfigError "<a_name> = "<a>", <b_name> = "<b>": must not be the same folder or one
// inside the other" when the two folders overlap (links followed where they exist): a spool on a
// stick leaves with it, and a media root holding the spool takes the spool's folders for sticks.
void check_folders_apart(const std::string& a_name, const std::filesystem::path& a,
                         const std::string& b_name, const std::filesystem::path& b);

// The settings as a TOML file that apply_booth_config_file reads back to the same values.
[[nodiscard]] std::string to_toml(const BoothConfig& config);

// Every key apply_* accepts, "section.key", in file order.
[[nodiscard]] std::vector<std::string> booth_config_keys();

// The bodies of a library: the names NAME of its folders that hold NAME/NAME.toml, sorted.
[[nodiscard]] std::vector<std::string> body_choices(const std::filesystem::path& library);

}  // namespace booth::config

// SPDX-License-Identifier: Apache-2.0
#include "booth/config/booth_config.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "booth/config/names.hpp"
#include "toml_check.hpp"

namespace booth::config {
namespace {

using detail::echo;
using detail::echo_float;
using detail::echo_string;

// One key of the file: how to read it into the settings and how to print it back. The table of
// fields below is the schema: the loader, the unknown-key check, the overrides and --print-config
// all walk it, so a new key is one row.
struct Context {
  const detail::TomlChecker& check;
  const std::filesystem::path& base_dir;
};

struct Field {
  std::string section;  // "" for top-level keys
  std::string key;
  std::function<void(BoothConfig&, const toml::node&, const std::string&, const Context&)> set;
  std::function<std::string(const BoothConfig&)> get;
  std::string comment;
};

template <typename T>
using Ref = T& (*)(BoothConfig&);

template <typename T>
const T& cref(Ref<T> ref, const BoothConfig& c) {
  return ref(const_cast<BoothConfig&>(c));  // the accessors only name members
}

std::string string_value(const toml::node& node, const std::string& name, const Context& ctx) {
  const auto* s = node.as_string();
  if (s == nullptr) ctx.check.fail(node, name, "must be a string");
  return s->get();
}

Field int_field(std::string section, std::string key, Ref<int> ref, int lo, int hi,
                std::string comment) {
  return {section, key,
          [ref, lo, hi](BoothConfig& c, const toml::node& n, const std::string& name,
                        const Context& ctx) {
            const auto* i = n.as_integer();
            if (i == nullptr) ctx.check.fail(n, name, "must be an integer");
            if (i->get() < lo || i->get() > hi) {
              ctx.check.fail(n, name,
                             "must be from " + std::to_string(lo) + " to " + std::to_string(hi));
            }
            ref(c) = static_cast<int>(i->get());
          },
          [ref](const BoothConfig& c) { return std::to_string(cref(ref, c)); }, std::move(comment)};
}

Field choice_int_field(std::string section, std::string key, Ref<int> ref, std::vector<int> choices,
                       std::string comment) {
  return {section, key,
          [ref, choices](BoothConfig& c, const toml::node& n, const std::string& name,
                         const Context& ctx) {
            const auto* i = n.as_integer();
            if (i == nullptr) ctx.check.fail(n, name, "must be an integer");
            if (std::find(choices.begin(), choices.end(), i->get()) == choices.end()) {
              std::string list;
              for (int v : choices) list += (list.empty() ? "" : ", ") + std::to_string(v);
              ctx.check.fail(n, name, "must be one of " + list);
            }
            ref(c) = static_cast<int>(i->get());
          },
          [ref](const BoothConfig& c) { return std::to_string(cref(ref, c)); }, std::move(comment)};
}

Field double_field(std::string section, std::string key, Ref<double> ref, double lo, double hi,
                   std::string comment) {
  return {section, key,
          [ref, lo, hi](BoothConfig& c, const toml::node& n, const std::string& name,
                        const Context& ctx) {
            const double v = ctx.check.number(n, name);
            if (v < lo || v > hi) {
              ctx.check.fail(n, name, "must be from " + echo_float(lo) + " to " + echo_float(hi));
            }
            ref(c) = v;
          },
          [ref](const BoothConfig& c) { return echo_float(cref(ref, c)); }, std::move(comment)};
}

Field bool_field(std::string section, std::string key, Ref<bool> ref, std::string comment) {
  return {section, key,
          [ref](BoothConfig& c, const toml::node& n, const std::string& name, const Context& ctx) {
            const auto* b = n.as_boolean();
            if (b == nullptr) ctx.check.fail(n, name, "must be true or false");
            ref(c) = b->get();
          },
          [ref](const BoothConfig& c) { return std::string(cref(ref, c) ? "true" : "false"); },
          std::move(comment)};
}

Field string_field(std::string section, std::string key, Ref<std::string> ref,
                   std::vector<std::string> choices, bool allow_empty, std::string comment) {
  return {section, key,
          [ref, choices, allow_empty](BoothConfig& c, const toml::node& n, const std::string& name,
                                      const Context& ctx) {
            std::string v = string_value(n, name, ctx);
            if (!allow_empty && v.empty()) ctx.check.fail(n, name, "must not be empty");
            if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end()) {
              std::string list;
              for (const auto& s : choices) list += (list.empty() ? "" : ", ") + s;
              ctx.check.fail(n, name, "must be one of " + list);
            }
            ref(c) = std::move(v);
          },
          [ref](const BoothConfig& c) { return echo_string(cref(ref, c)); }, std::move(comment)};
}

Field path_field(std::string section, std::string key, Ref<std::filesystem::path> ref,
                 std::string comment) {
  return {section, key,
          [ref](BoothConfig& c, const toml::node& n, const std::string& name, const Context& ctx) {
            const std::string v = string_value(n, name, ctx);
            if (v.empty()) ctx.check.fail(n, name, "must not be empty");
            if (v.find('\0') != std::string::npos) ctx.check.fail(n, name, "contains a NUL byte");
            const std::filesystem::path p(v);
            ref(c) = p.is_absolute() ? p : (ctx.base_dir / p).lexically_normal();
          },
          [ref](const BoothConfig& c) { return echo_string(cref(ref, c).string()); },
          std::move(comment)};
}

// pipeline.body: a name of the body library; sets body_template to its file.
Field body_field() {
  return {"pipeline", "body",
          [](BoothConfig& c, const toml::node& n, const std::string& name, const Context& ctx) {
            std::string v = string_value(n, name, ctx);
            // "" (as --print-config writes it for a template of one's own): body_template stays.
            if (!v.empty() && (!safe_relative_path(v) || v.find('/') != std::string::npos)) {
              ctx.check.fail(n, name, "must be the plain name of a body of the library");
            }
            if (!v.empty()) c.pipeline.body_template = c.pipeline.body_library / v / (v + ".toml");
            c.pipeline.body = std::move(v);
          },
          [](const BoothConfig& c) { return echo_string(c.pipeline.body); },
          "body from the library the head is fused onto (\"\": body_template's own)"};
}

// pipeline.bodies: plain names, none twice (check_body_choices checks them against the library).
Field bodies_field() {
  return {"pipeline", "bodies",
          [](BoothConfig& c, const toml::node& n, const std::string& name, const Context& ctx) {
            const auto* arr = n.as_array();
            if (arr == nullptr) ctx.check.fail(n, name, "must be an array of body names");
            std::vector<std::string> out;
            for (std::size_t i = 0; i < arr->size(); ++i) {
              const toml::node& item = *arr->get(i);
              const std::string item_name = name + "[" + std::to_string(i) + "]";
              std::string v = string_value(item, item_name, ctx);
              if (v.empty() || !safe_relative_path(v) || v.find('/') != std::string::npos) {
                ctx.check.fail(item, item_name, "must be the plain name of a body of the library");
              }
              if (std::find(out.begin(), out.end(), v) != out.end()) {
                ctx.check.fail(item, item_name, "is named twice");
              }
              out.push_back(std::move(v));
            }
            c.pipeline.bodies = std::move(out);
          },
          [](const BoothConfig& c) {
            std::string s = "[";
            for (const std::string& b : c.pipeline.bodies) {
              s += (s.size() > 1 ? ", " : "") + echo_string(b);
            }
            return s + "]";
          },
          "the bodies the body button steps through; [] for none"};
}

// pipeline.body_template: a template file of the technician's own; clears body.
Field body_template_field() {
  Field f = path_field(
      "pipeline", "body_template",
      [](BoothConfig& c) -> std::filesystem::path& { return c.pipeline.body_template; },
      "body template the head is fused onto");
  auto set_path = f.set;
  f.set = [set_path](BoothConfig& c, const toml::node& n, const std::string& name,
                     const Context& ctx) {
    set_path(c, n, name, ctx);
    c.pipeline.body.clear();
  };
  return f;
}

// A folder below the stick's mount point: a relative path of plain names (names.hpp), so that no
// setting can point the library outside the stick ("../escape", "/abs", "a/../b", ".").
Field stick_folder_field(std::string section, std::string key, Ref<std::string> ref,
                         std::string comment) {
  return {section, key,
          [ref](BoothConfig& c, const toml::node& n, const std::string& name, const Context& ctx) {
            std::string v = string_value(n, name, ctx);
            if (!safe_relative_path(v)) {
              ctx.check.fail(n, name,
                             "\"" + v +
                                 "\" must be a folder below the stick's root: plain names joined "
                                 "by '/' (no '.', '..', empty or absolute part, no control "
                                 "character)");
            }
            ref(c) = std::move(v);
          },
          [ref](const BoothConfig& c) { return echo_string(cref(ref, c)); }, std::move(comment)};
}

bool all_digits(const std::string& text) {
  return !text.empty() &&
         std::all_of(text.begin(), text.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
}

constexpr long long kMaxLineOffset = 1023;

// A GPIO line: a name or an offset (written as an integer, kept as its decimal string). A string
// of digits is an offset too (boothd reads it as one), so it gets the same range and is kept in
// its plain decimal form ("007" -> "7"): written back, it reads as the same line.
std::string line_value(const toml::node& n, const std::string& name, const Context& ctx) {
  if (const auto* i = n.as_integer()) {
    if (i->get() < 0 || i->get() > kMaxLineOffset) {
      ctx.check.fail(n, name, "an offset must be 0 to 1023");
    }
    return std::to_string(i->get());
  }
  const auto* s = n.as_string();
  if (s == nullptr) ctx.check.fail(n, name, "must be a line name (string) or an offset (integer)");
  const std::string& text = s->get();
  if (text.empty()) ctx.check.fail(n, name, "must not be empty");
  if (!all_digits(text)) return text;
  long long offset = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), offset);
  if (ec != std::errc() || end != text.data() + text.size() || offset > kMaxLineOffset) {
    ctx.check.fail(n, name, "an offset must be 0 to 1023");
  }
  return std::to_string(offset);
}

std::string echo_line(const std::string& line) {
  return all_digits(line) ? line : echo_string(line);
}

Field line_field(std::string section, std::string key, Ref<std::string> ref, std::string comment) {
  return {section, key,
          [ref](BoothConfig& c, const toml::node& n, const std::string& name, const Context& ctx) {
            ref(c) = line_value(n, name, ctx);
          },
          [ref](const BoothConfig& c) { return echo_line(cref(ref, c)); }, std::move(comment)};
}

// A line, or "" for none.
Field optional_line_field(std::string section, std::string key, Ref<std::string> ref,
                          std::string comment) {
  return {section, key,
          [ref](BoothConfig& c, const toml::node& n, const std::string& name, const Context& ctx) {
            const auto* s = n.as_string();
            ref(c) = s != nullptr && s->get().empty() ? std::string() : line_value(n, name, ctx);
          },
          [ref](const BoothConfig& c) {
            return cref(ref, c).empty() ? std::string("\"\"") : echo_line(cref(ref, c));
          },
          std::move(comment)};
}

Field lines_field(std::string section, std::string key, Ref<std::vector<std::string>> ref,
                  std::size_t count, std::string comment) {
  return {section, key,
          [ref, count](BoothConfig& c, const toml::node& n, const std::string& name,
                       const Context& ctx) {
            const auto* arr = n.as_array();
            if (arr == nullptr || arr->size() != count) {
              ctx.check.fail(n, name, "must be an array of " + std::to_string(count) + " lines");
            }
            std::vector<std::string> out;
            for (std::size_t i = 0; i < arr->size(); ++i) {
              out.push_back(line_value(*arr->get(i), name + "[" + std::to_string(i) + "]", ctx));
            }
            ref(c) = std::move(out);
          },
          [ref](const BoothConfig& c) {
            std::string s = "[";
            for (const auto& l : cref(ref, c)) s += (s.size() > 1 ? ", " : "") + echo_line(l);
            return s + "]";
          },
          std::move(comment)};
}

// The table in three parts, each a section group, in the order a printed configuration reads.
std::vector<Field> device_fields() {
  return {
      string_field(
          "", "log_level", [](BoothConfig& c) -> std::string& { return c.log_level; },
          {"trace", "debug", "info", "warn", "error"}, false, "trace, debug, info, warn or error"),
      // camera
      string_field(
          "camera", "backend", [](BoothConfig& c) -> std::string& { return c.camera.backend; },
          {"openni2", "freenect", "oni"}, false,
          "openni2 (live, PrimeSense/Asus/virtual), freenect (Xbox Kinect v1), oni (replay)"),
      string_field(
          "camera", "uri", [](BoothConfig& c) -> std::string& { return c.camera.uri; }, {}, true,
          "openni2: device URI, empty for the first one; oni: the recording"),
      choice_int_field(
          "camera", "width", [](BoothConfig& c) -> int& { return c.camera.width; }, {320, 640},
          "depth image width: 320 or 640"),
      choice_int_field(
          "camera", "height", [](BoothConfig& c) -> int& { return c.camera.height; }, {240, 480},
          "depth image height: 240 or 480"),
      double_field(
          "camera", "capture_seconds",
          [](BoothConfig& c) -> double& { return c.camera.capture_seconds; }, 1.0, 120.0,
          "length of a capture: one turn of the subject"),
      int_field(
          "camera", "frame_timeout_ms",
          [](BoothConfig& c) -> int& { return c.camera.frame_timeout_ms; }, 100, 60000,
          "a live stream silent this long has stopped"),
      int_field(
          "camera", "restarts", [](BoothConfig& c) -> int& { return c.camera.restarts; }, 0, 10,
          "stream restarts, then a USB reset, before the job ends in \"camera lost\""),
      // gpio
      string_field(
          "gpio", "backend", [](BoothConfig& c) -> std::string& { return c.gpio.backend; },
          {"gpiod", "sim"}, false, "gpiod (the board's lines) or sim (scripted)"),
      string_field(
          "gpio", "chip", [](BoothConfig& c) -> std::string& { return c.gpio.chip; }, {}, false,
          "chip name, path or label"),
      line_field(
          "gpio", "button", [](BoothConfig& c) -> std::string& { return c.gpio.button; },
          "start / cancel / long press = eject"),
      optional_line_field(
          "gpio", "body_button", [](BoothConfig& c) -> std::string& { return c.gpio.body_button; },
          "picks the next of pipeline.bodies in Idle and Done; \"\": none"),
      lines_field(
          "gpio", "leds", [](BoothConfig& c) -> std::vector<std::string>& { return c.gpio.leds; },
          3, "ready (green), busy (amber), error (red)"),
      bool_field(
          "gpio", "active_low", [](BoothConfig& c) -> bool& { return c.gpio.active_low; },
          "lines are active low (button to ground, LED sinks)"),
      string_field(
          "gpio", "button_bias", [](BoothConfig& c) -> std::string& { return c.gpio.button_bias; },
          {"pull-up", "pull-down", "disable", "as-is"}, false,
          "the button line's bias: pull-up for a button to ground"),
      int_field(
          "gpio", "debounce_ms", [](BoothConfig& c) -> int& { return c.gpio.debounce_ms; }, 0, 500,
          "software debounce of the button"),
      int_field(
          "gpio", "long_press_ms", [](BoothConfig& c) -> int& { return c.gpio.long_press_ms; }, 500,
          10000, "held this long: eject"),
  };
}

std::vector<Field> storage_and_recon_fields() {
  return {
      path_field(
          "storage", "spool",
          [](BoothConfig& c) -> std::filesystem::path& { return c.storage.spool; },
          "the board's job spool"),
      path_field(
          "storage", "media_root",
          [](BoothConfig& c) -> std::filesystem::path& { return c.storage.media_root; },
          "USB sticks are mounted below this folder"),
      stick_folder_field(
          "storage", "library", [](BoothConfig& c) -> std::string& { return c.storage.library; },
          "the avatar library's folder on the stick"),
      int_field(
          "storage", "min_spool_free_mb",
          [](BoothConfig& c) -> int& { return c.storage.min_spool_free_mb; }, 0, 1 << 20,
          "below this much free space new scans are refused"),
      bool_field(
          "storage", "obj", [](BoothConfig& c) -> bool& { return c.storage.obj; },
          "also write an .obj per level"),
      bool_field(
          "storage", "ply", [](BoothConfig& c) -> bool& { return c.storage.ply; },
          "also write a .ply per level"),
      // recon
      double_field(
          "recon", "voxel_mm", [](BoothConfig& c) -> double& { return c.recon.voxel_mm; }, 0.5,
          20.0, "TSDF voxel edge"),
      double_field(
          "recon", "volume_m", [](BoothConfig& c) -> double& { return c.recon.volume_m; }, 0.1, 3.0,
          "edge of the cubic volume around the subject"),
      double_field(
          "recon", "crop_radius_m", [](BoothConfig& c) -> double& { return c.recon.crop_radius_m; },
          0.05, 2.0, "subject crop: a vertical cylinder this wide"),
      double_field(
          "recon", "crop_near_m", [](BoothConfig& c) -> double& { return c.recon.crop_near_m; },
          0.3, 5.0, "subject crop: nearest depth"),
      double_field(
          "recon", "crop_far_m", [](BoothConfig& c) -> double& { return c.recon.crop_far_m; }, 0.3,
          8.0, "subject crop: farthest depth"),
      int_field(
          "recon", "threads", [](BoothConfig& c) -> int& { return c.recon.threads; }, 1, 16,
          "threads for tracking and integration"),
      bool_field(
          "recon", "colour", [](BoothConfig& c) -> bool& { return c.recon.colour; },
          "fuse the camera's colour stream into the avatar (13 MiB more at 240^3)"),
  };
}

std::vector<Field> pipeline_and_display_fields() {
  return {
      path_field(
          "pipeline", "mask_preset",
          [](BoothConfig& c) -> std::filesystem::path& { return c.pipeline.mask_preset; },
          "feature mask preset placed on the face"),
      // body_template first: printed and read back, body (when from the library) sets it again.
      body_template_field(),
      body_field(),
      bodies_field(),
      path_field(
          "pipeline", "ladder",
          [](BoothConfig& c) -> std::filesystem::path& { return c.pipeline.ladder; },
          "LOD ladder: levels and switch distances"),
      double_field(
          "pipeline", "head_height_m",
          [](BoothConfig& c) -> double& { return c.pipeline.head_height_m; }, 0.0, 1.0,
          "scale the head to this chin-to-crown height; 0: as reconstructed"),
      int_field(
          "pipeline", "head_faces", [](BoothConfig& c) -> int& { return c.pipeline.head_faces; },
          1000, 10000000, "the cleaned head is simplified to at most this many faces"),
      int_field(
          "pipeline", "done_timeout_s",
          [](BoothConfig& c) -> int& { return c.pipeline.done_timeout_s; }, 1, 3600,
          "Done goes back to Idle after this long"),
      string_field(
          "pipeline", "fusion", [](BoothConfig& c) -> std::string& { return c.pipeline.fusion; },
          {"improved", "original"}, false, "FCF fusion variant: improved or original"),
      bool_field(
          "pipeline", "require_rig", [](BoothConfig& c) -> bool& { return c.pipeline.require_rig; },
          "refuse a body template without a rig (else: a static avatar)"),
      choice_int_field(
          "pipeline", "texture_size",
          [](BoothConfig& c) -> int& { return c.pipeline.texture_size; },
          {0, 256, 512, 1024, 2048, 4096},
          "a coloured avatar's baked textures, texels a side at the fine level; 0: vertex colours"),
      // memory
      int_field(
          "memory", "budget_mb", [](BoothConfig& c) -> int& { return c.memory.budget_mb; }, 16,
          1 << 16, "working memory of the whole chain"),
      // display
      string_field(
          "display", "enabled", [](BoothConfig& c) -> std::string& { return c.display.enabled; },
          {"auto", "on", "off"}, false,
          "an attached screen through KMS: auto (when one is connected), on or off"),
      string_field(
          "display", "device", [](BoothConfig& c) -> std::string& { return c.display.device; }, {},
          true, "DRM card, e.g. /dev/dri/card0; empty: the first with a connected screen"),
  };
}

std::vector<Field> all_fields() {
  std::vector<Field> all = device_fields();
  for (std::vector<Field> part : {storage_and_recon_fields(), pipeline_and_display_fields()}) {
    std::move(part.begin(), part.end(), std::back_inserter(all));
  }
  return all;
}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = all_fields();
  return table;
}

std::string accepted_keys(const std::string& section) {
  std::string list;
  for (const Field& f : fields()) {
    if (f.section == section) list += (list.empty() ? "" : ", ") + f.key;
  }
  if (section.empty()) {
    for (const Field& f : fields()) {
      if (!f.section.empty() && list.find("[" + f.section + "]") == std::string::npos) {
        list += ", [" + f.section + "]";
      }
    }
  }
  return list;
}

bool is_section(const std::string& name) {
  return std::any_of(fields().begin(), fields().end(),
                     [&](const Field& f) { return !f.section.empty() && f.section == name; });
}

const Field* find_field(const std::string& section, const std::string& key) {
  for (const Field& f : fields()) {
    if (f.section == section && f.key == key) return &f;
  }
  return nullptr;
}

void apply_table(BoothConfig& config, const toml::table& root, const Context& ctx) {
  // Walk in file order so that the first problem a reader meets is the one reported.
  std::vector<std::pair<const toml::key*, const toml::node*>> top;
  for (auto&& [key, value] : root) top.emplace_back(&key, &value);
  auto by_position = [](const auto& a, const auto& b) {
    const auto& pa = a.first->source().begin;
    const auto& pb = b.first->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  };
  std::sort(top.begin(), top.end(), by_position);
  for (const auto& [key, value] : top) {
    const std::string name(key->str());
    if (const Field* f = find_field("", name)) {
      f->set(config, *value, name, ctx);
      continue;
    }
    if (!is_section(name)) {
      ctx.check.fail(key->source(), name, echo(*value),
                     "unknown key (accepted: " + accepted_keys("") + ")");
    }
    const toml::table* tbl = value->as_table();
    if (tbl == nullptr) ctx.check.fail(*value, name, "must be a table: write [" + name + "]");
    std::vector<std::pair<const toml::key*, const toml::node*>> inner;
    for (auto&& [k, v] : *tbl) inner.emplace_back(&k, &v);
    std::sort(inner.begin(), inner.end(), by_position);
    for (const auto& [k, v] : inner) {
      const std::string full = name + "." + std::string(k->str());
      const Field* f = find_field(name, std::string(k->str()));
      if (f == nullptr) {
        ctx.check.fail(k->source(), full, echo(*v),
                       "unknown key (accepted in [" + name + "]: " + accepted_keys(name) + ")");
      }
      f->set(config, *v, full, ctx);
    }
  }
}

}  // namespace

BoothConfig default_booth_config(const std::filesystem::path& data_dir) {
  BoothConfig c;
  c.pipeline.mask_preset = (data_dir / c.pipeline.mask_preset).lexically_normal();
  c.pipeline.body_template = (data_dir / c.pipeline.body_template).lexically_normal();
  c.pipeline.body_library = (data_dir / c.pipeline.body_library).lexically_normal();
  c.pipeline.ladder = (data_dir / c.pipeline.ladder).lexically_normal();
  return c;
}

void apply_booth_config_text(BoothConfig& base, std::string_view text, std::string_view source_name,
                             const std::filesystem::path& base_dir) {
  const toml::table root = detail::parse_toml(text, source_name);
  const detail::TomlChecker check(source_name);
  BoothConfig next = base;  // all or nothing: a bad file leaves `base` as it was
  apply_table(next, root, Context{check, base_dir});
  base = std::move(next);
}

void apply_booth_config_file(BoothConfig& base, const std::filesystem::path& file) {
  const std::string text = detail::read_config_file(file, "config file");
  apply_booth_config_text(base, text, file.string(), file.parent_path());
}

void apply_booth_override(BoothConfig& base, std::string_view assignment,
                          const std::filesystem::path& base_dir) {
  const std::string source = "--set " + std::string(assignment);
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ConfigError(source + ": must be key=value, for example camera.width=320");
  }
  const std::string key(assignment.substr(0, eq));
  const std::string value(assignment.substr(eq + 1));
  const std::size_t dot = key.find('.');
  const std::string section = dot == std::string::npos ? "" : key.substr(0, dot);
  const std::string leaf = dot == std::string::npos ? key : key.substr(dot + 1);
  if (find_field(section, leaf) == nullptr) {
    std::string all;
    for (const std::string& k : booth_config_keys()) all += (all.empty() ? "" : ", ") + k;
    throw ConfigError(source + ": unknown key \"" + key + "\" (accepted: " + all + ")");
  }
  // The value as TOML ("320", "true", "[1, 2]", "\"x\""); anything that is not TOML is a string.
  const std::string head = section.empty() ? "" : "[" + section + "]\n";
  std::string text = head + leaf + " = " + value + "\n";
  bool is_toml = true;
  try {
    (void)toml::parse(text, source);
  } catch (const toml::parse_error&) {
    is_toml = false;
  }
  if (!is_toml) {
    toml::table t;
    toml::table inner;
    inner.insert(leaf, value);
    if (section.empty()) {
      t.insert(leaf, value);
    } else {
      t.insert(section, std::move(inner));
    }
    std::ostringstream os;
    os << t;
    text = os.str();
  }
  apply_booth_config_text(base, text, source, base_dir);
}

namespace {

// The path as the kernel would resolve it (links followed where they exist), for comparing.
std::filesystem::path resolved(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::path r = std::filesystem::weakly_canonical(std::filesystem::absolute(p), ec);
  return ec ? std::filesystem::absolute(p).lexically_normal() : r;
}

// True when `inner` is `outer` or lies below it.
bool within(const std::filesystem::path& inner, const std::filesystem::path& outer) {
  const auto [end, at] = std::mismatch(outer.begin(), outer.end(), inner.begin(), inner.end());
  return end == outer.end() || (std::next(end) == outer.end() && end->empty());
}

}  // namespace

void check_folders_apart(const std::string& a_name, const std::filesystem::path& a,
                         const std::string& b_name, const std::filesystem::path& b) {
  const std::filesystem::path ra = resolved(a);
  const std::filesystem::path rb = resolved(b);
  if (within(ra, rb) || within(rb, ra)) {
    throw ConfigError(a_name + " = " + echo_string(a.string()) + ", " + b_name + " = " +
                      echo_string(b.string()) +
                      ": must not be the same folder or one inside the other");
  }
}

// pipeline.body names a body of the library: else the error lists the choices.
static std::string library_list(const std::filesystem::path& library) {
  std::string list;
  for (const auto& b : body_choices(library)) list += (list.empty() ? "" : ", ") + b;
  return list.empty() ? "none" : list;
}

static void check_body(const PipelineSettings& p) {
  std::error_code ec;
  if (!p.body.empty() && !std::filesystem::is_regular_file(p.body_template, ec)) {
    throw ConfigError("pipeline.body = " + echo_string(p.body) + ": no such body in " +
                      p.body_library.string() + " (the choices: " + library_list(p.body_library) +
                      ")");
  }
  for (const std::string& b : p.bodies) {
    if (!std::filesystem::is_regular_file(p.body_library / b / (b + ".toml"), ec)) {
      throw ConfigError("pipeline.bodies: \"" + b + "\": no such body in " +
                        p.body_library.string() + " (the choices: " + library_list(p.body_library) +
                        ")");
    }
  }
  if (!p.bodies.empty() && std::find(p.bodies.begin(), p.bodies.end(), p.body) == p.bodies.end()) {
    throw ConfigError("pipeline.body = " + echo_string(p.body) +
                      ": must be one of pipeline.bodies, the body each scan starts from");
  }
}

// A body button needs bodies to step through.
static void check_body_button(const BoothConfig& c) {
  if (!c.gpio.body_button.empty() && c.pipeline.bodies.size() < 2) {
    throw ConfigError("gpio.body_button = " + echo_line(c.gpio.body_button) +
                      ": needs pipeline.bodies with two or more bodies to choose from");
  }
  if (!c.gpio.body_button.empty() && c.gpio.body_button == c.gpio.button) {
    throw ConfigError("gpio.body_button = " + echo_line(c.gpio.body_button) +
                      ": is the start button's line too");
  }
}

void check_booth_config(const BoothConfig& c) {
  check_folders_apart("storage.spool", c.storage.spool, "storage.media_root", c.storage.media_root);
  if (c.recon.crop_near_m >= c.recon.crop_far_m) {
    throw ConfigError("recon.crop_near_m = " + echo_float(c.recon.crop_near_m) +
                      ": must be less than recon.crop_far_m = " + echo_float(c.recon.crop_far_m));
  }
  if ((c.camera.width == 640) != (c.camera.height == 480)) {
    throw ConfigError("camera.width = " + std::to_string(c.camera.width) + ", camera.height = " +
                      std::to_string(c.camera.height) + ": must be 640 x 480 or 320 x 240");
  }
  if (c.camera.backend == "oni" && c.camera.uri.empty()) {
    throw ConfigError("camera.uri = \"\": the oni backend needs the recording's path");
  }
  if (!c.display.device.empty() && c.display.device.rfind("/dev/dri/card", 0) != 0) {
    throw ConfigError("display.device = " + echo_string(c.display.device) +
                      ": must be a DRM card, /dev/dri/cardN, or empty for the first connected one");
  }
  check_body(c.pipeline);
  check_body_button(c);
  std::error_code ec;
  for (const auto& [key, path] : {std::pair<std::string, std::filesystem::path>{
                                      "pipeline.mask_preset", c.pipeline.mask_preset},
                                  {"pipeline.body_template", c.pipeline.body_template},
                                  {"pipeline.ladder", c.pipeline.ladder}}) {
    if (!std::filesystem::is_regular_file(path, ec)) {
      throw ConfigError(key + " = " + echo_string(path.string()) + ": no such file");
    }
  }
}

std::string to_toml(const BoothConfig& c) {
  std::string out = "# booth settings (effective)\n";
  std::string section = "\x01";
  for (const Field& f : fields()) {
    if (f.section != section) {
      section = f.section;
      if (!section.empty()) out += "\n[" + section + "]\n";
    }
    out += f.key + " = " + f.get(c) + "  # " + f.comment + "\n";
  }
  return out;
}

std::vector<std::string> body_choices(const std::filesystem::path& library) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(library, ec)) {
    const std::string name = entry.path().filename().string();
    if (std::filesystem::is_regular_file(entry.path() / (name + ".toml"), ec)) {
      names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> booth_config_keys() {
  std::vector<std::string> keys;
  for (const Field& f : fields())
    keys.push_back(f.section.empty() ? f.key : f.section + "." + f.key);
  return keys;
}

}  // namespace booth::config

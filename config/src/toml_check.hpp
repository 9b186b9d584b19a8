// SPDX-License-Identifier: Apache-2.0
#pragma once
// What every TOML loader of config/ shares (private to config/src): echoing a value the way the
// file wrote it, failing with "<file>:<line>:<column>: <key> = <value>: <reason>", the checks each
// loader makes on numbers, and reading the file. Inline, so that each loader stays one source file
// (tests/fuzz builds a loader from its .cpp alone).

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>

#include <toml++/toml.h>

#include "booth/config/config_error.hpp"

namespace booth::config::detail {

// Echoes are for humans: a long list is cut rather than pasted whole into the message.
inline constexpr std::size_t kMaxEchoElements = 8;

inline std::string echo_float(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest form that round-trips
  std::string s(buf, res.ptr);
  // Keep a float looking like a TOML float, so that "-1.0" is not echoed as the integer "-1".
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

inline std::string echo_string(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04X",
                        static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

// The value as TOML would write it, on one line.
inline std::string echo(const toml::node& node) {
  if (const auto* s = node.as_string()) return echo_string(s->get());
  if (const auto* i = node.as_integer()) return std::to_string(i->get());
  if (const auto* f = node.as_floating_point()) return echo_float(f->get());
  if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* arr = node.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < arr->size(); ++i) {
      if (i > 0) out += ", ";
      if (i == kMaxEchoElements) {
        out += "... (" + std::to_string(arr->size()) + " elements)";
        break;
      }
      out += echo(*arr->get(i));
    }
    return out + "]";
  }
  if (const auto* tbl = node.as_table()) {
    std::string out = "{";
    std::size_t n = 0;
    for (auto&& [key, value] : *tbl) {
      out += n == 0 ? " " : ", ";
      if (n++ == kMaxEchoElements) {
        out += "...";
        break;
      }
      out += std::string(key.str()) + " = " + echo(value);
    }
    return out + (n == 0 ? "}" : " }");
  }
  std::ostringstream os;  // dates and times: toml++'s own form
  node.visit([&os](auto&& v) { os << v; });
  return os.str();
}

// The failing and checking half of a loader's validator; a loader's Validator derives from it.
class TomlChecker {
 public:
  explicit TomlChecker(std::string_view source_name) : source_(source_name) {}

  [[noreturn]] void fail(const toml::source_region& at, const std::string& key,
                         const std::string& value, std::string_view reason) const {
    throw ConfigError(source_ + ":" + std::to_string(at.begin.line) + ":" +
                      std::to_string(at.begin.column) + ": " + key + " = " + value + ": " +
                      std::string(reason));
  }
  [[noreturn]] void fail(const toml::node& node, const std::string& key,
                         std::string_view reason) const {
    fail(node.source(), key, echo(node), reason);
  }

  // A missing key has no place of its own: the message points at the table it belongs in.
  [[noreturn]] void missing(const toml::table& tbl, const std::string& key,
                            std::string_view reason) const {
    fail(tbl.source(), key, "(missing)", reason);
  }

  // The key earliest in the file for which `pred` holds, or nullptr: a message names what the
  // reader meets first, while toml::table iterates in key order.
  template <typename Pred>
  static const toml::key* first_key(const toml::table& tbl, Pred pred) {
    const toml::key* first = nullptr;
    for (auto&& [key, value] : tbl) {
      if (!pred(key)) continue;
      const toml::source_position at = key.source().begin;
      if (first == nullptr || at.line < first->source().begin.line ||
          (at.line == first->source().begin.line && at.column < first->source().begin.column)) {
        first = &key;
      }
    }
    return first;
  }

  // Integers are accepted wherever a number is (TOML writes 45 and 45.0 differently).
  double number(const toml::node& node, const std::string& key) const {
    double v = 0.0;
    if (const auto* i = node.as_integer()) {
      v = static_cast<double>(i->get());
    } else if (const auto* f = node.as_floating_point()) {
      v = f->get();
    } else {
      fail(node, key, "must be a number");
    }
    if (!std::isfinite(v)) fail(node, key, "must be finite");
    return v;
  }

  double positive(const toml::node& node, const std::string& key) const {
    const double v = number(node, key);
    if (v <= 0.0) fail(node, key, "must be greater than 0");
    return v;
  }

  // An array of exactly 3 finite numbers (each > 0 when each_positive); elements are named
  // "key[i]" in messages.
  std::array<double, 3> vec3(const toml::node& node, const std::string& key,
                             bool each_positive = false) const {
    const toml::array* arr = node.as_array();
    if (arr == nullptr) fail(node, key, "must be an array of 3 numbers");
    if (arr->size() != 3) {
      fail(node, key, "must be an array of 3 numbers, has " + std::to_string(arr->size()));
    }
    std::array<double, 3> out{};
    for (std::size_t i = 0; i < 3; ++i) {
      const std::string element = key + "[" + std::to_string(i) + "]";
      out[i] = each_positive ? positive(*arr->get(i), element) : number(*arr->get(i), element);
    }
    return out;
  }

  [[nodiscard]] const std::string& source() const { return source_; }

 private:
  std::string source_;
};

// Parses TOML text; a syntax error is a ConfigError "<file>:<line>:<column>: syntax error: ...".
inline toml::table parse_toml(std::string_view text, std::string_view source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(std::string(source_name) + ":" + std::to_string(e.source().begin.line) + ":" +
                      std::to_string(e.source().begin.column) +
                      ": syntax error: " + std::string(e.description()));
  }
}

// The whole file as text; `what` names the kind of file in messages ("mask file").
inline std::string read_config_file(const std::filesystem::path& path, std::string_view what) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError(name + ": cannot open " + std::string(what) + ": " +
                      std::generic_category().message(EISDIR));
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;  // set by the open(2) under the stream
    throw ConfigError(name + ": cannot open " + std::string(what) + ": " +
                      (err != 0 ? std::generic_category().message(err) : "unknown error"));
  }
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw ConfigError(name + ": cannot read " + std::string(what));
  return text;
}

}  // namespace booth::config::detail

/**
 * @file cell_reader.cpp
 * @brief The cell file's readers: one key each, the first problem recorded.
 */
#include "firmware/config/cell_reader.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <system_error>

namespace plc::cellfile {

KeyPath::KeyPath(const char* name) {
  (void)std::snprintf(buf_.data(), buf_.size(), "%s", name);
}

KeyPath::KeyPath(const KeyPath& parent, const char* key) : buf_{parent.buf_} {
  const std::size_t used = std::strlen(buf_.data());
  (void)std::snprintf(&buf_[used], buf_.size() - used, ".%s", key);
}

KeyPath::KeyPath(const KeyPath& parent, std::size_t index) : buf_{parent.buf_} {
  const std::size_t used = std::strlen(buf_.data());
  (void)std::snprintf(&buf_[used], buf_.size() - used, "[%zu]", index);
}

/// The shortest text that reads back as @p v ("0.35", "3600.0001", "nan").
void number_text(double v, NumberText& out) {
  const std::to_chars_result r = std::to_chars(out.data(), out.data() + out.size() - 1U, v);
  *(r.ec == std::errc{} ? r.ptr : out.data()) = '\0';
}

/// A string as a message quotes it: at most kQuotedStringMax characters,
/// anything unprintable as '?'.
void quoted(std::string_view s, QuotedText& out) {
  const std::string_view head = s.substr(0U, static_cast<std::size_t>(kQuotedStringMax));
  std::array<char, kQuotedStringMax + 1> shown{};
  std::size_t used = 0U;
  for (const char c : head) {
    shown[used] = (c >= ' ' && c <= '~') ? c : '?';
    ++used;
  }
  const bool cut = head.size() != s.size();
  (void)std::snprintf(out.data(), out.size(), "\"%s%s\"", shown.data(), cut ? "..." : "");
}

// Only the Checker's messages describe a node: not part of the readers' interface.
namespace {

/// What a node holds, for a message: "the integer 25", "the string \"fast\"", "a table".
void describe(const toml::node* node, ValueText& out) {
  if (node == nullptr) {
    (void)std::snprintf(out.data(), out.size(), "nothing");
  } else if (const auto* i = node->as_integer(); i != nullptr) {
    (void)std::snprintf(out.data(), out.size(), "the integer %lld",
                        static_cast<long long>(i->get()));
  } else if (const auto* f = node->as_floating_point(); f != nullptr) {
    NumberText n{};
    number_text(f->get(), n);
    (void)std::snprintf(out.data(), out.size(), "the float %s", n.data());
  } else if (const auto* b = node->as_boolean(); b != nullptr) {
    (void)std::snprintf(out.data(), out.size(), "the boolean %s", b->get() ? "true" : "false");
  } else if (const auto* s = node->as_string(); s != nullptr) {
    QuotedText q{};
    quoted(s->get(), q);
    (void)std::snprintf(out.data(), out.size(), "the string %s", q.data());
  } else if (node->is_table()) {
    (void)std::snprintf(out.data(), out.size(), "a table");
  } else if (node->is_array()) {
    (void)std::snprintf(out.data(), out.size(), "an array");
  } else {
    (void)std::snprintf(out.data(), out.size(), "a date or time");
  }
}

}  // namespace

/// The number a node holds as written (integer or float; already validated).
double number_of(const toml::node* node) {
  if (const auto* i = node->as_integer(); i != nullptr) {
    return static_cast<double>(i->get());
  }
  const auto* f = node->as_floating_point();
  return f != nullptr ? f->get() : std::numeric_limits<double>::quiet_NaN();
}

/// Record the first failure: "<file>:<line>: <key>: <reason>".
bool Checker::fail(LoadFault fault, const char* key, const toml::node* where, const char* reason) {
  if (failed_) {
    return false;
  }
  failed_ = true;
  error_.fault = fault;
  error_.line = where != nullptr ? static_cast<std::uint32_t>(where->source().begin.line) : 0U;
  (void)std::snprintf(error_.key.data(), error_.key.size(), "%s", key);
  if (error_.line > 0U) {
    (void)std::snprintf(error_.message.data(), error_.message.size(), "%s:%u: %s: %s", source_,
                        static_cast<unsigned>(error_.line), key, reason);
  } else {
    (void)std::snprintf(error_.message.data(), error_.message.size(), "%s: %s: %s", source_, key,
                        reason);
  }
  return false;
}

/// A problem of the file as a whole (no key): "<file>[:<line>]: <reason>".
bool Checker::fail_file(LoadFault fault, std::uint32_t line, const char* reason) {
  if (failed_) {
    return false;
  }
  failed_ = true;
  error_.fault = fault;
  error_.line = line;
  if (line > 0U) {
    (void)std::snprintf(error_.message.data(), error_.message.size(), "%s:%u: %s", source_,
                        static_cast<unsigned>(line), reason);
  } else {
    (void)std::snprintf(error_.message.data(), error_.message.size(), "%s: %s", source_, reason);
  }
  return false;
}

/// "wrong type: expected <expected>, got <what the node holds>".
bool Checker::fail_type(const char* key, const toml::node* node, const char* expected) {
  ValueText got{};
  describe(node, got);
  Reason reason{};
  (void)std::snprintf(reason.data(), reason.size(), "wrong type: expected %s, got %s", expected,
                      got.data());
  return fail(LoadFault::kWrongType, key, node, reason.data());
}

/// "<value> is out of range [lo, hi]<note>" ('(' for an open lower end).
bool Checker::fail_range(const char* key, const toml::node* node, const char* value,
                         const Range& range, const char* note) {
  Reason reason{};
  (void)std::snprintf(reason.data(), reason.size(), "%s is out of range %c%g, %g]%s", value,
                      range.lo_open ? '(' : '[', range.lo, range.hi, note);
  return fail(LoadFault::kOutOfRange, key, node, reason.data());
}

/// Refuse any key of @p table that is not in @p allowed (the message lists them).
bool no_unknown_keys(Checker& chk, const toml::table& table, const char* table_name,
                     std::initializer_list<std::string_view> allowed) {
  for (auto&& [key, node] : table) {
    bool known = false;
    for (const std::string_view name : allowed) {
      known = known || (key.str() == name);
    }
    if (!known) {
      std::array<char, kLoadKeyCapacity> name{};
      (void)std::snprintf(name.data(), name.size(), "%s%s%.*s", table_name,
                          table_name[0] == '\0' ? "" : ".", static_cast<int>(key.str().size()),
                          key.str().data());
      Reason reason{};
      std::size_t used = static_cast<std::size_t>(
          std::snprintf(reason.data(), reason.size(), "unknown key (allowed here:"));
      const char* separator = " ";
      for (const std::string_view a : allowed) {
        if (used < reason.size()) {
          used += static_cast<std::size_t>(std::snprintf(&reason[used], reason.size() - used,
                                                         "%s%.*s", separator,
                                                         static_cast<int>(a.size()), a.data()));
        }
        separator = ", ";
      }
      if (used < reason.size()) {
        (void)std::snprintf(&reason[used], reason.size() - used, ")");
      }
      return chk.fail(LoadFault::kUnknownKey, name.data(), &node, reason.data());
    }
  }
  return chk.ok();
}

const toml::node* require(Checker& chk, const toml::table& table, const KeyPath& path,
                          const char* key) {
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    (void)chk.fail(LoadFault::kMissingKey, path.c_str(), nullptr, "missing required key");
  }
  return node;
}

/// The array under @p key, which must hold exactly @p length elements.
const toml::array* require_array(Checker& chk, const toml::table& table, const KeyPath& path,
                                 const char* key, std::size_t length) {
  const toml::node* node = require(chk, table, path, key);
  if (node == nullptr) {
    return nullptr;
  }
  const toml::array* arr = node->as_array();
  if (arr == nullptr) {
    (void)chk.fail_type(path.c_str(), node, "an array");
    return nullptr;
  }
  if (arr->size() != length) {
    Reason reason{};
    (void)std::snprintf(reason.data(), reason.size(),
                        "wrong array length: %zu values, expected %zu", arr->size(), length);
    (void)chk.fail(LoadFault::kWrongLength, path.c_str(), node, reason.data());
    return nullptr;
  }
  return arr;
}

// Only read_real checks a range itself (plc::in_range); the sections pass
// theirs to it.
/// A real value: TOML integer or float, finite, inside @p range, and still
/// inside it once converted by @p unit into @p out.
bool read_real(Checker& chk, const toml::node* node, const KeyPath& path, const Range& range,
               double& out, double unit) {
  if (node == nullptr || !chk.ok()) {
    return false;
  }
  double v = 0.0;
  if (const auto* i = node->as_integer(); i != nullptr) {
    v = static_cast<double>(i->get());
  } else if (const auto* f = node->as_floating_point(); f != nullptr) {
    v = f->get();
  } else {
    return chk.fail_type(path.c_str(), node, "a number");
  }
  NumberText text{};
  number_text(v, text);
  if (!std::isfinite(v)) {
    Reason reason{};
    (void)std::snprintf(reason.data(), reason.size(), "not a finite number: %s", text.data());
    return chk.fail(LoadFault::kNotFinite, path.c_str(), node, reason.data());
  }
  if (!in_range(v, range)) {
    return chk.fail_range(path.c_str(), node, text.data(), range, "");
  }
  // A positive value so small that its radians underflow to 0 would be
  // refused by the parameter image (cell_values_in_range) and the channels.
  if (!in_range(v * unit, range, unit)) {
    return chk.fail_range(path.c_str(), node, text.data(), range,
                          ": in radians it underflows to 0");
  }
  out = v * unit;
  return true;
}

/// A whole number of milliseconds inside [lo, hi], converted to microseconds;
/// @p note says where a bound comes from ("" when it is the key's own).
bool read_ms(Checker& chk, const toml::table& table, const KeyPath& parent, const char* key,
             std::int64_t lo, std::int64_t hi, const char* note, std::uint32_t& out_us) {
  const KeyPath path{parent, key};
  const toml::node* node = require(chk, table, path, key);
  if (node == nullptr) {
    return false;
  }
  const auto* i = node->as_integer();
  if (i == nullptr) {
    return chk.fail_type(path.c_str(), node, "a whole number of ms");
  }
  if (i->get() < lo || i->get() > hi) {
    std::array<char, kNumberCapacity> text{};
    (void)std::snprintf(text.data(), text.size(), "%lld", static_cast<long long>(i->get()));
    return chk.fail_range(path.c_str(), node, text.data(),
                          Range{static_cast<double>(lo), static_cast<double>(hi), false}, note);
  }
  out_us = static_cast<std::uint32_t>(i->get() * 1000);
  return true;
}

bool read_real_key(Checker& chk, const toml::table& table, const KeyPath& parent, const char* key,
                   const Range& range, double& out) {
  const KeyPath path{parent, key};
  return read_real(chk, require(chk, table, path, key), path, range, out);
}

bool read_ifname(Checker& chk, const toml::table& table, const KeyPath& parent, const char* key,
                 std::array<char, kIfNameCapacity>& out) {
  const KeyPath path{parent, key};
  const toml::node* node = require(chk, table, path, key);
  if (node == nullptr) {
    return false;
  }
  const auto* s = node->as_string();
  if (s == nullptr) {
    return chk.fail_type(path.c_str(), node, "a string");
  }
  const std::string_view name = s->get();
  QuotedText shown{};
  quoted(name, shown);
  Reason reason{};
  if (name.empty() || name.size() >= kIfNameCapacity) {
    (void)std::snprintf(reason.data(), reason.size(),
                        "%s has %zu characters: an interface name must have 1 to %zu", shown.data(),
                        name.size(), kIfNameCapacity - 1U);
    return chk.fail(LoadFault::kBadValue, path.c_str(), node, reason.data());
  }
  for (const char c : name) {
    const bool allowed = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                         (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    if (!allowed) {
      (void)std::snprintf(reason.data(), reason.size(),
                          "interface name %s has the byte 0x%02X, outside [A-Za-z0-9_.-]",
                          shown.data(), static_cast<unsigned>(static_cast<unsigned char>(c)));
      return chk.fail(LoadFault::kBadValue, path.c_str(), node, reason.data());
    }
  }
  out.fill('\0');
  std::memcpy(out.data(), name.data(), name.size());
  return true;
}

const toml::table* require_table(Checker& chk, const toml::table& root, const char* key) {
  const toml::node* node = root.get(key);
  if (node == nullptr) {
    (void)chk.fail(LoadFault::kMissingTable, key, nullptr, "missing required table");
    return nullptr;
  }
  const toml::table* t = node->as_table();
  if (t == nullptr) {
    (void)chk.fail_type(key, node, "a table");
  }
  return t;
}

}  // namespace plc::cellfile

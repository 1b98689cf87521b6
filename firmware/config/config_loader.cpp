/**
 * @file config_loader.cpp
 * @brief TOML cell loader on toml++ (header-only, exceptions disabled).
 *
 * The schema is walked explicitly, table by table, so that every key the file
 * holds is either consumed or refused. The first problem found is reported,
 * with the value as the file holds it and the limit it broke.
 */
#include "firmware/config/config_loader.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <string_view>
#include <system_error>

// toml++ follows the compiler: with -fno-exceptions it reports parse errors
// through toml::parse_result, and nothing is thrown into the firmware.
// toml++ 3.3's own assertion in parse_key() fires on input as short as "[,"
// (marzer/tomlplusplus#301; its error path follows the assertion): off, as
// toml++ itself does under NDEBUG, so a bad file is refused, not aborted on.
#define TOML_ASSERT(expr) static_assert(true)
#include <toml++/toml.h>
#if TOML_EXCEPTIONS
#error "the loader must be built with -fno-exceptions: toml++ then reports errors by value"
#endif

namespace plc {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr std::size_t kMaxFileBytes = 1U << 20U;  // a cell file is a few kB
constexpr std::size_t kReasonCapacity = 288U;
constexpr std::size_t kValueCapacity = 80U;
constexpr std::size_t kQuotedCapacity = 48U;
constexpr std::size_t kNumberCapacity = 32U;
/// Longest string quoted in a message; the rest is cut off ("...").
constexpr int kQuotedStringMax = 32;
static_assert(kQuotedCapacity > kQuotedStringMax + sizeof "\"...\"");

using Reason = std::array<char, kReasonCapacity>;
using ValueText = std::array<char, kValueCapacity>;
using QuotedText = std::array<char, kQuotedCapacity>;
using NumberText = std::array<char, kNumberCapacity>;

/// A dotted key path such as "robot.dh[2].a_m", built without allocation.
class KeyPath {
 public:
  explicit KeyPath(const char* name) { (void)std::snprintf(buf_.data(), buf_.size(), "%s", name); }
  KeyPath(const KeyPath& parent, const char* key) : buf_{parent.buf_} {
    const std::size_t used = std::strlen(buf_.data());
    (void)std::snprintf(&buf_[used], buf_.size() - used, ".%s", key);
  }
  KeyPath(const KeyPath& parent, std::size_t index) : buf_{parent.buf_} {
    const std::size_t used = std::strlen(buf_.data());
    (void)std::snprintf(&buf_[used], buf_.size() - used, "[%zu]", index);
  }
  [[nodiscard]] const char* c_str() const { return buf_.data(); }

 private:
  std::array<char, kLoadKeyCapacity> buf_{};
};

/// Inclusive or exclusive numeric range with its printable form.
struct Range {
  double lo;
  double hi;
  bool lo_open;  ///< true: lo itself is refused
};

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

/// The number a node holds as written (integer or float; already validated).
double number_of(const toml::node* node) {
  if (const auto* i = node->as_integer(); i != nullptr) {
    return static_cast<double>(i->get());
  }
  const auto* f = node->as_floating_point();
  return f != nullptr ? f->get() : std::numeric_limits<double>::quiet_NaN();
}

/// Holds the first error; every check returns false once it has failed.
class Checker {
 public:
  explicit Checker(const char* source) : source_{source} {}

  /// Record the first failure: "<file>:<line>: <key>: <reason>".
  bool fail(LoadFault fault, const char* key, const toml::node* where, const char* reason) {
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
  bool fail_file(LoadFault fault, std::uint32_t line, const char* reason) {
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
  bool fail_type(const char* key, const toml::node* node, const char* expected) {
    ValueText got{};
    describe(node, got);
    Reason reason{};
    (void)std::snprintf(reason.data(), reason.size(), "wrong type: expected %s, got %s", expected,
                        got.data());
    return fail(LoadFault::kWrongType, key, node, reason.data());
  }

  /// "<value> is out of range [lo, hi]<note>" ('(' for an open lower end).
  bool fail_range(const char* key, const toml::node* node, const char* value, const Range& range,
                  const char* note) {
    Reason reason{};
    (void)std::snprintf(reason.data(), reason.size(), "%s is out of range %c%g, %g]%s", value,
                        range.lo_open ? '(' : '[', range.lo, range.hi, note);
    return fail(LoadFault::kOutOfRange, key, node, reason.data());
  }

  [[nodiscard]] bool ok() const { return !failed_; }
  [[nodiscard]] const LoadError& error() const { return error_; }

 private:
  const char* source_;
  LoadError error_{};
  bool failed_{false};
};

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

bool in_range(double v, const Range& r) {
  return (r.lo_open ? v > r.lo : v >= r.lo) && v <= r.hi;
}

/// A real value: TOML integer or float, finite, inside @p range.
bool read_real(Checker& chk, const toml::node* node, const KeyPath& path, const Range& range,
               double& out) {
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
  out = v;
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

/// A fixed-length array of reals; @p scale converts file units to SI.
template <std::size_t N>
bool read_real_array(Checker& chk, const toml::table& table, const KeyPath& parent, const char* key,
                     const Range& range, double scale, std::array<double, N>& out) {
  const KeyPath path{parent, key};
  const toml::array* arr = require_array(chk, table, path, key, N);
  if (arr == nullptr) {
    return false;
  }
  for (std::size_t k = 0U; k < N; ++k) {
    double v = 0.0;
    if (!read_real(chk, arr->get(k), KeyPath{path, k}, range, v)) {
      return false;
    }
    out[k] = v * scale;
  }
  return true;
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

bool load_cycle(Checker& chk, const toml::table& t, CycleConfig& c) {
  const KeyPath p{"cycle"};
  if (!no_unknown_keys(chk, t, "cycle", {"period_ms", "sct_ms", "srvt_ms", "discrepancy_ms"})) {
    return false;
  }
  if (!read_ms(chk, t, p, "period_ms", 2, 20, "", c.period_us)) {
    return false;
  }
  const std::int64_t period_ms = c.period_us / 1000U;
  // A producer sends once per period, so SCT must leave room for one late pair;
  // a pair's two frames belong to one cycle, so SRVT cannot exceed the period.
  std::array<char, 64> above{};
  std::array<char, 64> within{};
  (void)std::snprintf(above.data(), above.size(), ": more than cycle.period_ms = %lld",
                      static_cast<long long>(period_ms));
  (void)std::snprintf(within.data(), within.size(), ": at most cycle.period_ms = %lld",
                      static_cast<long long>(period_ms));
  std::array<char, 64> at_least{};
  (void)std::snprintf(at_least.data(), at_least.size(), ": at least cycle.period_ms = %lld",
                      static_cast<long long>(period_ms));
  return read_ms(chk, t, p, "sct_ms", period_ms + 1, 1000, above.data(), c.sct_us) &&
         read_ms(chk, t, p, "srvt_ms", 1, period_ms, within.data(), c.srvt_us) &&
         read_ms(chk, t, p, "discrepancy_ms", period_ms, 1000, at_least.data(), c.discrepancy_us);
}

bool load_bus(Checker& chk, const toml::table& t, BusConfig& b) {
  const KeyPath p{"bus"};
  return no_unknown_keys(chk, t, "bus", {"field", "link"}) &&
         read_ifname(chk, t, p, "field", b.field) && read_ifname(chk, t, p, "link", b.link);
}

constexpr Range kLength{-5.0, 5.0, false};
constexpr Range kAngleDeg{-360.0, 360.0, false};
constexpr Range kJointDeg{-720.0, 720.0, false};

bool load_dh(Checker& chk, const toml::table& robot, const KeyPath& parent,
             std::array<DhRow, kJointCount>& dh) {
  const KeyPath path{parent, "dh"};
  const toml::array* arr = require_array(chk, robot, path, "dh", kJointCount);
  if (arr == nullptr) {
    return false;
  }
  for (std::size_t j = 0U; j < kJointCount; ++j) {
    const KeyPath row_path{path, j};
    const toml::table* row = arr->get(j)->as_table();
    if (row == nullptr) {
      return chk.fail_type(row_path.c_str(), arr->get(j), "a table");
    }
    if (!no_unknown_keys(chk, *row, row_path.c_str(),
                         {"a_m", "alpha_deg", "d_m", "theta_offset_deg"})) {
      return false;
    }
    double alpha_deg = 0.0;
    double offset_deg = 0.0;
    if (!read_real_key(chk, *row, row_path, "a_m", kLength, dh[j].a_m) ||
        !read_real_key(chk, *row, row_path, "alpha_deg", kAngleDeg, alpha_deg) ||
        !read_real_key(chk, *row, row_path, "d_m", kLength, dh[j].d_m) ||
        !read_real_key(chk, *row, row_path, "theta_offset_deg", kAngleDeg, offset_deg)) {
      return false;
    }
    dh[j].alpha_rad = alpha_deg * kDegToRad;
    dh[j].theta_offset_rad = offset_deg * kDegToRad;
  }
  return true;
}

bool load_robot(Checker& chk, const toml::table& t, RobotConfig& r) {
  const KeyPath p{"robot"};
  if (!no_unknown_keys(chk, t, "robot",
                       {"dh", "tool_m", "q_min_deg", "q_max_deg", "qdot_max_deg_s",
                        "qddot_max_deg_s2", "q_ref_deg", "capsule_radius_m"})) {
    return false;
  }
  const bool read = load_dh(chk, t, p, r.dh) &&
                    read_real_array(chk, t, p, "tool_m", Range{-2.0, 2.0, false}, 1.0, r.tool_m) &&
                    read_real_array(chk, t, p, "q_min_deg", kJointDeg, kDegToRad, r.q_min_rad) &&
                    read_real_array(chk, t, p, "q_max_deg", kJointDeg, kDegToRad, r.q_max_rad) &&
                    read_real_array(chk, t, p, "qdot_max_deg_s", Range{0.0, 3600.0, true},
                                    kDegToRad, r.qdot_max_rad_s) &&
                    read_real_array(chk, t, p, "qddot_max_deg_s2", Range{0.0, 36000.0, true},
                                    kDegToRad, r.qddot_max_rad_s2) &&
                    read_real_array(chk, t, p, "q_ref_deg", kJointDeg, kDegToRad, r.q_ref_rad) &&
                    read_real_array(chk, t, p, "capsule_radius_m", Range{0.0, 2.0, false}, 1.0,
                                    r.capsule_radius_m);
  if (!read) {
    return false;
  }
  // Cross-key rules: a range must be non-empty and hold the reference pose.
  // The message quotes the degrees as the file holds them.
  const toml::array* qmin = t.get("q_min_deg")->as_array();
  const toml::array* qmax = t.get("q_max_deg")->as_array();
  const toml::array* qref = t.get("q_ref_deg")->as_array();
  for (std::size_t k = 0U; k < kJointCount; ++k) {
    NumberText lo{};
    NumberText hi{};
    NumberText ref{};
    number_text(number_of(qmin->get(k)), lo);
    number_text(number_of(qmax->get(k)), hi);
    number_text(number_of(qref->get(k)), ref);
    Reason reason{};
    if (!(r.q_min_rad[k] < r.q_max_rad[k])) {
      (void)std::snprintf(reason.data(), reason.size(),
                          "%s must be greater than q_min_deg of the same joint (%s)", hi.data(),
                          lo.data());
      return chk.fail(LoadFault::kInconsistent, KeyPath{KeyPath{p, "q_max_deg"}, k}.c_str(),
                      qmax->get(k), reason.data());
    }
    if (r.q_ref_rad[k] < r.q_min_rad[k] || r.q_ref_rad[k] > r.q_max_rad[k]) {
      (void)std::snprintf(reason.data(), reason.size(),
                          "%s is outside q_min_deg..q_max_deg of the same joint (%s..%s)",
                          ref.data(), lo.data(), hi.data());
      return chk.fail(LoadFault::kInconsistent, KeyPath{KeyPath{p, "q_ref_deg"}, k}.c_str(),
                      qref->get(k), reason.data());
    }
  }
  return true;
}

bool load_limits(Checker& chk, const toml::table& t, LimitsConfig& l) {
  const KeyPath p{"limits"};
  if (!no_unknown_keys(
          chk, t, "limits",
          {"tcp_speed_max_m_s", "stop_time_s", "min_distance_m", "max_rel_velocity_m_s"})) {
    return false;
  }
  constexpr Range kPositive{0.0, 10.0, true};
  if (!read_real_key(chk, t, p, "tcp_speed_max_m_s", kPositive, l.tcp_speed_max_m_s) ||
      !read_real_key(chk, t, p, "stop_time_s", kPositive, l.stop_time_s)) {
    return false;
  }
  // Optional keys: the channels derive the defaults (CONFIG.md) themselves.
  l.min_distance_given = t.get("min_distance_m") != nullptr;
  l.max_rel_velocity_given = t.get("max_rel_velocity_m_s") != nullptr;
  if (l.min_distance_given &&
      !read_real_key(chk, t, p, "min_distance_m", Range{0.0, 10.0, false}, l.min_distance_m)) {
    return false;
  }
  return !l.max_rel_velocity_given ||
         read_real_key(chk, t, p, "max_rel_velocity_m_s", kPositive, l.max_rel_velocity_m_s);
}

bool load_monitored(Checker& chk, const toml::table& t, const KeyPath& parent,
                    std::uint32_t& mask) {
  const KeyPath path{parent, "monitored_capsules"};
  const toml::node* node = require(chk, t, path, "monitored_capsules");
  if (node == nullptr) {
    return false;
  }
  const toml::array* arr = node->as_array();
  if (arr == nullptr) {
    return chk.fail_type(path.c_str(), node, "an array");
  }
  Reason reason{};
  if (arr->empty() || arr->size() > kCapsuleCount) {
    (void)std::snprintf(reason.data(), reason.size(), "lists %zu capsules: must list 1 to %zu",
                        arr->size(), kCapsuleCount);
    return chk.fail(LoadFault::kWrongLength, path.c_str(), node, reason.data());
  }
  mask = 0U;
  for (std::size_t i = 0U; i < arr->size(); ++i) {
    const KeyPath item{path, i};
    const auto* v = arr->get(i)->as_integer();
    if (v == nullptr) {
      return chk.fail_type(item.c_str(), arr->get(i), "a capsule number");
    }
    if (v->get() < 1 || v->get() > static_cast<std::int64_t>(kCapsuleCount)) {
      (void)std::snprintf(reason.data(), reason.size(), "capsule %lld is outside 1..%zu",
                          static_cast<long long>(v->get()), kCapsuleCount);
      return chk.fail(LoadFault::kOutOfRange, item.c_str(), arr->get(i), reason.data());
    }
    const std::uint32_t bit = 1U << static_cast<std::uint32_t>(v->get() - 1);
    if ((mask & bit) != 0U) {
      (void)std::snprintf(reason.data(), reason.size(), "capsule %lld listed twice",
                          static_cast<long long>(v->get()));
      return chk.fail(LoadFault::kBadValue, item.c_str(), arr->get(i), reason.data());
    }
    mask |= bit;
  }
  return true;
}

bool load_operator(Checker& chk, const toml::table& t, OperatorConfig& o) {
  const KeyPath p{"operator"};
  if (!no_unknown_keys(
          chk, t, "operator",
          {"offset_m", "offset_frame", "radius_m", "height_m", "monitored_capsules"})) {
    return false;
  }
  if (!read_real_array(chk, t, p, "offset_m", kLength, 1.0, o.offset_m)) {
    return false;
  }
  const KeyPath frame_path{p, "offset_frame"};
  const toml::node* frame = require(chk, t, frame_path, "offset_frame");
  if (frame == nullptr) {
    return false;
  }
  const auto* s = frame->as_string();
  if (s == nullptr) {
    return chk.fail_type(frame_path.c_str(), frame, "\"flange\" or \"world\"");
  }
  if (s->get() == "flange") {
    o.offset_frame = OffsetFrame::kFlange;
  } else if (s->get() == "world") {
    o.offset_frame = OffsetFrame::kWorld;
  } else {
    QuotedText shown{};
    quoted(s->get(), shown);
    Reason reason{};
    (void)std::snprintf(reason.data(), reason.size(),
                        "unknown frame %s: expected \"flange\" or \"world\"", shown.data());
    return chk.fail(LoadFault::kBadValue, frame_path.c_str(), frame, reason.data());
  }
  return read_real_key(chk, t, p, "radius_m", Range{0.0, 2.0, true}, o.radius_m) &&
         read_real_key(chk, t, p, "height_m", Range{0.0, 3.0, true}, o.height_m) &&
         load_monitored(chk, t, p, o.monitored_mask);
}

}  // namespace

hal::Expected<CellConfig, LoadError> load_cell_text(const char* text, std::size_t length,
                                                    const char* source_name) {
  Checker chk{source_name};
  // The cell file is ASCII (docs/CONFIG.md): toml++ 3.3 has undefined
  // behaviour on some non-ASCII whitespace code points (upstream #295), so
  // such bytes are refused before it parses anything.
  std::uint32_t line = 1U;
  for (std::size_t i = 0U; i < length; ++i) {
    const auto byte = static_cast<unsigned char>(text[i]);
    if (byte == static_cast<unsigned char>('\n')) {
      ++line;
    } else if (byte > 0x7FU) {
      Reason reason{};
      (void)std::snprintf(reason.data(), reason.size(),
                          "not ASCII (byte 0x%02X): the cell file must be ASCII",
                          static_cast<unsigned>(byte));
      (void)chk.fail_file(LoadFault::kNotAscii, line, reason.data());
      return hal::make_error(chk.error());
    }
  }
  toml::parse_result parsed =
      toml::parse(std::string_view{text, length}, std::string_view{source_name});
  if (!parsed) {
    const toml::parse_error& e = parsed.error();
    Reason reason{};
    (void)std::snprintf(reason.data(), reason.size(), "not valid TOML: %.*s",
                        static_cast<int>(e.description().size()), e.description().data());
    (void)chk.fail_file(LoadFault::kNotToml, static_cast<std::uint32_t>(e.source().begin.line),
                        reason.data());
    return hal::make_error(chk.error());
  }
  const toml::table& root = parsed.table();
  if (!no_unknown_keys(chk, root, "", {"cycle", "bus", "robot", "limits", "operator"})) {
    return hal::make_error(chk.error());
  }
  CellConfig c{};
  const toml::table* cycle = require_table(chk, root, "cycle");
  const toml::table* bus = chk.ok() ? require_table(chk, root, "bus") : nullptr;
  const toml::table* robot = chk.ok() ? require_table(chk, root, "robot") : nullptr;
  const toml::table* limits = chk.ok() ? require_table(chk, root, "limits") : nullptr;
  const toml::table* op = chk.ok() ? require_table(chk, root, "operator") : nullptr;
  const bool ok = chk.ok() && load_cycle(chk, *cycle, c.cycle) && load_bus(chk, *bus, c.bus) &&
                  load_robot(chk, *robot, c.robot) && load_limits(chk, *limits, c.limits) &&
                  load_operator(chk, *op, c.op);
  if (!ok) {
    return hal::make_error(chk.error());
  }
  return c;
}

hal::Expected<CellConfig, LoadError> load_cell_file(const char* path) {
  Checker chk{path};
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) {
    (void)chk.fail_file(LoadFault::kCannotOpen, 0U, std::strerror(errno));
    return hal::make_error(chk.error());
  }
  // Start-up only: one buffer for the file, released before the cyclic part.
  static std::array<char, kMaxFileBytes> buffer{};
  errno = 0;
  const std::size_t n = std::fread(buffer.data(), 1U, buffer.size(), f);
  // fread says no more than ferror; errno, when set, says why (e.g. a directory).
  const int read_errno = std::ferror(f) == 0 ? 0 : (errno != 0 ? errno : EIO);
  const bool too_big = n == buffer.size();
  (void)std::fclose(f);
  if (read_errno != 0) {
    std::array<char, 96> reason{};
    (void)std::snprintf(reason.data(), reason.size(), "read error: %s", std::strerror(read_errno));
    (void)chk.fail_file(LoadFault::kReadError, 0U, reason.data());
    return hal::make_error(chk.error());
  }
  if (too_big) {
    (void)chk.fail_file(LoadFault::kTooLarge, 0U, "file larger than 1 MiB");
    return hal::make_error(chk.error());
  }
  return load_cell_text(buffer.data(), n, path);
}

}  // namespace plc

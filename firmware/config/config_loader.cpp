/**
 * @file config_loader.cpp
 * @brief TOML cell loader on toml++ (header-only, exceptions disabled).
 *
 * The schema is walked explicitly, table by table, so that every key the file
 * holds is either consumed or refused. The first problem found is reported.
 */
#include "firmware/config/config_loader.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string_view>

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
constexpr std::size_t kPathCapacity = 96U;
constexpr std::size_t kMaxFileBytes = 1U << 20U;  // a cell file is a few kB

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
  std::array<char, kPathCapacity> buf_{};
};

/// Inclusive or exclusive numeric range with its printable form.
struct Range {
  double lo;
  double hi;
  bool lo_open;  ///< true: lo itself is refused
};

/// Holds the first error; every check returns false once it has failed.
class Checker {
 public:
  Checker(const char* source, LoadError& error) : source_{source}, error_{error} {}

  /// Record the first failure: "<file>:<line>: <key>: <reason>".
  bool fail(const char* key, const toml::node* where, const char* reason) {
    if (failed_) {
      return false;
    }
    failed_ = true;
    if (where != nullptr && where->source().begin.line > 0U) {
      (void)std::snprintf(error_.message.data(), error_.message.size(), "%s:%u: %s: %s", source_,
                          static_cast<unsigned>(where->source().begin.line), key, reason);
    } else {
      (void)std::snprintf(error_.message.data(), error_.message.size(), "%s: %s: %s", source_, key,
                          reason);
    }
    return false;
  }

  /// As fail(), with a reason that carries a numeric pair, e.g. a range.
  bool fail_pair(const char* key, const toml::node* where, const char* what, char open, double a,
                 double b, char close) {
    std::array<char, 128> reason{};
    (void)std::snprintf(reason.data(), reason.size(), "%s %c%g, %g%c", what, open, a, b, close);
    return fail(key, where, reason.data());
  }

  [[nodiscard]] bool ok() const { return !failed_; }
  [[nodiscard]] const char* source() const { return source_; }
  LoadError& error() { return error_; }

 private:
  const char* source_;
  LoadError& error_;
  bool failed_{false};
};

/// Refuse any key of @p table that is not in @p allowed.
bool no_unknown_keys(Checker& chk, const toml::table& table, const char* table_name,
                     std::initializer_list<std::string_view> allowed) {
  for (auto&& [key, node] : table) {
    bool known = false;
    for (const std::string_view name : allowed) {
      known = known || (key.str() == name);
    }
    if (!known) {
      std::array<char, kPathCapacity> name{};
      (void)std::snprintf(name.data(), name.size(), "%s%s%.*s", table_name,
                          table_name[0] == '\0' ? "" : ".", static_cast<int>(key.str().size()),
                          key.str().data());
      return chk.fail(name.data(), &node, "unknown key");
    }
  }
  return chk.ok();
}

const toml::node* require(Checker& chk, const toml::table& table, const KeyPath& path,
                          const char* key) {
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    (void)chk.fail(path.c_str(), nullptr, "missing required key");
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
    (void)chk.fail(path.c_str(), node, "wrong type: expected an array");
    return nullptr;
  }
  if (arr->size() != length) {
    (void)chk.fail_pair(path.c_str(), node, "wrong array length (got, expected) =", '(',
                        static_cast<double>(arr->size()), static_cast<double>(length), ')');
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
    return chk.fail(path.c_str(), node, "wrong type: expected a number");
  }
  if (!std::isfinite(v)) {
    return chk.fail(path.c_str(), node, "not a finite number");
  }
  if (!in_range(v, range)) {
    return chk.fail_pair(path.c_str(), node, "out of range", range.lo_open ? '(' : '[', range.lo,
                         range.hi, ']');
  }
  out = v;
  return true;
}

/// A whole number of milliseconds inside [lo, hi], converted to microseconds.
bool read_ms(Checker& chk, const toml::table& table, const KeyPath& parent, const char* key,
             std::int64_t lo, std::int64_t hi, std::uint32_t& out_us) {
  const KeyPath path{parent, key};
  const toml::node* node = require(chk, table, path, key);
  if (node == nullptr) {
    return false;
  }
  const auto* i = node->as_integer();
  if (i == nullptr) {
    return chk.fail(path.c_str(), node, "wrong type: expected a whole number of ms");
  }
  if (i->get() < lo || i->get() > hi) {
    return chk.fail_pair(path.c_str(), node, "out of range", '[', static_cast<double>(lo),
                         static_cast<double>(hi), ']');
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
    return chk.fail(path.c_str(), node, "wrong type: expected a string");
  }
  const std::string_view name = s->get();
  if (name.empty() || name.size() >= kIfNameCapacity) {
    return chk.fail(path.c_str(), node, "interface name must have 1 to 15 characters");
  }
  for (const char c : name) {
    const bool allowed = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                         (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    if (!allowed) {
      return chk.fail(path.c_str(), node, "interface name has a character outside [A-Za-z0-9_.-]");
    }
  }
  out.fill('\0');
  std::memcpy(out.data(), name.data(), name.size());
  return true;
}

const toml::table* require_table(Checker& chk, const toml::table& root, const char* key) {
  const toml::node* node = root.get(key);
  if (node == nullptr) {
    (void)chk.fail(key, nullptr, "missing required table");
    return nullptr;
  }
  const toml::table* t = node->as_table();
  if (t == nullptr) {
    (void)chk.fail(key, node, "wrong type: expected a table");
  }
  return t;
}

bool load_cycle(Checker& chk, const toml::table& t, CycleConfig& c) {
  const KeyPath p{"cycle"};
  if (!no_unknown_keys(chk, t, "cycle", {"period_ms", "sct_ms", "srvt_ms", "discrepancy_ms"})) {
    return false;
  }
  if (!read_ms(chk, t, p, "period_ms", 2, 20, c.period_us)) {
    return false;
  }
  const std::int64_t period_ms = c.period_us / 1000U;
  // A producer sends once per period, so SCT must leave room for one late pair;
  // a pair's two frames belong to one cycle, so SRVT cannot exceed the period.
  return read_ms(chk, t, p, "sct_ms", period_ms + 1, 1000, c.sct_us) &&
         read_ms(chk, t, p, "srvt_ms", 1, period_ms, c.srvt_us) &&
         read_ms(chk, t, p, "discrepancy_ms", period_ms, 1000, c.discrepancy_us);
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
      return chk.fail(row_path.c_str(), arr->get(j), "wrong type: expected a table");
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
  const toml::array* qmax = t.get("q_max_deg")->as_array();
  const toml::array* qref = t.get("q_ref_deg")->as_array();
  for (std::size_t k = 0U; k < kJointCount; ++k) {
    if (!(r.q_min_rad[k] < r.q_max_rad[k])) {
      return chk.fail(KeyPath{KeyPath{p, "q_max_deg"}, k}.c_str(), qmax->get(k),
                      "must be greater than q_min_deg of the same joint");
    }
    if (r.q_ref_rad[k] < r.q_min_rad[k] || r.q_ref_rad[k] > r.q_max_rad[k]) {
      return chk.fail(KeyPath{KeyPath{p, "q_ref_deg"}, k}.c_str(), qref->get(k),
                      "outside q_min_deg..q_max_deg of the same joint");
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
    return chk.fail(path.c_str(), node, "wrong type: expected an array");
  }
  if (arr->empty() || arr->size() > kCapsuleCount) {
    return chk.fail(path.c_str(), node, "must list 1 to 7 capsules");
  }
  mask = 0U;
  for (std::size_t i = 0U; i < arr->size(); ++i) {
    const KeyPath item{path, i};
    const auto* v = arr->get(i)->as_integer();
    if (v == nullptr) {
      return chk.fail(item.c_str(), arr->get(i), "wrong type: expected a capsule number");
    }
    if (v->get() < 1 || v->get() > static_cast<std::int64_t>(kCapsuleCount)) {
      return chk.fail(item.c_str(), arr->get(i), "capsule outside 1..7");
    }
    const std::uint32_t bit = 1U << static_cast<std::uint32_t>(v->get() - 1);
    if ((mask & bit) != 0U) {
      return chk.fail(item.c_str(), arr->get(i), "capsule listed twice");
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
    return chk.fail(frame_path.c_str(), frame, "wrong type: expected \"flange\" or \"world\"");
  }
  if (s->get() == "flange") {
    o.offset_frame = OffsetFrame::kFlange;
  } else if (s->get() == "world") {
    o.offset_frame = OffsetFrame::kWorld;
  } else {
    return chk.fail(frame_path.c_str(), frame, "unknown frame: expected \"flange\" or \"world\"");
  }
  return read_real_key(chk, t, p, "radius_m", Range{0.0, 2.0, true}, o.radius_m) &&
         read_real_key(chk, t, p, "height_m", Range{0.0, 3.0, true}, o.height_m) &&
         load_monitored(chk, t, p, o.monitored_mask);
}

}  // namespace

bool load_cell_text(const char* text, std::size_t length, const char* source_name, CellConfig& cell,
                    LoadError& error) {
  Checker chk{source_name, error};
  // The cell file is ASCII (docs/CONFIG.md): toml++ 3.3 has undefined
  // behaviour on some non-ASCII whitespace code points (upstream #295), so
  // such bytes are refused before it parses anything.
  std::uint32_t line = 1U;
  for (std::size_t i = 0U; i < length; ++i) {
    const auto byte = static_cast<unsigned char>(text[i]);
    if (byte == static_cast<unsigned char>('\n')) {
      ++line;
    } else if (byte > 0x7FU) {
      (void)std::snprintf(error.message.data(), error.message.size(),
                          "%s:%u: not ASCII (byte 0x%02X): the cell file must be ASCII",
                          source_name, static_cast<unsigned>(line), static_cast<unsigned>(byte));
      return false;
    }
  }
  toml::parse_result parsed =
      toml::parse(std::string_view{text, length}, std::string_view{source_name});
  if (!parsed) {
    const toml::parse_error& e = parsed.error();
    (void)std::snprintf(error.message.data(), error.message.size(), "%s:%u: not valid TOML: %.*s",
                        source_name, static_cast<unsigned>(e.source().begin.line),
                        static_cast<int>(e.description().size()), e.description().data());
    return false;
  }
  const toml::table& root = parsed.table();
  if (!no_unknown_keys(chk, root, "", {"cycle", "bus", "robot", "limits", "operator"})) {
    return false;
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
  if (ok) {
    cell = c;
  }
  return ok;
}

bool load_cell_file(const char* path, CellConfig& cell, LoadError& error) {
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) {
    (void)std::snprintf(error.message.data(), error.message.size(), "%s: %s", path,
                        std::strerror(errno));
    return false;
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
    (void)std::snprintf(error.message.data(), error.message.size(), "%s: read error: %s", path,
                        std::strerror(read_errno));
    return false;
  }
  if (too_big) {
    (void)std::snprintf(error.message.data(), error.message.size(), "%s: file larger than 1 MiB",
                        path);
    return false;
  }
  return load_cell_text(buffer.data(), n, path, cell, error);
}

}  // namespace plc

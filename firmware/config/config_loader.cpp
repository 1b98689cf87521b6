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
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "firmware/config/cell_reader.hpp"
#include "firmware/config/toml_bound.hpp"

namespace plc {
namespace {

using namespace cellfile;

constexpr std::size_t kMaxFileBytes = 1U << 20U;  // a cell file is a few kB

bool load_cycle(Checker& chk, const toml::table& t, CycleConfig& c) {
  const KeyPath p{"cycle"};
  if (!no_unknown_keys(chk, t, "cycle", {"period_ms", "sct_ms", "srvt_ms", "discrepancy_ms"})) {
    return false;
  }
  if (!read_ms(chk, t, p, "period_ms", kPeriodMinMs, kPeriodMaxMs, "", c.period_us)) {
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
  const std::int64_t discrepancy_min_ms = kDiscrepancyMinPeriods * period_ms;
  (void)std::snprintf(at_least.data(), at_least.size(), ": at least %u x cycle.period_ms = %lld",
                      static_cast<unsigned>(kDiscrepancyMinPeriods),
                      static_cast<long long>(discrepancy_min_ms));
  return read_ms(chk, t, p, "sct_ms", period_ms + 1, kSctMaxMs, above.data(), c.sct_us) &&
         read_ms(chk, t, p, "srvt_ms", 1, period_ms, within.data(), c.srvt_us) &&
         read_ms(chk, t, p, "discrepancy_ms", discrepancy_min_ms, kDiscrepancyMaxMs,
                 at_least.data(), c.discrepancy_us);
}

bool load_bus(Checker& chk, const toml::table& t, BusConfig& b) {
  const KeyPath p{"bus"};
  return no_unknown_keys(chk, t, "bus", {"field", "link"}) &&
         read_ifname(chk, t, p, "field", b.field) && read_ifname(chk, t, p, "link", b.link);
}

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
    if (!read_real_key(chk, *row, row_path, "a_m", kLengthRange_m, dh[j].a_m) ||
        !read_real_key(chk, *row, row_path, "alpha_deg", kDhAngleRange_deg, alpha_deg) ||
        !read_real_key(chk, *row, row_path, "d_m", kLengthRange_m, dh[j].d_m) ||
        !read_real_key(chk, *row, row_path, "theta_offset_deg", kDhAngleRange_deg, offset_deg)) {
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
  const bool read =
      load_dh(chk, t, p, r.dh) &&
      read_real_array(chk, t, p, "tool_m", kToolRange_m, 1.0, r.tool_m) &&
      read_real_array(chk, t, p, "q_min_deg", kJointRange_deg, kDegToRad, r.q_min_rad) &&
      read_real_array(chk, t, p, "q_max_deg", kJointRange_deg, kDegToRad, r.q_max_rad) &&
      read_real_array(chk, t, p, "qdot_max_deg_s", kJointSpeedRange_deg_s, kDegToRad,
                      r.qdot_max_rad_s) &&
      read_real_array(chk, t, p, "qddot_max_deg_s2", kJointAccelRange_deg_s2, kDegToRad,
                      r.qddot_max_rad_s2) &&
      read_real_array(chk, t, p, "q_ref_deg", kJointRange_deg, kDegToRad, r.q_ref_rad) &&
      read_real_array(chk, t, p, "capsule_radius_m", kCapsuleRadiusRange_m, 1.0,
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
    if (!joint_range_holds(r.q_min_rad[k], r.q_max_rad[k], r.q_ref_rad[k])) {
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
  if (!read_real_key(chk, t, p, "tcp_speed_max_m_s", kLimitRange, l.tcp_speed_max_m_s) ||
      !read_real_key(chk, t, p, "stop_time_s", kLimitRange, l.stop_time_s)) {
    return false;
  }
  // Optional keys: the channels derive the defaults (CONFIG.md) themselves.
  l.min_distance_given = t.get("min_distance_m") != nullptr;
  l.max_rel_velocity_given = t.get("max_rel_velocity_m_s") != nullptr;
  if (l.min_distance_given &&
      !read_real_key(chk, t, p, "min_distance_m", kMinDistanceRange_m, l.min_distance_m)) {
    return false;
  }
  return !l.max_rel_velocity_given ||
         read_real_key(chk, t, p, "max_rel_velocity_m_s", kLimitRange, l.max_rel_velocity_m_s);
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
  if (!read_real_array(chk, t, p, "offset_m", kLengthRange_m, 1.0, o.offset_m)) {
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
  return read_real_key(chk, t, p, "radius_m", kOperatorRadiusRange_m, o.radius_m) &&
         read_real_key(chk, t, p, "height_m", kOperatorHeightRange_m, o.height_m) &&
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
  const std::uint32_t deep_line = line_of_dot_past_bound(std::string_view{text, length});
  if (deep_line != 0U) {
    Reason reason{};
    (void)std::snprintf(reason.data(), reason.size(),
                        "more than %zu '.' in the file: a cell file holds far fewer", kMaxTomlDots);
    (void)chk.fail_file(LoadFault::kTooManyDots, deep_line, reason.data());
    return hal::make_error(chk.error());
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

/**
 * @file fuzz_config.cpp
 * @brief libFuzzer harness: the cell loader (firmware/config/config_loader.hpp)
 * on arbitrary text, through its in-memory entry point load_cell_text().
 *
 * The loader must accept or refuse, never crash, hang or leak (toml++ parses
 * with exceptions off). On top of that:
 *  - an accepted cell obeys every range of docs/CONFIG.md, checked here again
 *    on the converted (SI) values, and the parameter image takes it
 *    (plc::cell_values_in_range);
 *  - a refused file gives a NUL-terminated message that starts with the
 *    source name and names the key and the line the error names (if any);
 *  - the verdict, the message and the cell do not depend on anything but the
 *    text: loading the same bytes again gives the same result.
 */
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <type_traits>

// Only the library's version macros: the harness does not parse TOML itself.
#include <toml++/impl/version.h>

#include "firmware/config/cell_config.hpp"
#include "firmware/config/config_loader.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

constexpr const char* kSource = "fuzz.toml";
constexpr double kDeg = std::numbers::pi / 180.0;
/// Slack for the degree -> radian products at the ends of a range.
constexpr double kEps = 1e-12;

bool within(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo - kEps && v <= hi + kEps;
}
bool positive_within(double v, double hi) {
  return std::isfinite(v) && v > 0.0 && v <= hi + kEps;
}

/// An interface name as CONFIG.md allows it: 1..15 of [A-Za-z0-9_.-], NUL-terminated.
bool good_ifname(const std::array<char, plc::kIfNameCapacity>& name) {
  std::size_t n = 0U;
  while (n < name.size() && name[n] != '\0') {
    const char c = name[n];
    const bool allowed = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                         (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    if (!allowed) {
      return false;
    }
    ++n;
  }
  return n >= 1U && n < name.size();
}

/// Every range and cross-key rule of docs/CONFIG.md, on the loaded values.
void check_accepted(const plc::CellConfig& c) {
  const plc::CycleConfig& cy = c.cycle;
  FUZZ_CHECK(cy.period_us % 1000U == 0U && cy.sct_us % 1000U == 0U);
  FUZZ_CHECK(cy.srvt_us % 1000U == 0U && cy.discrepancy_us % 1000U == 0U);
  FUZZ_CHECK(cy.period_us >= 2000U && cy.period_us <= 20000U);
  FUZZ_CHECK(cy.sct_us > cy.period_us && cy.sct_us <= 1000000U);
  FUZZ_CHECK(cy.srvt_us >= 1000U && cy.srvt_us <= cy.period_us);
  FUZZ_CHECK(cy.discrepancy_us >= plc::kDiscrepancyMinPeriods * cy.period_us &&
             cy.discrepancy_us <= 1000000U);
  // The parameter image's form of the same rules agrees with them.
  FUZZ_CHECK(plc::cycle_timing_in_range(cy));
  // And of all its rules on values: a cell the loader takes, plc-param
  // writes and the firmware decodes.
  FUZZ_CHECK(plc::cell_values_in_range(c));
  FUZZ_CHECK(good_ifname(c.bus.field) && good_ifname(c.bus.link));

  const plc::RobotConfig& r = c.robot;
  for (const plc::DhRow& row : r.dh) {
    FUZZ_CHECK(within(row.a_m, -5.0, 5.0) && within(row.d_m, -5.0, 5.0));
    FUZZ_CHECK(within(row.alpha_rad, -360.0 * kDeg, 360.0 * kDeg));
    FUZZ_CHECK(within(row.theta_offset_rad, -360.0 * kDeg, 360.0 * kDeg));
  }
  for (const double v : r.tool_m) {
    FUZZ_CHECK(within(v, -2.0, 2.0));
  }
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    FUZZ_CHECK(within(r.q_min_rad[k], -720.0 * kDeg, 720.0 * kDeg));
    FUZZ_CHECK(within(r.q_max_rad[k], -720.0 * kDeg, 720.0 * kDeg));
    FUZZ_CHECK(r.q_min_rad[k] < r.q_max_rad[k]);
    FUZZ_CHECK(r.q_ref_rad[k] >= r.q_min_rad[k] && r.q_ref_rad[k] <= r.q_max_rad[k]);
    FUZZ_CHECK(positive_within(r.qdot_max_rad_s[k], 1800.0 * kDeg));
    FUZZ_CHECK(positive_within(r.qddot_max_rad_s2[k], 36000.0 * kDeg));
  }
  for (const double v : r.capsule_radius_m) {
    FUZZ_CHECK(within(v, 0.0, 2.0));
  }

  const plc::LimitsConfig& l = c.limits;
  FUZZ_CHECK(positive_within(l.tcp_speed_max_m_s, 10.0) && positive_within(l.stop_time_s, 10.0));
  FUZZ_CHECK(l.min_distance_given ? within(l.min_distance_m, 0.0, 10.0) : l.min_distance_m == 0.0);
  FUZZ_CHECK(l.max_rel_velocity_given ? positive_within(l.max_rel_velocity_m_s, 10.0)
                                      : l.max_rel_velocity_m_s == 0.0);

  const plc::OperatorConfig& o = c.op;
  for (const double v : o.offset_m) {
    FUZZ_CHECK(within(v, -5.0, 5.0));
  }
  FUZZ_CHECK(o.offset_frame == plc::OffsetFrame::kFlange ||
             o.offset_frame == plc::OffsetFrame::kWorld);
  FUZZ_CHECK(positive_within(o.radius_m, 2.0) && positive_within(o.height_m, 3.0));
  FUZZ_CHECK(o.monitored_mask != 0U && o.monitored_mask < (1U << plc::kCapsuleCount));
}

template <typename T, std::size_t N>
bool same_array(const std::array<T, N>& a, const std::array<T, N>& b) {
  for (std::size_t i = 0U; i < N; ++i) {
    if (!(a[i] == b[i])) {
      return false;
    }
  }
  return true;
}

/// Field by field (the structs have padding, so no memcmp of whole cells).
bool same_cell(const plc::CellConfig& a, const plc::CellConfig& b) {
  bool dh = true;
  for (std::size_t j = 0U; j < plc::kJointCount; ++j) {
    const plc::DhRow& x = a.robot.dh[j];
    const plc::DhRow& y = b.robot.dh[j];
    dh = dh && x.a_m == y.a_m && x.alpha_rad == y.alpha_rad && x.d_m == y.d_m &&
         x.theta_offset_rad == y.theta_offset_rad;
  }
  const plc::RobotConfig& r = a.robot;
  const plc::RobotConfig& s = b.robot;
  return a.cycle.period_us == b.cycle.period_us && a.cycle.sct_us == b.cycle.sct_us &&
         a.cycle.srvt_us == b.cycle.srvt_us && a.cycle.discrepancy_us == b.cycle.discrepancy_us &&
         same_array(a.bus.field, b.bus.field) && same_array(a.bus.link, b.bus.link) && dh &&
         same_array(r.tool_m, s.tool_m) && same_array(r.q_min_rad, s.q_min_rad) &&
         same_array(r.q_max_rad, s.q_max_rad) && same_array(r.qdot_max_rad_s, s.qdot_max_rad_s) &&
         same_array(r.qddot_max_rad_s2, s.qddot_max_rad_s2) &&
         same_array(r.q_ref_rad, s.q_ref_rad) &&
         same_array(r.capsule_radius_m, s.capsule_radius_m) &&
         a.limits.tcp_speed_max_m_s == b.limits.tcp_speed_max_m_s &&
         a.limits.stop_time_s == b.limits.stop_time_s &&
         a.limits.min_distance_m == b.limits.min_distance_m &&
         a.limits.min_distance_given == b.limits.min_distance_given &&
         a.limits.max_rel_velocity_m_s == b.limits.max_rel_velocity_m_s &&
         a.limits.max_rel_velocity_given == b.limits.max_rel_velocity_given &&
         same_array(a.op.offset_m, b.op.offset_m) && a.op.offset_frame == b.op.offset_frame &&
         a.op.radius_m == b.op.radius_m && a.op.height_m == b.op.height_m &&
         a.op.monitored_mask == b.op.monitored_mask;
}

/// One load: the verdict and what came with it.
struct Outcome {
  bool accepted{false};
  plc::CellConfig cell{};
  plc::LoadError error{};
};

Outcome load(const std::uint8_t* data, std::size_t size) {
  // reinterpret_cast: the loader takes text as char, libFuzzer gives bytes.
  const char* text = reinterpret_cast<const char*>(data);
  const hal::Expected<plc::CellConfig, plc::LoadError> r = plc::load_cell_text(text, size, kSource);
  Outcome out;
  out.accepted = r.has_value();
  if (out.accepted) {
    out.cell = r.value();
    check_accepted(out.cell);
    return out;
  }
  out.error = r.error();
  const std::array<char, plc::kLoadMessageCapacity>& m = out.error.message;
  FUZZ_CHECK(std::memchr(m.data(), '\0', m.size()) != nullptr);
  FUZZ_CHECK(std::memchr(out.error.key.data(), '\0', out.error.key.size()) != nullptr);
  FUZZ_CHECK(std::strncmp(m.data(), kSource, std::strlen(kSource)) == 0);
  FUZZ_CHECK(std::strlen(m.data()) > std::strlen(kSource) + 2U);
  if (out.error.key[0] != '\0') {
    FUZZ_CHECK(std::strstr(m.data(), out.error.key.data()) != nullptr);
  }
  if (out.error.line > 0U) {
    std::array<char, 32> at{};
    (void)std::snprintf(at.data(), at.size(), ":%u: ", static_cast<unsigned>(out.error.line));
    FUZZ_CHECK(std::strstr(m.data(), at.data()) != nullptr);
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Outcome first = load(data, size);
  const Outcome second = load(data, size);
  FUZZ_CHECK(first.accepted == second.accepted);
  FUZZ_CHECK(std::strcmp(first.error.message.data(), second.error.message.data()) == 0);
  if (first.accepted) {
    // The loader refuses any non-ASCII byte (toml++ 3.3 has undefined
    // behaviour on some non-ASCII whitespace: corpus/config/toml_whitespace_unreachable).
    for (std::size_t i = 0U; i < size; ++i) {
      FUZZ_CHECK(data[i] < 0x80U);
    }
    FUZZ_CHECK(same_cell(first.cell, second.cell));
  }
  return 0;
}

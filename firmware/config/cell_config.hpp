/**
 * @file cell_config.hpp
 * @brief The loaded robot cell: a plain, fixed-size parameter record.
 *
 * This is what the configuration loader (Linux front end) produces from the
 * TOML cell file (docs/CONFIG.md). Values are in SI units: angles in radians,
 * times in microseconds, lengths in metres. The channels never see this type;
 * firmware/adapt converts it into each channel's own parameter type.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <numbers>

namespace plc {

inline constexpr std::size_t kJointCount = 6U;       ///< revolute joints of the arm
inline constexpr std::size_t kCapsuleCount = 7U;     ///< 6 links + the tool
inline constexpr std::size_t kIfNameCapacity = 16U;  ///< IFNAMSIZ on Linux

/// Cycle timing of the field bus and of the channels (CONFIG.md [cycle]).
/// The shortest discrepancy time, in cycle periods: one late cycle lets the
/// channels disagree for about 2 T (each channel's watchdog runs on its own
/// clock, and channel A's input stage needs one more cycle of history than
/// B's), so a shorter one would latch a fault. The loader and the parameter
/// image both refuse less.
inline constexpr std::uint32_t kDiscrepancyMinPeriods = 3U;
/// The other cycle timing ranges of CONFIG.md [cycle], in whole
/// milliseconds: the loader reads the keys in them, the parameter image
/// refuses a record outside them (cycle_timing_in_range).
inline constexpr std::uint32_t kPeriodMinMs = 2U;
inline constexpr std::uint32_t kPeriodMaxMs = 20U;
inline constexpr std::uint32_t kSctMaxMs = 1000U;
inline constexpr std::uint32_t kDiscrepancyMaxMs = 1000U;

struct CycleConfig {
  std::uint32_t period_us{4000U};        ///< cycle period T
  std::uint32_t sct_us{10000U};          ///< safeguard cycle time
  std::uint32_t srvt_us{2000U};          ///< max gap inside an SRDO pair
  std::uint32_t discrepancy_us{20000U};  ///< tolerated channel disagreement
};

/// True when @p c keeps every range of CONFIG.md [cycle]: each time a whole
/// number of milliseconds, period 2..20, SCT above the period and at most
/// 1000, SRVT 1..period, discrepancy 3 periods..1000.
[[nodiscard]] constexpr bool cycle_timing_in_range(const CycleConfig& c) {
  constexpr std::uint64_t kUsPerMs = 1000U;
  const auto whole_ms = [](std::uint32_t us) { return us % kUsPerMs == 0U; };
  const std::uint64_t period = c.period_us;
  return whole_ms(c.period_us) && whole_ms(c.sct_us) && whole_ms(c.srvt_us) &&
         whole_ms(c.discrepancy_us) && period >= kPeriodMinMs * kUsPerMs &&
         period <= kPeriodMaxMs * kUsPerMs && c.sct_us > period &&
         c.sct_us <= kSctMaxMs * kUsPerMs && c.srvt_us >= kUsPerMs && c.srvt_us <= period &&
         c.discrepancy_us >= kDiscrepancyMinPeriods * period &&
         c.discrepancy_us <= kDiscrepancyMaxMs * kUsPerMs;
}

/// Network interfaces (not safety values: not part of the signature).
struct BusConfig {
  std::array<char, kIfNameCapacity> field{};  ///< NUL-terminated
  std::array<char, kIfNameCapacity> link{};   ///< NUL-terminated
};

/// One classic DH row: T = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha).
struct DhRow {
  double a_m{0.0};
  double alpha_rad{0.0};
  double d_m{0.0};
  double theta_offset_rad{0.0};
};

/// The arm: kinematics, joint ranges and capsule radii (CONFIG.md [robot]).
struct RobotConfig {
  std::array<DhRow, kJointCount> dh{};
  std::array<double, 3> tool_m{};  ///< TCP in the flange frame
  std::array<double, kJointCount> q_min_rad{};
  std::array<double, kJointCount> q_max_rad{};
  std::array<double, kJointCount> qdot_max_rad_s{};
  std::array<double, kJointCount> qddot_max_rad_s2{};
  std::array<double, kJointCount> q_ref_rad{};
  std::array<double, kCapsuleCount> capsule_radius_m{};
};

/// Task limits of the basic functions and of the monitoring (CONFIG.md [limits]).
struct LimitsConfig {
  double tcp_speed_max_m_s{0.0};
  double stop_time_s{0.0};
  /// Optional keys: when absent the flag is false, the value 0, and each
  /// channel applies the default of CONFIG.md itself.
  double min_distance_m{0.0};
  bool min_distance_given{false};
  double max_rel_velocity_m_s{0.0};
  bool max_rel_velocity_given{false};
};

/// Frame in which the operator's handle offset is expressed.
enum class OffsetFrame : std::uint32_t { kFlange = 0U, kWorld = 1U };

/// The operator capsule (CONFIG.md [operator]).
struct OperatorConfig {
  std::array<double, 3> offset_m{};
  OffsetFrame offset_frame{OffsetFrame::kFlange};
  double radius_m{0.0};
  double height_m{0.0};
  /// Bit (k-1) set: robot capsule k is checked against the operator.
  std::uint32_t monitored_mask{0U};
};

/// The whole cell as the loader hands it over.
struct CellConfig {
  CycleConfig cycle{};
  BusConfig bus{};
  RobotConfig robot{};
  LimitsConfig limits{};
  OperatorConfig op{};
};

/// The file's degrees in the record's radians.
inline constexpr double kDegToRad = std::numbers::pi / 180.0;

/// A numeric range of CONFIG.md, in the file's units.
struct Range {
  double lo;
  double hi;
  bool lo_open;  ///< true: lo itself is refused
};

/// True when @p v, in the file's units times @p unit, lies in @p r (false
/// for NaN). Scaling by a positive unit keeps the order, so a value the
/// loader read in degrees and converted stays in the range converted alike.
[[nodiscard]] constexpr bool in_range(double v, const Range& r, double unit = 1.0) {
  return (r.lo_open ? v > r.lo * unit : v >= r.lo * unit) && v <= r.hi * unit;
}

/// The ranges of CONFIG.md's real keys, in the file's units: the loader
/// reads each key in its range, and cell_values_in_range() holds a record
/// (the flashed parameter image's) to the same.
inline constexpr Range kLengthRange_m{-5.0, 5.0, false};         ///< dh a_m, d_m; operator offset_m
inline constexpr Range kDhAngleRange_deg{-360.0, 360.0, false};  ///< alpha, theta offset
inline constexpr Range kToolRange_m{-2.0, 2.0, false};
inline constexpr Range kJointRange_deg{-720.0, 720.0, false};  ///< q_min, q_max, q_ref
/// Below the largest speed the ICD's velocity field (int16 mrad/s) reports,
/// 32.767 rad/s (1877 deg/s): a bound at or above it would pass a reading
/// that saturated there.
inline constexpr Range kJointSpeedRange_deg_s{0.0, 1800.0, true};
inline constexpr Range kJointAccelRange_deg_s2{0.0, 36000.0, true};
inline constexpr Range kCapsuleRadiusRange_m{0.0, 2.0, false};
/// tcp_speed_max_m_s, stop_time_s, max_rel_velocity_m_s.
inline constexpr Range kLimitRange{0.0, 10.0, true};
inline constexpr Range kMinDistanceRange_m{0.0, 10.0, false};
inline constexpr Range kOperatorRadiusRange_m{0.0, 2.0, true};
inline constexpr Range kOperatorHeightRange_m{0.0, 3.0, true};

/// A joint's range q_min..q_max holds @p q (its reference pose), ends included.
[[nodiscard]] constexpr bool joint_range_holds(double q_min, double q_max, double q) {
  return q >= q_min && q <= q_max;
}

/// True when every value of @p c is one the loader accepts from a file:
/// the cycle timing, each real in its range (in the record's units), each
/// joint range non-empty and holding its reference, the optional limits
/// in range where given and 0 where not (as LimitsConfig has them), 1 to 7
/// capsules monitored. A parameter image's CRC says its
/// bytes are the ones written, not that their writer kept these rules.
[[nodiscard]] constexpr bool cell_values_in_range(const CellConfig& c) {
  const auto all_in = [](const auto& values, const Range& r, double unit) {
    bool ok = true;
    for (const double v : values) {
      ok = ok && in_range(v, r, unit);
    }
    return ok;
  };
  const RobotConfig& r = c.robot;
  bool ok = cycle_timing_in_range(c.cycle);
  for (const DhRow& row : r.dh) {
    ok = ok && in_range(row.a_m, kLengthRange_m) && in_range(row.d_m, kLengthRange_m) &&
         in_range(row.alpha_rad, kDhAngleRange_deg, kDegToRad) &&
         in_range(row.theta_offset_rad, kDhAngleRange_deg, kDegToRad);
  }
  ok = ok && all_in(r.tool_m, kToolRange_m, 1.0) &&
       all_in(r.q_min_rad, kJointRange_deg, kDegToRad) &&
       all_in(r.q_max_rad, kJointRange_deg, kDegToRad) &&
       all_in(r.q_ref_rad, kJointRange_deg, kDegToRad) &&
       all_in(r.qdot_max_rad_s, kJointSpeedRange_deg_s, kDegToRad) &&
       all_in(r.qddot_max_rad_s2, kJointAccelRange_deg_s2, kDegToRad) &&
       all_in(r.capsule_radius_m, kCapsuleRadiusRange_m, 1.0);
  for (std::size_t k = 0U; k < kJointCount; ++k) {
    ok = ok && r.q_min_rad[k] < r.q_max_rad[k] &&
         joint_range_holds(r.q_min_rad[k], r.q_max_rad[k], r.q_ref_rad[k]);
  }
  const LimitsConfig& l = c.limits;
  ok = ok && in_range(l.tcp_speed_max_m_s, kLimitRange) && in_range(l.stop_time_s, kLimitRange) &&
       (l.min_distance_given ? in_range(l.min_distance_m, kMinDistanceRange_m)
                             : l.min_distance_m == 0.0) &&
       (l.max_rel_velocity_given ? in_range(l.max_rel_velocity_m_s, kLimitRange)
                                 : l.max_rel_velocity_m_s == 0.0);
  const OperatorConfig& o = c.op;
  constexpr std::uint32_t kAllCapsules = (1U << kCapsuleCount) - 1U;
  return ok && all_in(o.offset_m, kLengthRange_m, 1.0) &&
         in_range(o.radius_m, kOperatorRadiusRange_m) &&
         in_range(o.height_m, kOperatorHeightRange_m) && o.monitored_mask != 0U &&
         (o.monitored_mask & ~kAllCapsules) == 0U;
}

}  // namespace plc

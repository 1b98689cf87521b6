/**
 * @file channel_adapters_b.cpp
 * @brief Field-by-field conversion between the cell and channel B's types.
 */
#include "firmware/adapt/channel_adapters.hpp"

#include <limits>

#include "channel_b/bounds.hpp"
#include "channel_b/fingerprint.hpp"

namespace plc {
namespace {

/// Widening to channel B's extended precision is exact; spelt out on purpose.
chb::real ext(double v) {
  return static_cast<chb::real>(v);
}

chb::Vec3 ext3(const std::array<double, 3>& v) {
  return chb::Vec3{ext(v[0]), ext(v[1]), ext(v[2])};
}

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

/// Channel B's own reason in the firmware's terms.
ChannelRefusal refusal_of(const chb::BoundsOutcome& o) {
  Refused what = Refused::kChecks;
  switch (o.issue) {
    case chb::BoundsIssue::kStopTime:
      what = Refused::kStopTime;
      break;
    case chb::BoundsIssue::kTcpSpeed:
      what = Refused::kTcpSpeed;
      break;
    case chb::BoundsIssue::kRate:
      what = Refused::kJointVelocityBound;
      break;
    case chb::BoundsIssue::kAccel:
      what = Refused::kJointAccelerationBound;
      break;
    case chb::BoundsIssue::kTcpAtRef:
      what = Refused::kTcpAtReference;
      break;
    case chb::BoundsIssue::kNone:
      break;
  }
  return ChannelRefusal{'B', what, o.issue_axis, static_cast<double>(o.issue_value)};
}

}  // namespace

chb::Config to_channel_b(const CellConfig& cell) {
  chb::Config c;
  c.timing = chb::Timing{cell.cycle.period_us, cell.cycle.sct_us, cell.cycle.srvt_us,
                         cell.cycle.discrepancy_us};
  for (std::size_t j = 0U; j < kJointCount; ++j) {
    const DhRow& row = cell.robot.dh[j];
    chb::Axis& ax = c.axis[j];
    ax.dh_a_m = ext(row.a_m);
    ax.dh_alpha_rad = ext(row.alpha_rad);
    ax.dh_d_m = ext(row.d_m);
    ax.dh_theta_rad = ext(row.theta_offset_rad);
    ax.lo_rad = ext(cell.robot.q_min_rad[j]);
    ax.hi_rad = ext(cell.robot.q_max_rad[j]);
    ax.rate_max_rad_s = ext(cell.robot.qdot_max_rad_s[j]);
    ax.accel_max_rad_s2 = ext(cell.robot.qddot_max_rad_s2[j]);
    ax.ref_rad = ext(cell.robot.q_ref_rad[j]);
  }
  c.tool_m = ext3(cell.robot.tool_m);
  for (std::size_t k = 0U; k < kCapsuleCount; ++k) {
    c.link_radius_m[k] = ext(cell.robot.capsule_radius_m[k]);
  }
  c.task.tcp_speed_max_m_s = ext(cell.limits.tcp_speed_max_m_s);
  c.task.stop_time_s = ext(cell.limits.stop_time_s);
  c.task.min_distance_m = ext(cell.limits.min_distance_m);
  c.task.min_distance_set = cell.limits.min_distance_given;
  c.task.max_approach_m_s = ext(cell.limits.max_rel_velocity_m_s);
  c.task.max_approach_set = cell.limits.max_rel_velocity_given;
  c.human.handle_offset_m = ext3(cell.op.offset_m);
  c.human.offset_in_world = cell.op.offset_frame == OffsetFrame::kWorld;
  c.human.radius_m = ext(cell.op.radius_m);
  c.human.height_m = ext(cell.op.height_m);
  c.human.watched_links = static_cast<std::uint8_t>(cell.op.monitored_mask & 0x7FU);
  return c;
}

hal::Expected<ChannelLimits, ChannelRefusal> channel_b_limits(const CellConfig& cell) {
  const chb::Config config = to_channel_b(cell);
  chb::Bounds b;
  const chb::BoundsOutcome outcome = chb::derive_bounds(config, b);
  if (!outcome.accepted()) {
    return hal::make_error(refusal_of(outcome));
  }
  std::uint32_t signature = 0U;
  if (!chb::fingerprint(config, signature)) {
    return hal::make_error(ChannelRefusal{'B', Refused::kSignature, 0U, kNoValue});
  }
  ChannelLimits out;
  for (std::size_t k = 0U; k < kJointCount; ++k) {
    out.qdot_ub_rad_s[k] = static_cast<double>(b.rate_ub_rad_s[k]);
    out.qddot_ub_rad_s2[k] = static_cast<double>(b.accel_ub_rad_s2[k]);
  }
  out.min_distance_m = static_cast<double>(b.min_distance_m);
  out.max_rel_velocity_m_s = static_cast<double>(b.max_approach_m_s);
  out.tcp_ref_m = {static_cast<double>(b.tcp_at_ref_m.x), static_cast<double>(b.tcp_at_ref_m.y),
                   static_cast<double>(b.tcp_at_ref_m.z)};
  out.signature = signature;
  return out;
}

}  // namespace plc

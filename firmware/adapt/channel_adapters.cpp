/**
 * @file channel_adapters.cpp
 * @brief Field-by-field conversion between the cell and the channels' own types.
 */
#include "firmware/adapt/channel_adapters.hpp"

#include <cstdio>
#include <limits>

#include "channel_a/limits.hpp"
#include "channel_a/signature.hpp"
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

/// Channel A's own reason in the firmware's terms.
ChannelRefusal refusal_of(const cha::LimitsCheck& c) {
  Refused what = Refused::kChecks;
  switch (c.fault) {
    case cha::LimitsFault::kStopTime:
      what = Refused::kStopTime;
      break;
    case cha::LimitsFault::kTcpSpeed:
      what = Refused::kTcpSpeed;
      break;
    case cha::LimitsFault::kJointVelocity:
      what = Refused::kJointVelocityBound;
      break;
    case cha::LimitsFault::kJointAcceleration:
      what = Refused::kJointAccelerationBound;
      break;
    case cha::LimitsFault::kTcpReference:
      what = Refused::kTcpAtReference;
      break;
    case cha::LimitsFault::kNone:
      break;
  }
  return ChannelRefusal{'A', what, c.fault_joint, c.fault_value};
}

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

cha::Params to_channel_a(const CellConfig& cell) {
  cha::Params p;
  p.period_us = cell.cycle.period_us;
  p.sct_us = cell.cycle.sct_us;
  p.srvt_us = cell.cycle.srvt_us;
  p.discrepancy_us = cell.cycle.discrepancy_us;
  for (std::size_t j = 0U; j < kJointCount; ++j) {
    const DhRow& row = cell.robot.dh[j];
    p.dh[j] = cha::DhParam{row.a_m, row.alpha_rad, row.d_m, row.theta_offset_rad};
  }
  p.tool_m = cell.robot.tool_m;
  p.q_min_rad = cell.robot.q_min_rad;
  p.q_max_rad = cell.robot.q_max_rad;
  p.qdot_max_rad_s = cell.robot.qdot_max_rad_s;
  p.qddot_max_rad_s2 = cell.robot.qddot_max_rad_s2;
  p.q_ref_rad = cell.robot.q_ref_rad;
  p.capsule_radius_m = cell.robot.capsule_radius_m;
  p.tcp_speed_max_m_s = cell.limits.tcp_speed_max_m_s;
  p.stop_time_s = cell.limits.stop_time_s;
  p.min_distance_m = cell.limits.min_distance_m;
  p.min_distance_given = cell.limits.min_distance_given;
  p.max_rel_velocity_m_s = cell.limits.max_rel_velocity_m_s;
  p.max_rel_velocity_given = cell.limits.max_rel_velocity_given;
  p.handle_offset_m = cell.op.offset_m;
  p.handle_frame = cell.op.offset_frame == OffsetFrame::kWorld ? cha::HandleFrame::kWorld
                                                               : cha::HandleFrame::kFlange;
  p.operator_radius_m = cell.op.radius_m;
  p.operator_height_m = cell.op.height_m;
  for (std::size_t k = 0U; k < kCapsuleCount; ++k) {
    p.monitored[k] = (cell.op.monitored_mask & (1U << k)) != 0U;
  }
  return p;
}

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

void describe(const ChannelRefusal& r, std::array<char, kRefusalTextCapacity>& out) {
  const unsigned joint = r.joint;
  const unsigned index = joint > 0U ? joint - 1U : 0U;
  switch (r.what) {
    case Refused::kStopTime:
      (void)std::snprintf(out.data(), out.size(),
                          "channel %c refuses limits.stop_time_s = %g: it must be positive and "
                          "finite",
                          r.channel, r.value);
      return;
    case Refused::kTcpSpeed:
      (void)std::snprintf(out.data(), out.size(),
                          "channel %c refuses limits.tcp_speed_max_m_s = %g: it must be positive "
                          "and finite",
                          r.channel, r.value);
      return;
    case Refused::kJointVelocityBound:
      (void)std::snprintf(out.data(), out.size(),
                          "channel %c refuses joint %u's velocity bound qdot_ub = %g rad/s (eq. 1 "
                          "of robot.qdot_max_deg_s[%u] and limits.tcp_speed_max_m_s): it must be "
                          "positive and finite",
                          r.channel, joint, r.value, index);
      return;
    case Refused::kJointAccelerationBound:
      (void)std::snprintf(out.data(), out.size(),
                          "channel %c refuses joint %u's acceleration bound qddot_ub = %g rad/s^2 "
                          "(eq. 2 of robot.qddot_max_deg_s2[%u], qdot_ub and limits.stop_time_s): "
                          "it must be positive and finite",
                          r.channel, joint, r.value, index);
      return;
    case Refused::kTcpAtReference:
      (void)std::snprintf(out.data(), out.size(),
                          "channel %c refuses the cell: the TCP at robot.q_ref_deg has the "
                          "coordinate %g (robot.dh, robot.tool_m): it must be finite",
                          r.channel, r.value);
      return;
    case Refused::kSignature:
      (void)std::snprintf(out.data(), out.size(),
                          "channel %c refuses the cell: its configuration signature cannot "
                          "encode every parameter (one is NaN or not exactly a binary64)",
                          r.channel);
      return;
    case Refused::kChecks:
      break;
  }
  (void)std::snprintf(out.data(), out.size(), "channel %c: its checks refuse the parameters",
                      r.channel);
}

hal::Expected<ChannelLimits, ChannelRefusal> channel_a_limits(const CellConfig& cell) {
  const cha::Params params = to_channel_a(cell);
  cha::DerivedLimits lim;
  const cha::LimitsCheck check = cha::derive_limits(params, lim);
  if (!check.ok()) {
    return hal::make_error(refusal_of(check));
  }
  std::uint32_t signature = 0U;
  if (!cha::config_signature(params, signature)) {
    return hal::make_error(ChannelRefusal{'A', Refused::kSignature, 0U, kNoValue});
  }
  ChannelLimits out;
  out.qdot_ub_rad_s = lim.qdot_ub_rad_s;
  out.qddot_ub_rad_s2 = lim.qddot_ub_rad_s2;
  out.min_distance_m = lim.min_distance_m;
  out.max_rel_velocity_m_s = lim.max_rel_velocity_m_s;
  out.tcp_ref_m = {lim.tcp_ref_m.x(), lim.tcp_ref_m.y(), lim.tcp_ref_m.z()};
  out.signature = signature;
  return out;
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

/**
 * @file channel_adapters_a.cpp
 * @brief Field-by-field conversion between the cell and channel A's types.
 */
#include "firmware/adapt/channel_adapters.hpp"

#include <limits>

#include "channel_a/limits.hpp"
#include "channel_a/signature.hpp"

namespace plc {
namespace {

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

}  // namespace plc

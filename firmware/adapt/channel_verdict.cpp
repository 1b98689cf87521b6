/**
 * @file channel_verdict.cpp
 * @brief Conversion of each channel's verdict to the firmware's record.
 */
#include "firmware/adapt/channel_verdict.hpp"

#include <limits>

namespace plc {
namespace {

std::uint8_t bit(bool ok, canp::VerdictBit b) {
  return ok ? static_cast<std::uint8_t>(b) : std::uint8_t{0U};
}

}  // namespace

ChannelVerdict from_channel_a(const cha::CheckResult& r) {
  ChannelVerdict v;
  v.bits = static_cast<std::uint8_t>(
      bit(r.tcp_speed_ok, canp::kVerdictTcp) | bit(r.joint_vel_ok, canp::kVerdictJointVel) |
      bit(r.joint_acc_ok, canp::kVerdictJointAcc) | bit(r.rel_dist_ok, canp::kVerdictRelDist) |
      bit(r.rel_vel_ok, canp::kVerdictRelVel));
  v.tcp_speed_m_s = r.tcp_speed_m_s;
  v.min_distance_m = r.min_distance_m;
  v.distance_capsule = r.min_distance_capsule;
  v.max_approach_m_s = r.max_approach_m_s;
  v.approach_point = r.max_approach_point;
  v.worst_joint_vel_ratio = r.worst_joint_vel_ratio;
  v.worst_joint_vel_joint = r.worst_joint_vel_joint;
  v.worst_joint_acc_ratio = r.worst_joint_acc_ratio;
  v.worst_joint_acc_joint = r.worst_joint_acc_joint;
  return v;
}

ChannelVerdict from_channel_b(const chb::Verdict& b) {
  ChannelVerdict v;
  v.bits = static_cast<std::uint8_t>(
      bit(b.tcp_ok, canp::kVerdictTcp) | bit(b.rate_ok, canp::kVerdictJointVel) |
      bit(b.accel_ok, canp::kVerdictJointAcc) | bit(b.clearance_ok, canp::kVerdictRelDist) |
      bit(b.approach_ok, canp::kVerdictRelVel));
  v.tcp_speed_m_s = static_cast<double>(b.tcp_speed_m_s);
  v.min_distance_m = std::numeric_limits<double>::quiet_NaN();
  v.distance_capsule = b.first_close_link;
  v.max_approach_m_s = static_cast<double>(b.max_approach_m_s);
  v.approach_point = b.max_approach_point;
  v.worst_joint_vel_ratio = static_cast<double>(b.worst_rate_share);
  v.worst_joint_vel_joint = b.worst_rate_axis;
  v.worst_joint_acc_ratio = static_cast<double>(b.worst_accel_share);
  v.worst_joint_acc_joint = b.worst_accel_axis;
  return v;
}

}  // namespace plc

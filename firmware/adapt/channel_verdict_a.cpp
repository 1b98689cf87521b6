/**
 * @file channel_verdict_a.cpp
 * @brief Channel A's verdict in the firmware's record (its own unit: channel
 * A's image links this one and not the other channel's).
 */
#include "firmware/adapt/channel_verdict.hpp"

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

}  // namespace plc

/**
 * @file channel_verdict_b.cpp
 * @brief Channel B's verdict in the firmware's record (its own unit: channel
 * B's image links this one and not the other channel's).
 */
#include "firmware/adapt/channel_verdict.hpp"

#include <limits>

namespace plc {
namespace {

std::uint8_t bit(bool ok, canp::VerdictBit b) {
  return ok ? static_cast<std::uint8_t>(b) : std::uint8_t{0U};
}

}  // namespace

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

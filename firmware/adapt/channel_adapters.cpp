/**
 * @file channel_adapters.cpp
 * @brief What both channels' adapters share: the sentence for a refusal.
 * Each channel's conversions are in channel_adapters_a.cpp and
 * channel_adapters_b.cpp, so that each image links only its own channel.
 */
#include "firmware/adapt/channel_adapters.hpp"

#include <cstdio>

namespace plc {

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

}  // namespace plc

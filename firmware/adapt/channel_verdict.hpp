/**
 * @file channel_verdict.hpp
 * @brief Each channel's verdict in the firmware's common form: the record the
 * cycle engine compares, puts on the link and reports.
 */
#pragma once

#include <cstdint>

#include "can_protocol/link.hpp"
#include "channel_a/checks.hpp"
#include "channel_b/monitor.hpp"

namespace plc {

/// One channel's verdict as the firmware compares and reports it.
struct ChannelVerdict {
  std::uint8_t bits{0U};  ///< canp::VerdictBit of the five checks, set = check ok
  double tcp_speed_m_s{0.0};
  double min_distance_m{0.0};         ///< NaN when the channel does not compute it
  std::uint8_t distance_capsule{0U};  ///< closest (A) or first too close (B), 1..7; 0 none
  double max_approach_m_s{0.0};
  std::uint8_t approach_point{0U};
  double worst_joint_vel_ratio{0.0};
  std::uint8_t worst_joint_vel_joint{0U};
  double worst_joint_acc_ratio{0.0};
  std::uint8_t worst_joint_acc_joint{0U};
};

/// Channel A's result in the firmware's form.
[[nodiscard]] ChannelVerdict from_channel_a(const cha::CheckResult& r);
/// Channel B's result in the firmware's form (no distance value: NaN).
[[nodiscard]] ChannelVerdict from_channel_b(const chb::Verdict& b);

}  // namespace plc

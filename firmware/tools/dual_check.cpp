/**
 * @file dual_check.cpp
 * @brief Both channels' checks on one joint state, and the verdict bits as text.
 */
#include "firmware/tools/dual_check.hpp"

#include "firmware/adapt/channel_adapters.hpp"

namespace plc {

bool DualCheck::init(const CellConfig& cell) {
  const bool a_ok = a_.init(to_channel_a(cell));
  const bool b_ok = b_.configure(to_channel_b(cell));
  return a_ok && b_ok;
}

void DualCheck::evaluate(const JointStateSi& s, ChannelVerdict& a, ChannelVerdict& b) const {
  cha::JointState sa;
  chb::Motion sb;
  for (std::size_t k = 0U; k < kJointCount; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    sa.q_rad(i) = s.q_rad[k];
    sa.qd_rad_s(i) = s.qd_rad_s[k];
    sa.qdd_rad_s2(i) = s.qdd_rad_s2[k];
    sb.q_rad[k] = static_cast<chb::real>(s.q_rad[k]);
    sb.rate_rad_s[k] = static_cast<chb::real>(s.qd_rad_s[k]);
    sb.accel_rad_s2[k] = static_cast<chb::real>(s.qdd_rad_s2[k]);
  }
  a = from_channel_a(a_.evaluate(sa));
  b = from_channel_b(b_.judge(sb));
}

void format_bits(std::uint8_t bits, std::array<char, 6>& out) {
  const canp::VerdictBit order[] = {canp::kVerdictTcp, canp::kVerdictJointVel,
                                    canp::kVerdictJointAcc, canp::kVerdictRelDist,
                                    canp::kVerdictRelVel};
  for (std::size_t i = 0U; i < 5U; ++i) {
    out[i] = (bits & order[i]) != 0U ? '1' : '0';
  }
  out[5] = '\0';
}

}  // namespace plc

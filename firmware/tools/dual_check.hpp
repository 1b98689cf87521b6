/**
 * @file dual_check.hpp
 * @brief Both channels' checks side by side, off-line (plc-check, the
 * agreement tests): the cell in, each channel's own verdict out, in the
 * firmware's common form (firmware/adapt/channel_verdict.hpp).
 */
#pragma once

#include <array>
#include <cstdint>

#include "channel_a/checks.hpp"
#include "channel_b/monitor.hpp"
#include "firmware/adapt/channel_verdict.hpp"
#include "firmware/config/cell_config.hpp"

namespace plc {

/// A joint state in SI units (radians, rad/s, rad/s^2).
struct JointStateSi {
  std::array<double, kJointCount> q_rad{};
  std::array<double, kJointCount> qd_rad_s{};
  std::array<double, kJointCount> qdd_rad_s2{};
};

/// Channel A's and channel B's checks side by side, configured from one cell.
class DualCheck {
 public:
  /// @return false when either channel refuses the cell's parameters
  [[nodiscard]] bool init(const CellConfig& cell);
  /// Both channels on the same joint state (bypassing their input stages).
  void evaluate(const JointStateSi& state, ChannelVerdict& a, ChannelVerdict& b) const;

 private:
  cha::Checker a_{};
  chb::Monitor b_{};
};

/// Five characters "tcp,jvel,jacc,dist,vel", '1' = ok, and a NUL.
void format_bits(std::uint8_t bits, std::array<char, 6>& out);

}  // namespace plc

/**
 * @file brake.hpp
 * @brief What the joints do on safe torque off: each joint coasts for an
 * engage delay, then its brake decelerates it at a constant rate to standstill
 * and holds it there.
 *
 * Defaults for the shipped cell: delay 5 ms and deceleration qdot_max / 0.30 s
 * per joint, capped at 2 qddot_max: joints 1-3 brake at 667 deg/s^2 and
 * stand still 0.305 s after torque off from their 200 deg/s, joints 4-6 at
 * 900 deg/s^2 and 0.338 s from 300 deg/s: 12 ms inside stop_time_s = 0.35 s
 * for the PLC's detection (one cycle) and reaction.
 *
 * Why the cap: the PLC's input stage (docs/CHECKS.md) takes a drive velocity
 * that differs from the position difference by more than qddot_max T
 * + 2 µrad / T + 1 mrad/s for a sensor fault. Braking at a constant rate a
 * makes that difference a T / 2 (plus up to 1 µrad / T + 0.5 mrad/s of
 * quantisation), so any brake harder than 2 qddot_max plus the quantisation
 * allowance (921 deg/s^2 at 4 ms, 906 at 20 ms) is an input fault to the PLC,
 * which then trips even when torque was only withheld (enabling device
 * released). qdot_max / 0.30 s would be 1000 deg/s^2 for joints 4-6: too hard.
 * Stopping 300 deg/s within 0.35 s needs at least 857 deg/s^2, so the window
 * is narrow; exactly 2 qddot_max sits in it at every cycle time of the cell
 * range, its margin to the tolerance being the quantisation allowance itself. The motion is exact
 * (piecewise polynomial in time), not integrated, so the instant of standstill
 * is known to the microsecond. The joint range ends are hard stops.
 */
#pragma once

#include "firmware/config/cell_config.hpp"
#include "sim/vec3.hpp"

namespace sim {

/// Brake parameters of the six joints.
struct BrakeParams {
  double engage_delay_s{0.020};  ///< from torque off to the brake acting
  Joints decel_rad_s2{};         ///< constant deceleration of each joint's brake
};

/**
 * @brief Delay @p engage_delay_s and decel_k = min(qdot_max_k / @p ramp_s,
 * @p cap_qddot_max * qddot_max_k) (no cap when @p cap_qddot_max is 0).
 */
[[nodiscard]] BrakeParams default_brake_params(const plc::RobotConfig& robot,
                                               double engage_delay_s = 0.005, double ramp_s = 0.30,
                                               double cap_qddot_max = 2.0);

/// Longest time from torque off to standstill over the joints, each from qdot_max.
[[nodiscard]] double worst_case_stop_s(const BrakeParams& brake, const plc::RobotConfig& robot);

/// The six brakes.
class Brakes {
 public:
  /// Parameters, and the joint range ends (hard stops) of @p robot.
  void configure(const BrakeParams& params, const plc::RobotConfig& robot);

  /// Torque went off at @p t_off_s with the joints moving at @p qd_rad_s.
  void torque_off(double t_off_s, const Joints& qd_rad_s);

  /// Torque is back: the brakes open, the joints are the controller's again.
  void release() { braking_ = false; }

  /// True between torque_off() and release().
  [[nodiscard]] bool braking() const { return braking_; }

  /// Move the joints from @p t0_s to @p t1_s under the brakes (t0_s >= the torque-off time).
  void advance(Joints& q_rad, Joints& qd_rad_s, double t0_s, double t1_s);

  /// True once every joint is at rest since the last torque_off().
  [[nodiscard]] bool at_standstill() const;

  /// When the last joint came to rest (meaningful once at_standstill()).
  [[nodiscard]] double standstill_s() const;

  /// When torque went off.
  [[nodiscard]] double torque_off_s() const { return t_off_s_; }

  [[nodiscard]] const BrakeParams& params() const { return params_; }

 private:
  BrakeParams params_{};
  Joints q_min_rad_{};
  Joints q_max_rad_{};
  bool braking_{false};
  double t_off_s_{0.0};
  Joints rest_at_s_{};  ///< when each joint came to rest
  std::array<bool, kJoints> at_rest_{};
};

}  // namespace sim

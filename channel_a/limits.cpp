/**
 * @file limits.cpp
 * @brief Channel A: eq. (1) and (2) from the Jacobian columns at q_ref.
 */
#include "channel_a/limits.hpp"

#include <algorithm>
#include <cmath>

#include "channel_a/kinematics.hpp"

namespace cha {

LimitsCheck derive_limits(const Params& params, DerivedLimits& out) {
  JointVector q_ref;
  for (std::size_t k = 0U; k < kJoints; ++k) {
    q_ref(static_cast<Eigen::Index>(k)) = params.q_ref_rad[k];
  }
  Frames frames;
  forward_kinematics(params, q_ref, frames);
  const PositionJacobian jac = point_jacobian(frames, kPoints - 1U);

  DerivedLimits result;
  LimitsCheck check;
  const auto refuse = [&check](LimitsFault fault, std::size_t joint, double value) {
    if (check.ok()) {
      check = LimitsCheck{fault, static_cast<std::uint8_t>(joint), value};
    }
  };
  const bool stop_ok = params.stop_time_s > 0.0;  // false for NaN too
  const bool speed_ok = params.tcp_speed_max_m_s > 0.0;
  if (!stop_ok) {
    refuse(LimitsFault::kStopTime, 0U, params.stop_time_s);
  }
  if (!speed_ok) {
    refuse(LimitsFault::kTcpSpeed, 0U, params.tcp_speed_max_m_s);
  }
  for (std::size_t k = 0U; k < kJoints; ++k) {
    const double column_norm = jac.col(static_cast<Eigen::Index>(k)).norm();
    const double qdot_ub =
        column_norm < kZeroColumnNorm_m
            ? params.qdot_max_rad_s[k]
            : std::min(params.qdot_max_rad_s[k], params.tcp_speed_max_m_s / column_norm);
    const double qddot_ub = std::min(params.qddot_max_rad_s2[k], qdot_ub / params.stop_time_s);
    const bool velocity_ok = std::isfinite(qdot_ub) && qdot_ub > 0.0;
    const bool acceleration_ok = std::isfinite(qddot_ub) && qddot_ub > 0.0;
    if (!velocity_ok) {
      refuse(LimitsFault::kJointVelocity, k + 1U, qdot_ub);
    }
    if (!acceleration_ok) {
      refuse(LimitsFault::kJointAcceleration, k + 1U, qddot_ub);
    }
    result.qdot_ub_rad_s[k] = qdot_ub;
    result.qddot_ub_rad_s2[k] = qddot_ub;
  }
  result.min_distance_m = resolved_min_distance_m(params);
  result.max_rel_velocity_m_s = resolved_max_rel_velocity_m_s(params);
  result.tcp_ref_m = frames.point[kPoints - 1U];
  for (Eigen::Index i = 0; i < 3; ++i) {
    if (!std::isfinite(result.tcp_ref_m(i))) {
      refuse(LimitsFault::kTcpReference, 0U, result.tcp_ref_m(i));
    }
  }
  out = result;
  return check;
}

}  // namespace cha

/**
 * @file limits.hpp
 * @brief Channel A: the derived limits of eq. (1) and (2) and the monitoring thresholds.
 */
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "channel_a/params.hpp"

namespace cha {

/// A Jacobian column shorter than this [m/rad] counts as zero in eq. (1).
inline constexpr double kZeroColumnNorm_m = 1e-12;

/// The bounds the checks of channel A compare against.
struct DerivedLimits {
  std::array<double, kJoints> qdot_ub_rad_s{};    ///< eq. (1)
  std::array<double, kJoints> qddot_ub_rad_s2{};  ///< eq. (2)
  double min_distance_m{0.0};
  double max_rel_velocity_m_s{0.0};
  Eigen::Vector3d tcp_ref_m{Eigen::Vector3d::Zero()};  ///< TCP at q_ref
};

/// What derive_limits() refused (the channel must then not run).
enum class LimitsFault : std::uint8_t {
  kNone,
  kStopTime,           ///< stop_time_s not positive
  kTcpSpeed,           ///< tcp_speed_max_m_s not positive
  kJointVelocity,      ///< a joint's eq. (1) bound not finite and positive
  kJointAcceleration,  ///< a joint's eq. (2) bound not finite and positive
  kTcpReference,       ///< the TCP at q_ref not finite
};

/// derive_limits()'s verdict: the first problem found, or none.
struct LimitsCheck {
  LimitsFault fault{LimitsFault::kNone};
  std::uint8_t fault_joint{0U};  ///< 1..6 for a joint's bound, 0 otherwise
  double fault_value{0.0};       ///< the refused parameter or bound
  [[nodiscard]] bool ok() const { return fault == LimitsFault::kNone; }
};

/**
 * @brief Derive the limits from the parameters with channel A's kinematics.
 *
 * qdot_ub[k] = min(qdot_max[k], tcp_speed_max / |J_p(q_ref)[:,k]|), a zero column
 * giving qdot_max[k]; qddot_ub[k] = min(qddot_max[k], qdot_ub[k] / stop_time);
 * min_distance and max_rel_velocity as given or by their CONFIG.md defaults.
 * @p out is filled either way.
 * @return not ok() when a result is not finite and positive (the channel must
 * not run): the first such problem, in the order of LimitsFault, joints from 1
 */
[[nodiscard]] LimitsCheck derive_limits(const Params& params, DerivedLimits& out);

}  // namespace cha

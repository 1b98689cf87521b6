/**
 * @file checks.cpp
 * @brief Channel A: eq. (3) and eq. (4) per docs/CHECKS.md.
 */
#include "channel_a/checks.hpp"

#include <cmath>
#include <limits>

#include "channel_a/segment_distance.hpp"

namespace cha {
namespace {

/// A point this close to the operator's axis has no approach direction [m].
constexpr double kOnAxis_m = 1e-12;

/// Worst ratio |x_k| / bound_k; a NaN ratio is the worst of all.
void worst_ratio(const JointVector& x, const std::array<double, kJoints>& bound, double& ratio,
                 std::uint8_t& joint, bool& ok) {
  ratio = -1.0;
  ok = true;
  for (std::size_t k = 0U; k < kJoints; ++k) {
    const double v = std::fabs(x(static_cast<Eigen::Index>(k)));
    ok = ok && v <= bound[k];  // false for NaN
    const double r = v / bound[k];
    if (std::isnan(r) || r > ratio) {
      ratio = r;
      joint = static_cast<std::uint8_t>(k + 1U);
      if (std::isnan(r)) {
        return;
      }
    }
  }
}

}  // namespace

bool Checker::init(const Params& params) {
  params_ = params;
  ready_ = derive_limits(params_, limits_).ok();
  return ready_;
}

CheckResult Checker::evaluate(const JointState& state) const {
  CheckResult r;
  if (!ready_) {
    return r;  // every check false
  }
  Frames f;
  forward_kinematics(params_, state.q_rad, f);

  // Basic safety functions, eq. (3).
  const Eigen::Vector3d v_tcp = point_jacobian(f, kPoints - 1U) * state.qd_rad_s;
  r.tcp_speed_m_s = v_tcp.norm();
  r.tcp_speed_ok = r.tcp_speed_m_s <= params_.tcp_speed_max_m_s;
  worst_ratio(state.qd_rad_s, limits_.qdot_ub_rad_s, r.worst_joint_vel_ratio,
              r.worst_joint_vel_joint, r.joint_vel_ok);
  worst_ratio(state.qdd_rad_s2, limits_.qddot_ub_rad_s2, r.worst_joint_acc_ratio,
              r.worst_joint_acc_joint, r.joint_acc_ok);

  // The operator: a vertical capsule through the handle point.
  const Eigen::Vector3d offset{params_.handle_offset_m[0], params_.handle_offset_m[1],
                               params_.handle_offset_m[2]};
  const Eigen::Vector3d handle =
      params_.handle_frame == HandleFrame::kFlange
          ? Eigen::Vector3d{f.point[kJoints] + f.flange_rotation * offset}
          : Eigen::Vector3d{f.point[kJoints] + offset};
  const Eigen::Vector3d axis_lo{handle.x(), handle.y(), 0.0};
  const Eigen::Vector3d axis_hi{handle.x(), handle.y(), params_.operator_height_m};

  // Dynamic monitoring, eq. (4): distance of each monitored capsule.
  r.min_distance_m = std::numeric_limits<double>::infinity();
  r.rel_dist_ok = true;
  std::uint32_t end_points = 0U;  // bit i: P_i is an end of a monitored capsule
  for (std::size_t k = 0U; k < kCapsules; ++k) {
    if (!params_.monitored[k]) {
      continue;
    }
    end_points |= (1U << k) | (1U << (k + 1U));
    const double d =
        closest_segment_segment(f.point[k], f.point[k + 1U], axis_lo, axis_hi).distance_m -
        params_.capsule_radius_m[k] - params_.operator_radius_m;
    // Any non-finite distance fails, +inf too (docs/CHECKS.md); the worst
    // reported is the least distance, or NaN.
    r.rel_dist_ok = r.rel_dist_ok && std::isfinite(d) && d >= limits_.min_distance_m;
    if (std::isnan(d) || d < r.min_distance_m) {
      r.min_distance_m = d;
      r.min_distance_capsule = static_cast<std::uint8_t>(k + 1U);
    }
  }

  // Approach velocity of each end-point towards the operator's axis.
  r.max_approach_m_s = -std::numeric_limits<double>::infinity();
  r.rel_vel_ok = true;
  for (std::size_t i = 0U; i < kPoints; ++i) {
    if ((end_points & (1U << i)) == 0U) {
      continue;
    }
    const Eigen::Vector3d towards =
        closest_point_on_segment(f.point[i], axis_lo, axis_hi) - f.point[i];
    const double gap = towards.norm();
    if (gap < kOnAxis_m) {
      continue;  // no direction; the distance check has failed already
    }
    const Eigen::Vector3d v = point_jacobian(f, i) * state.qd_rad_s;
    const double approach = v.dot(towards) / gap;
    // -inf too fails: an infinite rate moving the point away is no measurement.
    r.rel_vel_ok =
        r.rel_vel_ok && std::isfinite(approach) && approach <= limits_.max_rel_velocity_m_s;
    if (std::isnan(approach) || approach > r.max_approach_m_s) {
      r.max_approach_m_s = approach;
      r.max_approach_point = static_cast<std::uint8_t>(i);
    }
  }
  return r;
}

}  // namespace cha

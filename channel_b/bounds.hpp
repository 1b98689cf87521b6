/**
 * @file bounds.hpp
 * @brief Channel B: the derived limits of eq. (1) and (2) and the monitoring thresholds.
 */
#pragma once

#include <array>
#include <cstdint>

#include "channel_b/params.hpp"
#include "channel_b/vec.hpp"

namespace chb {

/// TCP speed per unit joint rate [m/rad] below which eq. (1) uses qdot_max.
inline constexpr real kNoLeverArm_m = 1e-12L;

/// The bounds channel B checks against.
struct Bounds {
  std::array<real, kAxes> rate_ub_rad_s{};    ///< eq. (1)
  std::array<real, kAxes> accel_ub_rad_s2{};  ///< eq. (2)
  real min_distance_m{0.0L};
  real max_approach_m_s{0.0L};
  Vec3 tcp_at_ref_m{};
};

/// Why derive_bounds() refused the configuration (the channel must then not run).
enum class BoundsIssue : std::uint8_t {
  kNone,
  kStopTime,  ///< task stop time not finite and positive
  kTcpSpeed,  ///< task TCP speed limit not finite and positive
  kRate,      ///< an axis's eq. (1) bound not finite and positive
  kAccel,     ///< an axis's eq. (2) bound not finite and positive
  kTcpAtRef,  ///< the TCP at the reference pose not finite
};

/// What derive_bounds() found: the first issue, or none.
struct BoundsOutcome {
  BoundsIssue issue{BoundsIssue::kNone};
  std::uint8_t issue_axis{0U};  ///< 1..6 for an axis's bound, 0 otherwise
  real issue_value{0.0L};       ///< the refused setting or bound
  [[nodiscard]] bool accepted() const { return issue == BoundsIssue::kNone; }
};

/**
 * @brief Derive the bounds: the TCP speed produced by a unit rate of each joint
 * alone at q_ref (by velocity propagation) replaces the Jacobian column norm.
 * @p out is filled either way.
 * @return not accepted() when a bound is not finite and positive (the channel
 * must not run): the first issue, in the order of BoundsIssue, axes from 1
 */
[[nodiscard]] BoundsOutcome derive_bounds(const Config& config, Bounds& out);

}  // namespace chb

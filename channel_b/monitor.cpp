/**
 * @file monitor.cpp
 * @brief Channel B: checks by velocity propagation and libccd (MPR).
 */
#include "channel_b/monitor.hpp"

#include <cmath>
#include <limits>

#include "channel_b/proximity.hpp"

namespace chb {
namespace {

constexpr real kOnAxis_m = 1e-12L;

/// Largest |x_k| / bound_k; false in ok when any |x_k| exceeds its bound or is NaN.
void share_of_bound(const Joints& x, const std::array<real, kAxes>& bound, real& share,
                    std::uint8_t& axis, bool& ok) {
  ok = true;
  share = -1.0L;
  bool nan_seen = false;
  for (std::size_t k = 0U; k < kAxes; ++k) {
    const real magnitude = x[k] < 0.0L ? -x[k] : x[k];
    if (!(magnitude <= bound[k])) {
      ok = false;
    }
    const real s = magnitude / bound[k];
    if (!nan_seen && (std::isnan(s) || s > share)) {
      share = s;
      axis = static_cast<std::uint8_t>(k + 1U);
      nan_seen = std::isnan(s);
    }
  }
}

/**
 * @brief Dynamic monitoring, eq. (4): no watched link within min_distance.
 * @return the end points of the watched links (bit i: end point i)
 */
std::uint32_t check_clearance(const Config& config, const Bounds& bounds, const Chain& chain,
                              const Capsule& person, Verdict& v) {
  v.clearance_ok = true;
  std::uint32_t watched_points = 0U;
  for (std::size_t k = 0U; k < kLinks; ++k) {
    if ((config.human.watched_links & (1U << k)) == 0U) {
      continue;
    }
    watched_points |= (1U << k) | (1U << (k + 1U));
    const Capsule link{chain.end_point[k], chain.end_point[k + 1U], config.link_radius_m[k]};
    if (capsules_within(link, person, bounds.min_distance_m) != Proximity::kClear) {
      if (v.clearance_ok) {
        v.first_close_link = static_cast<std::uint8_t>(k + 1U);
      }
      v.clearance_ok = false;
    }
  }
  return watched_points;
}

/// Approach velocity of each watched end point towards the nearest point of
/// the operator's axis, found by clamping the height. Every joint's rate is
/// an input of the check: a non-finite one fails it, also where it moves no
/// watched point (the propagation never reaches it there).
void check_approach(const Chain& chain, const std::array<Vec3, kEndPoints>& velocity,
                    const Joints& rate_rad_s, const Vec3& handle, real height_m,
                    real max_approach_m_s, std::uint32_t watched_points, Verdict& v) {
  v.max_approach_m_s = -std::numeric_limits<real>::infinity();
  v.approach_ok = true;
  bool nan_seen = false;
  for (std::size_t i = 0U; i < kEndPoints; ++i) {
    if ((watched_points & (1U << i)) == 0U) {
      continue;
    }
    const Vec3 p = chain.end_point[i];
    const real z = p.z < 0.0L ? 0.0L : (p.z > height_m ? height_m : p.z);
    const Vec3 towards = Vec3{handle.x, handle.y, z} - p;
    const real gap = norm(towards);
    if (gap < kOnAxis_m) {
      continue;
    }
    const real approach = dot(velocity[i], towards) / gap;
    if (!(approach <= max_approach_m_s)) {
      v.approach_ok = false;
    }
    if (!nan_seen && (std::isnan(approach) || approach > v.max_approach_m_s)) {
      v.max_approach_m_s = approach;
      v.max_approach_point = static_cast<std::uint8_t>(i);
      nan_seen = std::isnan(approach);
    }
  }
  for (std::size_t k = 0U; k < kAxes; ++k) {
    if (!std::isfinite(rate_rad_s[k])) {
      v.approach_ok = false;
      v.max_approach_m_s = std::numeric_limits<real>::quiet_NaN();
    }
  }
}

}  // namespace

bool Monitor::configure(const Config& config) {
  config_ = config;
  configured_ = derive_bounds(config_, bounds_).accepted();
  return configured_;
}

Verdict Monitor::judge(const Motion& m) const {
  Verdict v;
  if (!configured_) {
    return v;
  }
  Chain chain;
  solve_chain(config_, m.q_rad, chain);
  std::array<Vec3, kEndPoints> velocity{};
  propagate_velocities(chain, m.rate_rad_s, velocity);

  // Basic safety functions, eq. (3).
  v.tcp_speed_m_s = norm(velocity[kEndPoints - 1U]);
  v.tcp_ok = v.tcp_speed_m_s <= config_.task.tcp_speed_max_m_s;
  share_of_bound(m.rate_rad_s, bounds_.rate_ub_rad_s, v.worst_rate_share, v.worst_rate_axis,
                 v.rate_ok);
  share_of_bound(m.accel_rad_s2, bounds_.accel_ub_rad_s2, v.worst_accel_share, v.worst_accel_axis,
                 v.accel_ok);

  // The operator's axis: vertical through the handle point.
  const Human& h = config_.human;
  const Vec3 flange = chain.end_point[kAxes];
  const Vec3 handle = h.offset_in_world ? flange + h.handle_offset_m
                                        : flange + rotate(chain.attitude[kAxes], h.handle_offset_m);
  const Capsule person{Vec3{handle.x, handle.y, 0.0L}, Vec3{handle.x, handle.y, h.height_m},
                       h.radius_m};

  const std::uint32_t watched_points = check_clearance(config_, bounds_, chain, person, v);
  check_approach(chain, velocity, m.rate_rad_s, handle, h.height_m, bounds_.max_approach_m_s,
                 watched_points, v);
  return v;
}

}  // namespace chb

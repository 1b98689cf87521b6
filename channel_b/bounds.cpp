/**
 * @file bounds.cpp
 * @brief Channel B: eq. (1) and (2) by unit-rate velocity propagation.
 */
#include "channel_b/bounds.hpp"

#include <cmath>
#include <initializer_list>

#include "channel_b/chain.hpp"

namespace chb {
namespace {

[[nodiscard]] bool positive_finite(real v) {
  return std::isfinite(v) && v > 0.0L;
}

}  // namespace

BoundsOutcome derive_bounds(const Config& config, Bounds& out) {
  Joints q_ref{};
  for (std::size_t i = 0U; i < kAxes; ++i) {
    q_ref[i] = config.axis[i].ref_rad;
  }
  Chain chain;
  solve_chain(config, q_ref, chain);

  Bounds b;
  const Task& task = config.task;
  BoundsOutcome outcome;
  const auto note = [&outcome](BoundsIssue issue, std::size_t axis, real value) {
    if (outcome.accepted()) {
      outcome = BoundsOutcome{issue, static_cast<std::uint8_t>(axis), value};
    }
  };
  if (!positive_finite(task.stop_time_s)) {
    note(BoundsIssue::kStopTime, 0U, task.stop_time_s);
  }
  if (!positive_finite(task.tcp_speed_max_m_s)) {
    note(BoundsIssue::kTcpSpeed, 0U, task.tcp_speed_max_m_s);
  }
  for (std::size_t k = 0U; k < kAxes; ++k) {
    Joints unit_rate{};
    unit_rate[k] = 1.0L;
    std::array<Vec3, kEndPoints> v{};
    propagate_velocities(chain, unit_rate, v);
    const real lever_m = norm(v[kEndPoints - 1U]);
    real rate = config.axis[k].rate_max_rad_s;
    if (lever_m >= kNoLeverArm_m && task.tcp_speed_max_m_s / lever_m < rate) {
      rate = task.tcp_speed_max_m_s / lever_m;
    }
    real accel = rate / task.stop_time_s;
    if (config.axis[k].accel_max_rad_s2 < accel) {
      accel = config.axis[k].accel_max_rad_s2;
    }
    if (!positive_finite(rate)) {
      note(BoundsIssue::kRate, k + 1U, rate);
    }
    if (!positive_finite(accel)) {
      note(BoundsIssue::kAccel, k + 1U, accel);
    }
    b.rate_ub_rad_s[k] = rate;
    b.accel_ub_rad_s2[k] = accel;
  }
  b.min_distance_m = task.min_distance_or_default_m();
  b.max_approach_m_s = task.max_approach_or_default_m_s();
  b.tcp_at_ref_m = chain.end_point[kEndPoints - 1U];
  for (const real c : {b.tcp_at_ref_m.x, b.tcp_at_ref_m.y, b.tcp_at_ref_m.z}) {
    if (!std::isfinite(c)) {
      note(BoundsIssue::kTcpAtRef, 0U, c);
    }
  }
  out = b;
  return outcome;
}

}  // namespace chb

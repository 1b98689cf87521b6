/**
 * @file phases.cpp
 * @brief The scenario's phases in turn, and the command each gives the plant
 * for the next period: hold, strokes by admittance, joint profiles, a
 * time-scaled move, the playback of a program.
 */
#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/simulation.hpp"

namespace sim::detail {
namespace {

constexpr double kWaitForTorque_s = 1.0;  ///< a motion phase waits this long for torque
constexpr double kHoldDecelShare = 0.5;   ///< hold: brake the arm at this share of eq. (2)

double move_toward(double from, double to, double step) {
  if (to > from) {
    return std::min(to, from + step);
  }
  return std::max(to, from - step);
}

/// Minimum-jerk blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its derivative.
void min_jerk(double tau, double& s, double& ds) {
  const double t = std::clamp(tau, 0.0, 1.0);
  s = t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
  ds = 30.0 * t * t * (1.0 - t) * (1.0 - t);
}

}  // namespace

Joints Simulation::move_time_scaled(const Joints& from, const Joints& to, double fraction,
                                    double& duration_s) const {
  // Minimum jerk: peak velocity 1.875 d / T, peak acceleration 5.774 d / T^2.
  double t = period_s_;
  for (std::size_t k = 0U; k < kJoints; ++k) {
    const double d = std::fabs(to[k] - from[k]);
    t = std::max(t, 1.875 * d / (fraction * limits_.qdot_ub_rad_s[k]));
    t = std::max(t, std::sqrt(5.774 * d / (fraction * limits_.qddot_ub_rad_s2[k])));
  }
  // And the TCP no faster than fraction * tcp_speed_max along the way.
  double peak = 0.0;
  for (int i = 1; i < 50; ++i) {
    double s = 0.0;
    double ds = 0.0;
    min_jerk(static_cast<double>(i) / 50.0, s, ds);
    Joints q{};
    Joints qd{};
    for (std::size_t k = 0U; k < kJoints; ++k) {
      q[k] = from[k] + s * (to[k] - from[k]);
      qd[k] = ds * (to[k] - from[k]) / t;
    }
    peak = std::max(peak, kin_.tcp_speed_m_s(q, qd));
  }
  const double allowed = fraction * limits_.tcp_speed_max_m_s;
  if (peak > allowed) {
    t *= peak / allowed;
  }
  duration_s = std::ceil(t / period_s_) * period_s_;
  return to;
}

void Simulation::begin_phase(std::size_t index, double t_s) {
  run_ = PhaseRun{};
  run_.index = index;
  run_.start_s = t_s;
  if (in_tail()) {
    tail_start_s_ = t_s;
  }
}

void Simulation::advance_phases(double t_s, bool went_off) {
  for (std::size_t guard = 0U; guard <= sc_.phases.size() && !in_tail(); ++guard) {
    const Phase& p = phase();
    const double in_phase = t_s - run_.start_s;
    bool over = false;
    switch (p.kind) {
      case PhaseKind::kHold:
      case PhaseKind::kReset:
        over = in_phase >= p.duration_s - 1e-9;
        break;
      default:
        over = run_.done || (p.duration_s > 0.0 && in_phase >= p.duration_s - 1e-9) ||
               (run_.started && went_off) || (!run_.started && in_phase >= kWaitForTorque_s);
        break;
    }
    if (!over) {
      return;
    }
    begin_phase(run_.index + 1U, t_s);
  }
}

void Simulation::hold_command() {
  for (std::size_t k = 0U; k < kJoints; ++k) {
    qd_cmd_[k] = move_toward(qd_[k], 0.0, kHoldDecelShare * limits_.qddot_ub_rad_s2[k] * period_s_);
  }
}

void Simulation::command(double t_s) {
  direct_ = false;
  if (in_tail()) {
    hold_command();
    return;
  }
  const Phase& p = phase();
  switch (p.kind) {
    case PhaseKind::kHold:
    case PhaseKind::kReset:
      hold_command();
      return;
    case PhaseKind::kStrokes: {
      if (!run_.started) {
        run_.started = true;
        run_.motion_start_s = t_s;
        const Vec3 tcp = kin_.pose(q_).points_m[kPoints - 1U];
        std::vector<Vec3> wp = p.waypoints_m;
        if (p.relative) {
          for (Vec3& w : wp) {
            w = tcp + w;
          }
        }
        run_.path.set(tcp, wp, p.speed_m_s, p.path_accel_m_s2, p.dwell_s);
        adm_.start(kin_, q_, qd_);
      }
      const double tau = t_s - run_.motion_start_s;
      const PathRef ref = run_.path.at(tau);
      const Vec3 tcp = kin_.pose(q_).points_m[kPoints - 1U];
      const Vec3 tcp_v = kin_.tcp_velocity_m_s(q_, qd_);
      const Vec3 f = operator_force_n(sc_.op, ref, tcp, tcp_v);
      qd_cmd_ = adm_.step(kin_, q_, qd_, f, period_s_);
      if (tau >= run_.path.duration_s() + p.settle_s) {
        run_.done = true;
      }
      return;
    }
    case PhaseKind::kJointProfile: {
      if (!run_.started) {
        run_.started = true;
        run_.motion_start_s = t_s;
        run_.prof_v = qd_;
        run_.prof_a = Joints{};
      }
      for (std::size_t k = 0U; k < kJoints; ++k) {
        if (!(p.accel_rad_s2[k] > 0.0)) {
          continue;  // this joint keeps its velocity
        }
        double& v = run_.prof_v[k];
        double& a = run_.prof_a[k];
        const double err = p.speed_rad_s[k] - v;
        if (!(p.jerk_rad_s3[k] > 0.0)) {
          v = move_toward(v, p.speed_rad_s[k], p.accel_rad_s2[k] * period_s_);
          continue;
        }
        // Jerk-limited: the acceleration follows its own braking curve to land on the speed.
        const double j = p.jerk_rad_s3[k];
        const double want =
            std::copysign(std::min(p.accel_rad_s2[k], std::sqrt(2.0 * j * std::fabs(err))), err);
        a = move_toward(a, want, j * period_s_);
        const double next = v + a * period_s_;
        v = (err > 0.0) ? std::min(next, p.speed_rad_s[k]) : std::max(next, p.speed_rad_s[k]);
      }
      qd_cmd_ = run_.prof_v;
      return;
    }
    case PhaseKind::kMoveTo:
    case PhaseKind::kPlayback: {
      const bool playback = p.kind == PhaseKind::kPlayback;
      if (!run_.started) {
        run_.started = true;
        run_.motion_start_s = t_s;
        run_.move_from = q_;
        if (playback) {
          playing_ = p.program == "taught" ? &out_.taught : &file_program_;
          if (playing_->samples.empty()) {
            run_.done = true;
            hold_command();
            return;
          }
          run_.player = ProgramPlayer{playing_};
          run_.move_to = move_time_scaled(q_, playing_->samples.front().q_rad, 0.3, run_.move_s);
        } else {
          run_.move_to = move_time_scaled(q_, p.target_rad, p.speed_fraction, run_.move_s);
        }
      }
      if (!run_.approached) {
        const double tau = (t_s + period_s_ - run_.motion_start_s) / run_.move_s;
        double s = 0.0;
        double ds = 0.0;
        min_jerk(tau, s, ds);
        direct_ = true;
        for (std::size_t k = 0U; k < kJoints; ++k) {
          const double d = run_.move_to[k] - run_.move_from[k];
          q_direct_[k] = tau >= 1.0 ? run_.move_to[k] : run_.move_from[k] + s * d;
          qd_cmd_[k] = tau >= 1.0 ? 0.0 : ds * d / run_.move_s;
        }
        if (tau >= 1.0 - 1e-12) {
          run_.approached = true;
          run_.done = !playback;
        }
        return;
      }
      ProgramSample sample;
      if (!run_.player.next(sample)) {
        run_.done = true;
        hold_command();
        return;
      }
      direct_ = true;
      q_direct_ = sample.q_rad;
      qd_cmd_ = sample.qd_rad_s;
      return;
    }
  }
}

}  // namespace sim::detail

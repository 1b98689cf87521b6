#include "tests/bench/bench_pool.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "channel_a/checks.hpp"
#include "firmware/adapt/channel_adapters.hpp"

namespace bench {
namespace {

/// Distance bands [m] around channel A's min_distance (0.455 m in the shipped cell).
constexpr double kFarBeyond_m = 0.30;
constexpr double kNearBand_m = 0.02;
constexpr double kTouching_m = 0.005;
/// Attempts allowed before the remaining slots are filled with whatever comes.
constexpr std::size_t kMaxAttempts = 4000000U;

struct Quantised {
  std::array<std::int32_t, plc::kJointCount> pos_urad{};
  std::array<std::int32_t, plc::kJointCount> step_urad{};
  std::array<std::int16_t, plc::kJointCount> vel_mrad_s{};
};

Quantised quantise(const std::array<double, plc::kJointCount>& q,
                   const std::array<double, plc::kJointCount>& qd, double period_s) {
  Quantised out;
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    out.pos_urad[k] = static_cast<std::int32_t>(std::lround(q[k] * 1e6));
    out.step_urad[k] = static_cast<std::int32_t>(std::lround(qd[k] * period_s * 1e6));
    out.vel_mrad_s[k] = static_cast<std::int16_t>(std::lround(qd[k] * 1e3));
  }
  return out;
}

cha::JointState state_of(const Quantised& z, double period_s) {
  cha::JointState s;
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    s.q_rad(i) = static_cast<double>(z.pos_urad[k]) * 1e-6;
    s.qd_rad_s(i) = static_cast<double>(z.step_urad[k]) * 1e-6 / period_s;
  }
  return s;
}

PoolState to_pool_state(const Quantised& z, double period_s, std::size_t index, Regime regime) {
  PoolState p;
  const auto c0 = static_cast<std::uint8_t>(3U * index);
  for (std::size_t n = 0U; n < 3U; ++n) {
    plc::EncoderCycle& e = n < 2U ? p.prime[n] : p.cycle;
    const auto back = static_cast<std::int32_t>(2U - n);
    for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
      e.position_urad[k] = z.pos_urad[k] - back * z.step_urad[k];
      e.velocity_mrad_s[k] = z.vel_mrad_s[k];
    }
    e.counter = static_cast<std::uint8_t>(c0 + n);
    e.complete = true;
  }
  const cha::JointState s = state_of(z, period_s);
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    p.q_rad[k] = s.q_rad(static_cast<Eigen::Index>(k));
    p.qd_rad_s[k] = s.qd_rad_s(static_cast<Eigen::Index>(k));
  }
  p.regime = regime;
  return p;
}

}  // namespace

const char* regime_name(Regime r) {
  switch (r) {
    case Regime::kFar:
      return "far";
    case Regime::kNearDistance:
      return "near_min_distance";
    case Regime::kTouching:
      return "touching";
    case Regime::kNearApproach:
      return "near_max_approach";
  }
  return "?";
}

Pool make_pool(const plc::CellConfig& cell, std::uint32_t seed) {
  cha::Checker checker;
  Pool pool;
  if (!checker.init(plc::to_channel_a(cell))) {
    return pool;
  }
  const double period_s = static_cast<double>(cell.cycle.period_us) * 1e-6;
  const double dmin = checker.limits().min_distance_m;
  const double vmax = checker.limits().max_rel_velocity_m_s;
  const std::size_t quota = kPoolSize / kRegimes;
  std::mt19937 rng{seed};
  std::uniform_real_distribution<double> unit{-1.0, 1.0};
  std::uniform_real_distribution<double> near_one{0.9, 1.1};
  pool.states.reserve(kPoolSize);

  std::array<double, plc::kJointCount> q{};
  std::array<double, plc::kJointCount> qd{};
  while (pool.states.size() < kPoolSize) {
    ++pool.attempts;
    const bool fill_any = pool.attempts > kMaxAttempts;
    for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
      // Keep three cycles of travel off the joint limits, so that the two
      // priming cycles are inside the range too.
      const double margin = 3.0 * cell.robot.qdot_max_rad_s[k] * period_s;
      const double lo = cell.robot.q_min_rad[k] + margin;
      const double hi = cell.robot.q_max_rad[k] - margin;
      q[k] = lo + (hi - lo) * 0.5 * (unit(rng) + 1.0);
      qd[k] = 0.3 * cell.robot.qdot_max_rad_s[k] * unit(rng);
    }
    Quantised z = quantise(q, qd, period_s);
    cha::CheckResult r = checker.evaluate(state_of(z, period_s));
    const double d = r.min_distance_m;
    Regime regime = Regime::kFar;
    bool take = false;
    if (d <= kTouching_m) {
      regime = Regime::kTouching;
      take = pool.count[2] < quota;
    } else if (std::abs(d - dmin) < kNearBand_m) {
      regime = Regime::kNearDistance;
      take = pool.count[1] < quota;
    } else if (d > dmin + kFarBeyond_m && pool.count[0] < quota) {
      regime = Regime::kFar;
      take = true;
    } else if (d > dmin + kNearBand_m && pool.count[3] < quota && r.max_approach_m_s > 0.05) {
      // Scale the joint rates so that the fastest approach lands within 10 %
      // of the limit; the rates stay below 0.9 qdot_max so that the approach
      // check, not the joint velocity check or the input stage, decides.
      const double s = vmax / r.max_approach_m_s * near_one(rng);
      bool rates_ok = true;
      for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
        qd[k] *= s;
        rates_ok = rates_ok && std::abs(qd[k]) <= 0.9 * cell.robot.qdot_max_rad_s[k];
      }
      if (rates_ok) {
        z = quantise(q, qd, period_s);
        r = checker.evaluate(state_of(z, period_s));
        regime = Regime::kNearApproach;
        take = std::abs(r.max_approach_m_s - vmax) <= 0.1 * vmax;
      }
    }
    if (!take && fill_any) {
      take = true;  // quotas that random poses cannot fill: counted as they are
    }
    if (take) {
      ++pool.count[static_cast<std::size_t>(regime)];
      pool.states.push_back(to_pool_state(z, period_s, pool.states.size(), regime));
    }
  }
  return pool;
}

}  // namespace bench

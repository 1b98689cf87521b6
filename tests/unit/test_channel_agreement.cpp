/**
 * @file test_channel_agreement.cpp
 * @brief Channel A against channel B on 100,000 random joint states over the
 * whole joint range, and on states placed close to each threshold. A verdict
 * disagreement is allowed only inside a documented band around a threshold
 * (docs/CHECKS.md, "Agreement of the channels"); the counts are printed.
 */
#include <cstdio>
#include <random>

#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/tools/dual_check.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/random_poses.hpp"

namespace {

// The bands: both channels compute the same quantities in different
// arithmetic (double vs long double) and formulation; the distance check of
// channel B is a GJK intersection test whose boundary is resolved to about
// 1e-9 m in double.
constexpr double kSpeedBand_m_s = 1e-9;
constexpr double kRatioBand = 1e-9;
constexpr double kDistanceBand_m = 1e-6;

struct Tally {
  int states = 0;
  int disagreements_inside_band = 0;
  int disagreements_outside_band = 0;
  std::array<int, 5> per_check{};
  double widest_m = 0.0;  ///< largest |A's distance - threshold| of a distance disagreement
};

const plc::DualCheck& dual() {
  static plc::DualCheck d;
  static bool ready = false;
  if (!ready) {
    ready = d.init(testcells::shipped());
  }
  return d;
}

double threshold_distance() {
  return plc::channel_a_limits(testcells::shipped()).value().min_distance_m;
}

/// Compare the channels on one state; count and judge any disagreement.
void compare(const plc::JointStateSi& s, Tally& t) {
  plc::ChannelVerdict a;
  plc::ChannelVerdict b;
  dual().evaluate(s, a, b);
  ++t.states;
  const std::uint8_t differ = static_cast<std::uint8_t>(a.bits ^ b.bits);
  if (differ == 0U) {
    return;
  }
  const double margins[5] = {std::fabs(a.tcp_speed_m_s - 1.30) / kSpeedBand_m_s,
                             std::fabs(a.worst_joint_vel_ratio - 1.0) / kRatioBand,
                             std::fabs(a.worst_joint_acc_ratio - 1.0) / kRatioBand,
                             std::fabs(a.min_distance_m - threshold_distance()) / kDistanceBand_m,
                             std::fabs(a.max_approach_m_s - 1.30) / kSpeedBand_m_s};
  // In the order of margins[].
  const std::uint8_t checks[5] = {canp::kVerdictTcp, canp::kVerdictJointVel, canp::kVerdictJointAcc,
                                  canp::kVerdictRelDist, canp::kVerdictRelVel};
  for (std::size_t i = 0U; i < 5U; ++i) {
    if ((differ & checks[i]) == 0U) {
      continue;
    }
    ++t.per_check[i];
    if (i == 3U) {
      t.widest_m = std::max(t.widest_m, margins[i] * kDistanceBand_m);
    }
    if (margins[i] <= 1.0) {
      ++t.disagreements_inside_band;
    } else {
      ++t.disagreements_outside_band;
      print_error("check %zu disagrees %.3g bands from its threshold\n", i, margins[i]);
    }
  }
}

plc::JointStateSi random_state(testcells::RandomPoses& poses, std::mt19937& rng) {
  const plc::CellConfig& c = testcells::shipped();
  plc::JointStateSi s;
  s.q_rad = poses.next();
  std::uniform_real_distribution<double> u{-1.5, 1.5};
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    // Up to 1.5x the joint maxima, so that every check fails now and then.
    s.qd_rad_s[k] = u(rng) * c.robot.qdot_max_rad_s[k] * 0.3;
    s.qdd_rad_s2[k] = u(rng) * c.robot.qddot_max_rad_s2[k] * 0.4;
  }
  return s;
}

void report(const char* what, const Tally& t) {
  std::printf(
      "%s: %d states, %d disagreements inside the band, %d outside "
      "(tcp %d, jvel %d, jacc %d, dist %d, vel %d); widest distance disagreement %.3g m\n",
      what, t.states, t.disagreements_inside_band, t.disagreements_outside_band, t.per_check[0],
      t.per_check[1], t.per_check[2], t.per_check[3], t.per_check[4], t.widest_m);
}

void the_channels_agree_on_100000_random_states(void** /*state*/) {
  testcells::RandomPoses poses{testcells::shipped(), 31U};
  std::mt19937 rng{32U};
  Tally t;
  for (int n = 0; n < 100000; ++n) {
    compare(random_state(poses, rng), t);
  }
  report("random states", t);
  assert_int_equal(t.disagreements_outside_band, 0);
}

void the_channels_agree_next_to_every_threshold(void** /*state*/) {
  testcells::RandomPoses poses{testcells::shipped(), 41U};
  std::mt19937 rng{42U};
  const double offsets[] = {-1e-4, -1e-6, -1e-8, -1e-10, -1e-12, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4};
  Tally t;
  plc::ChannelVerdict a;
  plc::ChannelVerdict b;
  for (int n = 0; n < 2000; ++n) {
    plc::JointStateSi s = random_state(poses, rng);
    s.qdd_rad_s2 = {};
    dual().evaluate(s, a, b);
    for (const double off : offsets) {
      // TCP speed and joint velocity: scale the velocities.
      plc::JointStateSi v = s;
      for (double& x : v.qd_rad_s) {
        x *= 1.30 * (1.0 + off) / a.tcp_speed_m_s;
      }
      compare(v, t);
      v = s;
      for (double& x : v.qd_rad_s) {
        x *= (1.0 + off) / a.worst_joint_vel_ratio;
      }
      compare(v, t);
      // Approach velocity, when some point approaches.
      if (a.max_approach_m_s > 0.0) {
        v = s;
        for (double& x : v.qd_rad_s) {
          x *= 1.30 * (1.0 + off) / a.max_approach_m_s;
        }
        compare(v, t);
      }
      // Joint acceleration: one joint at its bound.
      v = s;
      const plc::ChannelLimits l = plc::channel_a_limits(testcells::shipped()).value();
      const std::size_t k = static_cast<std::size_t>(n) % plc::kJointCount;
      v.qdd_rad_s2[k] = l.qddot_ub_rad_s2[k] * (1.0 + off);
      compare(v, t);
    }
  }
  // Distance: bisect joint 3 between a clear and a close pose.
  for (int n = 0; n < 300; ++n) {
    plc::JointStateSi lo = random_state(poses, rng);
    lo.qd_rad_s = {};
    lo.qdd_rad_s2 = {};
    plc::JointStateSi hi = lo;
    lo.q_rad[2] = testcells::shipped().robot.q_min_rad[2];
    hi.q_rad[2] = testcells::shipped().robot.q_max_rad[2];
    dual().evaluate(lo, a, b);
    const double d_lo = a.min_distance_m - threshold_distance();
    dual().evaluate(hi, a, b);
    const double d_hi = a.min_distance_m - threshold_distance();
    if (!(d_lo * d_hi < 0.0)) {
      continue;
    }
    for (int it = 0; it < 80; ++it) {
      plc::JointStateSi mid = lo;
      mid.q_rad[2] = 0.5 * (lo.q_rad[2] + hi.q_rad[2]);
      dual().evaluate(mid, a, b);
      const double d_mid = a.min_distance_m - threshold_distance();
      if ((d_mid < 0.0) == (d_lo < 0.0)) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    for (const double off : offsets) {
      plc::JointStateSi p = lo;
      p.q_rad[2] += off;
      compare(p, t);
    }
  }
  report("states next to a threshold", t);
  assert_int_equal(t.disagreements_outside_band, 0);
  assert_true(t.states > 50000);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_channels_agree_on_100000_random_states),
      cmocka_unit_test(the_channels_agree_next_to_every_threshold),
  };
  return cmocka_run_group_tests_name("channel A against channel B", tests, nullptr, nullptr);
}

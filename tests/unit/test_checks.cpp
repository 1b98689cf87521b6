/**
 * @file test_checks.cpp
 * @brief The five checks of docs/CHECKS.md in both channels, each just below
 * and just above its bound, with the paper's numbers, equality, non-finite
 * values, and which capsules count.
 *
 * Poses are on the shipped cell at q = 0 (docs/CELL.md): the TCP at
 * (1.37, 0.1, 1.57); joint 1 alone moves it at |J1| = sqrt(1.8869) m/rad.
 * For the distance checks the operator is placed by a world-frame offset so
 * that the nearest robot capsule (the base column, radius 0.25 m, reaching
 * x = 0.2 at its top) is at a chosen distance: d = x_axis - 0.2 - 0.25 - 0.20.
 */
#include <limits>

#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/tools/dual_check.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace {

using testcells::deg;
const double kJ1 = std::sqrt(1.8869);  // m/rad, joint 1's lever arm at q = 0

struct Both {
  plc::ChannelVerdict a;
  plc::ChannelVerdict b;
};

Both check(const plc::CellConfig& cell, const plc::JointStateSi& s) {
  plc::DualCheck dual;
  assert_true(dual.init(cell));
  Both r;
  dual.evaluate(s, r.a, r.b);
  return r;
}

Both check(const plc::JointStateSi& s) {
  return check(testcells::shipped(), s);
}

void expect_bit(const Both& r, canp::VerdictBit bit, bool ok) {
  const bool a = (r.a.bits & bit) != 0U;
  const bool b = (r.b.bits & bit) != 0U;
  if (a != ok || b != ok) {
    print_error("check bit 0x%02X: channel A %d, channel B %d, expected %d\n", bit, a, b, ok);
    fail();
  }
}

plc::JointStateSi joint1_at(double tcp_speed_m_s) {
  plc::JointStateSi s;
  s.qd_rad_s[0] = tcp_speed_m_s / kJ1;
  return s;
}

/// The cell with the operator's axis at (x, 0), independent of the pose.
plc::CellConfig operator_at_x(double x_m) {
  plc::CellConfig c = testcells::shipped();
  c.op.offset_frame = plc::OffsetFrame::kWorld;
  c.op.offset_m = {x_m - 1.12, -0.1, 0.0};  // flange origin at q = 0 is (1.12, 0.1, 1.57)
  return c;
}

// -- TCP speed --------------------------------------------------------------

void the_papers_tcp_speed_of_1_29_m_s_passes(void** /*state*/) {
  expect_bit(check(joint1_at(1.29)), canp::kVerdictTcp, true);
}

void the_papers_tcp_speed_of_1_31_m_s_trips(void** /*state*/) {
  expect_bit(check(joint1_at(1.31)), canp::kVerdictTcp, false);
}

void a_tcp_speed_just_below_the_limit_passes(void** /*state*/) {
  expect_bit(check(joint1_at(1.30 * (1.0 - 1e-9))), canp::kVerdictTcp, true);
}

void a_tcp_speed_just_above_the_limit_trips(void** /*state*/) {
  expect_bit(check(joint1_at(1.30 * (1.0 + 1e-9))), canp::kVerdictTcp, false);
}

void both_channels_report_the_tcp_speed(void** /*state*/) {
  const Both r = check(joint1_at(1.2));
  assert_near(r.a.tcp_speed_m_s, 1.2, 1e-12);
  assert_near(r.b.tcp_speed_m_s, 1.2, 1e-12);
}

// -- joint velocities and accelerations ---------------------------------------

plc::ChannelLimits limits_a() {
  const auto l = plc::channel_a_limits(testcells::shipped());
  assert_true(l.has_value());
  return l.value();
}

void a_joint_velocity_just_below_its_bound_passes_for_every_joint(void** /*state*/) {
  const plc::ChannelLimits l = limits_a();
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    plc::JointStateSi s;
    s.qd_rad_s[k] = -l.qdot_ub_rad_s[k] * (1.0 - 1e-9);  // the sign does not matter
    expect_bit(check(s), canp::kVerdictJointVel, true);
  }
}

void a_joint_velocity_just_above_its_bound_trips_for_every_joint(void** /*state*/) {
  const plc::ChannelLimits l = limits_a();
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    plc::JointStateSi s;
    s.qd_rad_s[k] = l.qdot_ub_rad_s[k] * (1.0 + 1e-9);
    const Both r = check(s);
    expect_bit(r, canp::kVerdictJointVel, false);
    assert_int_equal(r.a.worst_joint_vel_joint, k + 1U);
    assert_int_equal(r.b.worst_joint_vel_joint, k + 1U);
  }
}

void a_joint_velocity_equal_to_its_bound_passes(void** /*state*/) {
  // Each channel against its own bound, so that equality is exact.
  plc::DualCheck dual;
  assert_true(dual.init(testcells::shipped()));
  plc::JointStateSi s;
  s.qd_rad_s[4] = limits_a().qdot_ub_rad_s[4];
  plc::ChannelVerdict a;
  plc::ChannelVerdict b;
  dual.evaluate(s, a, b);
  assert_true((a.bits & canp::kVerdictJointVel) != 0U);
  assert_near(a.worst_joint_vel_ratio, 1.0, 0.0);
}

void a_joint_acceleration_just_below_its_bound_passes_for_every_joint(void** /*state*/) {
  const plc::ChannelLimits l = limits_a();
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    plc::JointStateSi s;
    s.qdd_rad_s2[k] = l.qddot_ub_rad_s2[k] * (1.0 - 1e-9);
    expect_bit(check(s), canp::kVerdictJointAcc, true);
  }
}

void a_joint_acceleration_just_above_its_bound_trips_for_every_joint(void** /*state*/) {
  const plc::ChannelLimits l = limits_a();
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    plc::JointStateSi s;
    s.qdd_rad_s2[k] = -l.qddot_ub_rad_s2[k] * (1.0 + 1e-9);
    const Both r = check(s);
    expect_bit(r, canp::kVerdictJointAcc, false);
    assert_int_equal(r.a.worst_joint_acc_joint, k + 1U);
    assert_int_equal(r.b.worst_joint_acc_joint, k + 1U);
  }
}

// -- distance -------------------------------------------------------------------

void the_papers_distance_of_0_454_m_trips(void** /*state*/) {
  const Both r = check(operator_at_x(0.2 + 0.25 + 0.2 + 0.454), plc::JointStateSi{});
  expect_bit(r, canp::kVerdictRelDist, false);
  assert_near(r.a.min_distance_m, 0.454, 1e-12);
  assert_int_equal(r.a.distance_capsule, 1U);
  assert_int_equal(r.b.distance_capsule, 1U);
}

void the_papers_distance_of_0_456_m_passes(void** /*state*/) {
  const Both r = check(operator_at_x(0.2 + 0.25 + 0.2 + 0.456), plc::JointStateSi{});
  expect_bit(r, canp::kVerdictRelDist, true);
  assert_near(r.a.min_distance_m, 0.456, 1e-12);
}

void a_distance_1_um_below_the_threshold_trips(void** /*state*/) {
  expect_bit(check(operator_at_x(0.65 + 0.455 - 1e-6), plc::JointStateSi{}), canp::kVerdictRelDist,
             false);
}

void a_distance_1_um_above_the_threshold_passes(void** /*state*/) {
  expect_bit(check(operator_at_x(0.65 + 0.455 + 1e-6), plc::JointStateSi{}), canp::kVerdictRelDist,
             true);
}

void an_unmonitored_capsule_does_not_count(void** /*state*/) {
  // In the shipped pose the forearm (capsule 4) is 0.11 m from the operator.
  plc::CellConfig c = testcells::shipped();
  const Both clear = check(c, plc::JointStateSi{});
  expect_bit(clear, canp::kVerdictRelDist, true);
  c.op.monitored_mask |= 1U << 3U;
  const Both close = check(c, plc::JointStateSi{});
  expect_bit(close, canp::kVerdictRelDist, false);
  assert_int_equal(close.a.distance_capsule, 4U);
  assert_int_equal(close.b.distance_capsule, 4U);
}

void ordinary_spraying_poses_pass_the_distance_check(void** /*state*/) {
  // Arm forward, TCP 1.2 to 2.0 m from the base axis, various heights and sides.
  const double poses[][5] = {{0, 30, -20, 0, -10},  {0, 45, -10, 0, -35},  {40, 30, 0, 0, -30},
                             {-40, 20, -30, 0, 10}, {0, 60, -30, 0, -30},  {20, 10, -40, 0, 30},
                             {0, 20, 20, 0, -40},   {-60, 40, -20, 0, -20}};
  for (const auto& p : poses) {
    plc::JointStateSi s;
    for (std::size_t k = 0U; k < 5U; ++k) {
      s.q_rad[k] = deg(p[k]);
    }
    const Both r = check(s);
    expect_bit(r, canp::kVerdictRelDist, true);
    assert_true(r.a.min_distance_m > 0.6);
  }
}

// -- approach velocity ----------------------------------------------------------

/// Joint 2 alone moves the elbow end-point P_3 (0.2, 0, 1.57) along +x at
/// 0.97 m/rad, straight at an operator standing on the x axis.
plc::JointStateSi elbow_towards_operator(double approach_m_s) {
  plc::JointStateSi s;
  s.qd_rad_s[1] = approach_m_s / 0.97;
  return s;
}

void the_papers_approach_velocity_of_1_29_m_s_passes(void** /*state*/) {
  const Both r = check(operator_at_x(1.5), elbow_towards_operator(1.29));
  expect_bit(r, canp::kVerdictRelVel, true);
  assert_near(r.a.max_approach_m_s, 1.29, 1e-12);
  assert_near(r.b.max_approach_m_s, 1.29, 1e-12);
  assert_int_equal(r.a.approach_point, 3U);
  assert_int_equal(r.b.approach_point, 3U);
}

void the_papers_approach_velocity_of_1_31_m_s_trips(void** /*state*/) {
  expect_bit(check(operator_at_x(1.5), elbow_towards_operator(1.31)), canp::kVerdictRelVel, false);
}

void an_approach_just_above_the_limit_trips(void** /*state*/) {
  expect_bit(check(operator_at_x(1.5), elbow_towards_operator(1.30 * (1.0 + 1e-9))),
             canp::kVerdictRelVel, false);
}

void moving_away_from_the_operator_is_no_approach(void** /*state*/) {
  const Both r = check(operator_at_x(1.5), elbow_towards_operator(-3.0));
  expect_bit(r, canp::kVerdictRelVel, true);
  assert_true(r.a.max_approach_m_s <= 0.0);
}

void the_approach_is_measured_towards_the_nearest_point_of_the_axis(void** /*state*/) {
  // An operator of 1.0 m: the elbow (z = 1.57) looks down at the axis top,
  // so only the x share of the direction counts: 0.97 * cos(atan(0.57 / 1.3)).
  plc::CellConfig c = operator_at_x(1.5);
  c.op.height_m = 1.0;
  const Both r = check(c, elbow_towards_operator(1.0));
  const double along = 1.3 / std::hypot(1.3, 0.57);
  assert_near(r.a.max_approach_m_s, along, 1e-12);
  assert_near(r.b.max_approach_m_s, along, 1e-12);
}

// -- non-finite values ----------------------------------------------------------

void a_nan_velocity_fails_the_checks_that_use_it(void** /*state*/) {
  plc::JointStateSi s;
  s.qd_rad_s[2] = std::numeric_limits<double>::quiet_NaN();
  const Both r = check(s);
  expect_bit(r, canp::kVerdictTcp, false);
  expect_bit(r, canp::kVerdictJointVel, false);
  expect_bit(r, canp::kVerdictRelVel, false);
  expect_bit(r, canp::kVerdictJointAcc, true);
}

void a_nan_velocity_of_a_joint_past_every_monitored_capsule_fails_the_approach_check(
    void** /*state*/) {
  // Joint 6 moves none of the shipped cell's monitored points (capsules
  // 1-3): its rate is an input of the check all the same.
  plc::JointStateSi s;
  s.qd_rad_s[5] = std::numeric_limits<double>::quiet_NaN();
  expect_bit(check(s), canp::kVerdictRelVel, false);
}

void an_infinite_velocity_of_a_joint_past_every_monitored_capsule_fails_the_approach_check(
    void** /*state*/) {
  plc::JointStateSi s;
  s.qd_rad_s[3] = -std::numeric_limits<double>::infinity();
  expect_bit(check(s), canp::kVerdictRelVel, false);
}

void an_infinite_velocity_that_moves_every_monitored_point_away_fails_the_approach_check(
    void** /*state*/) {
  // Only the elbow capsule is monitored, and in this pose joint 2 moves both
  // its ends with no zero component: the approach is -inf, not NaN.
  plc::CellConfig c = testcells::shipped();
  c.op.monitored_mask = 1U << 2U;
  plc::JointStateSi s;
  s.q_rad = {1.3174, 0.8352, 0.6479, 0.9083, -1.2216, 0.0545};
  s.qd_rad_s[1] = -std::numeric_limits<double>::infinity();
  expect_bit(check(c, s), canp::kVerdictRelVel, false);
}

void an_infinite_acceleration_fails_the_acceleration_check(void** /*state*/) {
  plc::JointStateSi s;
  s.qdd_rad_s2[0] = std::numeric_limits<double>::infinity();
  expect_bit(check(s), canp::kVerdictJointAcc, false);
}

void a_nan_position_fails_every_check_that_uses_the_pose(void** /*state*/) {
  plc::JointStateSi s;
  s.q_rad[1] = std::numeric_limits<double>::quiet_NaN();
  s.qd_rad_s[1] = 0.1;
  const Both r = check(s);
  expect_bit(r, canp::kVerdictTcp, false);
  expect_bit(r, canp::kVerdictRelDist, false);
  expect_bit(r, canp::kVerdictRelVel, false);
}

void a_resting_robot_in_the_reference_pose_passes_everything(void** /*state*/) {
  const Both r = check(plc::JointStateSi{});
  assert_int_equal(r.a.bits, canp::kVerdictChecks);
  assert_int_equal(r.b.bits, canp::kVerdictChecks);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_papers_tcp_speed_of_1_29_m_s_passes),
      cmocka_unit_test(the_papers_tcp_speed_of_1_31_m_s_trips),
      cmocka_unit_test(a_tcp_speed_just_below_the_limit_passes),
      cmocka_unit_test(a_tcp_speed_just_above_the_limit_trips),
      cmocka_unit_test(both_channels_report_the_tcp_speed),
      cmocka_unit_test(a_joint_velocity_just_below_its_bound_passes_for_every_joint),
      cmocka_unit_test(a_joint_velocity_just_above_its_bound_trips_for_every_joint),
      cmocka_unit_test(a_joint_velocity_equal_to_its_bound_passes),
      cmocka_unit_test(a_joint_acceleration_just_below_its_bound_passes_for_every_joint),
      cmocka_unit_test(a_joint_acceleration_just_above_its_bound_trips_for_every_joint),
      cmocka_unit_test(the_papers_distance_of_0_454_m_trips),
      cmocka_unit_test(the_papers_distance_of_0_456_m_passes),
      cmocka_unit_test(a_distance_1_um_below_the_threshold_trips),
      cmocka_unit_test(a_distance_1_um_above_the_threshold_passes),
      cmocka_unit_test(an_unmonitored_capsule_does_not_count),
      cmocka_unit_test(ordinary_spraying_poses_pass_the_distance_check),
      cmocka_unit_test(the_papers_approach_velocity_of_1_29_m_s_passes),
      cmocka_unit_test(the_papers_approach_velocity_of_1_31_m_s_trips),
      cmocka_unit_test(an_approach_just_above_the_limit_trips),
      cmocka_unit_test(moving_away_from_the_operator_is_no_approach),
      cmocka_unit_test(the_approach_is_measured_towards_the_nearest_point_of_the_axis),
      cmocka_unit_test(a_nan_velocity_fails_the_checks_that_use_it),
      cmocka_unit_test(
          a_nan_velocity_of_a_joint_past_every_monitored_capsule_fails_the_approach_check),
      cmocka_unit_test(
          an_infinite_velocity_of_a_joint_past_every_monitored_capsule_fails_the_approach_check),
      cmocka_unit_test(
          an_infinite_velocity_that_moves_every_monitored_point_away_fails_the_approach_check),
      cmocka_unit_test(an_infinite_acceleration_fails_the_acceleration_check),
      cmocka_unit_test(a_nan_position_fails_every_check_that_uses_the_pose),
      cmocka_unit_test(a_resting_robot_in_the_reference_pose_passes_everything),
  };
  return cmocka_run_group_tests_name("the checks, both channels", tests, nullptr, nullptr);
}

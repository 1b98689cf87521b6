/**
 * @file test_limits.cpp
 * @brief eq. (1), eq. (2) and the thresholds' defaults, both channels, against
 * hand computation on the shipped cell at q_ref = 0.
 *
 * At q = 0 the TCP is at (1.37, 0.1, 1.57). Columns z_{k-1} x (TCP - o_{k-1}):
 *   J1 = (0,0,1) x (1.37, 0.1, 1.57)          = (-0.1, 1.37, 0)     |J1| = sqrt(1.8869)
 *   J2 = (0,1,0) x (1.17, 0.1, 0.97)          = (0.97, 0, -1.17)    |J2| = sqrt(2.3098)
 *   J3 = (0,1,0) x (1.17, 0.1, 0.12)          = (0.12, 0, -1.17)    |J3| = sqrt(1.3833)
 *   J4 = (1,0,0) x (1.17, 0.1, 0)             = (0, 0, 0.1)         |J4| = 0.1
 *   J5 = (0,1,0) x (0.37, 0.1, 0)             = (0, 0, -0.37)       |J5| = 0.37
 *   J6 = (1,0,0) x (0.37, 0, 0)               = 0                   zero column
 * So joints 1-3 are bounded by the TCP speed, joint 4 by qdot_max (1.3/0.1 =
 * 13 rad/s > 300 deg/s), joint 6 by qdot_max (zero column); eq. (2) then
 * saturates at qddot_max for joints 4, 5 and 6. A cell either channel
 * refuses comes back with what it refused: the setting or the joint's bound.
 */
#include <array>
#include <cmath>

#include "channel_a/limits.hpp"
#include "channel_b/bounds.hpp"
#include "firmware/adapt/channel_adapters.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace {

using testcells::deg;
constexpr double kTol = 1e-12;

/// The limits a channel derived; the test fails, with the reason, if it refused.
plc::ChannelLimits accepted(const hal::Expected<plc::ChannelLimits, plc::ChannelRefusal>& r) {
  if (!r) {
    std::array<char, plc::kRefusalTextCapacity> text{};
    plc::describe(r.error(), text);
    print_error("%s\n", text.data());
    fail();
  }
  return r.value();
}

/// Channel @p channel refused, naming @p what (and @p joint, 0 for none).
void expect_refused(const hal::Expected<plc::ChannelLimits, plc::ChannelRefusal>& r, char channel,
                    plc::Refused what, unsigned joint) {
  assert_false(r.has_value());
  assert_int_equal(r.error().channel, channel);
  assert_int_equal(static_cast<int>(r.error().what), static_cast<int>(what));
  assert_int_equal(r.error().joint, joint);
}
constexpr double kSpeed = 1.30;
constexpr double kStop = 0.35;

void expect_channels(const plc::CellConfig& cell, std::size_t joint, double qdot_ub,
                     double qddot_ub) {
  const plc::ChannelLimits a = accepted(plc::channel_a_limits(cell));
  const plc::ChannelLimits b = accepted(plc::channel_b_limits(cell));
  assert_near(a.qdot_ub_rad_s[joint], qdot_ub, kTol);
  assert_near(b.qdot_ub_rad_s[joint], qdot_ub, kTol);
  assert_near(a.qddot_ub_rad_s2[joint], qddot_ub, kTol);
  assert_near(b.qddot_ub_rad_s2[joint], qddot_ub, kTol);
}

void joint_1_speed_bound_is_tcp_limit_over_its_lever_arm(void** /*state*/) {
  const double ub = kSpeed / std::sqrt(1.8869);
  expect_channels(testcells::shipped(), 0U, ub, ub / kStop);
}

void joint_2_speed_bound_is_tcp_limit_over_its_lever_arm(void** /*state*/) {
  const double ub = kSpeed / std::sqrt(2.3098);
  expect_channels(testcells::shipped(), 1U, ub, ub / kStop);
}

void joint_3_speed_bound_is_tcp_limit_over_its_lever_arm(void** /*state*/) {
  const double ub = kSpeed / std::sqrt(1.3833);
  expect_channels(testcells::shipped(), 2U, ub, ub / kStop);
}

void a_short_lever_arm_saturates_both_bounds_at_the_joint_maxima(void** /*state*/) {
  // Joint 4: 1.3 / 0.1 = 13 rad/s > qdot_max = 300 deg/s; 300 deg/s / 0.35 s > 450 deg/s^2.
  expect_channels(testcells::shipped(), 3U, deg(300.0), deg(450.0));
}

void the_acceleration_bound_saturates_alone_when_the_speed_bound_does_not(void** /*state*/) {
  // Joint 5: 1.3 / 0.37 = 3.51 rad/s < 300 deg/s; 3.51 / 0.35 = 10.0 > 450 deg/s^2.
  const double ub = kSpeed / 0.37;
  assert_true(ub < deg(300.0));
  expect_channels(testcells::shipped(), 4U, ub, deg(450.0));
}

void a_zero_jacobian_column_gives_the_joint_speed_maximum(void** /*state*/) {
  // Joint 6: the TCP lies on its axis.
  expect_channels(testcells::shipped(), 5U, deg(300.0), deg(450.0));
}

void the_speed_bound_saturates_alone_when_the_stop_is_slow(void** /*state*/) {
  // With a 2 s stopping time, joint 4's bound 300 deg/s gives 150 deg/s^2 < 450.
  plc::CellConfig cell = testcells::shipped();
  cell.limits.stop_time_s = 2.0;
  expect_channels(cell, 3U, deg(300.0), deg(300.0) / 2.0);
}

void a_lower_joint_maximum_caps_a_lever_arm_bound(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.robot.qdot_max_rad_s[0] = deg(30.0);  // below 54.2 deg/s from the lever arm
  expect_channels(cell, 0U, deg(30.0), deg(30.0) / kStop);
}

void the_default_min_distance_is_stop_time_times_tcp_speed(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.limits.min_distance_given = false;
  cell.limits.max_rel_velocity_given = false;
  const plc::ChannelLimits a = accepted(plc::channel_a_limits(cell));
  const plc::ChannelLimits b = accepted(plc::channel_b_limits(cell));
  assert_near(a.min_distance_m, 0.455, 1e-15);
  assert_near(b.min_distance_m, 0.455, 1e-15);
  assert_near(a.max_rel_velocity_m_s, 1.30, 0.0);
  assert_near(b.max_rel_velocity_m_s, 1.30, 0.0);
}

void channel_bs_default_min_distance_is_the_binary64_product_it_signs(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.limits.min_distance_given = false;
  chb::Bounds b{};
  assert_true(chb::derive_bounds(plc::to_channel_b(cell), b).accepted());
  const double product = 0.35 * 1.3;  // 0.45499999999999996, not 0.455
  assert_true(b.min_distance_m == static_cast<long double>(product));
}

void given_thresholds_override_the_defaults(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.limits.min_distance_m = 0.6;
  cell.limits.max_rel_velocity_m_s = 0.9;
  const plc::ChannelLimits a = accepted(plc::channel_a_limits(cell));
  const plc::ChannelLimits b = accepted(plc::channel_b_limits(cell));
  assert_near(a.min_distance_m, 0.6, 0.0);
  assert_near(b.min_distance_m, 0.6, 0.0);
  assert_near(a.max_rel_velocity_m_s, 0.9, 0.0);
  assert_near(b.max_rel_velocity_m_s, 0.9, 0.0);
}

void the_reference_tcp_is_reported_by_both_channels(void** /*state*/) {
  const plc::ChannelLimits a = accepted(plc::channel_a_limits(testcells::shipped()));
  const plc::ChannelLimits b = accepted(plc::channel_b_limits(testcells::shipped()));
  const std::array<double, 3> tcp{1.37, 0.1, 1.57};
  for (std::size_t c = 0U; c < 3U; ++c) {
    assert_near(a.tcp_ref_m[c], tcp[c], kTol);
    assert_near(b.tcp_ref_m[c], tcp[c], kTol);
  }
}

void a_zero_stopping_time_is_refused_by_both_channels_naming_it(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.limits.stop_time_s = 0.0;
  expect_refused(plc::channel_a_limits(cell), 'A', plc::Refused::kStopTime, 0U);
  expect_refused(plc::channel_b_limits(cell), 'B', plc::Refused::kStopTime, 0U);
  assert_near(plc::channel_a_limits(cell).error().value, 0.0, 0.0);
}

void a_non_finite_joint_maximum_is_refused_by_both_channels_naming_the_joint(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.robot.qdot_max_rad_s[5] = std::nan("");
  expect_refused(plc::channel_a_limits(cell), 'A', plc::Refused::kJointVelocityBound, 6U);
  expect_refused(plc::channel_b_limits(cell), 'B', plc::Refused::kJointVelocityBound, 6U);
  assert_true(std::isnan(plc::channel_b_limits(cell).error().value));
}

void a_zero_tcp_speed_limit_is_refused_by_both_channels_naming_it(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.limits.tcp_speed_max_m_s = 0.0;
  expect_refused(plc::channel_a_limits(cell), 'A', plc::Refused::kTcpSpeed, 0U);
  expect_refused(plc::channel_b_limits(cell), 'B', plc::Refused::kTcpSpeed, 0U);
}

void a_zero_joint_acceleration_maximum_is_refused_naming_the_joint(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.robot.qddot_max_rad_s2[2] = 0.0;
  expect_refused(plc::channel_a_limits(cell), 'A', plc::Refused::kJointAccelerationBound, 3U);
  expect_refused(plc::channel_b_limits(cell), 'B', plc::Refused::kJointAccelerationBound, 3U);
}

void a_refusal_reads_as_one_sentence_with_key_value_and_rule(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.limits.stop_time_s = 0.0;
  std::array<char, plc::kRefusalTextCapacity> text{};
  plc::describe(plc::channel_a_limits(cell).error(), text);
  assert_string_equal(text.data(),
                      "channel A refuses limits.stop_time_s = 0: it must be positive and finite");
  cell = testcells::shipped();
  cell.robot.qdot_max_rad_s[5] = std::nan("");
  plc::describe(plc::channel_b_limits(cell).error(), text);
  assert_string_equal(text.data(),
                      "channel B refuses joint 6's velocity bound qdot_ub = nan rad/s (eq. 1 of "
                      "robot.qdot_max_deg_s[5] and limits.tcp_speed_max_m_s): it must be positive "
                      "and finite");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(joint_1_speed_bound_is_tcp_limit_over_its_lever_arm),
      cmocka_unit_test(joint_2_speed_bound_is_tcp_limit_over_its_lever_arm),
      cmocka_unit_test(joint_3_speed_bound_is_tcp_limit_over_its_lever_arm),
      cmocka_unit_test(a_short_lever_arm_saturates_both_bounds_at_the_joint_maxima),
      cmocka_unit_test(the_acceleration_bound_saturates_alone_when_the_speed_bound_does_not),
      cmocka_unit_test(a_zero_jacobian_column_gives_the_joint_speed_maximum),
      cmocka_unit_test(the_speed_bound_saturates_alone_when_the_stop_is_slow),
      cmocka_unit_test(a_lower_joint_maximum_caps_a_lever_arm_bound),
      cmocka_unit_test(the_default_min_distance_is_stop_time_times_tcp_speed),
      cmocka_unit_test(channel_bs_default_min_distance_is_the_binary64_product_it_signs),
      cmocka_unit_test(given_thresholds_override_the_defaults),
      cmocka_unit_test(the_reference_tcp_is_reported_by_both_channels),
      cmocka_unit_test(a_zero_stopping_time_is_refused_by_both_channels_naming_it),
      cmocka_unit_test(a_non_finite_joint_maximum_is_refused_by_both_channels_naming_the_joint),
      cmocka_unit_test(a_zero_tcp_speed_limit_is_refused_by_both_channels_naming_it),
      cmocka_unit_test(a_zero_joint_acceleration_maximum_is_refused_naming_the_joint),
      cmocka_unit_test(a_refusal_reads_as_one_sentence_with_key_value_and_rule),
  };
  return cmocka_run_group_tests_name("derived limits", tests, nullptr, nullptr);
}

/**
 * @file test_input_stages.cpp
 * @brief Both channels' input stages: derivatives, warm-up, gaps, and each
 * plausibility rule at its limit.
 */
#include <cmath>

#include "channel_a/channel.hpp"
#include "channel_a/input_stage.hpp"
#include "channel_b/channel.hpp"
#include "channel_b/intake.hpp"
#include "firmware/adapt/channel_adapters.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace {

constexpr double kT = 0.004;  // the shipped cell's cycle

/// One cycle of all six axes at the same position and drive velocity.
struct Cycle {
  std::int32_t pos_urad;
  std::int16_t vel_mrad_s;
  std::uint8_t counter;
  bool complete = true;
};

cha::CycleInput to_a(const Cycle& c, std::size_t only_axis = 99U, std::int32_t pos_other = 0) {
  cha::CycleInput in;
  for (std::size_t k = 0U; k < 6U; ++k) {
    const bool mine = only_axis == 99U || only_axis == k;
    in.axis[k] =
        cha::AxisSample{mine ? c.pos_urad : pos_other, mine ? c.vel_mrad_s : std::int16_t{0}};
  }
  in.counter = c.counter;
  in.complete = c.complete;
  return in;
}

chb::Readings to_b(const Cycle& c, std::size_t only_axis = 99U, std::int32_t pos_other = 0) {
  chb::Readings in;
  for (std::size_t k = 0U; k < 6U; ++k) {
    const bool mine = only_axis == 99U || only_axis == k;
    in.axis[k] =
        chb::AxisReading{mine ? c.pos_urad : pos_other, mine ? c.vel_mrad_s : std::int16_t{0}};
  }
  in.sequence = c.counter;
  in.all_present = c.complete;
  return in;
}

struct Stages {
  cha::Params pa = plc::to_channel_a(testcells::shipped());
  chb::Config pb = plc::to_channel_b(testcells::shipped());
  cha::InputStage a;
  chb::IntakeStage b;
  cha::InputResult ra;
  chb::Intake rb;
  void feed(const Cycle& c) {
    ra = a.step(pa, to_a(c));
    rb = b.take(pb, to_b(c));
  }
};

/// Axis moving at v rad/s from 0.1 rad: positions and drive velocities of cycles 0, 1, 2, ...
Cycle moving(int n, double v_rad_s, std::uint8_t first_counter = 10U) {
  const double q = 0.1 + v_rad_s * kT * n;
  return Cycle{static_cast<std::int32_t>(std::lround(q * 1e6)),
               static_cast<std::int16_t>(std::lround(v_rad_s * 1e3)),
               static_cast<std::uint8_t>(first_counter + n)};
}

void the_first_cycle_is_not_trusted_by_either_channel(void** /*state*/) {
  Stages s;
  s.feed(moving(0, 0.5));
  assert_false(s.ra.inputs_ok);
  assert_false(s.rb.trusted);
  assert_int_equal(static_cast<int>(s.ra.fault), static_cast<int>(cha::InputFault::kWarmingUp));
  assert_int_equal(static_cast<int>(s.rb.issue), static_cast<int>(chb::IntakeIssue::kNoHistory));
}

void channel_b_trusts_the_second_cycle_and_channel_a_the_third(void** /*state*/) {
  Stages s;
  s.feed(moving(0, 0.5));
  s.feed(moving(1, 0.5));
  assert_false(s.ra.inputs_ok);  // no acceleration yet from positions
  assert_true(s.rb.trusted);
  s.feed(moving(2, 0.5));
  assert_true(s.ra.inputs_ok);
  assert_true(s.rb.trusted);
}

void channel_a_differentiates_positions_and_channel_b_takes_the_drive_velocity(void** /*state*/) {
  Stages s;
  for (int n = 0; n < 3; ++n) {
    s.feed(moving(n, 0.5));
  }
  assert_near(s.ra.state.qd_rad_s(0), 0.5, 2e-6 / kT);  // position quantisation over T
  assert_near(static_cast<double>(s.rb.motion.rate_rad_s[0]), 0.5, 1e-12);
  assert_near(s.ra.state.qdd_rad_s2(0), 0.0, 2 * 2e-6 / kT / kT);
  assert_near(static_cast<double>(s.rb.motion.accel_rad_s2[0]), 0.0, 1e-9);
}

void both_channels_see_a_constant_acceleration(void** /*state*/) {
  // q = 0.1 + a t^2 / 2 with a = 2 rad/s^2; the drive reports a t.
  Stages s;
  for (int n = 0; n < 4; ++n) {
    const double t = kT * n;
    s.feed(Cycle{static_cast<std::int32_t>(std::lround((0.1 + t * t) * 1e6)),
                 static_cast<std::int16_t>(std::lround(2.0 * t * 1e3)),
                 static_cast<std::uint8_t>(n)});
  }
  assert_true(s.ra.inputs_ok);
  assert_near(s.ra.state.qdd_rad_s2(0), 2.0, 0.3);  // 1 urad quantisation over T^2
  assert_near(static_cast<double>(s.rb.motion.accel_rad_s2[0]), 2.0, 0.3);
}

void an_incomplete_cycle_restarts_both_histories(void** /*state*/) {
  Stages s;
  for (int n = 0; n < 3; ++n) {
    s.feed(moving(n, 0.5));
  }
  Cycle gap = moving(3, 0.5);
  gap.complete = false;
  s.feed(gap);
  assert_false(s.ra.inputs_ok);
  assert_false(s.rb.trusted);
  s.feed(moving(4, 0.5));
  assert_false(s.ra.inputs_ok);
  assert_false(s.rb.trusted);  // first cycle of the new history
}

void the_cycle_after_an_incomplete_one_has_no_derivative_even_when_its_counter_follows_on(
    void** /*state*/) {
  // Cycle 3 is decided incomplete (the watchdog), then its data completes
  // late under the same counter: the counter follows cycle 2's, but an axis
  // was missing in between, so the history restarts all the same.
  Stages s;
  for (int n = 0; n < 3; ++n) {
    s.feed(moving(n, 0.5));
  }
  Cycle gap = moving(3, 0.5);
  gap.complete = false;
  s.feed(gap);
  s.feed(moving(3, 0.5));
  assert_false(s.ra.inputs_ok);
  assert_false(s.rb.trusted);
  assert_int_equal(static_cast<int>(s.ra.fault), static_cast<int>(cha::InputFault::kWarmingUp));
  assert_int_equal(static_cast<int>(s.rb.issue), static_cast<int>(chb::IntakeIssue::kNoHistory));
}

void an_incomplete_cycle_at_rest_is_not_trusted_by_either_channel(void** /*state*/) {
  // The arm stands still: the incomplete cycle carries exactly the data of
  // the cycles before it, so only the missing axis can make it untrusted.
  Stages s;
  for (int n = 0; n < 3; ++n) {
    s.feed(moving(n, 0.0));
  }
  assert_true(s.ra.inputs_ok);
  assert_true(s.rb.trusted);
  Cycle gap = moving(3, 0.0);
  gap.complete = false;
  s.feed(gap);
  assert_false(s.ra.inputs_ok);
  assert_false(s.rb.trusted);
  assert_int_equal(static_cast<int>(s.ra.fault), static_cast<int>(cha::InputFault::kMissing));
  assert_int_equal(static_cast<int>(s.rb.issue), static_cast<int>(chb::IntakeIssue::kGap));
}

void a_skipped_counter_is_a_gap_for_both_channels(void** /*state*/) {
  Stages s;
  for (int n = 0; n < 3; ++n) {
    s.feed(moving(n, 0.5));
  }
  s.feed(moving(4, 0.5));  // counter jumps by 2
  assert_int_equal(static_cast<int>(s.ra.fault), static_cast<int>(cha::InputFault::kMissing));
  assert_int_equal(static_cast<int>(s.rb.issue), static_cast<int>(chb::IntakeIssue::kGap));
}

void a_position_outside_the_joint_range_is_refused(void** /*state*/) {
  // Joint 3's range is -80..80 deg: 1.4 rad is outside, 1.39 inside.
  cha::InputStage a;
  chb::IntakeStage b;
  const cha::Params pa = plc::to_channel_a(testcells::shipped());
  const chb::Config pb = plc::to_channel_b(testcells::shipped());
  const Cycle c{1400000, 0, 1U};
  const cha::InputResult ra = a.step(pa, to_a(c, 2U));
  const chb::Intake rb = b.take(pb, to_b(c, 2U));
  assert_int_equal(static_cast<int>(ra.fault), static_cast<int>(cha::InputFault::kOutOfRange));
  assert_int_equal(ra.fault_joint, 3U);
  assert_int_equal(static_cast<int>(rb.issue), static_cast<int>(chb::IntakeIssue::kOutOfRange));
  assert_int_equal(rb.issue_axis, 3U);
}

void a_position_below_the_joint_range_is_refused(void** /*state*/) {
  // Joint 3's range is -80..80 deg: -1.4 rad is below it.
  cha::InputStage a;
  chb::IntakeStage b;
  const cha::Params pa = plc::to_channel_a(testcells::shipped());
  const chb::Config pb = plc::to_channel_b(testcells::shipped());
  const Cycle c{-1400000, 0, 1U};
  const cha::InputResult ra = a.step(pa, to_a(c, 2U));
  const chb::Intake rb = b.take(pb, to_b(c, 2U));
  assert_int_equal(static_cast<int>(ra.fault), static_cast<int>(cha::InputFault::kOutOfRange));
  assert_int_equal(ra.fault_joint, 3U);
  assert_int_equal(static_cast<int>(rb.issue), static_cast<int>(chb::IntakeIssue::kOutOfRange));
  assert_int_equal(rb.issue_axis, 3U);
}

void a_position_at_the_end_of_the_range_is_accepted(void** /*state*/) {
  cha::InputStage a;
  const cha::Params pa = plc::to_channel_a(testcells::shipped());
  const auto end_urad = static_cast<std::int32_t>(std::floor(pa.q_max_rad[2] * 1e6));
  const cha::InputResult ra = a.step(pa, to_a(Cycle{end_urad, 0, 1U}, 2U));
  assert_int_equal(static_cast<int>(ra.fault), static_cast<int>(cha::InputFault::kWarmingUp));
}

void a_step_faster_than_the_axis_can_move_is_refused(void** /*state*/) {
  // Joint 1: qdot_max = 200 deg/s; 1.5 * 3.49 rad/s * 4 ms = 20.9 mrad per cycle.
  const double step_max = 1.5 * (200.0 * M_PI / 180.0) * kT + 2e-6;
  for (const bool too_far : {false, true}) {
    Stages s;
    const double step = step_max + (too_far ? 2e-6 : -2e-6);
    const auto vel = static_cast<std::int16_t>(std::lround(step / kT * 1e3));
    s.ra = s.a.step(s.pa, to_a(Cycle{100000, vel, 1U}, 0U));
    s.rb = s.b.take(s.pb, to_b(Cycle{100000, vel, 1U}, 0U));
    const auto p2 = static_cast<std::int32_t>(100000 + std::lround(step * 1e6));
    s.ra = s.a.step(s.pa, to_a(Cycle{p2, vel, 2U}, 0U));
    s.rb = s.b.take(s.pb, to_b(Cycle{p2, vel, 2U}, 0U));
    const bool a_step = s.ra.fault == cha::InputFault::kStep;
    const bool b_step = s.rb.issue == chb::IntakeIssue::kJump;
    assert_int_equal(a_step, too_far);
    assert_int_equal(b_step, too_far);
  }
}

void a_drive_velocity_that_disagrees_with_the_positions_is_refused(void** /*state*/) {
  // Tolerance for joint 1: qddot_max T + 2 urad / T + 1 mrad/s = 32.9 mrad/s.
  const double tol = (450.0 * M_PI / 180.0) * kT + 2e-6 / kT + 1e-3;
  for (const bool off : {false, true}) {
    Stages s;
    const double v_true = 0.5;
    const double v_drive = v_true + (off ? tol + 3e-3 : tol - 3e-3);
    const auto vd = static_cast<std::int16_t>(std::lround(v_drive * 1e3));
    const auto p1 = 100000;
    const auto p2 = static_cast<std::int32_t>(p1 + std::lround(v_true * kT * 1e6));
    s.ra = s.a.step(s.pa, to_a(Cycle{p1, vd, 1U}, 0U));
    s.rb = s.b.take(s.pb, to_b(Cycle{p1, vd, 1U}, 0U));
    s.ra = s.a.step(s.pa, to_a(Cycle{p2, vd, 2U}, 0U));
    s.rb = s.b.take(s.pb, to_b(Cycle{p2, vd, 2U}, 0U));
    assert_int_equal(s.ra.fault == cha::InputFault::kVelocityMismatch, off);
    assert_int_equal(s.rb.issue == chb::IntakeIssue::kRateMismatch, off);
  }
}

void a_frozen_position_with_a_moving_velocity_is_refused(void** /*state*/) {
  Stages s;
  s.feed(Cycle{200000, 800, 1U});
  s.feed(Cycle{200000, 800, 2U});
  assert_int_equal(static_cast<int>(s.ra.fault),
                   static_cast<int>(cha::InputFault::kVelocityMismatch));
  assert_int_equal(static_cast<int>(s.rb.issue), static_cast<int>(chb::IntakeIssue::kRateMismatch));
}

void the_positions_arrive_in_radians(void** /*state*/) {
  Stages s;
  s.feed(Cycle{-1570796, 0, 1U});
  assert_near(s.ra.state.q_rad(0), -1.570796, 1e-12);
  assert_near(static_cast<double>(s.rb.motion.q_rad[0]), -1.570796, 1e-12);
}

void a_channel_is_safe_only_once_its_inputs_are_trusted(void** /*state*/) {
  cha::ChannelA a;
  chb::ChannelB b;
  assert_true(a.init(plc::to_channel_a(testcells::shipped())));
  assert_true(b.configure(plc::to_channel_b(testcells::shipped())));
  bool a_safe[3]{};
  bool b_safe[3]{};
  for (int n = 0; n < 3; ++n) {
    a_safe[n] = a.cycle(to_a(moving(n, 0.1))).safe();
    b_safe[n] = b.cycle(to_b(moving(n, 0.1))).safe();
  }
  assert_false(a_safe[0]);
  assert_false(a_safe[1]);
  assert_true(a_safe[2]);
  assert_false(b_safe[0]);
  assert_true(b_safe[1]);
  assert_true(b_safe[2]);
}

void a_channel_with_refused_parameters_is_never_safe(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.limits.stop_time_s = 0.0;
  cha::ChannelA a;
  chb::ChannelB b;
  assert_false(a.init(plc::to_channel_a(cell)));
  assert_false(b.configure(plc::to_channel_b(cell)));
  for (int n = 0; n < 4; ++n) {
    assert_false(a.cycle(to_a(moving(n, 0.0))).safe());
    assert_false(b.cycle(to_b(moving(n, 0.0))).safe());
  }
}

void a_reset_makes_both_channels_warm_up_again(void** /*state*/) {
  cha::ChannelA a;
  chb::ChannelB b;
  assert_true(a.init(plc::to_channel_a(testcells::shipped())));
  assert_true(b.configure(plc::to_channel_b(testcells::shipped())));
  for (int n = 0; n < 3; ++n) {
    (void)a.cycle(to_a(moving(n, 0.1)));
    (void)b.cycle(to_b(moving(n, 0.1)));
  }
  a.reset();
  b.restart();
  assert_false(a.cycle(to_a(moving(3, 0.1))).inputs_ok);
  assert_false(b.cycle(to_b(moving(3, 0.1))).inputs_trusted);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_first_cycle_is_not_trusted_by_either_channel),
      cmocka_unit_test(channel_b_trusts_the_second_cycle_and_channel_a_the_third),
      cmocka_unit_test(channel_a_differentiates_positions_and_channel_b_takes_the_drive_velocity),
      cmocka_unit_test(both_channels_see_a_constant_acceleration),
      cmocka_unit_test(an_incomplete_cycle_restarts_both_histories),
      cmocka_unit_test(
          the_cycle_after_an_incomplete_one_has_no_derivative_even_when_its_counter_follows_on),
      cmocka_unit_test(an_incomplete_cycle_at_rest_is_not_trusted_by_either_channel),
      cmocka_unit_test(a_skipped_counter_is_a_gap_for_both_channels),
      cmocka_unit_test(a_position_outside_the_joint_range_is_refused),
      cmocka_unit_test(a_position_below_the_joint_range_is_refused),
      cmocka_unit_test(a_position_at_the_end_of_the_range_is_accepted),
      cmocka_unit_test(a_step_faster_than_the_axis_can_move_is_refused),
      cmocka_unit_test(a_drive_velocity_that_disagrees_with_the_positions_is_refused),
      cmocka_unit_test(a_frozen_position_with_a_moving_velocity_is_refused),
      cmocka_unit_test(the_positions_arrive_in_radians),
      cmocka_unit_test(a_channel_is_safe_only_once_its_inputs_are_trusted),
      cmocka_unit_test(a_channel_with_refused_parameters_is_never_safe),
      cmocka_unit_test(a_reset_makes_both_channels_warm_up_again),
  };
  return cmocka_run_group_tests_name("input stages, both channels", tests, nullptr, nullptr);
}

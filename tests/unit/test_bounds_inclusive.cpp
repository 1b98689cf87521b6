/**
 * @file test_bounds_inclusive.cpp
 * @brief Every bound is inclusive, in both channels (docs/CHECKS.md, "Common
 * rules"): for each of the five checks, a value exactly at its bound passes
 * and a value one step past it fails, in channel A and in channel B.
 *
 * Equality is made exact in each channel's own arithmetic: the bound is set
 * to the value the channel itself computes for a state (TCP speed, distance,
 * approach velocity), or the value is set to the bound the channel itself
 * derived (eq. 1 and eq. 2 for the joints). "One step past" is the next
 * representable value beyond the bound (double in channel A, long double in
 * channel B). Channel B's distance check gives no value, only a yes/no answer
 * in double (channel_b/proximity.hpp), so it is held to the rule on capsules
 * whose distance is exact in binary: at the bound it answers clear, and past
 * it by the smallest step it can see it answers within (one unit in the last
 * place of the reach for its exact end-point test, MPR's boundary tolerance
 * for its search).
 */
#include <cmath>
#include <limits>

#include "channel_a/checks.hpp"
#include "channel_b/monitor.hpp"
#include "channel_b/proximity.hpp"
#include "firmware/adapt/channel_adapters.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace {

// ---- each channel on its own parameters ----------------------------------------

cha::Params params_a(const plc::CellConfig& cell = testcells::shipped()) {
  return plc::to_channel_a(cell);
}

chb::Config config_b(const plc::CellConfig& cell = testcells::shipped()) {
  return plc::to_channel_b(cell);
}

cha::CheckResult run_a(const cha::Params& p, const cha::JointState& s) {
  cha::Checker checker;
  assert_true(checker.init(p));
  return checker.evaluate(s);
}

chb::Verdict run_b(const chb::Config& c, const chb::Motion& m) {
  chb::Monitor monitor;
  assert_true(monitor.configure(c));
  return monitor.judge(m);
}

cha::DerivedLimits limits_of_a() {
  cha::Checker checker;
  assert_true(checker.init(params_a()));
  return checker.limits();
}

chb::Bounds bounds_of_b() {
  chb::Monitor monitor;
  assert_true(monitor.configure(config_b()));
  return monitor.bounds();
}

double past_a(double bound) {
  return std::nextafter(bound, std::numeric_limits<double>::infinity());
}

chb::real past_b(chb::real bound) {
  return std::nextafter(bound, std::numeric_limits<chb::real>::infinity());
}

double below_a(double bound) {
  return std::nextafter(bound, 0.0);
}

chb::real below_b(chb::real bound) {
  return std::nextafter(bound, 0.0L);
}

// ---- the states ------------------------------------------------------------------

/// The shipped cell at q = 0 with joints 1, 2 and 5 turning: the TCP at about 1.2 m/s.
constexpr double kRates_rad_s[plc::kJointCount] = {0.6, 0.5, 0.0, 0.0, 0.4, 0.0};

cha::JointState moving_a() {
  cha::JointState s;
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    s.qd_rad_s(static_cast<Eigen::Index>(k)) = kRates_rad_s[k];
  }
  return s;
}

chb::Motion moving_b() {
  chb::Motion m;
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    m.rate_rad_s[k] = static_cast<chb::real>(kRates_rad_s[k]);
  }
  return m;
}

/// The operator's axis at (x, 0) in the world, whatever the pose (see
/// test_checks.cpp): at q = 0 the base column's top is 0.65 m from it less
/// than x, and joint 2 alone moves the elbow straight at it.
plc::CellConfig operator_at_x(double x_m) {
  plc::CellConfig c = testcells::shipped();
  c.op.offset_frame = plc::OffsetFrame::kWorld;
  c.op.offset_m = {x_m - 1.12, -0.1, 0.0};
  return c;
}

constexpr double kElbowRate_rad_s = 1.2;  // joint 2: the elbow at about 1.16 m/s towards x

cha::JointState elbow_towards_operator_a() {
  cha::JointState s;
  s.qd_rad_s(1) = kElbowRate_rad_s;
  return s;
}

chb::Motion elbow_towards_operator_b() {
  chb::Motion m;
  m.rate_rad_s[1] = static_cast<chb::real>(kElbowRate_rad_s);
  return m;
}

/// Report which channel broke the rule, then fail.
void expect(bool channel_a_ok, bool channel_b_ok, bool expected, const char* what) {
  if (channel_a_ok != expected || channel_b_ok != expected) {
    print_error("%s: channel A %s, channel B %s, expected %s\n", what,
                channel_a_ok ? "passes" : "fails", channel_b_ok ? "passes" : "fails",
                expected ? "pass" : "fail");
    fail();
  }
}

// ---- TCP speed -------------------------------------------------------------------

void a_tcp_speed_exactly_at_its_bound_passes_in_both_channels(void** /*state*/) {
  cha::Params pa = params_a();
  const double va = run_a(pa, moving_a()).tcp_speed_m_s;
  pa.tcp_speed_max_m_s = va;
  const cha::CheckResult ra = run_a(pa, moving_a());
  assert_true(ra.tcp_speed_m_s == va);  // the value did not move with its bound

  chb::Config cb = config_b();
  const chb::real vb = run_b(cb, moving_b()).tcp_speed_m_s;
  cb.task.tcp_speed_max_m_s = vb;
  const chb::Verdict rb = run_b(cb, moving_b());
  assert_true(rb.tcp_speed_m_s == vb);
  expect(ra.tcp_speed_ok, rb.tcp_ok, true, "TCP speed equal to its bound");
}

void a_tcp_speed_one_step_past_its_bound_fails_in_both_channels(void** /*state*/) {
  cha::Params pa = params_a();
  pa.tcp_speed_max_m_s = below_a(run_a(pa, moving_a()).tcp_speed_m_s);
  chb::Config cb = config_b();
  cb.task.tcp_speed_max_m_s = below_b(run_b(cb, moving_b()).tcp_speed_m_s);
  expect(run_a(pa, moving_a()).tcp_speed_ok, run_b(cb, moving_b()).tcp_ok, false,
         "TCP speed one step above its bound");
}

// ---- joint velocity (eq. 1 bounds) ---------------------------------------------------

void a_joint_velocity_exactly_at_its_eq_1_bound_passes_in_both_channels_for_every_joint(
    void** /*state*/) {
  const cha::DerivedLimits la = limits_of_a();
  const chb::Bounds lb = bounds_of_b();
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    for (const double sign : {1.0, -1.0}) {
      cha::JointState s;
      s.qd_rad_s(static_cast<Eigen::Index>(k)) = sign * la.qdot_ub_rad_s[k];
      chb::Motion m;
      m.rate_rad_s[k] = static_cast<chb::real>(sign) * lb.rate_ub_rad_s[k];
      expect(run_a(params_a(), s).joint_vel_ok, run_b(config_b(), m).rate_ok, true,
             "joint velocity equal to its bound");
    }
  }
}

void a_joint_velocity_one_step_past_its_eq_1_bound_fails_in_both_channels_for_every_joint(
    void** /*state*/) {
  const cha::DerivedLimits la = limits_of_a();
  const chb::Bounds lb = bounds_of_b();
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    for (const double sign : {1.0, -1.0}) {
      cha::JointState s;
      s.qd_rad_s(static_cast<Eigen::Index>(k)) = sign * past_a(la.qdot_ub_rad_s[k]);
      chb::Motion m;
      m.rate_rad_s[k] = static_cast<chb::real>(sign) * past_b(lb.rate_ub_rad_s[k]);
      expect(run_a(params_a(), s).joint_vel_ok, run_b(config_b(), m).rate_ok, false,
             "joint velocity one step above its bound");
    }
  }
}

// ---- joint acceleration (eq. 2 bounds) -----------------------------------------------

void a_joint_acceleration_exactly_at_its_eq_2_bound_passes_in_both_channels_for_every_joint(
    void** /*state*/) {
  const cha::DerivedLimits la = limits_of_a();
  const chb::Bounds lb = bounds_of_b();
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    for (const double sign : {1.0, -1.0}) {
      cha::JointState s;
      s.qdd_rad_s2(static_cast<Eigen::Index>(k)) = sign * la.qddot_ub_rad_s2[k];
      chb::Motion m;
      m.accel_rad_s2[k] = static_cast<chb::real>(sign) * lb.accel_ub_rad_s2[k];
      expect(run_a(params_a(), s).joint_acc_ok, run_b(config_b(), m).accel_ok, true,
             "joint acceleration equal to its bound");
    }
  }
}

void a_joint_acceleration_one_step_past_its_eq_2_bound_fails_in_both_channels_for_every_joint(
    void** /*state*/) {
  const cha::DerivedLimits la = limits_of_a();
  const chb::Bounds lb = bounds_of_b();
  for (std::size_t k = 0U; k < plc::kJointCount; ++k) {
    for (const double sign : {1.0, -1.0}) {
      cha::JointState s;
      s.qdd_rad_s2(static_cast<Eigen::Index>(k)) = sign * past_a(la.qddot_ub_rad_s2[k]);
      chb::Motion m;
      m.accel_rad_s2[k] = static_cast<chb::real>(sign) * past_b(lb.accel_ub_rad_s2[k]);
      expect(run_a(params_a(), s).joint_acc_ok, run_b(config_b(), m).accel_ok, false,
             "joint acceleration one step above its bound");
    }
  }
}

// ---- approach velocity ---------------------------------------------------------------

void an_approach_velocity_exactly_at_its_bound_passes_in_both_channels(void** /*state*/) {
  cha::Params pa = params_a(operator_at_x(1.5));
  const double va = run_a(pa, elbow_towards_operator_a()).max_approach_m_s;
  assert_true(va > 1.0);
  pa.max_rel_velocity_given = true;
  pa.max_rel_velocity_m_s = va;
  const cha::CheckResult ra = run_a(pa, elbow_towards_operator_a());
  assert_true(ra.max_approach_m_s == va);

  chb::Config cb = config_b(operator_at_x(1.5));
  const chb::real vb = run_b(cb, elbow_towards_operator_b()).max_approach_m_s;
  assert_true(vb > 1.0L);
  cb.task.max_approach_set = true;
  cb.task.max_approach_m_s = vb;
  const chb::Verdict rb = run_b(cb, elbow_towards_operator_b());
  assert_true(rb.max_approach_m_s == vb);
  expect(ra.rel_vel_ok, rb.approach_ok, true, "approach velocity equal to its bound");
}

void an_approach_velocity_one_step_past_its_bound_fails_in_both_channels(void** /*state*/) {
  cha::Params pa = params_a(operator_at_x(1.5));
  pa.max_rel_velocity_given = true;
  pa.max_rel_velocity_m_s = below_a(run_a(pa, elbow_towards_operator_a()).max_approach_m_s);
  chb::Config cb = config_b(operator_at_x(1.5));
  cb.task.max_approach_set = true;
  cb.task.max_approach_m_s = below_b(run_b(cb, elbow_towards_operator_b()).max_approach_m_s);
  expect(run_a(pa, elbow_towards_operator_a()).rel_vel_ok,
         run_b(cb, elbow_towards_operator_b()).approach_ok, false,
         "approach velocity one step above its bound");
}

// ---- minimum distance: channel A's value -----------------------------------------------

void a_distance_exactly_at_its_bound_passes_in_channel_a(void** /*state*/) {
  cha::Params p = params_a(operator_at_x(1.2));
  const double d = run_a(p, cha::JointState{}).min_distance_m;
  assert_true(d > 0.0);
  p.min_distance_given = true;
  p.min_distance_m = d;
  const cha::CheckResult r = run_a(p, cha::JointState{});
  assert_true(r.min_distance_m == d);
  assert_true(r.rel_dist_ok);
}

void a_distance_one_step_below_its_bound_fails_in_channel_a(void** /*state*/) {
  cha::Params p = params_a(operator_at_x(1.2));
  p.min_distance_given = true;
  p.min_distance_m = past_a(run_a(p, cha::JointState{}).min_distance_m);
  assert_false(run_a(p, cha::JointState{}).rel_dist_ok);
}

// ---- minimum distance: channel B's answer on capsules exact in binary --------------------

/// A monitored capsule (radius 0.125 m) along x whose end is 0.625 m from
/// the operator's capsule (radius 0.25 m) core: 3-4-5 scaled by 1/8, so the
/// distance is 0.25 m exactly in binary. Three placements, so that each way
/// channel B's end test measures (to the segment's inside, past its far end,
/// before its near end) meets the bound exactly.
struct EndCase {
  const char* where;
  chb::Capsule link;
  chb::Capsule person;
};
const EndCase kEndCases[] = {
    {"beside the operator's side",
     {{0.0L, 0.0L, 0.5L}, {1.0L, 0.0L, 0.5L}, 0.125L},
     {{1.375L, 0.5L, 0.0L}, {1.375L, 0.5L, 1.75L}, 0.25L}},
    {"beside the operator's head",
     {{0.0L, 0.0L, 1.75L}, {1.0L, 0.0L, 1.75L}, 0.125L},
     {{1.375L, 0.5L, 0.0L}, {1.375L, 0.5L, 1.75L}, 0.25L}},
    {"beside the operator's head, the link the other way round",
     {{1.0L, 0.0L, 1.75L}, {0.0L, 0.0L, 1.75L}, 0.125L},
     {{1.375L, 0.5L, 0.0L}, {1.375L, 0.5L, 1.75L}, 0.25L}},
};
constexpr chb::real kEndDistance_m = 0.25L;

/// A monitored capsule along x at height 0.5 m and the operator's axis at
/// (0, 1) crossing above it: the closest points are inside both segments,
/// 1 m apart; radii 0.25 m each, so the distance is 0.5 m exactly.
const chb::Capsule kLinkAcross{{-1.0L, 0.0L, 0.5L}, {1.0L, 0.0L, 0.5L}, 0.25L};
const chb::Capsule kOperatorAcross{{0.0L, 1.0L, 0.0L}, {0.0L, 1.0L, 1.75L}, 0.25L};
constexpr chb::real kAcrossDistance_m = 0.5L;

/// The least margin above @p margin_m that channel B's double arithmetic
/// tells apart from it: the reach (both radii and the margin, in double)
/// grows by one unit in its last place.
chb::real next_margin_seen(const chb::Capsule& a, const chb::Capsule& b, chb::real margin_m) {
  const auto reach = [&](double m) {
    return static_cast<double>(a.radius_m) + (static_cast<double>(b.radius_m) + m);
  };
  auto m = static_cast<double>(margin_m);
  const double at = reach(m);
  for (int i = 0; i < 64 && !(reach(m) > at); ++i) {
    m = std::nextafter(m, 1.0);
  }
  return static_cast<chb::real>(m);
}

void a_distance_exactly_at_its_bound_at_a_capsule_end_passes_in_channel_b(void** /*state*/) {
  for (const EndCase& c : kEndCases) {
    chb::SettledBy by = chb::SettledBy::kInput;
    if (chb::capsules_within(c.link, c.person, kEndDistance_m, &by) != chb::Proximity::kClear) {
      print_error("distance equal to min_distance at a capsule end %s: not clear (settled by %d)\n",
                  c.where, static_cast<int>(by));
      fail();
    }
  }
}

void a_distance_one_step_below_its_bound_at_a_capsule_end_fails_in_channel_b(void** /*state*/) {
  for (const EndCase& c : kEndCases) {
    const chb::real margin = next_margin_seen(c.link, c.person, kEndDistance_m);
    assert_true(margin > kEndDistance_m);
    chb::SettledBy by = chb::SettledBy::kInput;
    if (chb::capsules_within(c.link, c.person, margin, &by) != chb::Proximity::kWithin ||
        by != chb::SettledBy::kEnds) {
      print_error(
          "distance one step below min_distance at a capsule end %s: not within by the "
          "end test (settled by %d)\n",
          c.where, static_cast<int>(by));
      fail();
    }
  }
}

void a_distance_exactly_at_its_bound_between_capsule_interiors_passes_in_channel_b(
    void** /*state*/) {
  assert_int_equal(
      static_cast<int>(chb::capsules_within(kLinkAcross, kOperatorAcross, kAcrossDistance_m)),
      static_cast<int>(chb::Proximity::kClear));
  assert_int_equal(
      static_cast<int>(chb::mpr_within(kLinkAcross, kOperatorAcross, kAcrossDistance_m)),
      static_cast<int>(chb::Proximity::kClear));
}

void a_distance_below_its_bound_by_the_mpr_tolerance_fails_in_channel_b(void** /*state*/) {
  const chb::real margin = kAcrossDistance_m + static_cast<chb::real>(chb::kMprTolerance_m);
  chb::SettledBy by = chb::SettledBy::kInput;
  assert_int_equal(
      static_cast<int>(chb::capsules_within(kLinkAcross, kOperatorAcross, margin, &by)),
      static_cast<int>(chb::Proximity::kWithin));
  assert_int_equal(static_cast<int>(by), static_cast<int>(chb::SettledBy::kSearch));
  for (const EndCase& c : kEndCases) {
    assert_int_equal(
        static_cast<int>(chb::mpr_within(
            c.link, c.person, kEndDistance_m + static_cast<chb::real>(chb::kMprTolerance_m))),
        static_cast<int>(chb::Proximity::kWithin));
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_tcp_speed_exactly_at_its_bound_passes_in_both_channels),
      cmocka_unit_test(a_tcp_speed_one_step_past_its_bound_fails_in_both_channels),
      cmocka_unit_test(
          a_joint_velocity_exactly_at_its_eq_1_bound_passes_in_both_channels_for_every_joint),
      cmocka_unit_test(
          a_joint_velocity_one_step_past_its_eq_1_bound_fails_in_both_channels_for_every_joint),
      cmocka_unit_test(
          a_joint_acceleration_exactly_at_its_eq_2_bound_passes_in_both_channels_for_every_joint),
      cmocka_unit_test(
          a_joint_acceleration_one_step_past_its_eq_2_bound_fails_in_both_channels_for_every_joint),
      cmocka_unit_test(an_approach_velocity_exactly_at_its_bound_passes_in_both_channels),
      cmocka_unit_test(an_approach_velocity_one_step_past_its_bound_fails_in_both_channels),
      cmocka_unit_test(a_distance_exactly_at_its_bound_passes_in_channel_a),
      cmocka_unit_test(a_distance_one_step_below_its_bound_fails_in_channel_a),
      cmocka_unit_test(a_distance_exactly_at_its_bound_at_a_capsule_end_passes_in_channel_b),
      cmocka_unit_test(a_distance_one_step_below_its_bound_at_a_capsule_end_fails_in_channel_b),
      cmocka_unit_test(
          a_distance_exactly_at_its_bound_between_capsule_interiors_passes_in_channel_b),
      cmocka_unit_test(a_distance_below_its_bound_by_the_mpr_tolerance_fails_in_channel_b),
  };
  return cmocka_run_group_tests_name("every bound is inclusive, in both channels", tests, nullptr,
                                     nullptr);
}

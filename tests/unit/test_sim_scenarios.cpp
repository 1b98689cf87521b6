/**
 * @file test_sim_scenarios.cpp
 * @brief Every scenario of sim/scenarios/ against both PLC channels in
 * virtual time (the --fast path, called as a library function): each gives
 * its expected outcome; per scenario what it stands for (the first violating
 * cycle trips, the robot stops within stop_time_s, torque comes back); runs
 * are deterministic; the scenario reader refuses what it does not understand.
 */
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/runner.hpp"
#include "sim/scenario.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/sim_fixtures.hpp"

namespace {

using simtest::run;
using simtest::scenario;

/// The STO pair's state bytes (ICD SRDO 1, byte 1).
constexpr std::uint8_t kRun = canp::state_byte(canp::PlcState::kRun);
constexpr std::uint8_t kTripped = canp::state_byte(canp::PlcState::kTripped);
constexpr std::uint8_t kStartup = canp::state_byte(canp::PlcState::kStartup);

constexpr double kStopTime_s = 0.35;

/// Rows index of a cycle.
const sim::CycleRow& row(const sim::RunResult& r, std::uint32_t cycle) {
  assert_true(cycle < r.rows.size());
  return r.rows[cycle];
}

void expect_trip(const sim::RunResult& r, const char* check) {
  assert_true(r.matches);
  assert_true(r.observed.tripped);
  assert_string_equal(r.observed.trip_check.c_str(), check);
  assert_int_equal(r.observed.check_first_cycle, r.observed.trip_cycle);
  assert_true(r.observed.stopped);
  assert_true(r.observed.stop_s <= kStopTime_s);
}

void every_scenario_file_gives_its_expected_outcome(void** /*state*/) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator{"sim/scenarios"}) {
    if (e.path().extension() == ".toml") {
      names.push_back(e.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  assert_true(names.size() >= 9U);
  int failed = 0;
  for (const std::string& n : names) {
    const sim::Scenario s = scenario(n);
    sim::RunOptions opt;
    const sim::RunResult r = sim::run_fast(simtest::cell_of(s), s, opt);
    std::printf("%s\n", r.ran ? r.summary.c_str() : r.error.c_str());
    failed += r.ran && r.matches ? 0 : 1;
  }
  assert_int_equal(failed, 0);
}

void nominal_strokes_at_1_2_m_s_never_trip(void** /*state*/) {
  const sim::RunResult r = run(scenario("nominal_strokes"));
  assert_true(r.matches);
  assert_false(r.observed.tripped);
  assert_true(r.observed.peak_tcp_speed_m_s > 1.15 && r.observed.peak_tcp_speed_m_s < 1.30);
  assert_true(r.observed.min_distance_m > 0.455);
  assert_true(r.rows.back().torque);
  assert_int_equal(r.rows.back().sto_state, kRun);
}

void a_tcp_over_speed_trips_on_the_first_cycle_above_1_3_m_s(void** /*state*/) {
  const sim::RunResult r = run(scenario("tcp_overspeed"));
  expect_trip(r, "tcp_speed");
  const std::uint32_t c = r.observed.trip_cycle;
  assert_true(row(r, c).tcp_speed_m_s > 1.30);
  for (std::uint32_t i = 0U; i < c; ++i) {
    assert_true(r.rows[i].tcp_speed_m_s <= 1.30);
  }
  assert_true(r.rows[c].torque);        // the violating sample itself was taken with torque
  assert_false(r.rows[c + 1U].torque);  // by the next cycle the drives have it off
}

void pulling_the_gun_back_to_the_body_trips_min_distance(void** /*state*/) {
  const sim::RunResult r = run(scenario("min_distance"));
  expect_trip(r, "min_distance");
  const std::uint32_t c = r.observed.trip_cycle;
  assert_true(row(r, c).min_distance_m < 0.455);
  assert_true(row(r, c - 1U).min_distance_m >= 0.455);
  assert_true(row(r, c).tcp_speed_m_s < 1.30);
}

void an_elbow_swinging_at_the_operator_trips_approach_velocity(void** /*state*/) {
  const sim::Scenario s = scenario("approach_velocity");
  assert_string_equal(s.cell.c_str(), "sim/scenarios/cells/ga_ol_strict_approach.toml");
  const sim::RunResult r = run(s);
  expect_trip(r, "approach_velocity");
  const std::uint32_t c = r.observed.trip_cycle;
  assert_true(row(r, c).max_approach_m_s > 0.60);
  assert_true(row(r, c - 1U).max_approach_m_s <= 0.60);
  assert_true(row(r, c).min_distance_m >= 0.455);
  assert_true(row(r, c).tcp_speed_m_s < 1.30);
}

void joint_4_above_its_bound_trips_joint_velocity(void** /*state*/) {
  const sim::RunResult r = run(scenario("joint_velocity"));
  expect_trip(r, "joint_velocity");
  const std::uint32_t c = r.observed.trip_cycle;
  assert_true(std::fabs(row(r, c).qd_rad_s[3]) > simtest::deg(300.0) - 1e-3);
  assert_true(row(r, c).tcp_speed_m_s < 1.30);
}

void joint_1_jerked_trips_joint_acceleration(void** /*state*/) {
  const sim::RunResult r = run(scenario("joint_acceleration"));
  expect_trip(r, "joint_acceleration");
  // As the drives report it: velocities in whole mrad/s (one step is 14.3 deg/s^2 over T).
  const std::uint32_t c = r.observed.trip_cycle;
  auto sent = [&](std::uint32_t i) { return std::round(row(r, i).qd_rad_s[0] * 1e3) * 1e-3; };
  assert_true((sent(c) - sent(c - 1U)) / 0.004 > simtest::deg(154.9));
  assert_true((sent(c - 1U) - sent(c - 2U)) / 0.004 <= simtest::deg(154.9));
  assert_true(std::fabs(row(r, c).qd_rad_s[0]) < simtest::deg(54.2));
}

void releasing_the_enabling_device_takes_torque_off_without_a_trip(void** /*state*/) {
  const sim::RunResult r = run(scenario("enabling_released"));
  assert_true(r.matches);
  assert_true(r.observed.torque_off_without_trip);
  assert_false(r.observed.tripped);
  // torque back with the device in the middle, no reset, and the teaching went on
  assert_true(r.rows.back().torque);
  for (const sim::CycleRow& x : r.rows) {
    assert_true(x.sto_state == kRun || x.sto_state == kStartup);
  }
}

void after_a_panic_torque_returns_only_through_released(void** /*state*/) {
  const sim::RunResult r = run(scenario("enabling_panic"));
  assert_true(r.matches);
  // Off through the 0.3 s of panic and the 0.1 s straight back in the middle.
  std::size_t longest_off = 0U;
  std::size_t off = 0U;
  for (const sim::CycleRow& x : r.rows) {
    off = x.torque ? 0U : off + 1U;
    longest_off = std::max(longest_off, x.time_s > 0.2 ? off : 0U);
  }
  assert_true(longest_off * 4U >= 400U);
  assert_true(r.rows.back().torque);
  assert_int_equal(r.rows.back().sto_state, kRun);
}

void released_at_speed_the_braking_does_not_latch_a_trip(void** /*state*/) {
  // The arm brakes beyond the eq. (2) bounds while the enabling device
  // withholds torque: torque off, the PLC stays in run.
  const sim::RunResult r = run(scenario("enabling_released_moving"));
  assert_true(r.observed.torque_off_without_trip);
  assert_string_equal(r.observed.off_check.c_str(), "enabling");
  assert_false(r.observed.tripped);
  assert_true(r.matches);
}

void an_emergency_stop_trips_and_stays_tripped(void** /*state*/) {
  const sim::RunResult r = run(scenario("estop"));
  expect_trip(r, "estop");
  assert_int_equal(r.rows.back().sto_state, kTripped);
  assert_false(r.rows.back().torque);
}

void after_a_trip_a_reset_lets_the_teaching_go_on(void** /*state*/) {
  const sim::RunResult r = run(scenario("reset_resume"));
  expect_trip(r, "tcp_speed");
  assert_true(r.observed.resumed);
  assert_false(r.observed.second_trip);
  assert_int_equal(r.rows.back().sto_state, kRun);
  // it moved again after the reset
  double moved = 0.0;
  for (std::size_t i = r.observed.trip_cycle + 200U; i < r.rows.size(); ++i) {
    moved = std::max(moved, r.rows[i].tcp_speed_m_s);
  }
  assert_true(moved > 0.9);
}

void a_run_is_deterministic(void** /*state*/) {
  const sim::Scenario s = scenario("reset_resume");
  const sim::RunResult a = run(s);
  const sim::RunResult b = run(s);
  assert_int_equal(a.rows.size(), b.rows.size());
  for (std::size_t i = 0U; i < a.rows.size(); ++i) {
    for (std::size_t k = 0U; k < sim::kJoints; ++k) {
      assert_true(a.rows[i].q_rad[k] == b.rows[i].q_rad[k]);
    }
    assert_int_equal(a.rows[i].sto_state, b.rows[i].sto_state);
  }
}

void the_reader_refuses_what_it_does_not_understand(void** /*state*/) {
  const std::string head = "name = \"x\"\nexpect = \"no_trip\"\nstart_q_deg = [0, 0, 0, 0, 0, 0]\n";
  const std::string hold = "[[phase]]\nkind = \"hold\"\nduration_s = 0.1\n";
  struct Case {
    std::string text;
    const char* says;
  };
  const std::vector<Case> cases{
      {head + hold + "colour = \"red\"\n", "unknown key"},
      {head + "[[phase]]\nkind = \"hold\"\nduration_s = \"long\"\n", "wrong type"},
      {head + "[[phase]]\nkind = \"hold\"\n", "missing required key"},
      {head + "[[phase]]\nkind = \"dance\"\nduration_s = 1\n", "unknown phase kind"},
      {head + "[[phase]]\nkind = \"hold\"\nduration_s = 1\nspeed_m_s = 1\n", "unknown key"},
      {head + "[[phase]]\nkind = \"hold\"\nduration_s = 1\nenabling = \"half\"\n", "middle"},
      {head, "[[phase]]"},
      {"name = \"x\"\nexpect = \"trip\"\nstart_q_deg = [0, 0, 0, 0, 0, 0]\n" + hold, "check"},
      {"name = \"x\"\nexpect = \"maybe\"\nstart_q_deg = [0, 0, 0, 0, 0, 0]\n" + hold, "expected"},
      {"name = \"x\"\nexpect = \"no_trip\"\nstart_q_deg = [0, 0, 0]\n" + hold, "array length"},
      {head + "[[phase]]\nkind = \"strokes\"\nspeed_m_s = 1\nwaypoints_m = [[1, 2]]\n",
       "[x, y, z]"},
      {head + hold + "[[phase]\n", "not valid TOML"},
  };
  for (const Case& c : cases) {
    sim::Scenario s;
    std::string error;
    assert_false(sim::load_scenario_text(c.text, "bad.toml", s, error));
    if (error.find(c.says) == std::string::npos || error.find("bad.toml") != 0U) {
      print_error("message \"%s\" does not say \"%s\"\n", error.c_str(), c.says);
      fail();
    }
  }
}

void a_dotted_key_deep_enough_to_exhaust_the_parsers_stack_is_refused(void** /*state*/) {
  // 200,000 parts: toml++ 3.3's recursion per part would overflow the stack.
  std::string text = "# a scenario\na";
  for (int i = 0; i < 200000; ++i) {
    text += ".a";
  }
  text += " = 1\n";
  sim::Scenario s;
  std::string error;
  assert_false(sim::load_scenario_text(text, "deep.toml", s, error));
  assert_string_equal(error.c_str(),
                      "deep.toml:2: more than 1024 '.' in the file: a scenario holds far fewer");
}

void a_scenario_with_a_missing_program_file_is_bad_input(void** /*state*/) {
  const std::string text =
      "name = \"x\"\nexpect = \"no_trip\"\nstart_q_deg = [0, 0, 0, 0, 0, 0]\n"
      "[[phase]]\nkind = \"playback\"\nprogram = \"no_such_program.csv\"\n";
  sim::Scenario s;
  std::string error;
  assert_true(sim::load_scenario_text(text, "/tmp/x.toml", s, error));
  const sim::RunResult r = sim::run_fast(testcells::shipped(), s, sim::RunOptions{});
  assert_false(r.ran);
  assert_true(r.error.find("no_such_program.csv") != std::string::npos);
}

void the_summary_says_when_the_drive_took_torque_off_itself(void** /*state*/) {
  sim::Observed o;
  o.drive_torque_losses = 2U;
  o.drive_first_loss_s = 1.5;
  o.drive_first_loss_cause = "srvt_timeout";
  const std::string line = sim::summary_line(scenario("nominal_strokes"), o, false, "why");
  assert_true(line.find("; the drive took torque off itself 2 times, first at 1.500 s "
                        "(srvt_timeout); peak TCP") != std::string::npos);
}

void a_summary_without_a_loss_at_the_drive_does_not_mention_one(void** /*state*/) {
  const std::string line =
      sim::summary_line(scenario("nominal_strokes"), sim::Observed{}, true, "");
  assert_true(line.find("took torque off itself") == std::string::npos);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(every_scenario_file_gives_its_expected_outcome),
      cmocka_unit_test(nominal_strokes_at_1_2_m_s_never_trip),
      cmocka_unit_test(the_summary_says_when_the_drive_took_torque_off_itself),
      cmocka_unit_test(a_summary_without_a_loss_at_the_drive_does_not_mention_one),
      cmocka_unit_test(a_tcp_over_speed_trips_on_the_first_cycle_above_1_3_m_s),
      cmocka_unit_test(pulling_the_gun_back_to_the_body_trips_min_distance),
      cmocka_unit_test(an_elbow_swinging_at_the_operator_trips_approach_velocity),
      cmocka_unit_test(joint_4_above_its_bound_trips_joint_velocity),
      cmocka_unit_test(joint_1_jerked_trips_joint_acceleration),
      cmocka_unit_test(releasing_the_enabling_device_takes_torque_off_without_a_trip),
      cmocka_unit_test(after_a_panic_torque_returns_only_through_released),
      cmocka_unit_test(released_at_speed_the_braking_does_not_latch_a_trip),
      cmocka_unit_test(an_emergency_stop_trips_and_stays_tripped),
      cmocka_unit_test(after_a_trip_a_reset_lets_the_teaching_go_on),
      cmocka_unit_test(a_run_is_deterministic),
      cmocka_unit_test(the_reader_refuses_what_it_does_not_understand),
      cmocka_unit_test(a_dotted_key_deep_enough_to_exhaust_the_parsers_stack_is_refused),
      cmocka_unit_test(a_scenario_with_a_missing_program_file_is_bad_input),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

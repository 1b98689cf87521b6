/**
 * @file test_config_loader.cpp
 * @brief The cell loader accepts the shipped cell and refuses every bad file,
 * naming the key (docs/CONFIG.md).
 */
#include <cstdio>
#include <cstring>

#include "firmware/config/config_loader.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace {

using testcells::deg;

void expect_refused(const char* file, const char* key) {
  plc::CellConfig cell{};
  plc::LoadError error{};
  const bool accepted = plc::load_cell_file(file, cell, error);
  if (accepted) {
    print_error("%s was accepted\n", file);
  }
  assert_false(accepted);
  // The message is "<file>:<line>: <key>: <reason>": the key stands between ": " and ": ".
  char needle[128];
  (void)std::snprintf(needle, sizeof needle, ": %s: ", key);
  if (std::strstr(error.message.data(), needle) == nullptr) {
    print_error("message \"%s\" does not name %s\n", error.message.data(), key);
    fail();
  }
}

void the_shipped_cell_is_accepted(void** /*state*/) {
  plc::CellConfig cell{};
  plc::LoadError error{};
  assert_true(plc::load_cell_file(testcells::kShippedCell, cell, error));
}

void the_shipped_cell_carries_the_papers_limits_in_si_units(void** /*state*/) {
  const plc::CellConfig& c = testcells::shipped();
  assert_near(c.limits.tcp_speed_max_m_s, 1.30, 0.0);
  assert_near(c.limits.stop_time_s, 0.35, 0.0);
  assert_near(c.limits.min_distance_m, 0.455, 0.0);
  assert_near(c.limits.max_rel_velocity_m_s, 1.30, 0.0);
  assert_near(c.robot.qdot_max_rad_s[0], deg(200.0), 0.0);
  assert_near(c.robot.qdot_max_rad_s[5], deg(300.0), 0.0);
  assert_near(c.robot.qddot_max_rad_s2[3], deg(450.0), 0.0);
  assert_near(c.robot.capsule_radius_m[0], 0.25, 0.0);
  assert_near(c.robot.capsule_radius_m[6], 0.075, 0.0);
  assert_near(c.op.radius_m, 0.20, 0.0);
  assert_near(c.op.height_m, 1.80, 0.0);
  assert_near(c.op.offset_m[2], 0.25, 0.0);
}

void dh_angles_are_converted_from_degrees_to_radians(void** /*state*/) {
  const plc::CellConfig& c = testcells::shipped();
  assert_near(c.robot.dh[0].alpha_rad, -std::acos(0.0), 1e-15);
  assert_near(c.robot.dh[1].theta_offset_rad, -std::acos(0.0), 1e-15);
  assert_near(c.robot.q_min_rad[5], deg(-360.0), 0.0);
}

void cycle_times_are_converted_to_microseconds(void** /*state*/) {
  const plc::CellConfig& c = testcells::shipped();
  assert_int_equal(c.cycle.period_us, 4000);
  assert_int_equal(c.cycle.sct_us, 10000);
  assert_int_equal(c.cycle.srvt_us, 2000);
  assert_int_equal(c.cycle.discrepancy_us, 20000);
}

void monitored_capsules_become_a_bit_mask(void** /*state*/) {
  assert_int_equal(testcells::shipped().op.monitored_mask, 0x7U);
}

void interface_names_are_kept_nul_terminated(void** /*state*/) {
  assert_string_equal(testcells::shipped().bus.field.data(), "vcan0");
  assert_string_equal(testcells::shipped().bus.link.data(), "vcan1");
}

void given_optional_limits_are_flagged_as_given(void** /*state*/) {
  assert_true(testcells::shipped().limits.min_distance_given);
  assert_true(testcells::shipped().limits.max_rel_velocity_given);
}

void absent_optional_limits_are_left_for_the_channels_to_derive(void** /*state*/) {
  plc::CellConfig cell{};
  plc::LoadError error{};
  assert_true(plc::load_cell_file("tests/configs/good/ga_ol_defaults.toml", cell, error));
  assert_false(cell.limits.min_distance_given);
  assert_false(cell.limits.max_rel_velocity_given);
}

void a_missing_file_is_refused_naming_the_path(void** /*state*/) {
  plc::CellConfig cell{};
  plc::LoadError error{};
  assert_false(plc::load_cell_file("tests/configs/no_such_file.toml", cell, error));
  assert_non_null(std::strstr(error.message.data(), "tests/configs/no_such_file.toml"));
}

void a_file_that_is_not_toml_is_refused_with_the_parser_line(void** /*state*/) {
  plc::CellConfig cell{};
  plc::LoadError error{};
  assert_false(plc::load_cell_file("tests/configs/bad/not_toml.toml", cell, error));
  assert_non_null(std::strstr(error.message.data(), "not valid TOML"));
  assert_non_null(std::strstr(error.message.data(), "not_toml.toml:46:"));
}

void a_byte_that_is_not_ascii_is_refused_with_its_line(void** /*state*/) {
  plc::CellConfig cell{};
  plc::LoadError error{};
  static const char kText[] = "# caf\xC3\xA9\n[cycle]\n";
  assert_false(plc::load_cell_text(kText, sizeof kText - 1U, "cell.toml", cell, error));
  assert_non_null(std::strstr(error.message.data(), "cell.toml:1: not ASCII (byte 0xC3)"));
}

void a_truncated_table_header_is_refused_not_aborted_on(void** /*state*/) {
  plc::CellConfig cell{};
  plc::LoadError error{};
  // "[," made toml++ 3.3 assert (found by tests/fuzz): it must be a refusal.
  assert_false(plc::load_cell_text("[,", 2U, "cell.toml", cell, error));
  assert_non_null(std::strstr(error.message.data(), "not valid TOML"));
}

void a_refused_file_leaves_the_output_untouched(void** /*state*/) {
  plc::CellConfig cell{};
  cell.cycle.period_us = 1234U;
  plc::LoadError error{};
  assert_false(plc::load_cell_file("tests/configs/bad/period_too_long.toml", cell, error));
  assert_int_equal(cell.cycle.period_us, 1234U);
}

void the_message_gives_the_line_of_the_offending_value(void** /*state*/) {
  plc::CellConfig cell{};
  plc::LoadError error{};
  assert_false(plc::load_cell_file("tests/configs/bad/nan_stop_time.toml", cell, error));
  assert_non_null(std::strstr(error.message.data(), "nan_stop_time.toml:48: limits.stop_time_s: "));
}

#define REFUSED(test_name, file, key)                       \
  void test_name(void** /*state*/) {                        \
    expect_refused("tests/configs/bad/" file ".toml", key); \
  }

REFUSED(an_unknown_table_is_refused, "unknown_table", "extras")
REFUSED(a_misspelt_key_is_refused, "unknown_key_in_cycle", "cycle.period_msec")
REFUSED(a_missing_required_key_is_refused, "missing_sct", "cycle.sct_ms")
REFUSED(a_missing_required_table_is_refused, "missing_limits_table", "limits")
REFUSED(a_string_where_a_number_belongs_is_refused, "string_for_number", "limits.tcp_speed_max_m_s")
REFUSED(a_value_where_a_table_belongs_is_refused, "table_for_robot", "robot")
REFUSED(a_short_array_is_refused, "short_qdot_array", "robot.qdot_max_deg_s")
REFUSED(a_dh_table_of_five_rows_is_refused, "five_dh_rows", "robot.dh")
REFUSED(an_unknown_key_in_a_dh_row_is_refused, "misspelt_dh_key", "robot.dh[2].alfa_deg")
REFUSED(a_nan_is_refused, "nan_stop_time", "limits.stop_time_s")
REFUSED(an_infinity_inside_an_array_is_refused, "inf_joint_limit", "robot.q_max_deg[3]")
REFUSED(a_cycle_period_above_20_ms_is_refused, "period_too_long", "cycle.period_ms")
REFUSED(a_fractional_period_is_refused, "fractional_period", "cycle.period_ms")
REFUSED(an_srvt_longer_than_the_cycle_is_refused, "srvt_beyond_period", "cycle.srvt_ms")
REFUSED(a_negative_capsule_radius_is_refused, "negative_radius", "robot.capsule_radius_m[1]")
REFUSED(a_zero_joint_speed_limit_is_refused, "zero_joint_speed", "robot.qdot_max_deg_s[0]")
REFUSED(an_empty_joint_range_is_refused, "empty_joint_range", "robot.q_max_deg[0]")
REFUSED(a_reference_pose_outside_the_range_is_refused, "reference_outside_range",
        "robot.q_ref_deg[2]")
REFUSED(an_unknown_offset_frame_is_refused, "unknown_offset_frame", "operator.offset_frame")
REFUSED(a_monitored_capsule_above_7_is_refused, "capsule_eight", "operator.monitored_capsules[3]")
REFUSED(a_monitored_capsule_0_is_refused, "capsule_zero", "operator.monitored_capsules[0]")
REFUSED(a_capsule_listed_twice_is_refused, "capsule_twice", "operator.monitored_capsules[2]")
REFUSED(an_operator_of_no_height_is_refused, "zero_operator_height", "operator.height_m")
REFUSED(an_interface_name_over_15_characters_is_refused, "long_interface_name", "bus.field")
REFUSED(a_boolean_inside_a_number_array_is_refused, "boolean_for_number", "robot.tool_m[2]")

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_shipped_cell_is_accepted),
      cmocka_unit_test(the_shipped_cell_carries_the_papers_limits_in_si_units),
      cmocka_unit_test(dh_angles_are_converted_from_degrees_to_radians),
      cmocka_unit_test(cycle_times_are_converted_to_microseconds),
      cmocka_unit_test(monitored_capsules_become_a_bit_mask),
      cmocka_unit_test(interface_names_are_kept_nul_terminated),
      cmocka_unit_test(given_optional_limits_are_flagged_as_given),
      cmocka_unit_test(absent_optional_limits_are_left_for_the_channels_to_derive),
      cmocka_unit_test(a_missing_file_is_refused_naming_the_path),
      cmocka_unit_test(a_file_that_is_not_toml_is_refused_with_the_parser_line),
      cmocka_unit_test(a_byte_that_is_not_ascii_is_refused_with_its_line),
      cmocka_unit_test(a_truncated_table_header_is_refused_not_aborted_on),
      cmocka_unit_test(a_refused_file_leaves_the_output_untouched),
      cmocka_unit_test(the_message_gives_the_line_of_the_offending_value),
      cmocka_unit_test(an_unknown_table_is_refused),
      cmocka_unit_test(a_misspelt_key_is_refused),
      cmocka_unit_test(a_missing_required_key_is_refused),
      cmocka_unit_test(a_missing_required_table_is_refused),
      cmocka_unit_test(a_string_where_a_number_belongs_is_refused),
      cmocka_unit_test(a_value_where_a_table_belongs_is_refused),
      cmocka_unit_test(a_short_array_is_refused),
      cmocka_unit_test(a_dh_table_of_five_rows_is_refused),
      cmocka_unit_test(an_unknown_key_in_a_dh_row_is_refused),
      cmocka_unit_test(a_nan_is_refused),
      cmocka_unit_test(an_infinity_inside_an_array_is_refused),
      cmocka_unit_test(a_cycle_period_above_20_ms_is_refused),
      cmocka_unit_test(a_fractional_period_is_refused),
      cmocka_unit_test(an_srvt_longer_than_the_cycle_is_refused),
      cmocka_unit_test(a_negative_capsule_radius_is_refused),
      cmocka_unit_test(a_zero_joint_speed_limit_is_refused),
      cmocka_unit_test(an_empty_joint_range_is_refused),
      cmocka_unit_test(a_reference_pose_outside_the_range_is_refused),
      cmocka_unit_test(an_unknown_offset_frame_is_refused),
      cmocka_unit_test(a_monitored_capsule_above_7_is_refused),
      cmocka_unit_test(a_monitored_capsule_0_is_refused),
      cmocka_unit_test(a_capsule_listed_twice_is_refused),
      cmocka_unit_test(an_operator_of_no_height_is_refused),
      cmocka_unit_test(an_interface_name_over_15_characters_is_refused),
      cmocka_unit_test(a_boolean_inside_a_number_array_is_refused),
  };
  return cmocka_run_group_tests_name("config loader", tests, nullptr, nullptr);
}

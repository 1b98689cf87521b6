/**
 * @file test_config_loader.cpp
 * @brief The cell loader accepts the shipped cell and refuses every bad file
 * with its reason: the kind of fault, the key, the value and the limit it
 * broke (docs/CONFIG.md).
 */
#include <cstdio>
#include <cstring>
#include <string>

#include "firmware/config/config_loader.hpp"
#include "firmware/config/toml_bound.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace {

using plc::LoadFault;
using testcells::deg;

/// The cell in @p file, which must be accepted.
plc::CellConfig accepted(const char* file) {
  const auto r = plc::load_cell_file(file);
  if (!r) {
    print_error("%s refused: %s\n", file, r.error().message.data());
    fail();
  }
  return r.value();
}

/// @p file must be refused as @p fault on @p key, the message ending in
/// "<key>: <reason>".
void expect_refused(const char* file, LoadFault fault, const char* key, const char* reason) {
  const auto r = plc::load_cell_file(file);
  if (r) {
    print_error("%s was accepted\n", file);
    fail();
  }
  const plc::LoadError& e = r.error();
  char tail[plc::kLoadMessageCapacity];
  (void)std::snprintf(tail, sizeof tail, ": %s: %s", key, reason);
  const std::size_t have = std::strlen(e.message.data());
  const std::size_t want = std::strlen(tail);
  if (have < want || std::strcmp(e.message.data() + (have - want), tail) != 0) {
    print_error("message \"%s\" does not end in \"%s\"\n", e.message.data(), tail);
    fail();
  }
  assert_string_equal(e.key.data(), key);
  assert_int_equal(static_cast<int>(e.fault), static_cast<int>(fault));
}

void the_shipped_cell_is_accepted(void** /*state*/) {
  assert_true(plc::load_cell_file(testcells::kShippedCell).has_value());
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
  const plc::CellConfig cell = accepted("tests/configs/good/ga_ol_defaults.toml");
  assert_false(cell.limits.min_distance_given);
  assert_false(cell.limits.max_rel_velocity_given);
}

void a_missing_file_is_refused_naming_the_path(void** /*state*/) {
  const auto r = plc::load_cell_file("tests/configs/no_such_file.toml");
  assert_false(r.has_value());
  assert_int_equal(static_cast<int>(r.error().fault), static_cast<int>(LoadFault::kCannotOpen));
  assert_string_equal(r.error().message.data(),
                      "tests/configs/no_such_file.toml: No such file or directory");
}

void a_file_that_is_not_toml_is_refused_with_the_parser_line(void** /*state*/) {
  const auto r = plc::load_cell_file("tests/configs/bad/not_toml.toml");
  assert_false(r.has_value());
  assert_int_equal(static_cast<int>(r.error().fault), static_cast<int>(LoadFault::kNotToml));
  assert_int_equal(r.error().line, 46U);
  assert_string_equal(r.error().key.data(), "");
  assert_non_null(std::strstr(r.error().message.data(), "not_toml.toml:46: not valid TOML: "));
}

void a_byte_that_is_not_ascii_is_refused_with_its_line(void** /*state*/) {
  static const char kText[] = "# caf\xC3\xA9\n[cycle]\n";
  const auto r = plc::load_cell_text(kText, sizeof kText - 1U, "cell.toml");
  assert_false(r.has_value());
  assert_int_equal(static_cast<int>(r.error().fault), static_cast<int>(LoadFault::kNotAscii));
  assert_int_equal(r.error().line, 1U);
  assert_non_null(std::strstr(r.error().message.data(), "cell.toml:1: not ASCII (byte 0xC3)"));
}

/// A cell text whose line 2 is a key of @p parts dotted parts.
std::string dotted_key_text(std::size_t parts) {
  std::string text = "# a cell\na";
  for (std::size_t i = 1U; i < parts; ++i) {
    text += ".a";
  }
  return text + " = 1\n";
}

void a_dotted_key_deep_enough_to_exhaust_the_parsers_stack_is_refused(void** /*state*/) {
  // 200,000 parts: toml++ 3.3's recursion per part would overflow the stack.
  const std::string text = dotted_key_text(200000U);
  const auto r = plc::load_cell_text(text.data(), text.size(), "cell.toml");
  assert_false(r.has_value());
  assert_int_equal(static_cast<int>(r.error().fault), static_cast<int>(LoadFault::kTooManyDots));
  assert_int_equal(r.error().line, 2U);
  assert_non_null(
      std::strstr(r.error().message.data(),
                  "cell.toml:2: more than 1024 '.' in the file: a cell file holds far fewer"));
}

void a_file_with_exactly_the_bound_of_dots_reaches_the_parser(void** /*state*/) {
  const std::string text = dotted_key_text(plc::kMaxTomlDots + 1U);
  const auto r = plc::load_cell_text(text.data(), text.size(), "cell.toml");
  assert_false(r.has_value());
  assert_int_equal(static_cast<int>(r.error().fault), static_cast<int>(LoadFault::kUnknownKey));
}

void a_file_with_one_dot_more_than_the_bound_is_refused(void** /*state*/) {
  const std::string text = dotted_key_text(plc::kMaxTomlDots + 2U);
  const auto r = plc::load_cell_text(text.data(), text.size(), "cell.toml");
  assert_false(r.has_value());
  assert_int_equal(static_cast<int>(r.error().fault), static_cast<int>(LoadFault::kTooManyDots));
}

void a_truncated_table_header_is_refused_not_aborted_on(void** /*state*/) {
  // "[," made toml++ 3.3 assert (found by tests/fuzz): it must be a refusal.
  const auto r = plc::load_cell_text("[,", 2U, "cell.toml");
  assert_false(r.has_value());
  assert_int_equal(static_cast<int>(r.error().fault), static_cast<int>(LoadFault::kNotToml));
  assert_non_null(std::strstr(r.error().message.data(), "not valid TOML"));
}

void the_message_gives_the_line_of_the_offending_value(void** /*state*/) {
  const auto r = plc::load_cell_file("tests/configs/bad/nan_stop_time.toml");
  assert_false(r.has_value());
  assert_int_equal(r.error().line, 48U);
  assert_non_null(
      std::strstr(r.error().message.data(), "nan_stop_time.toml:48: limits.stop_time_s: "));
}

void a_missing_key_has_no_line_to_give(void** /*state*/) {
  const auto r = plc::load_cell_file("tests/configs/bad/missing_sct.toml");
  assert_false(r.has_value());
  assert_int_equal(r.error().line, 0U);
  assert_string_equal(r.error().message.data(),
                      "tests/configs/bad/missing_sct.toml: cycle.sct_ms: missing required key");
}

#define REFUSED(test_name, file, fault, key, reason)                                  \
  void test_name(void** /*state*/) {                                                  \
    expect_refused("tests/configs/bad/" file ".toml", LoadFault::fault, key, reason); \
  }

REFUSED(an_unknown_table_is_refused_with_the_tables_allowed, "unknown_table", kUnknownKey, "extras",
        "unknown key (allowed here: cycle, bus, robot, limits, operator)")
REFUSED(a_misspelt_key_is_refused_with_the_keys_allowed, "unknown_key_in_cycle", kUnknownKey,
        "cycle.period_msec",
        "unknown key (allowed here: period_ms, sct_ms, srvt_ms, discrepancy_ms)")
REFUSED(a_missing_required_key_is_refused, "missing_sct", kMissingKey, "cycle.sct_ms",
        "missing required key")
REFUSED(a_missing_required_table_is_refused, "missing_limits_table", kMissingTable, "limits",
        "missing required table")
REFUSED(a_string_where_a_number_belongs_is_refused_quoting_it, "string_for_number", kWrongType,
        "limits.tcp_speed_max_m_s", "wrong type: expected a number, got the string \"1.30\"")
REFUSED(a_value_where_a_table_belongs_is_refused_naming_it, "table_for_robot", kWrongType, "robot",
        "wrong type: expected a table, got the integer 5")
REFUSED(a_short_array_is_refused_with_both_lengths, "short_qdot_array", kWrongLength,
        "robot.qdot_max_deg_s", "wrong array length: 5 values, expected 6")
REFUSED(a_dh_table_of_five_rows_is_refused_with_both_lengths, "five_dh_rows", kWrongLength,
        "robot.dh", "wrong array length: 5 values, expected 6")
REFUSED(an_unknown_key_in_a_dh_row_is_refused_with_the_keys_allowed, "misspelt_dh_key", kUnknownKey,
        "robot.dh[2].alfa_deg", "unknown key (allowed here: a_m, alpha_deg, d_m, theta_offset_deg)")
REFUSED(a_nan_is_refused_as_not_finite, "nan_stop_time", kNotFinite, "limits.stop_time_s",
        "not a finite number: nan")
REFUSED(an_infinity_inside_an_array_is_refused_as_not_finite, "inf_joint_limit", kNotFinite,
        "robot.q_max_deg[3]", "not a finite number: inf")
REFUSED(a_cycle_period_above_20_ms_is_refused_with_value_and_range, "period_too_long", kOutOfRange,
        "cycle.period_ms", "25 is out of range [2, 20]")
REFUSED(a_fractional_period_is_refused_quoting_it, "fractional_period", kWrongType,
        "cycle.period_ms", "wrong type: expected a whole number of ms, got the float 4.5")
REFUSED(an_srvt_longer_than_the_cycle_is_refused_naming_the_period, "srvt_beyond_period",
        kOutOfRange, "cycle.srvt_ms", "5 is out of range [1, 4]: at most cycle.period_ms = 4")
REFUSED(an_sct_of_one_period_is_refused_naming_the_period, "sct_of_one_period", kOutOfRange,
        "cycle.sct_ms", "4 is out of range [5, 1000]: more than cycle.period_ms = 4")
REFUSED(a_discrepancy_time_under_three_periods_is_refused_naming_them,
        "discrepancy_under_three_periods", kOutOfRange, "cycle.discrepancy_ms",
        "8 is out of range [12, 1000]: at least 3 x cycle.period_ms = 12")
REFUSED(a_negative_capsule_radius_is_refused_with_value_and_range, "negative_radius", kOutOfRange,
        "robot.capsule_radius_m[1]", "-0.2 is out of range [0, 2]")
REFUSED(a_zero_joint_speed_limit_is_refused_against_an_open_range, "zero_joint_speed", kOutOfRange,
        "robot.qdot_max_deg_s[0]", "0 is out of range (0, 1800]")
REFUSED(a_joint_speed_limit_whose_radians_underflow_to_zero_is_refused,
        "joint_speed_vanishing_in_radians", kOutOfRange, "robot.qdot_max_deg_s[0]",
        "1e-322 is out of range (0, 1800]: in radians it underflows to 0")
REFUSED(a_joint_speed_limit_beyond_the_icds_velocity_field_is_refused,
        "joint_speed_beyond_velocity_field", kOutOfRange, "robot.qdot_max_deg_s[0]",
        "1900 is out of range (0, 1800]")
REFUSED(an_empty_joint_range_is_refused_with_both_ends, "empty_joint_range", kInconsistent,
        "robot.q_max_deg[0]", "-170 must be greater than q_min_deg of the same joint (-170)")
REFUSED(a_reference_pose_outside_the_range_is_refused_with_the_range, "reference_outside_range",
        kInconsistent, "robot.q_ref_deg[2]",
        "95 is outside q_min_deg..q_max_deg of the same joint (-80..80)")
REFUSED(an_unknown_offset_frame_is_refused_quoting_it, "unknown_offset_frame", kBadValue,
        "operator.offset_frame", "unknown frame \"tool\": expected \"flange\" or \"world\"")
REFUSED(a_monitored_capsule_above_7_is_refused_naming_it, "capsule_eight", kOutOfRange,
        "operator.monitored_capsules[3]", "capsule 8 is outside 1..7")
REFUSED(a_monitored_capsule_0_is_refused_naming_it, "capsule_zero", kOutOfRange,
        "operator.monitored_capsules[0]", "capsule 0 is outside 1..7")
REFUSED(a_capsule_listed_twice_is_refused_naming_it, "capsule_twice", kBadValue,
        "operator.monitored_capsules[2]", "capsule 2 listed twice")
REFUSED(an_operator_of_no_height_is_refused_against_an_open_range, "zero_operator_height",
        kOutOfRange, "operator.height_m", "0 is out of range (0, 3]")
REFUSED(an_interface_name_over_15_characters_is_refused_with_its_length, "long_interface_name",
        kBadValue, "bus.field",
        "\"vcan0123456789abc\" has 17 characters: an interface name must have 1 to 15")
REFUSED(a_boolean_inside_a_number_array_is_refused_naming_it, "boolean_for_number", kWrongType,
        "robot.tool_m[2]", "wrong type: expected a number, got the boolean true")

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
      cmocka_unit_test(a_dotted_key_deep_enough_to_exhaust_the_parsers_stack_is_refused),
      cmocka_unit_test(a_file_with_exactly_the_bound_of_dots_reaches_the_parser),
      cmocka_unit_test(a_file_with_one_dot_more_than_the_bound_is_refused),
      cmocka_unit_test(a_truncated_table_header_is_refused_not_aborted_on),
      cmocka_unit_test(the_message_gives_the_line_of_the_offending_value),
      cmocka_unit_test(a_missing_key_has_no_line_to_give),
      cmocka_unit_test(an_unknown_table_is_refused_with_the_tables_allowed),
      cmocka_unit_test(a_misspelt_key_is_refused_with_the_keys_allowed),
      cmocka_unit_test(a_missing_required_key_is_refused),
      cmocka_unit_test(a_missing_required_table_is_refused),
      cmocka_unit_test(a_string_where_a_number_belongs_is_refused_quoting_it),
      cmocka_unit_test(a_value_where_a_table_belongs_is_refused_naming_it),
      cmocka_unit_test(a_short_array_is_refused_with_both_lengths),
      cmocka_unit_test(a_dh_table_of_five_rows_is_refused_with_both_lengths),
      cmocka_unit_test(an_unknown_key_in_a_dh_row_is_refused_with_the_keys_allowed),
      cmocka_unit_test(a_nan_is_refused_as_not_finite),
      cmocka_unit_test(an_infinity_inside_an_array_is_refused_as_not_finite),
      cmocka_unit_test(a_cycle_period_above_20_ms_is_refused_with_value_and_range),
      cmocka_unit_test(a_fractional_period_is_refused_quoting_it),
      cmocka_unit_test(an_srvt_longer_than_the_cycle_is_refused_naming_the_period),
      cmocka_unit_test(an_sct_of_one_period_is_refused_naming_the_period),
      cmocka_unit_test(a_negative_capsule_radius_is_refused_with_value_and_range),
      cmocka_unit_test(a_zero_joint_speed_limit_is_refused_against_an_open_range),
      cmocka_unit_test(a_discrepancy_time_under_three_periods_is_refused_naming_them),
      cmocka_unit_test(a_joint_speed_limit_whose_radians_underflow_to_zero_is_refused),
      cmocka_unit_test(a_joint_speed_limit_beyond_the_icds_velocity_field_is_refused),
      cmocka_unit_test(an_empty_joint_range_is_refused_with_both_ends),
      cmocka_unit_test(a_reference_pose_outside_the_range_is_refused_with_the_range),
      cmocka_unit_test(an_unknown_offset_frame_is_refused_quoting_it),
      cmocka_unit_test(a_monitored_capsule_above_7_is_refused_naming_it),
      cmocka_unit_test(a_monitored_capsule_0_is_refused_naming_it),
      cmocka_unit_test(a_capsule_listed_twice_is_refused_naming_it),
      cmocka_unit_test(an_operator_of_no_height_is_refused_against_an_open_range),
      cmocka_unit_test(an_interface_name_over_15_characters_is_refused_with_its_length),
      cmocka_unit_test(a_boolean_inside_a_number_array_is_refused_naming_it),
  };
  return cmocka_run_group_tests_name("config loader", tests, nullptr, nullptr);
}

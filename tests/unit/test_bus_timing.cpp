/**
 * @file test_bus_timing.cpp
 * @brief Worst-case frame lengths and the Davis et al. (2007) response times.
 */
#include "firmware/tools/bus_timing.hpp"
#include "tests/support/cmocka.hpp"

namespace {

void a_standard_frame_is_55_plus_10_bits_per_byte_worst_case(void** /*state*/) {
  for (std::uint8_t n = 0U; n <= 8U; ++n) {
    assert_int_equal(canp::worst_case_frame_bits(n, false), 55U + 10U * n);
  }
}

void an_extended_frame_is_80_plus_10_bits_per_byte_worst_case(void** /*state*/) {
  assert_int_equal(canp::worst_case_frame_bits(0U, true), 80U);
  assert_int_equal(canp::worst_case_frame_bits(8U, true), 160U);
}

void a_lone_message_responds_in_its_own_transmission_time(void** /*state*/) {
  const canp::BusMessage m{0x100U, 8U, false, 1000U, 1000U, 0U, "m"};
  canp::ResponseTime r;
  assert_true(canp::analyse_response_times(&m, 1U, 1000000U, &r));
  assert_true(r.converged);
  assert_int_equal(r.worst_ns, 135000U);
  assert_int_equal(r.instances, 1U);
}

void the_highest_priority_waits_for_the_longest_lower_frame(void** /*state*/) {
  const canp::BusMessage m[] = {{0x100U, 0U, false, 1000U, 1000U, 0U, "high"},
                                {0x200U, 8U, false, 1000U, 1000U, 0U, "low"}};
  canp::ResponseTime r[2];
  assert_true(canp::analyse_response_times(m, 2U, 1000000U, r));
  assert_int_equal(r[0].worst_ns, (135U + 55U) * 1000U);  // blocked by "low", then sent
  assert_int_equal(r[1].worst_ns, (55U + 135U) * 1000U);  // waits for "high" once
}

void jitter_adds_to_the_response_and_the_interference(void** /*state*/) {
  // "high" released with 60 us jitter: "low" may meet two of its instances.
  const canp::BusMessage m[] = {{0x100U, 0U, false, 100U, 100U, 60U, "high"},
                                {0x200U, 0U, false, 1000U, 1000U, 0U, "low"}};
  canp::ResponseTime r[2];
  assert_true(canp::analyse_response_times(m, 2U, 1000000U, r));
  assert_int_equal(r[0].worst_ns, (60U + 55U + 55U) * 1000U);
  assert_int_equal(r[1].worst_ns, (55U + 55U + 55U) * 1000U);
}

void an_overloaded_bus_has_no_bounded_response(void** /*state*/) {
  const canp::BusMessage m[] = {{0x100U, 8U, false, 200U, 200U, 0U, "a"},
                                {0x200U, 8U, false, 200U, 200U, 0U, "b"}};
  canp::ResponseTime r[2];
  assert_true(canp::analyse_response_times(m, 2U, 1000000U, r));
  assert_false(r[1].converged);
  assert_false(r[1].meets(200U));
}

void the_shipped_field_bus_loads_half_a_4_ms_cycle_at_1_mbit(void** /*state*/) {
  canp::BusMessage m[canp::kFieldBusMessages];
  canp::field_bus_messages(4000U, m);
  assert_near(canp::bus_load(m, canp::kFieldBusMessages, 1000000U), 0.5, 1e-12);
  assert_near(canp::bus_load(m, canp::kFieldBusMessages, 500000U), 1.0, 1e-12);
}

void the_shipped_field_bus_meets_every_deadline_at_1_mbit(void** /*state*/) {
  canp::BusMessage m[canp::kFieldBusMessages];
  canp::field_bus_messages(4000U, m);
  canp::ResponseTime r[canp::kFieldBusMessages];
  assert_true(canp::analyse_response_times(m, canp::kFieldBusMessages, 1000000U, r));
  for (std::size_t i = 0U; i < canp::kFieldBusMessages; ++i) {
    assert_true(r[i].meets(4000U));
  }
  // The lowest priority (handle inverted) waits for the other 15 frames: 2000 us.
  assert_int_equal(r[canp::kFieldBusMessages - 1U].worst_ns, 2000000U);
}

void a_2_ms_cycle_at_500_kbit_misses_deadlines(void** /*state*/) {
  canp::BusMessage m[canp::kFieldBusMessages];
  canp::field_bus_messages(2000U, m);
  canp::ResponseTime r[canp::kFieldBusMessages];
  assert_true(canp::analyse_response_times(m, canp::kFieldBusMessages, 500000U, r));
  assert_false(r[canp::kFieldBusMessages - 1U].meets(2000U));
}

void duplicate_identifiers_are_refused(void** /*state*/) {
  const canp::BusMessage m[] = {{0x100U, 0U, false, 100U, 100U, 0U, "a"},
                                {0x100U, 0U, false, 100U, 100U, 0U, "b"}};
  canp::ResponseTime r[2];
  assert_false(canp::analyse_response_times(m, 2U, 1000000U, r));
}

void a_bit_rate_that_is_not_a_whole_number_of_ns_is_refused(void** /*state*/) {
  const canp::BusMessage m{0x100U, 0U, false, 100U, 100U, 0U, "a"};
  canp::ResponseTime r;
  assert_false(canp::analyse_response_times(&m, 1U, 333333U, &r));
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_standard_frame_is_55_plus_10_bits_per_byte_worst_case),
      cmocka_unit_test(an_extended_frame_is_80_plus_10_bits_per_byte_worst_case),
      cmocka_unit_test(a_lone_message_responds_in_its_own_transmission_time),
      cmocka_unit_test(the_highest_priority_waits_for_the_longest_lower_frame),
      cmocka_unit_test(jitter_adds_to_the_response_and_the_interference),
      cmocka_unit_test(an_overloaded_bus_has_no_bounded_response),
      cmocka_unit_test(the_shipped_field_bus_loads_half_a_4_ms_cycle_at_1_mbit),
      cmocka_unit_test(the_shipped_field_bus_meets_every_deadline_at_1_mbit),
      cmocka_unit_test(a_2_ms_cycle_at_500_kbit_misses_deadlines),
      cmocka_unit_test(duplicate_identifiers_are_refused),
      cmocka_unit_test(a_bit_rate_that_is_not_a_whole_number_of_ns_is_refused),
  };
  return cmocka_run_group_tests_name("bus timing", tests, nullptr, nullptr);
}

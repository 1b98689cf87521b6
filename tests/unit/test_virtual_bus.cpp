/**
 * @file test_virtual_bus.cpp
 * @brief The virtual bus: broadcast, ordering, latency, filters, every fault
 * hook, injection, error frames, and the virtual clock.
 */
#include "hal/virtual_bus.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/frames.hpp"

namespace {

using testframes::frame;

struct Bench {
  hal::VirtualBus bus{100U};
  hal::VirtualPort* a = bus.attach();
  hal::VirtualPort* b = bus.attach();
  hal::VirtualPort* c = bus.attach();
};

hal::RxFrame must_receive(hal::VirtualPort* p, std::uint32_t timeout_us = 0U) {
  hal::RxFrame rx;
  assert_int_equal(static_cast<int>(p->receive(rx, timeout_us)),
                   static_cast<int>(hal::CanStatus::kOk));
  return rx;
}

void expect_nothing(hal::VirtualPort* p) {
  hal::RxFrame rx;
  assert_int_equal(static_cast<int>(p->receive(rx, 0U)),
                   static_cast<int>(hal::CanStatus::kTimeout));
}

void a_frame_reaches_every_node_but_its_sender(void** /*state*/) {
  Bench t;
  assert_int_equal(static_cast<int>(t.a->send(frame(0x123U, "01"))), 0);
  t.bus.advance_to(100U);
  assert_int_equal(must_receive(t.b).frame.id, 0x123U);
  assert_int_equal(must_receive(t.c).frame.id, 0x123U);
  expect_nothing(t.a);
}

void a_frame_arrives_after_the_bus_latency_and_not_before(void** /*state*/) {
  Bench t;
  t.bus.clock().advance_to(1000U);
  (void)t.a->send(frame(0x123U, "01"));
  t.bus.advance_to(1099U);
  expect_nothing(t.b);
  t.bus.advance_to(1100U);
  assert_int_equal(must_receive(t.b).rx_time_us, 1100U);
}

void a_receive_with_timeout_moves_the_clock_to_the_delivery(void** /*state*/) {
  Bench t;
  (void)t.a->send(frame(0x123U, "01"));
  const hal::RxFrame rx = must_receive(t.b, 500U);
  assert_int_equal(rx.rx_time_us, 100U);
  assert_int_equal(t.bus.clock().now_us(), 100U);
}

void a_receive_that_times_out_moves_the_clock_by_the_timeout(void** /*state*/) {
  Bench t;
  hal::RxFrame rx;
  assert_int_equal(static_cast<int>(t.b->receive(rx, 700U)),
                   static_cast<int>(hal::CanStatus::kTimeout));
  assert_int_equal(t.bus.clock().now_us(), 700U);
}

void simultaneous_frames_are_delivered_in_priority_order(void** /*state*/) {
  Bench t;
  (void)t.a->send(frame(0x110U, "01"));
  (void)t.c->send(frame(0x103U, "02"));
  (void)t.a->send(frame(0x101U, "03"));
  t.bus.advance_to(100U);
  assert_int_equal(must_receive(t.b).frame.id, 0x101U);
  assert_int_equal(must_receive(t.b).frame.id, 0x103U);
  assert_int_equal(must_receive(t.b).frame.id, 0x110U);
}

void an_earlier_frame_goes_first_whatever_its_priority(void** /*state*/) {
  Bench t;
  (void)t.a->send(frame(0x700U, "01"));
  t.bus.clock().advance_to(10U);
  (void)t.a->send(frame(0x001U, "02"));
  t.bus.advance_to(200U);
  assert_int_equal(must_receive(t.b).frame.id, 0x700U);
  assert_int_equal(must_receive(t.b).frame.id, 0x001U);
}

void a_standard_frame_wins_over_an_extended_one_with_the_same_base_id(void** /*state*/) {
  Bench t;
  hal::CanFrame ext = frame(0x123U << 18U, "01");
  ext.flags = hal::kFlagExtended;
  (void)t.a->send(ext);
  (void)t.a->send(frame(0x123U, "02"));
  t.bus.advance_to(100U);
  assert_int_equal(must_receive(t.b).frame.flags, 0U);
  assert_int_equal(must_receive(t.b).frame.flags, hal::kFlagExtended);
}

void frames_of_equal_time_and_id_keep_their_sending_order(void** /*state*/) {
  Bench t;
  (void)t.a->send(frame(0x123U, "01"));
  (void)t.c->send(frame(0x123U, "02"));
  t.bus.advance_to(100U);
  assert_int_equal(must_receive(t.b).frame.data[0], 1U);
  assert_int_equal(must_receive(t.b).frame.data[0], 2U);
}

void a_filter_keeps_out_other_ids_but_not_error_frames(void** /*state*/) {
  Bench t;
  const hal::CanFilter f{0x100U, 0x7F0U};
  assert_int_equal(static_cast<int>(t.b->set_filters(&f, 1U)), 0);
  (void)t.a->send(frame(0x205U, "01"));
  (void)t.a->send(frame(0x105U, "02"));
  hal::CanFrame err;
  err.flags = hal::kFlagError;
  err.id = hal::kErrController;
  assert_true(t.bus.inject(err, 0U));
  t.bus.advance_to(100U);
  assert_int_equal(must_receive(t.b).frame.flags, hal::kFlagError);
  assert_int_equal(must_receive(t.b).frame.id, 0x105U);
  expect_nothing(t.b);
}

void a_filter_keeps_out_an_extended_frame_whose_id_it_matches(void** /*state*/) {
  // As the real ports: a filter is for standard identifiers only.
  Bench t;
  const hal::CanFilter f{0x101U, 0x7FFU};
  assert_int_equal(static_cast<int>(t.b->set_filters(&f, 1U)), 0);
  hal::CanFrame ext = frame(0x101U, "01");
  ext.flags = hal::kFlagExtended;
  (void)t.a->send(ext);
  (void)t.a->send(frame(0x101U, "02"));
  t.bus.advance_to(100U);
  const hal::RxFrame got = must_receive(t.b);
  assert_int_equal(got.frame.flags, 0U);
  assert_int_equal(got.frame.data[0], 0x02U);
  expect_nothing(t.b);
}

void more_filters_than_the_port_holds_are_refused(void** /*state*/) {
  Bench t;
  std::array<hal::CanFilter, hal::kMaxFilters + 1U> f{};
  assert_int_equal(static_cast<int>(t.b->set_filters(f.data(), f.size())),
                   static_cast<int>(hal::CanStatus::kTooManyFilters));
}

void the_drop_hook_loses_only_the_chosen_cob_id(void** /*state*/) {
  Bench t;
  assert_true(t.bus.add_fault(hal::FaultRule{0x103U, hal::FaultKind::kDrop, 0U, 0U, 0U}));
  (void)t.a->send(frame(0x103U, "01"));
  (void)t.a->send(frame(0x104U, "02"));
  t.bus.advance_to(100U);
  assert_int_equal(must_receive(t.b).frame.id, 0x104U);
  expect_nothing(t.b);
  assert_int_equal(t.bus.faults_applied(), 1U);
}

void the_skip_and_count_of_a_hook_choose_which_frames_it_hits(void** /*state*/) {
  Bench t;
  assert_true(t.bus.add_fault(hal::FaultRule{0x103U, hal::FaultKind::kDrop, 0U, 1U, 2U}));
  for (std::uint8_t i = 0U; i < 5U; ++i) {
    hal::CanFrame f = frame(0x103U, "00");
    f.data[0] = i;
    (void)t.a->send(f);
  }
  t.bus.advance_to(100U);
  assert_int_equal(must_receive(t.b).frame.data[0], 0U);
  assert_int_equal(must_receive(t.b).frame.data[0], 3U);
  assert_int_equal(must_receive(t.b).frame.data[0], 4U);
}

void the_delay_hook_delivers_late_by_its_parameter(void** /*state*/) {
  Bench t;
  assert_true(t.bus.add_fault(hal::FaultRule{0x103U, hal::FaultKind::kDelay, 2500U, 0U, 0U}));
  (void)t.a->send(frame(0x103U, "01"));
  t.bus.advance_to(2599U);
  expect_nothing(t.b);
  t.bus.advance_to(2600U);
  assert_int_equal(must_receive(t.b).rx_time_us, 2600U);
}

void the_duplicate_hook_delivers_twice(void** /*state*/) {
  Bench t;
  assert_true(t.bus.add_fault(hal::FaultRule{0x103U, hal::FaultKind::kDuplicate, 50U, 0U, 1U}));
  (void)t.a->send(frame(0x103U, "01"));
  t.bus.advance_to(1000U);
  assert_int_equal(must_receive(t.b).rx_time_us, 100U);
  assert_int_equal(must_receive(t.b).rx_time_us, 150U);
  expect_nothing(t.b);
}

void the_reorder_hook_lets_the_next_frame_overtake(void** /*state*/) {
  Bench t;
  assert_true(t.bus.add_fault(hal::FaultRule{0x103U, hal::FaultKind::kReorder, 0U, 0U, 1U}));
  (void)t.a->send(frame(0x103U, "01"));
  (void)t.a->send(frame(0x104U, "02"));
  t.bus.advance_to(1000U);
  assert_int_equal(must_receive(t.b).frame.id, 0x104U);
  assert_int_equal(must_receive(t.b).frame.id, 0x103U);
}

void the_flip_bit_hook_inverts_exactly_one_data_bit(void** /*state*/) {
  Bench t;
  assert_true(t.bus.add_fault(hal::FaultRule{0x103U, hal::FaultKind::kFlipBit, 13U, 0U, 0U}));
  (void)t.a->send(frame(0x103U, "0000"));
  t.bus.advance_to(100U);
  const hal::RxFrame rx = must_receive(t.b);
  assert_int_equal(rx.frame.data[0], 0x00U);
  assert_int_equal(rx.frame.data[1], 0x20U);
}

void an_injected_frame_reaches_every_node_at_its_time(void** /*state*/) {
  Bench t;
  assert_true(t.bus.inject(frame(0x555U, "AA"), 300U));
  t.bus.advance_to(300U);
  assert_int_equal(must_receive(t.a).rx_time_us, 300U);
  assert_int_equal(must_receive(t.b).frame.id, 0x555U);
  assert_int_equal(must_receive(t.c).frame.id, 0x555U);
}

void a_bus_off_error_frame_stops_sending_until_restarted(void** /*state*/) {
  Bench t;
  hal::CanFrame err;
  err.flags = hal::kFlagError;
  err.id = hal::kErrBusOff;
  assert_true(t.bus.inject(err, 0U));
  t.bus.advance_to(0U);
  assert_true(t.b->health().bus_off);
  assert_int_equal(static_cast<int>(t.b->send(frame(0x123U, "01"))),
                   static_cast<int>(hal::CanStatus::kBusOff));
  err.id = hal::kErrRestarted;
  assert_true(t.bus.inject(err, 0U));
  t.bus.advance_to(0U);
  assert_false(t.b->health().bus_off);
  assert_int_equal(t.b->health().error_frames, 2U);
}

void a_full_receive_queue_counts_what_it_loses(void** /*state*/) {
  Bench t;
  for (std::size_t i = 0U; i < hal::kNodeQueueFrames + 3U; ++i) {
    (void)t.a->send(frame(0x123U, "01"));
    t.bus.advance_to(t.bus.clock().now_us() + 100U);
  }
  assert_int_equal(t.b->queued(), hal::kNodeQueueFrames);
  assert_int_equal(t.b->health().rx_overflows, 3U);
}

void an_overlong_classic_frame_is_refused(void** /*state*/) {
  Bench t;
  hal::CanFrame f = frame(0x123U, "01");
  f.len = 9U;
  assert_int_equal(static_cast<int>(t.a->send(f)), static_cast<int>(hal::CanStatus::kBadFrame));
}

void the_virtual_clock_never_runs_backwards(void** /*state*/) {
  hal::VirtualClock c;
  c.advance_to(50U);
  c.advance_to(20U);
  assert_int_equal(c.now_us(), 50U);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_frame_reaches_every_node_but_its_sender),
      cmocka_unit_test(a_frame_arrives_after_the_bus_latency_and_not_before),
      cmocka_unit_test(a_receive_with_timeout_moves_the_clock_to_the_delivery),
      cmocka_unit_test(a_receive_that_times_out_moves_the_clock_by_the_timeout),
      cmocka_unit_test(simultaneous_frames_are_delivered_in_priority_order),
      cmocka_unit_test(an_earlier_frame_goes_first_whatever_its_priority),
      cmocka_unit_test(a_standard_frame_wins_over_an_extended_one_with_the_same_base_id),
      cmocka_unit_test(frames_of_equal_time_and_id_keep_their_sending_order),
      cmocka_unit_test(a_filter_keeps_out_other_ids_but_not_error_frames),
      cmocka_unit_test(a_filter_keeps_out_an_extended_frame_whose_id_it_matches),
      cmocka_unit_test(more_filters_than_the_port_holds_are_refused),
      cmocka_unit_test(the_drop_hook_loses_only_the_chosen_cob_id),
      cmocka_unit_test(the_skip_and_count_of_a_hook_choose_which_frames_it_hits),
      cmocka_unit_test(the_delay_hook_delivers_late_by_its_parameter),
      cmocka_unit_test(the_duplicate_hook_delivers_twice),
      cmocka_unit_test(the_reorder_hook_lets_the_next_frame_overtake),
      cmocka_unit_test(the_flip_bit_hook_inverts_exactly_one_data_bit),
      cmocka_unit_test(an_injected_frame_reaches_every_node_at_its_time),
      cmocka_unit_test(a_bus_off_error_frame_stops_sending_until_restarted),
      cmocka_unit_test(a_full_receive_queue_counts_what_it_loses),
      cmocka_unit_test(an_overlong_classic_frame_is_refused),
      cmocka_unit_test(the_virtual_clock_never_runs_backwards),
  };
  return cmocka_run_group_tests_name("virtual bus", tests, nullptr, nullptr);
}

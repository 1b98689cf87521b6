/**
 * @file test_no_heap.cpp
 * @brief No heap allocation in either channel's per-cycle path: input stage
 * and checks, over 10,000 cycles, counted by interposing the C allocator
 * (which also catches operator new and allocations inside libccd).
 */
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "channel_a/channel.hpp"
#include "channel_b/channel.hpp"
#include "firmware/adapt/channel_adapters.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define NO_HEAP_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NO_HEAP_UNDER_ASAN 1
#endif
#endif

#ifndef NO_HEAP_UNDER_ASAN
#include "tests/support/counting_malloc.hpp"
#endif

namespace {

void skip_under_asan() {
#ifdef NO_HEAP_UNDER_ASAN
  skip();  // ASan owns the allocator; the normal build runs this test
#endif
}

std::uint64_t allocations() {
#ifndef NO_HEAP_UNDER_ASAN
  return alloccount::allocations;
#else
  return 0U;
#endif
}

void set_counting(bool on) {
#ifndef NO_HEAP_UNDER_ASAN
  alloccount::counting = on;
#else
  (void)on;
#endif
}

void the_counter_sees_an_allocation(void** /*state*/) {
  skip_under_asan();
  const std::uint64_t before = allocations();
  set_counting(true);
  // The control: must be counted (through a volatile pointer, which a
  // compiler may not elide as it may a new/delete pair).
  int* volatile p = new int(3);
  set_counting(false);
  delete p;
  assert_int_equal(allocations() - before, 1U);
}

void ten_thousand_cycles_of_both_channels_allocate_nothing(void** /*state*/) {
  skip_under_asan();
  // Start-up, where allocation is allowed: parameters, limits, stages.
  static cha::ChannelA channel_a;
  static chb::ChannelB channel_b;
  assert_true(channel_a.init(plc::to_channel_a(testcells::shipped())));
  assert_true(channel_b.configure(plc::to_channel_b(testcells::shipped())));

  const std::uint64_t before = allocations();
  set_counting(true);
  int safe_a = 0;
  int safe_b = 0;
  for (int n = 0; n < 10000; ++n) {
    cha::CycleInput in_a;
    chb::Readings in_b;
    for (std::size_t k = 0U; k < 6U; ++k) {
      // A slow sweep of every axis (0.2 rad amplitude, 0.2 rad/s peak), drive
      // velocity consistent with the positions.
      const double t = n * 0.004;
      const double phase = t + static_cast<double>(k);
      const auto pos = static_cast<std::int32_t>(std::lround(200000.0 * std::sin(phase)));
      const auto vel = static_cast<std::int16_t>(std::lround(200.0 * std::cos(phase)));
      in_a.axis[k] = cha::AxisSample{pos, vel};
      in_b.axis[k] = chb::AxisReading{pos, vel};
    }
    in_a.counter = static_cast<std::uint8_t>(n);
    in_b.sequence = static_cast<std::uint8_t>(n);
    in_a.complete = true;
    in_b.all_present = true;
    safe_a += channel_a.cycle(in_a).safe() ? 1 : 0;
    safe_b += channel_b.cycle(in_b).safe() ? 1 : 0;
  }
  set_counting(false);
  std::printf("10000 cycles: %llu allocations; %d and %d cycles judged safe by A and B\n",
              static_cast<unsigned long long>(allocations() - before), safe_a, safe_b);
  assert_int_equal(allocations() - before, 0U);
  // The path ran all the way through, and the motion was judged safe once the
  // input stages had their history (2 cycles for A, 1 for B).
  assert_int_equal(safe_a, 9998);
  assert_int_equal(safe_b, 9999);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_counter_sees_an_allocation),
      cmocka_unit_test(ten_thousand_cycles_of_both_channels_allocate_nothing),
  };
  return cmocka_run_group_tests_name("no heap in the cycle", tests, nullptr, nullptr);
}

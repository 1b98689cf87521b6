/**
 * @file test_linux_clock.cpp
 * @brief The Linux clock's reads: a read that fails reads as 0 and is kept,
 * with the errno of the first failure, for the rest of the process, so that
 * whoever acts on time learns of it after the read (the PLC stops; a port
 * refuses the frames it cannot time). clock_gettime is wrapped
 * (-Wl,--wrap=clock_gettime); each test runs in a process of its own, the
 * failure being kept for the process's life.
 */

#include <cerrno>
#include <ctime>

#include "hal/linux_clock.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/own_process.hpp"

extern "C" int __real_clock_gettime(clockid_t id,
                                    timespec* ts);  // NOLINT(bugprone-reserved-identifier)
extern "C" int __wrap_clock_gettime(clockid_t id,
                                    timespec* ts);  // NOLINT(bugprone-reserved-identifier)

namespace {

/// What the next reads of the wrapped clock do.
enum class Next { kRead, kFail, kBeforeEpoch };
Next g_next = Next::kRead;
int g_errno = EINVAL;

}  // namespace

extern "C" int __wrap_clock_gettime(clockid_t id,
                                    timespec* ts) {  // NOLINT(bugprone-reserved-identifier)
  switch (g_next) {
    case Next::kFail:
      errno = g_errno;
      return -1;
    case Next::kBeforeEpoch:
      errno = EAGAIN;  // left over from an earlier call: not the clock's
      ts->tv_sec = -1;
      ts->tv_nsec = 0;
      return 0;
    case Next::kRead:
      break;
  }
  return __real_clock_gettime(id, ts);
}

namespace {

using testsupport::in_own_process;

void a_clock_read_well_gives_its_time_and_no_failure(void** /*state*/) {
  in_own_process([] {
    std::uint64_t mono_us = 0U;
    std::uint64_t epoch_us = 0U;
    return hal::read_monotonic_us(mono_us) && mono_us > 0U && hal::read_epoch_us(epoch_us) &&
           epoch_us > 1600000000ULL * 1000000ULL && hal::clock_failure() == 0;
  });
}

void a_failed_monotonic_read_reads_as_0_and_is_kept_with_its_errno(void** /*state*/) {
  in_own_process([] {
    g_next = Next::kFail;
    g_errno = EINVAL;
    std::uint64_t t_us = 123U;
    const bool read = hal::read_monotonic_us(t_us);
    return !read && t_us == 0U && hal::clock_failure() == EINVAL &&
           hal::MonotonicClock{}.now_us() == 0U;
  });
}

void a_failed_wall_clock_read_is_kept_as_the_monotonic_clocks_is(void** /*state*/) {
  in_own_process([] {
    g_next = Next::kFail;
    g_errno = EFAULT;
    return hal::epoch_now_us() == 0U && hal::clock_failure() == EFAULT;
  });
}

void the_first_failure_stays_though_later_reads_succeed_or_fail_otherwise(void** /*state*/) {
  in_own_process([] {
    g_next = Next::kFail;
    g_errno = EINVAL;
    std::uint64_t t_us = 0U;
    (void)hal::read_monotonic_us(t_us);
    g_next = Next::kRead;
    const bool good_again = hal::read_monotonic_us(t_us) && t_us > 0U;
    g_next = Next::kFail;
    g_errno = EFAULT;
    (void)hal::read_epoch_us(t_us);
    return good_again && hal::clock_failure() == EINVAL;
  });
}

void a_time_before_the_epoch_is_a_failure_named_eoverflow_not_a_stale_errno(void** /*state*/) {
  in_own_process([] {
    g_next = Next::kBeforeEpoch;
    std::uint64_t t_us = 1U;
    return !hal::read_monotonic_us(t_us) && t_us == 0U && hal::clock_failure() == EOVERFLOW;
  });
}

void a_timer_that_cannot_read_its_clock_gives_a_tick_that_is_not_ok(void** /*state*/) {
  in_own_process([] {
    hal::LinuxPeriodicTimer timer;
    timer.start(0U, 1000U);
    g_next = Next::kFail;
    const hal::TimerTick tick = timer.wait_next();
    return !tick.ok && hal::clock_failure() != 0;
  });
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_clock_read_well_gives_its_time_and_no_failure),
      cmocka_unit_test(a_failed_monotonic_read_reads_as_0_and_is_kept_with_its_errno),
      cmocka_unit_test(a_failed_wall_clock_read_is_kept_as_the_monotonic_clocks_is),
      cmocka_unit_test(the_first_failure_stays_though_later_reads_succeed_or_fail_otherwise),
      cmocka_unit_test(a_time_before_the_epoch_is_a_failure_named_eoverflow_not_a_stale_errno),
      cmocka_unit_test(a_timer_that_cannot_read_its_clock_gives_a_tick_that_is_not_ok),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

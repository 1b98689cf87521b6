/**
 * @file test_socketcan_clock.cpp
 * @brief The SocketCAN port and a clock that cannot be read: the frames of a
 * read whose time cannot be taken are refused (kIoError), not stamped 0,
 * and so are those of every read after any clock read of the process
 * failed, though the clock reads well again. On real vcan, inside
 * `scripts/with-vcan`; clock_gettime is wrapped (-Wl,--wrap=clock_gettime),
 * and each test runs in a process of its own (a failure is kept for the
 * process's life).
 */
#include <unistd.h>

#include <array>
#include <cerrno>
#include <ctime>

#include "hal/linux_clock.hpp"
#include "hal/socketcan_port.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/frames.hpp"
#include "tests/support/own_process.hpp"

extern "C" int __real_clock_gettime(clockid_t id,
                                    timespec* ts);  // NOLINT(bugprone-reserved-identifier)
extern "C" int __wrap_clock_gettime(clockid_t id,
                                    timespec* ts);  // NOLINT(bugprone-reserved-identifier)

namespace {

/// Reads of the wrapped clock left to fail (of @p g_failing), then good again.
int g_fail_reads = 0;
clockid_t g_failing = CLOCK_MONOTONIC;

}  // namespace

extern "C" int __wrap_clock_gettime(clockid_t id,
                                    timespec* ts) {  // NOLINT(bugprone-reserved-identifier)
  if (g_fail_reads > 0 && id == g_failing) {
    --g_fail_reads;
    errno = EINVAL;
    return -1;
  }
  return __real_clock_gettime(id, ts);
}

namespace {

using testsupport::in_own_process;

/// A frame sent on vcan0 and the port's receive of it, with @p fail_reads
/// reads of @p clock failing first. @return the receive's result
hal::BatchResult receive_one_with_failing(clockid_t clock, int fail_reads, std::size_t& got) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rx;
  if (tx.open("vcan0") != hal::CanStatus::kOk || rx.open("vcan0") != hal::CanStatus::kOk ||
      tx.send(testframes::frame(0x300U, "01")) != hal::CanStatus::kOk) {
    return hal::BatchResult{0U, hal::CanStatus::kNotOpen};
  }
  ::usleep(20000U);  // the frame is in the queue
  g_failing = clock;
  g_fail_reads = fail_reads;
  std::array<hal::RxFrame, 4> out{};
  const hal::BatchResult r = rx.receive_batch(out.data(), out.size());
  got = r.count;
  return r;
}

void a_read_whose_monotonic_time_cannot_be_taken_refuses_its_frames(void** /*state*/) {
  in_own_process([] {
    std::size_t got = 99U;
    const hal::BatchResult r = receive_one_with_failing(CLOCK_MONOTONIC, 1, got);
    return r.status == hal::CanStatus::kIoError && got == 0U && hal::clock_failure() == EINVAL;
  });
}

void a_read_whose_wall_clock_offset_cannot_be_taken_refuses_its_frames(void** /*state*/) {
  in_own_process([] {
    std::size_t got = 99U;
    const hal::BatchResult r = receive_one_with_failing(CLOCK_REALTIME, 1, got);
    return r.status == hal::CanStatus::kIoError && got == 0U;
  });
}

void once_a_clock_read_failed_the_frames_of_later_reads_are_refused_though_it_reads_well(
    void** /*state*/) {
  in_own_process([] {
    std::uint64_t t_us = 0U;
    g_failing = CLOCK_MONOTONIC;
    g_fail_reads = 1;
    (void)hal::read_monotonic_us(t_us);  // one read failed, elsewhere in the process
    std::size_t got = 99U;
    const hal::BatchResult r = receive_one_with_failing(CLOCK_MONOTONIC, 0, got);
    return hal::read_monotonic_us(t_us) && r.status == hal::CanStatus::kIoError && got == 0U;
  });
}

void with_every_clock_read_good_the_frame_is_taken(void** /*state*/) {
  in_own_process([] {
    std::size_t got = 0U;
    const hal::BatchResult r = receive_one_with_failing(CLOCK_MONOTONIC, 0, got);
    return r.status == hal::CanStatus::kOk && got == 1U && hal::clock_failure() == 0;
  });
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(with_every_clock_read_good_the_frame_is_taken),
      cmocka_unit_test(a_read_whose_monotonic_time_cannot_be_taken_refuses_its_frames),
      cmocka_unit_test(a_read_whose_wall_clock_offset_cannot_be_taken_refuses_its_frames),
      cmocka_unit_test(
          once_a_clock_read_failed_the_frames_of_later_reads_are_refused_though_it_reads_well),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

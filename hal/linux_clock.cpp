/**
 * @file linux_clock.cpp
 * @brief Monotonic clock and absolute-time periodic timer.
 */
#include "hal/linux_clock.hpp"

#include <atomic>
#include <cerrno>
#include <ctime>

namespace hal {
namespace {

constexpr std::uint64_t kUsPerS = 1000000U;
constexpr std::uint64_t kNsPerUs = 1000U;

// Process-wide: the ports read the clock through their own temporaries.
std::atomic<int> g_first_failure{0};

bool read_us(clockid_t id, std::uint64_t& out_us) {
  timespec ts{};
  const bool read = clock_gettime(id, &ts) == 0;
  if (!read || ts.tv_sec < 0) {
    // errno only when the call failed; a time before the epoch is none.
    const int err = !read && errno != 0 ? errno : EOVERFLOW;
    int none = 0;
    (void)g_first_failure.compare_exchange_strong(none, err, std::memory_order_relaxed);
    out_us = 0U;
    return false;
  }
  out_us = static_cast<std::uint64_t>(ts.tv_sec) * kUsPerS +
           static_cast<std::uint64_t>(ts.tv_nsec) / kNsPerUs;
  return true;
}

}  // namespace

bool read_monotonic_us(std::uint64_t& out_us) {
  return read_us(CLOCK_MONOTONIC, out_us);
}

bool read_epoch_us(std::uint64_t& out_us) {
  return read_us(CLOCK_REALTIME, out_us);
}

int clock_failure() {
  return g_first_failure.load(std::memory_order_relaxed);
}

std::uint64_t MonotonicClock::now_us() const {
  std::uint64_t t_us = 0U;
  (void)read_monotonic_us(t_us);  // a failure is kept for clock_failure()
  return t_us;
}

std::uint64_t epoch_now_us() {
  std::uint64_t t_us = 0U;
  (void)read_epoch_us(t_us);  // as now_us()
  return t_us;
}

void LinuxPeriodicTimer::start(std::uint64_t first_us, std::uint32_t period_us) {
  next_us_ = first_us;
  period_us_ = period_us;
}

TimerTick LinuxPeriodicTimer::wait_next() {
  TimerTick tick;
  if (period_us_ == 0U) {
    return tick;  // not started
  }
  std::uint64_t now = 0U;
  if (!read_monotonic_us(now)) {
    return tick;  // not ok: a release it cannot time
  }
  if (now > next_us_) {
    // Late: release now for the latest period that has begun, count the rest.
    const std::uint64_t behind = (now - next_us_) / period_us_;
    tick.missed = static_cast<std::uint32_t>(behind);
    next_us_ += behind * period_us_;
  }
  const timespec at{static_cast<time_t>(next_us_ / kUsPerS),
                    static_cast<long>((next_us_ % kUsPerS) * kNsPerUs)};
  int rc = EINTR;
  // A signal may interrupt the sleep; resume towards the same absolute time.
  for (int attempt = 0; attempt < 1000 && rc == EINTR; ++attempt) {
    rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr);
  }
  tick.ok = rc == 0;
  tick.deadline_us = next_us_;
  next_us_ += period_us_;
  return tick;
}

}  // namespace hal

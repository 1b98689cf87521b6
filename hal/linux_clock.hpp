/**
 * @file linux_clock.hpp
 * @brief hal::Clock and hal::PeriodicTimer on Linux: CLOCK_MONOTONIC and
 * clock_nanosleep(TIMER_ABSTIME).
 */
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace hal {

/**
 * @brief Read CLOCK_MONOTONIC into @p out_us. @return false when the clock
 * cannot be read (@p out_us then 0); the failure is also kept in
 * clock_failure(), which no later read clears.
 */
[[nodiscard]] bool read_monotonic_us(std::uint64_t& out_us);

/// Read the wall clock (microseconds since 1970) into @p out_us, as read_monotonic_us.
[[nodiscard]] bool read_epoch_us(std::uint64_t& out_us);

/**
 * @brief The errno of the first clock read that failed in this process, or 0.
 * A process whose clock cannot be read can time nothing, and a failed read
 * returns 0, time run backwards: a caller that acts on time asks this after
 * its reads. Safe from any thread.
 */
[[nodiscard]] int clock_failure();

/// CLOCK_MONOTONIC in microseconds; 0 when it cannot be read (clock_failure()).
class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::uint64_t now_us() const override;
};

/// Wall-clock time in microseconds since 1970 (for bus-log timestamps only);
/// 0 when it cannot be read (clock_failure()).
[[nodiscard]] std::uint64_t epoch_now_us();

/// Absolute-time periodic releases on CLOCK_MONOTONIC.
class LinuxPeriodicTimer final : public PeriodicTimer {
 public:
  void start(std::uint64_t first_us, std::uint32_t period_us) override;
  [[nodiscard]] TimerTick wait_next() override;

 private:
  std::uint64_t next_us_{0U};
  std::uint32_t period_us_{0U};
};

}  // namespace hal

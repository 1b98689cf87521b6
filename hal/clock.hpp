/**
 * @file clock.hpp
 * @brief Time for the layers that may have it (never the channels' core logic,
 * which receives time as a parameter): a monotonic clock and a periodic timer.
 */
#pragma once

#include <cstdint>

namespace hal {

/// A monotonic clock in microseconds.
class Clock {
 public:
  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  Clock(Clock&&) = delete;
  Clock& operator=(Clock&&) = delete;
  virtual ~Clock() = default;
  [[nodiscard]] virtual std::uint64_t now_us() const = 0;
};

/**
 * @brief A clock that moves only when its owner moves it: the virtual bus's
 * time, or on the target the time of one pass of the loop, read from the
 * counter once and seen by every reader of that pass (a read of the counter
 * is cheap on a core but a system call under an emulator).
 */
class VirtualClock final : public Clock {
 public:
  [[nodiscard]] std::uint64_t now_us() const override { return now_us_; }
  /// Move forward to @p t_us (never backwards).
  void advance_to(std::uint64_t t_us) {
    if (t_us > now_us_) {
      now_us_ = t_us;
    }
  }

 private:
  std::uint64_t now_us_{0U};
};

/// Outcome of one periodic wait.
struct TimerTick {
  std::uint64_t deadline_us{0U};  ///< the release time this tick stands for
  std::uint32_t missed{0U};       ///< periods skipped because the caller was late
  bool ok{false};                 ///< false: the wait itself failed
};

/**
 * @brief Releases at absolute times start + n * period, so that lateness in one
 * cycle does not shift the next (no drift).
 */
class PeriodicTimer {
 public:
  PeriodicTimer() = default;
  PeriodicTimer(const PeriodicTimer&) = delete;
  PeriodicTimer& operator=(const PeriodicTimer&) = delete;
  PeriodicTimer(PeriodicTimer&&) = delete;
  PeriodicTimer& operator=(PeriodicTimer&&) = delete;
  virtual ~PeriodicTimer() = default;

  /// First release at @p first_us, then every @p period_us.
  virtual void start(std::uint64_t first_us, std::uint32_t period_us) = 0;

  /// Wait until the next release time; a release already past is skipped and counted.
  [[nodiscard]] virtual TimerTick wait_next() = 0;
};

}  // namespace hal

/**
 * @file event_line.hpp
 * @brief The engine's events as JSON lines, and the line a writer that
 * never waits has not yet got rid of: one schema for every front end (the
 * Linux process's --events file, the flashed image's UART).
 *
 * {"time_us":..., "channel":"a", "cycle":..., "event":"trip", "check":"tcp_speed",
 *  "value":1.31, "bound":1.3, "detail":"own", "number":0}; a missing value is null.
 */
#pragma once

#include <array>
#include <cstddef>

#include "firmware/engine/events.hpp"

namespace plc {

/// A line of the log at most this long (the names are short identifiers).
inline constexpr std::size_t kEventLineCapacity = 320U;

/**
 * @brief One line of the log, written out by a sink that may take only part
 * of it. The sink refuses the next event while a rest is held, so the
 * engine's ring keeps the events and nothing is ever torn or waited for.
 */
class HeldLine {
 public:
  /// Format @p e for channel @p channel. @return false when it does not fit
  /// (cannot happen with the engine's names) or a rest is still held
  [[nodiscard]] bool take(const EngineEvent& e, char channel);

  /**
   * @brief Hand the held bytes to @p write (const char*, std::size_t) -> long:
   * > 0 bytes taken, 0 the writer is full for now, < 0 a failure that loses
   * the rest of the line. Bounded: every round takes at least one byte.
   * @return true when nothing is held any more
   */
  template <typename Write>
  [[nodiscard]] bool flush(Write write) {
    while (from_ < to_) {
      const long n = write(text_.data() + from_, to_ - from_);
      if (n == 0) {
        return false;
      }
      if (n < 0) {
        failed_ = true;  // the rest of the line is lost
        break;
      }
      from_ += static_cast<std::size_t>(n);
    }
    from_ = 0U;
    to_ = 0U;
    return true;
  }

  [[nodiscard]] bool empty() const { return from_ == to_; }
  /// True once a line was lost to a failed write or did not fit.
  [[nodiscard]] bool failed() const { return failed_; }

 private:
  std::array<char, kEventLineCapacity> text_{};
  std::size_t from_{0U};
  std::size_t to_{0U};
  bool failed_{false};
};

}  // namespace plc

/**
 * @file event_log.hpp
 * @brief can-inject's injection log: JSON lines, one per injection event,
 * between a "start" and a "stop" record (the format is in options.cpp's
 * help). Each line carries the monotonic time of the event (the injector's
 * time base) and the same instant in CLOCK_REALTIME, which is what candump -l
 * stamps frames with, so that a campaign can correlate the two.
 */
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

#include "tests/inject/injector.hpp"
#include "tests/inject/options.hpp"

namespace inject {

/// What only the program knows: sends the kernel refused.
struct IoCounters {
  std::uint64_t send_failed_robot{0U};  ///< frames not sent on the robot side
  std::uint64_t send_failed_plc{0U};    ///< frames not sent on the PLC side (error frames included)
};

/// Two readings of the clocks taken together: realtime = monotonic + offset.
struct ClockOffset {
  std::int64_t real_minus_mono_us{0};
  /// @p mono_us in CLOCK_REALTIME microseconds.
  [[nodiscard]] std::uint64_t to_real(std::uint64_t mono_us) const;
};

/// @p s as the inside of a JSON string (quotes, backslashes, control characters escaped).
[[nodiscard]] std::string json_escape(std::string_view s);

/// One injection event as a JSON line (without '\n').
[[nodiscard]] std::string format_entry(const LogEntry& e, const ClockOffset& clock);

/// The "start" record: arguments, interfaces, origin, seed, rate, faults.
[[nodiscard]] std::string format_start(const Options& o, std::uint64_t now_mono_us,
                                       std::uint64_t origin_mono_us, const ClockOffset& clock);

/// The "stop" record with the counters.
[[nodiscard]] std::string format_stop(const Counters& c, const IoCounters& io,
                                      std::uint64_t now_mono_us, const ClockOffset& clock);

/// The log file (or standard output), written and flushed line by line.
class EventLog {
 public:
  EventLog() = default;
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;
  EventLog(EventLog&&) = delete;
  EventLog& operator=(EventLog&&) = delete;

  /**
   * @brief Open (truncate) @p path, or standard output when empty.
   * @return false with @p error when it cannot be opened
   */
  [[nodiscard]] bool open(const std::string& path, std::string& error);

  /// Write @p line and '\n', then flush. False when the write failed.
  bool write_line(const std::string& line);

  /// Close the file (not standard output). False when closing failed.
  bool close();

 private:
  std::FILE* file_{nullptr};
  bool owned_{false};
};

}  // namespace inject

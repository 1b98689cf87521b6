/**
 * @file events.hpp
 * @brief What a channel's cycle engine reports for its event log, and the
 * fixed-capacity ring that holds it until the front end has time for it.
 *
 * The engine never writes a log itself: on the cycle that trips, the STO half
 * must leave before anything slow happens. It pushes typed records into an
 * EventRing; the front end drains the ring into an EventSink after the cycle
 * (Linux: JSON lines; a target: its UART). A full ring drops its oldest
 * record and counts it; the count reaches the sink as an event of its own.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace plc {

/// What an event reports.
enum class EventKind : std::uint8_t {
  kStart,          ///< the engine took the cell (check: the channel)
  kStop,           ///< the process stops; its last STO half was sent or not
  kState,          ///< a PLC state change (check: new state, detail: old)
  kTrip,           ///< a latched trip (check: the cause; value, bound)
  kFault,          ///< a latched fault (check: the cause)
  kRejected,       ///< a frame or a half rejected (check: the rejection)
  kResync,         ///< a receiver reset after its producer's outage
  kLink,           ///< the internal link: a send failed, the peer is missing
  kDoubt,          ///< the first cycle decided or voted under a doubt
  kBus,            ///< an error frame or a receive-queue overflow
  kSto,            ///< the STO half could not be sent
  kHealth,         ///< a periodic health figure (check: which; number: its value)
  kEventsDropped,  ///< the ring was full: number = records lost since the last report
};
inline constexpr std::size_t kEventKindCount =
    static_cast<std::size_t>(EventKind::kEventsDropped) + 1U;

/// Stable name of an event kind, as the JSON log writes it.
[[nodiscard]] constexpr const char* event_kind_name(EventKind k) {
  switch (k) {
    case EventKind::kStart:
      return "start";
    case EventKind::kStop:
      return "stop";
    case EventKind::kState:
      return "state";
    case EventKind::kTrip:
      return "trip";
    case EventKind::kFault:
      return "fault";
    case EventKind::kRejected:
      return "rejected";
    case EventKind::kResync:
      return "resync";
    case EventKind::kLink:
      return "link";
    case EventKind::kDoubt:
      return "doubt";
    case EventKind::kBus:
      return "bus";
    case EventKind::kSto:
      return "sto";
    case EventKind::kHealth:
      return "health";
    case EventKind::kEventsDropped:
      return "events_dropped";
  }
  return "unknown";
}

/// One event. Strings are static names; NaN means "no value".
struct EngineEvent {
  std::uint64_t time_us{0U};
  std::uint8_t cycle{0U};
  EventKind kind{EventKind::kStart};
  const char* check{""};     ///< the check, cause or rejection named by the event
  double value{0.0};         ///< the value behind it, or NaN
  double bound{0.0};         ///< its bound, or NaN
  const char* detail{""};    ///< e.g. the new state's name, or the failed send's status
  std::uint32_t number{0U};  ///< e.g. the joint, capsule or COB-ID the event concerns
};

/**
 * @brief Takes the engine's events (the Linux front end writes JSON lines).
 * emit() must not wait: a sink that cannot take an event now returns false,
 * and the event stays in the ring for the next drain.
 */
class EventSink {
 public:
  EventSink() = default;
  EventSink(const EventSink&) = delete;
  EventSink& operator=(const EventSink&) = delete;
  EventSink(EventSink&&) = delete;
  EventSink& operator=(EventSink&&) = delete;
  virtual ~EventSink() = default;
  /// @return false when the event was not taken (would block); it is offered again
  [[nodiscard]] virtual bool emit(const EngineEvent& e) = 0;
};

/**
 * @brief A ring of the last @p N events. push() never fails: when full it
 * overwrites the oldest and counts the loss. drain_to() offers the records
 * oldest first; a loss since the last drain is offered first, as one
 * kEventsDropped record, so that the log itself says it is incomplete.
 */
template <std::size_t N>
class EventRing {
  static_assert(N > 0U, "an event ring holds at least one record");

 public:
  void push(const EngineEvent& e) {
    if (size_ == N) {
      last_drop_time_us_ = records_[head_].time_us;  // the oldest goes
      head_ = (head_ + 1U) % N;
      --size_;
      ++dropped_total_;
    }
    records_[(head_ + size_) % N] = e;
    ++size_;
  }

  /**
   * @brief Offer every record to @p sink, oldest first, until it refuses one.
   * @return the number of records the sink took (the drop report included)
   */
  std::size_t drain_to(EventSink& sink) {
    std::size_t taken = 0U;
    if (dropped_total_ != dropped_reported_) {
      EngineEvent report;
      report.time_us = last_drop_time_us_;  // the newest lost: before every record kept
      report.cycle = 0U;                    // a loss spans cycles: none is named
      report.kind = EventKind::kEventsDropped;
      report.check = "ring_full";
      report.value = std::numeric_limits<double>::quiet_NaN();
      report.bound = std::numeric_limits<double>::quiet_NaN();
      report.number = dropped_total_ - dropped_reported_;
      if (!sink.emit(report)) {
        return 0U;
      }
      dropped_reported_ = dropped_total_;
      ++taken;
    }
    // At most N records are held: the loop is bounded by the capacity.
    while (size_ > 0U && sink.emit(records_[head_])) {
      head_ = (head_ + 1U) % N;
      --size_;
      ++taken;
    }
    return taken;
  }

  [[nodiscard]] std::size_t size() const { return size_; }
  /// Records lost to a full ring since start.
  [[nodiscard]] std::uint32_t dropped() const { return dropped_total_; }

 private:
  std::array<EngineEvent, N> records_{};
  std::size_t head_{0U};
  std::size_t size_{0U};
  std::uint32_t dropped_total_{0U};
  std::uint32_t dropped_reported_{0U};
  std::uint64_t last_drop_time_us_{0U};
};

}  // namespace plc

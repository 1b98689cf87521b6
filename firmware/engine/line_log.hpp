/**
 * @file line_log.hpp
 * @brief The event log of every front end: the engine's events as JSON lines
 * on a byte stream that never waits (the flashed channel's UART, the Linux
 * process's non-blocking descriptor). A line the stream cannot take at once
 * is held, and the next event is refused until it is out: the engine's ring
 * keeps the events and counts what it must drop.
 */
#pragma once

#include "firmware/engine/event_line.hpp"
#include "firmware/engine/events.hpp"
#include "hal/byte_writer.hpp"

namespace plc {

class LineLog final : public EventSink {
 public:
  LineLog(hal::ByteWriter& out, char channel) : out_{out}, channel_{channel} {}

  [[nodiscard]] bool emit(const EngineEvent& e) override;
  /// Write the held rest of a line. @return true when nothing is held
  [[nodiscard]] bool flush();
  /// False once a line was lost.
  [[nodiscard]] bool good() const { return !line_.failed(); }

 private:
  hal::ByteWriter& out_;
  char channel_;
  HeldLine line_{};
};

}  // namespace plc

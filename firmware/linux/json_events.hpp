/**
 * @file json_events.hpp
 * @brief The event log of a PLC process: one JSON object per line
 * (firmware/engine/event_line.hpp has the schema).
 *
 * Each line goes to the file descriptor with one write(2), no stdio buffer,
 * so a killed process loses nothing it logged. The descriptor is made
 * non-blocking: when a reader stalls (a full pipe), the rest of a line waits
 * here and emit() refuses further events until it is out, so the engine's
 * ring keeps them (and counts what it must drop) while the cycle goes on.
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/engine/events.hpp"
#include "firmware/engine/line_log.hpp"

namespace plc {

/// EventSink writing JSON lines to a file descriptor (not owned).
class JsonEventLog final : public EventSink {
 public:
  /// @p fd < 0: a log that takes and drops everything.
  JsonEventLog(int fd, char channel) : out_{fd}, line_{out_, channel} {}

  /// Make the descriptor non-blocking. @return false on failure (errno set)
  [[nodiscard]] bool make_non_blocking() const;
  [[nodiscard]] bool emit(const EngineEvent& e) override;
  /// At shutdown: wait at most 10 ms for the reader, then write what is held.
  /// @return true when no partial line is left
  [[nodiscard]] bool finish();
  /// False once a write has failed for a reason other than a full pipe.
  [[nodiscard]] bool good() const { return line_.good(); }
  /// System calls the log made (its writes).
  [[nodiscard]] std::uint64_t system_calls() const { return out_.calls(); }

 private:
  /// The descriptor as a byte stream that never waits.
  class FdWriter final : public hal::ByteWriter {
   public:
    explicit FdWriter(int fd) : fd_{fd} {}
    [[nodiscard]] long try_write(const char* data, std::size_t size) override;
    [[nodiscard]] int fd() const { return fd_; }
    [[nodiscard]] std::uint64_t calls() const { return calls_; }

   private:
    int fd_;
    std::uint64_t calls_{0U};
  };

  FdWriter out_;
  LineLog line_;
};

}  // namespace plc

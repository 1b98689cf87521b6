/**
 * @file json_events.hpp
 * @brief The event log of a PLC process: one JSON object per line
 * (firmware/engine/event_line.hpp has the schema).
 *
 * The lines of one drain of the engine's events are gathered in a fixed
 * buffer and go to the file descriptor with one write(2) at its end
 * (commit()), no stdio: a killed process loses at most the drain it was in
 * (and, behind a FileRelay, what the relay had not yet copied),
 * and an event cycle costs one system call, not one per line. The
 * descriptor is made non-blocking: when a reader stalls (a full pipe), the
 * buffer keeps what it could not write, a line that no longer fits waits in
 * the line log, and emit() refuses further events until there is room, so
 * the engine's ring keeps them (and counts what it must drop) while the
 * cycle goes on. A regular file ignores O_NONBLOCK: the PLC process puts a
 * FileRelay (file_relay.hpp) between the log and such a file.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/engine/events.hpp"
#include "firmware/engine/line_log.hpp"

namespace plc {

class CycleEngine;

/// EventSink writing JSON lines to a file descriptor (not owned).
class JsonEventLog final : public EventSink {
 public:
  /// Bytes gathered between two commits: a trip's lines and more.
  static constexpr std::size_t kBufferBytes = 4096U;

  /// @p fd < 0: a log that takes and drops everything.
  JsonEventLog(int fd, char channel) : out_{fd}, line_{out_, channel} {}

  /// Make the descriptor non-blocking. @return false on failure (errno set)
  [[nodiscard]] bool make_non_blocking() const;

  [[nodiscard]] bool emit(const EngineEvent& e) override;

  /// Write what was gathered since the last commit, with one write(2),
  /// never waiting. @return true when nothing is left to write
  [[nodiscard]] bool commit();

  /// At shutdown: wait at most 10 ms for the reader, then write what is held.
  /// @return true when nothing is left to write
  [[nodiscard]] bool finish();

  /// False once a line was lost to a write error (a full pipe is none).
  [[nodiscard]] bool good() const { return line_.good() && !out_.failed(); }

  /// System calls the log made (its writes).
  [[nodiscard]] std::uint64_t system_calls() const { return out_.calls(); }

 private:
  /// The descriptor behind a buffer: a byte stream that never waits.
  class FdBuffer final : public hal::ByteWriter {
   public:
    explicit FdBuffer(int fd) : fd_{fd} {}
    /// Gather; @return the bytes that fitted (0: full until the next commit)
    [[nodiscard]] long try_write(const char* data, std::size_t size) override;
    [[nodiscard]] bool commit();
    [[nodiscard]] int fd() const { return fd_; }
    [[nodiscard]] bool empty() const { return size_ == 0U; }
    [[nodiscard]] bool failed() const { return failed_; }
    [[nodiscard]] std::uint64_t calls() const { return calls_; }

   private:
    int fd_;
    std::array<char, kBufferBytes> bytes_{};
    std::size_t size_{0U};
    bool failed_{false};
    std::uint64_t calls_{0U};
  };

  FdBuffer out_;
  LineLog line_;
};

/**
 * @brief The log's part of one wake of the Linux front end, after the
 * receive and time contexts: the engine's events into @p log and one write
 * for them; nothing while a decided cycle's STO half waits for the peer's
 * verdict (CycleEngine::vote_pending()), which the write would delay.
 * @return whether the log was drained
 */
[[nodiscard]] bool log_after_wake(CycleEngine& engine, JsonEventLog& log);

}  // namespace plc

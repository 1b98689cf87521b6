/**
 * @file bus_log_file.hpp
 * @brief Bus logs read and written through a `std::FILE*`, line by line
 * (bus_log_parse.hpp, bus_log_format.hpp). Opening a file allocates inside the
 * C library: off-line and start-up use, not the cyclic part.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "firmware/tools/bus_log_format.hpp"
#include "firmware/tools/bus_log_parse.hpp"
#include "firmware/tools/bus_log_types.hpp"

namespace canp {

/// Reads a bus log line by line. Not copyable; closes a file it opened itself.
class LogReader {
 public:
  /// Result of LogReader::next().
  enum class Next : std::uint8_t {
    record,  ///< a record was read
    end,     ///< end of the file: no more records
    error,   ///< a malformed line or a read error; see error(). Sticky.
  };

  LogReader() = default;
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;
  LogReader(LogReader&&) = delete;
  LogReader& operator=(LogReader&&) = delete;

  /// Open @p path for reading. @return false (error() says why) if it cannot be opened.
  [[nodiscard]] bool open(const char* path);
  /// Read from an already open stream; the caller keeps ownership. @return false if null.
  [[nodiscard]] bool attach(std::FILE* stream);

  /// Next record, skipping lines that do not start with '('.
  [[nodiscard]] Next next(LogRecord& record);

  /// 1-based number of the line last read (the offending one after an error).
  [[nodiscard]] std::uint32_t line_number() const { return line_number_; }
  /// Why next() or open() failed.
  [[nodiscard]] const LogError& error() const { return error_; }

  /// Close a file opened by open(). @return false if closing failed.
  [[nodiscard]] bool close();

 private:
  enum class LineRead : std::uint8_t { line, end, error };
  [[nodiscard]] LineRead read_line();
  void set_error(LogFault fault, const char* reason);

  std::FILE* stream_{nullptr};
  bool owned_{false};
  bool failed_{false};
  std::uint32_t line_number_{0U};
  std::size_t line_length_{0U};
  std::array<char, kLineBufferSize> line_{};
  LogError error_{};
};

/// Writes a bus log record by record. Not copyable; closes a file it opened itself.
class LogWriter {
 public:
  LogWriter() = default;
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;
  LogWriter(LogWriter&&) = delete;
  LogWriter& operator=(LogWriter&&) = delete;

  /// Create (truncate) @p path for writing. @return false (error() says why) on failure.
  [[nodiscard]] bool open(const char* path, const LogFormat& format = LogFormat{});
  /// Write to an already open stream; the caller keeps ownership. @return false if null
  /// or if the format is invalid.
  [[nodiscard]] bool attach(std::FILE* stream, const LogFormat& format = LogFormat{});

  /// Append one line. @return false if the record is not representable or the write
  /// failed; a failed write is sticky (every later write and close() fail).
  [[nodiscard]] bool write(const LogRecord& record);

  /// Flush, and close a file opened by open(). @return true only if every write and
  /// the flush/close succeeded.
  [[nodiscard]] bool close();

  /// Number of lines written so far.
  [[nodiscard]] std::uint32_t lines_written() const { return lines_written_; }
  /// Why the last failing call failed.
  [[nodiscard]] const LogError& error() const { return error_; }

 private:
  void set_error(LogFault fault, const char* reason);
  void set_line_error(LogFault fault, const char* reason);

  std::FILE* stream_{nullptr};
  bool owned_{false};
  bool io_failed_{false};
  std::uint32_t lines_written_{0U};
  LogFormat format_{};
  std::array<char, kLineBufferSize> line_{};
  LogError error_{};
};

}  // namespace canp

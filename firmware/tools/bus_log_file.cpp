/**
 * @file bus_log_file.cpp
 * @brief Bus logs through a `std::FILE*`: the reader skips what canplayer
 * skips and stops at the first refused line; the writer stops at the first
 * failed write.
 */
#include "firmware/tools/bus_log_file.hpp"

#include <cerrno>
#include <cstring>

namespace canp {

// ---------------------------------------------------------------- LogReader

LogReader::~LogReader() {
  if (owned_ && stream_ != nullptr) {
    (void)std::fclose(stream_);
  }
}

void LogReader::set_error(LogFault fault, const char* reason) {
  failed_ = true;
  fill_log_error(error_, fault, line_number_, reason);
}

bool LogReader::open(const char* path) {
  if (stream_ != nullptr) {
    fill_log_error(error_, LogFault::io_error, 0U, "reader is already open");
    return false;
  }
  error_ = LogError{};
  failed_ = false;
  line_number_ = 0U;
  if (path == nullptr) {
    set_error(LogFault::io_error, "no path given");
    return false;
  }
  stream_ = std::fopen(path, "r");
  if (stream_ == nullptr) {
    failed_ = true;
    error_.fault = LogFault::io_error;
    error_.line_number = 0U;
    (void)std::snprintf(error_.message.data(), error_.message.size(),
                        "bus log %s: cannot open for reading: %s", path, std::strerror(errno));
    return false;
  }
  owned_ = true;
  return true;
}

bool LogReader::attach(std::FILE* stream) {
  if (stream_ != nullptr) {
    fill_log_error(error_, LogFault::io_error, 0U, "reader is already open");
    return false;
  }
  if (stream == nullptr) {
    set_error(LogFault::io_error, "no stream given");
    return false;
  }
  error_ = LogError{};
  failed_ = false;
  line_number_ = 0U;
  stream_ = stream;
  owned_ = false;
  return true;
}

LogReader::LineRead LogReader::read_line() {
  line_length_ = 0U;
  // Store at most kMaxLineChars + 1 characters: one more than allowed is enough
  // to refuse the line, and the error stops the reader.
  for (std::size_t i = 0U; i <= kMaxLineChars; ++i) {
    const int c = std::fgetc(stream_);
    if (c == EOF) {
      if (std::ferror(stream_) != 0) {
        return LineRead::error;
      }
      return line_length_ == 0U ? LineRead::end : LineRead::line;
    }
    if (c == '\n') {
      return LineRead::line;
    }
    line_[line_length_] = static_cast<char>(c);
    ++line_length_;
  }
  return LineRead::line;  // too long: parse_log_line refuses it
}

LogReader::Next LogReader::next(LogRecord& record) {
  if (failed_) {
    return Next::error;
  }
  if (stream_ == nullptr) {
    set_error(LogFault::io_error, "reader is not open");
    return Next::error;
  }
  while (line_number_ < kMaxLogLines) {
    errno = 0;
    const LineRead read = read_line();
    if (read == LineRead::end) {
      return Next::end;
    }
    ++line_number_;
    if (read == LineRead::error) {
      // The stream's error says no more than "failed"; errno says why (e.g. a directory).
      set_error(LogFault::io_error, std::strerror(errno != 0 ? errno : EIO));
      return Next::error;
    }
    LogError line_error{};
    switch (parse_log_line(line_.data(), line_length_, line_number_, record, line_error)) {
      case LineResult::record:
        return Next::record;
      case LineResult::skipped:
        break;
      case LineResult::error:
      default:
        failed_ = true;
        error_ = line_error;
        return Next::error;
    }
  }
  set_error(LogFault::too_many_lines, "too many lines");
  return Next::error;
}

bool LogReader::close() {
  if (stream_ == nullptr) {
    return true;
  }
  bool ok = true;
  if (owned_ && std::fclose(stream_) != 0) {
    ok = false;
  }
  stream_ = nullptr;
  owned_ = false;
  if (!ok) {
    set_error(LogFault::io_error, "close failed");
  }
  return ok;
}

// ---------------------------------------------------------------- LogWriter

LogWriter::~LogWriter() {
  if (owned_ && stream_ != nullptr) {
    (void)std::fclose(stream_);
  }
}

void LogWriter::set_error(LogFault fault, const char* reason) {
  fill_log_error(error_, fault, 0U, reason);
}

void LogWriter::set_line_error(LogFault fault, const char* reason) {
  // lines_written_ < kMaxLogLines here, so the next line number does not wrap.
  fill_log_error(error_, fault, lines_written_ + 1U, reason);
}

bool LogWriter::open(const char* path, const LogFormat& format) {
  if (stream_ != nullptr) {
    set_error(LogFault::io_error, "writer is already open");
    return false;
  }
  error_ = LogError{};
  io_failed_ = false;
  lines_written_ = 0U;
  if (path == nullptr || !is_valid_log_format(format)) {
    set_error(LogFault::io_error, path == nullptr ? "no path given" : "invalid log format");
    return false;
  }
  stream_ = std::fopen(path, "w");
  if (stream_ == nullptr) {
    error_.fault = LogFault::io_error;
    error_.line_number = 0U;
    (void)std::snprintf(error_.message.data(), error_.message.size(),
                        "bus log %s: cannot open for writing: %s", path, std::strerror(errno));
    return false;
  }
  owned_ = true;
  format_ = format;
  return true;
}

bool LogWriter::attach(std::FILE* stream, const LogFormat& format) {
  if (stream_ != nullptr || stream == nullptr || !is_valid_log_format(format)) {
    set_error(LogFault::io_error, stream_ != nullptr  ? "writer is already open"
                                  : stream == nullptr ? "no stream given"
                                                      : "invalid log format");
    return false;
  }
  error_ = LogError{};
  io_failed_ = false;
  lines_written_ = 0U;
  stream_ = stream;
  owned_ = false;
  format_ = format;
  return true;
}

bool LogWriter::write(const LogRecord& record) {
  if (stream_ == nullptr) {
    set_error(LogFault::io_error, "writer is not open");
    return false;
  }
  if (io_failed_) {
    return false;
  }
  if (lines_written_ >= kMaxLogLines) {
    set_error(LogFault::too_many_lines, "too many lines");
    return false;
  }
  const std::size_t length = format_log_line(record, format_, line_.data(), line_.size());
  if (length == 0U) {
    set_line_error(LogFault::not_representable,
                   "record has no log line (ID, length, flags, interface or time)");
    return false;
  }
  if (std::fwrite(line_.data(), 1U, length, stream_) != length) {
    io_failed_ = true;
    set_line_error(LogFault::io_error, "write failed");
    return false;
  }
  ++lines_written_;
  return true;
}

bool LogWriter::close() {
  if (stream_ == nullptr) {
    return !io_failed_;
  }
  const bool owned = owned_;
  bool finished = false;
  if (owned) {
    finished = std::fclose(stream_) == 0;
  } else {
    finished = std::fflush(stream_) == 0;
  }
  stream_ = nullptr;
  owned_ = false;
  if (!finished && !io_failed_) {
    io_failed_ = true;
    set_error(LogFault::io_error, owned ? "close failed" : "flush failed");
  }
  return finished && !io_failed_;
}

}  // namespace canp

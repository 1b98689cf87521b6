/**
 * @file fuzz_bus_log.cpp
 * @brief libFuzzer harness: the candump log reader and writer
 * (firmware/tools/bus_log_*.hpp).
 *
 * The input is the text of a log. Checks:
 *  - line by line, parse_log_line() gives a record, a skip or an error, and
 *    fills only the output that goes with its answer; with or without the
 *    line's '\n' it answers the same;
 *  - every record it accepts has a log line (format_log_line), that line
 *    parses back to the same record: exactly with 9 fraction digits, with the
 *    nanoseconds cut to microseconds with 6 (what candump writes), whatever
 *    the interface padding;
 *  - LogReader over the same text (a FILE* on memory) yields the same records
 *    and stops at the same line with the same fault;
 *  - LogWriter writes those records, and LogReader reads the written log back
 *    as the same records.
 */
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "firmware/tools/bus_log_file.hpp"
#include "firmware/tools/bus_log_format.hpp"
#include "firmware/tools/bus_log_parse.hpp"
#include "firmware/tools/bus_log_types.hpp"
#include "hal/can_frame.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

using canp::LineResult;
using canp::LogFault;
using canp::LogRecord;

/// At most this many lines of an input are looked at (keeps each run short).
constexpr std::size_t kMaxLines = 512U;

bool same_record(const LogRecord& a, const LogRecord& b) {
  return a.seconds == b.seconds && a.nanoseconds == b.nanoseconds && a.iface == b.iface &&
         hal::same_frame(a.frame, b.frame) && a.frame.data == b.frame.data &&
         a.fd_fdf_flag == b.fd_fdf_flag && a.direction == b.direction;
}

LogRecord sentinel_record() {
  LogRecord r;
  r.seconds = 0xDEADBEEFU;
  r.iface[0] = '?';
  return r;
}

/// Format @p r, parse the line back, and compare (nanoseconds as the format keeps them).
void check_round_trip(const LogRecord& r, const canp::LogFormat& format) {
  std::array<char, canp::kLineBufferSize> line{};
  const std::size_t n = canp::format_log_line(r, format, line.data(), line.size());
  FUZZ_CHECK(n > 0U);  // every record the parser gives has a log line
  FUZZ_CHECK(n <= canp::kMaxLineChars + 1U && line[n - 1U] == '\n' && line[n] == '\0');
  FUZZ_CHECK(std::strlen(line.data()) == n);
  LogRecord back = sentinel_record();
  canp::LogError error{};
  FUZZ_CHECK(canp::parse_log_line(line.data(), n, 1U, back, error) == LineResult::record);
  LogRecord expected = r;
  if (format.fraction_digits == canp::FractionDigits::micro) {
    expected.nanoseconds = r.nanoseconds / 1000U * 1000U;
  }
  FUZZ_CHECK(same_record(back, expected));
  // Too small a buffer is refused, never overrun.
  std::array<char, canp::kLineBufferSize> small{};
  FUZZ_CHECK(canp::format_log_line(r, format, small.data(), n) == 0U);
}

/// What the pure parser made of the text: the records, and where it stopped.
struct Parsed {
  std::vector<LogRecord> records;
  std::uint32_t error_line{0U};  ///< 0: no error
  LogFault fault{LogFault::none};
};

Parsed parse_lines(const char* text, std::size_t size) {
  Parsed out;
  std::size_t start = 0U;
  std::uint32_t number = 0U;
  while (start < size && number < kMaxLines) {
    const void* nl = std::memchr(text + start, '\n', size - start);
    const std::size_t end =
        nl == nullptr ? size : static_cast<std::size_t>(static_cast<const char*>(nl) - text);
    const std::size_t length = end - start;
    ++number;

    LogRecord r = sentinel_record();
    canp::LogError error{};
    const LineResult result = canp::parse_log_line(text + start, length, number, r, error);
    if (end < size) {  // the same line with its '\n' gives the same answer
      LogRecord r2 = sentinel_record();
      canp::LogError e2{};
      FUZZ_CHECK(canp::parse_log_line(text + start, length + 1U, number, r2, e2) == result);
      FUZZ_CHECK(same_record(r, r2) && e2.fault == error.fault);
    }
    if (result == LineResult::record) {
      FUZZ_CHECK(error.fault == LogFault::none && error.line_number == 0U);
      FUZZ_CHECK(r.nanoseconds < 1000000000U && r.iface[0] != '\0');
      check_round_trip(r, canp::LogFormat{canp::FractionDigits::nano, number % 16U});
      check_round_trip(r, canp::LogFormat{canp::FractionDigits::micro, 0U});
      out.records.push_back(r);
    } else if (result == LineResult::skipped) {
      FUZZ_CHECK(length == 0U || text[start] != '(');
      FUZZ_CHECK(error.fault == LogFault::none && same_record(r, sentinel_record()));
    } else {
      FUZZ_CHECK(result == LineResult::error);
      FUZZ_CHECK(error.fault != LogFault::none && error.line_number == number);
      FUZZ_CHECK(std::memchr(error.message.data(), '\0', error.message.size()) != nullptr);
      FUZZ_CHECK(same_record(r, sentinel_record()));
      out.error_line = number;
      out.fault = error.fault;
      return out;  // the reader stops at the first bad line too
    }
    start = end + 1U;
  }
  return out;
}

/// Read a whole log from memory with LogReader.
Parsed read_log(std::vector<char>& text) {
  Parsed out;
  if (text.empty()) {
    return out;  // fmemopen() of zero bytes is refused by older C libraries
  }
  std::FILE* f = fmemopen(text.data(), text.size(), "r");
  FUZZ_CHECK(f != nullptr);
  {
    canp::LogReader reader;
    FUZZ_CHECK(reader.attach(f));
    LogRecord r;
    for (std::size_t i = 0U; i <= kMaxLines; ++i) {
      const canp::LogReader::Next next = reader.next(r);
      if (next == canp::LogReader::Next::end) {
        break;
      }
      if (next == canp::LogReader::Next::error) {
        out.error_line = reader.error().line_number;
        out.fault = reader.error().fault;
        FUZZ_CHECK(reader.next(r) == canp::LogReader::Next::error);  // sticky
        break;
      }
      if (reader.line_number() > kMaxLines) {
        break;  // beyond what parse_lines() looked at
      }
      out.records.push_back(r);
    }
    FUZZ_CHECK(reader.close());
  }
  (void)std::fclose(f);
  return out;
}

void check_reader_and_writer(const std::uint8_t* data, std::size_t size, const Parsed& parsed) {
  std::vector<char> text(data, data + size);
  const Parsed read = read_log(text);
  FUZZ_CHECK(read.records.size() == parsed.records.size());
  for (std::size_t i = 0U; i < read.records.size(); ++i) {
    FUZZ_CHECK(same_record(read.records[i], parsed.records[i]));
  }
  if (parsed.error_line != 0U) {
    FUZZ_CHECK(read.error_line == parsed.error_line && read.fault == parsed.fault);
  }
  if (parsed.records.empty()) {
    return;
  }

  char* buffer = nullptr;
  std::size_t length = 0U;
  std::FILE* out = open_memstream(&buffer, &length);
  FUZZ_CHECK(out != nullptr);
  {
    canp::LogWriter writer;
    // Nine fraction digits: the written log must give back exactly the records.
    FUZZ_CHECK(writer.attach(out, canp::LogFormat{canp::FractionDigits::nano, size % 16U}));
    for (const LogRecord& r : parsed.records) {
      FUZZ_CHECK(writer.write(r));
    }
    FUZZ_CHECK(writer.lines_written() == parsed.records.size());
    FUZZ_CHECK(writer.close());
  }
  FUZZ_CHECK(std::fclose(out) == 0);
  std::vector<char> written(buffer, buffer + length);
  std::free(buffer);
  const Parsed again = read_log(written);
  FUZZ_CHECK(again.error_line == 0U && again.records.size() == parsed.records.size());
  for (std::size_t i = 0U; i < again.records.size(); ++i) {
    FUZZ_CHECK(same_record(again.records[i], parsed.records[i]));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // reinterpret_cast: the parser reads characters, libFuzzer gives bytes.
  const char* text = reinterpret_cast<const char*>(data);
  const Parsed parsed = parse_lines(text, size);
  check_reader_and_writer(data, size, parsed);
  return 0;
}

/**
 * @file bus_log_parse.cpp
 * @brief candump log format: the strict parser.
 *
 * What candump writes (and so what every line this parser accepts looks like)
 * is at the top of bus_log_format.cpp. What the can-utils readers accept, as
 * read in linux-can/can-utils (lib.c, canplayer.c, log2asc.c at the revision
 * whose usage texts and format strings match the installed can-utils 2020.11
 * binaries: `strings /usr/bin/canplayer` shows "(%lu.%lu) %s %s" and
 * "timestamp format in logfile requires 6 decimal places"):
 *
 * parse_canframe (lib.c; used by canplayer, cansend, log2asc) accepts more than
 * candump writes: lower-case hex and 'r', '.' between bytes, data beyond 8/64
 * bytes silently dropped, any FD byte count, 3-digit IDs up to FFF (masked to
 * 7FF when sent), and an 8-digit ID without CAN_ERR_FLAG becomes extended. This
 * parser takes lower-case hex and 'r' and refuses the rest with a reason.
 *
 * canplayer.c: fgets into BUFSZ = sizeof("(1345212884.318850)") + IFNAMSIZ + 4
 * + CL_CFSZ + 200 (about 520) bytes; lines with buf[0] != '(' are skipped;
 * sscanf(buf, "(%lu.%lu) %s %s", ...), so any run of white space separates the
 * fields (the padding is harmless) and a trailing " R"/" T" is ignored; then
 * strchr(buf, ')') - strchr(buf, '.') must be 7: exactly 6 fraction digits.
 * A 9-digit log (FractionDigits::nano) is therefore refused by canplayer
 * 2020.11: it is for our own tools only. log2asc reads the same line with an
 * optional fifth field (the -x marker).
 *
 * Not supported (refused): the len8_dlc suffix "_<dlc>" and CAN XL "###" of
 * later can-utils releases, which candump 2020.11 does not write.
 */
#include "firmware/tools/bus_log_parse.hpp"

#include <cstring>

namespace canp {
namespace {

constexpr std::uint32_t kFlagBitsAboveErr = 0xC0000000U;  // CAN_EFF_FLAG | CAN_RTR_FLAG
constexpr std::uint8_t kFdNibbleKnown =
    candump::kFdNibbleBrs | candump::kFdNibbleEsi | candump::kFdNibbleFdf;
constexpr std::uint8_t kNotHex = 16U;

/// Value of one hex digit (either case), kNotHex if @p c is none.
std::uint8_t hex_value(char c) {
  if (c >= '0' && c <= '9') {
    return static_cast<std::uint8_t>(c - '0');
  }
  if (c >= 'A' && c <= 'F') {
    return static_cast<std::uint8_t>(c - 'A' + 10);
  }
  if (c >= 'a' && c <= 'f') {
    return static_cast<std::uint8_t>(c - 'a' + 10);
  }
  return kNotHex;
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

/// Position in one line; never reads past `length`.
class Cursor {
 public:
  Cursor(const char* text, std::size_t length) : text_{text}, length_{length} {}
  [[nodiscard]] bool at_end() const { return pos_ >= length_; }
  [[nodiscard]] char peek() const { return at_end() ? '\0' : text_[pos_]; }
  [[nodiscard]] const char* here() const { return text_ + pos_; }
  [[nodiscard]] std::size_t remaining() const { return at_end() ? 0U : length_ - pos_; }
  void advance() {
    if (!at_end()) {
      ++pos_;
    }
  }
  /// Skip spaces; @return how many were skipped.
  std::size_t skip_spaces() {
    const std::size_t start = pos_;
    while (!at_end() && text_[pos_] == ' ') {
      ++pos_;
    }
    return pos_ - start;
  }
  /// Skip a run of non-space characters; @return its length.
  std::size_t skip_token() {
    const std::size_t start = pos_;
    while (!at_end() && text_[pos_] != ' ') {
      ++pos_;
    }
    return pos_ - start;
  }

 private:
  const char* text_;
  std::size_t length_;
  std::size_t pos_{0U};
};

/// Parse `(SECONDS.FRACTION)`; the cursor stands on '(' and ends after ')'.
bool parse_timestamp(Cursor& cur, LogRecord& out, const char*& reason) {
  cur.advance();  // '('
  std::uint64_t seconds = 0U;
  std::size_t digits = 0U;
  while (is_digit(cur.peek())) {
    const auto d = static_cast<std::uint64_t>(cur.peek() - '0');
    if (seconds > (UINT64_MAX - d) / 10U) {
      reason = "timestamp seconds out of range";
      return false;
    }
    seconds = seconds * 10U + d;
    ++digits;
    cur.advance();
  }
  if (digits == 0U) {
    reason = "timestamp has no seconds after '('";
    return false;
  }
  if (cur.peek() != '.') {
    reason = "timestamp has no '.' after the seconds";
    return false;
  }
  cur.advance();
  std::uint32_t fraction = 0U;
  std::size_t fraction_digits = 0U;
  while (is_digit(cur.peek()) && fraction_digits < 9U) {
    fraction = fraction * 10U + static_cast<std::uint32_t>(cur.peek() - '0');
    ++fraction_digits;
    cur.advance();
  }
  if (is_digit(cur.peek())) {
    reason = "timestamp needs 6 or 9 fraction digits";
    return false;
  }
  if (cur.peek() != ')') {
    reason = "timestamp not closed by ')'";
    return false;
  }
  if (fraction_digits == 6U) {
    fraction *= candump::kNanosPerMicro;
  } else if (fraction_digits != 9U) {
    reason = "timestamp needs 6 or 9 fraction digits";
    return false;
  }
  cur.advance();  // ')'
  out.seconds = seconds;
  out.nanoseconds = fraction;
  return true;
}

/// Why a field of the line was refused; LogFault::none when it was read.
struct FieldParse {
  LogFault fault{LogFault::none};
  const char* reason{""};
};

FieldParse field_fault(LogFault fault, const char* reason) {
  return FieldParse{fault, reason};
}

/// Parse the identifier part of the frame field (up to the first '#').
FieldParse parse_id(const char* text, std::size_t digits, hal::CanFrame& frame) {
  if (digits != candump::kStandardIdDigits && digits != candump::kExtendedIdDigits) {
    return field_fault(LogFault::bad_id, "CAN ID needs 3 or 8 hex digits before '#'");
  }
  std::uint32_t value = 0U;
  for (std::size_t i = 0U; i < digits; ++i) {
    const std::uint8_t v = hex_value(text[i]);
    if (v == kNotHex) {
      return field_fault(LogFault::bad_id, "bad hex digit in CAN ID");
    }
    value = (value << 4U) | v;
  }
  if (digits == candump::kStandardIdDigits) {
    if (value > candump::kStandardIdMax) {
      return field_fault(LogFault::bad_id, "standard CAN ID above 7FF");
    }
    frame.id = value;
    frame.flags = 0U;
  } else if ((value & candump::kCanErrFlag) != 0U) {
    if ((value & kFlagBitsAboveErr) != 0U) {
      return field_fault(LogFault::bad_id, "error frame ID with flag bits other than 20000000");
    }
    frame.id = value & candump::kExtendedIdMax;
    frame.flags = hal::kFlagError;
  } else {
    if (value > candump::kExtendedIdMax) {
      return field_fault(LogFault::bad_id, "extended CAN ID above 1FFFFFFF");
    }
    frame.id = value;
    frame.flags = hal::kFlagExtended;
  }
  return FieldParse{};
}

bool is_error_frame(const hal::CanFrame& frame) {
  return (frame.flags & hal::kFlagError) != 0U;
}

/// `R[d]`: @p pos stands on the 'R'; the rest of the field is at most the DLC digit.
FieldParse parse_remote(const char* text, std::size_t length, std::size_t pos,
                        hal::CanFrame& frame) {
  if (is_error_frame(frame)) {
    return field_fault(LogFault::bad_remote, "remote request on an error frame");
  }
  frame.flags = static_cast<std::uint8_t>(frame.flags | hal::kFlagRemote);
  ++pos;
  if (pos == length) {
    return FieldParse{};
  }
  if (length - pos != 1U || text[pos] < '0' || text[pos] > '8') {
    return field_fault(LogFault::bad_remote, "remote frame DLC must be one digit 0..8");
  }
  frame.len = static_cast<std::uint8_t>(text[pos] - '0');
  return FieldParse{};
}

/// The CAN FD flags digit: @p pos stands just after the second '#'.
FieldParse parse_fd_flags(const char* text, std::size_t length, std::size_t pos,
                          hal::CanFrame& frame, bool& fdf) {
  if (is_error_frame(frame)) {
    return field_fault(LogFault::bad_error_frame, "error frame written as CAN FD");
  }
  if (pos == length) {
    return field_fault(LogFault::bad_fd_flags, "missing CAN FD flags digit after '##'");
  }
  const std::uint8_t nibble = hex_value(text[pos]);
  if (nibble == kNotHex) {
    return field_fault(LogFault::bad_fd_flags, "bad CAN FD flags digit");
  }
  if ((nibble & static_cast<std::uint8_t>(~kFdNibbleKnown)) != 0U) {
    return field_fault(LogFault::bad_fd_flags, "unknown CAN FD flag 8 in the flags digit");
  }
  std::uint32_t flags = frame.flags | hal::kFlagFd;
  if ((nibble & candump::kFdNibbleBrs) != 0U) {
    flags |= hal::kFlagFdBrs;
  }
  if ((nibble & candump::kFdNibbleEsi) != 0U) {
    flags |= hal::kFlagFdEsi;
  }
  frame.flags = static_cast<std::uint8_t>(flags);
  fdf = (nibble & candump::kFdNibbleFdf) != 0U;
  return FieldParse{};
}

/// The data bytes from @p pos to the end of the field, at most @p max_bytes of them.
FieldParse parse_data(const char* text, std::size_t length, std::size_t pos, std::size_t max_bytes,
                      hal::CanFrame& frame) {
  const std::size_t digits = length - pos;
  for (std::size_t i = pos; i < length; ++i) {
    if (hex_value(text[i]) == kNotHex) {
      return field_fault(LogFault::bad_data, "bad hex digit in data");
    }
  }
  if ((digits % 2U) != 0U) {
    return field_fault(LogFault::odd_digit_count, "odd number of hex digits in data");
  }
  const bool fd = max_bytes == hal::kMaxPayload;
  const std::size_t bytes = digits / 2U;
  if (bytes > max_bytes) {
    return fd ? field_fault(LogFault::bad_fd_length, "CAN FD frame with more than 64 data bytes")
              : field_fault(LogFault::classic_too_long,
                            "classic frame with more than 8 data bytes");
  }
  if (fd && !is_valid_fd_length(bytes)) {
    return field_fault(LogFault::bad_fd_length,
                       "CAN FD length must be 0..8, 12, 16, 20, 24, 32, 48 or 64 bytes");
  }
  for (std::size_t i = 0U; i < bytes; ++i) {
    const std::uint8_t hi = hex_value(text[pos + 2U * i]);
    const std::uint8_t lo = hex_value(text[pos + 2U * i + 1U]);
    frame.data[i] = static_cast<std::uint8_t>((hi << 4U) | lo);
  }
  frame.len = static_cast<std::uint8_t>(bytes);
  return FieldParse{};
}

/// Parse `ID#DATA`, `ID#R[d]` or `ID##fDATA` (the whole field, no spaces).
FieldParse parse_frame(const char* text, std::size_t length, hal::CanFrame& frame, bool& fdf) {
  const void* found = std::memchr(text, '#', length);
  if (found == nullptr) {
    return field_fault(LogFault::bad_id, "no '#' after the CAN ID");
  }
  const auto hash = static_cast<std::size_t>(static_cast<const char*>(found) - text);
  const FieldParse id = parse_id(text, hash, frame);
  if (id.fault != LogFault::none) {
    return id;
  }
  std::size_t pos = hash + 1U;
  fdf = false;
  frame.len = 0U;
  frame.data = {};
  if (pos < length && (text[pos] == 'R' || text[pos] == 'r')) {
    return parse_remote(text, length, pos, frame);
  }
  std::size_t max_bytes = hal::kClassicMaxPayload;
  if (pos < length && text[pos] == '#') {
    ++pos;
    const FieldParse flags = parse_fd_flags(text, length, pos, frame, fdf);
    if (flags.fault != LogFault::none) {
      return flags;
    }
    max_bytes = hal::kMaxPayload;
    ++pos;
  }
  return parse_data(text, length, pos, max_bytes, frame);
}

/// The interface name (@p name_length characters at @p name), before a frame
/// field of @p field_length characters.
FieldParse parse_interface(const char* name, std::size_t name_length, std::size_t field_length,
                           LogRecord& record) {
  if (name_length == 0U) {
    return field_fault(LogFault::missing_interface, "missing interface name and CAN frame");
  }
  if (field_length == 0U) {
    return std::memchr(name, '#', name_length) != nullptr
               ? field_fault(LogFault::missing_interface,
                             "missing interface name before the CAN frame")
               : field_fault(LogFault::missing_frame, "missing CAN frame after the interface name");
  }
  if (name_length > kMaxInterfaceChars) {
    return field_fault(LogFault::bad_interface, "interface name longer than 15 characters");
  }
  for (std::size_t i = 0U; i < name_length; ++i) {
    if (!candump::is_name_char(name[i])) {
      return field_fault(LogFault::bad_interface, "interface name with a non-printable character");
    }
    record.iface[i] = name[i];
  }
  return FieldParse{};
}

/// What may follow the frame: nothing, or candump -x's " R" / " T".
FieldParse parse_direction(const char* tail, std::size_t rest, LogRecord& record) {
  if (rest == 2U && tail[0] == ' ' && tail[1] == 'R') {
    record.direction = LogDirection::received;
  } else if (rest == 2U && tail[0] == ' ' && tail[1] == 'T') {
    record.direction = LogDirection::sent;
  } else if (rest != 0U) {
    return field_fault(LogFault::trailing_garbage, "unexpected characters after the CAN frame");
  }
  return FieldParse{};
}

/// Every field of a line that starts with '(': timestamp, interface, frame, marker.
FieldParse parse_fields(const char* line, std::size_t length, LogRecord& record) {
  Cursor cur{line, length};
  const char* reason = "";
  if (!parse_timestamp(cur, record, reason)) {
    return field_fault(LogFault::bad_timestamp, reason);
  }
  if (!cur.at_end() && cur.peek() != ' ') {
    return field_fault(LogFault::bad_timestamp, "no space after the timestamp");
  }
  (void)cur.skip_spaces();
  const char* name = cur.here();
  const std::size_t name_length = cur.skip_token();
  (void)cur.skip_spaces();
  const char* field = cur.here();
  const std::size_t field_length = cur.skip_token();
  const FieldParse iface = parse_interface(name, name_length, field_length, record);
  if (iface.fault != LogFault::none) {
    return iface;
  }
  const FieldParse frame = parse_frame(field, field_length, record.frame, record.fd_fdf_flag);
  if (frame.fault != LogFault::none) {
    return frame;
  }
  return parse_direction(cur.here(), cur.remaining(), record);
}

}  // namespace

LineResult parse_log_line(const char* line, std::size_t length, std::uint32_t line_number,
                          LogRecord& record, LogError& error) {
  if (line == nullptr) {
    length = 0U;
  }
  if (length > 0U && line[length - 1U] == '\n') {
    --length;
  }
  if (length > kMaxLineChars) {
    fill_log_error(error, LogFault::line_too_long, line_number, "line longer than 256 characters");
    return LineResult::error;
  }
  if (length > 0U && std::memchr(line, '\0', length) != nullptr) {
    fill_log_error(error, LogFault::nul_character, line_number, "NUL character in the line");
    return LineResult::error;
  }
  if (length == 0U || line[0] != '(') {
    return LineResult::skipped;
  }
  LogRecord parsed{};
  const FieldParse fields = parse_fields(line, length, parsed);
  if (fields.fault != LogFault::none) {
    fill_log_error(error, fields.fault, line_number, fields.reason);
    return LineResult::error;
  }
  record = parsed;
  return LineResult::record;
}

}  // namespace canp

/**
 * @file bus_log.cpp
 * @brief candump log format: strict parser, exact formatter, FILE* reader and writer.
 *
 * Format facts, as read in linux-can/can-utils (lib.c, candump.c, canplayer.c,
 * log2asc.c at the revision whose usage texts and format strings match the
 * installed can-utils 2020.11 binaries: `strings /usr/bin/candump` shows
 * "(%010lu.%06lu) %*s %s%s" and the -H/-D/-x options, `strings /usr/bin/canplayer`
 * shows "(%lu.%lu) %s %s" and "timestamp format in logfile requires 6 decimal places"):
 *
 * candump -l (candump.c): every frame is written by ONE
 *   fprintf(logfile, "(%010lu.%06lu) %*s %s%s\n", tv.tv_sec, tv.tv_usec,
 *           max_devname_len, devname[idx], buf, extra_info);
 *  - seconds zero-padded to at least 10 digits, then exactly 6 fraction digits
 *    (struct timeval from SO_TIMESTAMP; with -H the hardware timespec is cut to
 *    microseconds). candump never writes 9 digits.
 *  - the interface name is right-aligned (`%*s`, space-padded on the LEFT) to
 *    max_devname_len: the longest of the names given on the command line (text
 *    before the first ',', so `any` counts 3) and of every interface a frame has
 *    arrived from so far. One interface: no padding. `any` or several interfaces
 *    with names of different lengths: shorter names get leading spaces, and the
 *    width can grow during a capture. LogFormat::interface_width reproduces it.
 *  - buf is sprint_canframe(buf, &frame, 0, maxdlen): no '.' separators.
 *  - extra_info is "" or, with -x, " R" (received) / " T" (sent, MSG_DONTROUTE).
 *  - with -d, "DROPCOUNT: ..." lines go into the log too: they do not start
 *    with '(' and are skipped like comments.
 *
 * sprint_canframe (lib.c), upper-case hex from the hex_asc_upper table:
 *  - error frame (CAN_ERR_FLAG): 8 digits of can_id & (CAN_ERR_MASK | CAN_ERR_FLAG),
 *    so the 0x20000000 flag stays in the printed ID ("20000004#..."); the kernel
 *    delivers error frames as classic frames with 8 data bytes (CAN_ERR_DLC).
 *  - extended: 8 digits of the 29-bit ID; standard: 3 digits of the 11-bit ID; '#'.
 *  - remote (classic only): 'R', plus the single DLC digit if len is 1..8.
 *  - CAN FD (the socket read returned CANFD_MTU): a second '#' and one hex digit
 *    of flags & 0xF (CANFD_BRS 0x1, CANFD_ESI 0x2). Since Linux 6.0 the kernel
 *    also sets CANFD_FDF 0x4 on every CAN FD frame (can_skb_headroom_valid,
 *    alloc_canfd_skb), so the same frame reads "##1" on older kernels and "##5"
 *    on newer ones; LogRecord::fd_fdf_flag keeps that bit for the round trip.
 *  - data: "%02X" per byte, nothing at all for 0 bytes ("123#", "123##0").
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
#include "can_protocol/bus_log.hpp"

#include <cerrno>
#include <cstring>

namespace canp {
namespace {

constexpr std::uint32_t kCanErrFlag = 0x20000000U;        // CAN_ERR_FLAG in a printed ID
constexpr std::uint32_t kFlagBitsAboveErr = 0xC0000000U;  // CAN_EFF_FLAG | CAN_RTR_FLAG
constexpr std::uint32_t kStandardIdMax = 0x7FFU;
constexpr std::uint32_t kExtendedIdMax = 0x1FFFFFFFU;
constexpr std::size_t kStandardIdDigits = 3U;
constexpr std::size_t kExtendedIdDigits = 8U;
constexpr std::uint8_t kFdNibbleBrs = 0x1U;
constexpr std::uint8_t kFdNibbleEsi = 0x2U;
constexpr std::uint8_t kFdNibbleFdf = 0x4U;
constexpr std::uint8_t kFdNibbleKnown = kFdNibbleBrs | kFdNibbleEsi | kFdNibbleFdf;
constexpr std::uint8_t kNotHex = 16U;
constexpr std::uint32_t kNanosPerMicro = 1000U;
constexpr std::uint32_t kNanosPerSecond = 1000000000U;
constexpr std::size_t kMinSecondsDigits = 10U;  // candump's %010lu
constexpr std::size_t kMaxSecondsDigits = 20U;  // UINT64_MAX has 20 digits
constexpr std::uint8_t kKnownFrameFlags = hal::kFlagExtended | hal::kFlagRemote | hal::kFlagError |
                                          hal::kFlagFd | hal::kFlagFdBrs | hal::kFlagFdEsi;
constexpr std::array<char, 16> kHexUpper{'0', '1', '2', '3', '4', '5', '6', '7',
                                         '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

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

/// Printable, not a space: what an interface name may hold in a log line.
bool is_name_char(char c) {
  return c > ' ' && c <= '~';
}

/// "bus log line N: reason", or "bus log: reason" when no line is concerned (N = 0).
void fill_error(LogError& error, LogFault fault, std::uint32_t line_number, const char* reason) {
  error.fault = fault;
  error.line_number = line_number;
  if (line_number == 0U) {
    (void)std::snprintf(error.message.data(), error.message.size(), "bus log: %s", reason);
  } else {
    (void)std::snprintf(error.message.data(), error.message.size(), "bus log line %u: %s",
                        static_cast<unsigned>(line_number), reason);
  }
}

/// Position in one line; never reads past `length`.
class Cursor {
 public:
  Cursor(const char* text, std::size_t length) : text_{text}, length_{length} {}
  [[nodiscard]] bool at_end() const { return pos_ >= length_; }
  [[nodiscard]] char peek() const { return at_end() ? '\0' : text_[pos_]; }
  [[nodiscard]] std::size_t pos() const { return pos_; }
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
    fraction *= kNanosPerMicro;
  } else if (fraction_digits != 9U) {
    reason = "timestamp needs 6 or 9 fraction digits";
    return false;
  }
  cur.advance();  // ')'
  out.seconds = seconds;
  out.nanoseconds = fraction;
  return true;
}

/// Outcome of parsing the CAN frame field.
struct FrameParse {
  LogFault fault{LogFault::none};
  const char* reason{""};
};

FrameParse frame_fault(LogFault fault, const char* reason) {
  return FrameParse{fault, reason};
}

/// Parse the identifier part of the frame field (up to the first '#').
FrameParse parse_id(const char* text, std::size_t digits, hal::CanFrame& frame) {
  if (digits != kStandardIdDigits && digits != kExtendedIdDigits) {
    return frame_fault(LogFault::bad_id, "CAN ID needs 3 or 8 hex digits before '#'");
  }
  std::uint32_t value = 0U;
  for (std::size_t i = 0U; i < digits; ++i) {
    const std::uint8_t v = hex_value(text[i]);
    if (v == kNotHex) {
      return frame_fault(LogFault::bad_id, "bad hex digit in CAN ID");
    }
    value = (value << 4U) | v;
  }
  if (digits == kStandardIdDigits) {
    if (value > kStandardIdMax) {
      return frame_fault(LogFault::bad_id, "standard CAN ID above 7FF");
    }
    frame.id = value;
    frame.flags = 0U;
  } else if ((value & kCanErrFlag) != 0U) {
    if ((value & kFlagBitsAboveErr) != 0U) {
      return frame_fault(LogFault::bad_id, "error frame ID with flag bits other than 20000000");
    }
    frame.id = value & kExtendedIdMax;
    frame.flags = hal::kFlagError;
  } else {
    if (value > kExtendedIdMax) {
      return frame_fault(LogFault::bad_id, "extended CAN ID above 1FFFFFFF");
    }
    frame.id = value;
    frame.flags = hal::kFlagExtended;
  }
  return FrameParse{};
}

/// Parse `ID#DATA`, `ID#R[d]` or `ID##fDATA` (the whole field, no spaces).
FrameParse parse_frame(const char* text, std::size_t length, hal::CanFrame& frame, bool& fdf) {
  std::size_t hash = 0U;
  while (hash < length && text[hash] != '#') {
    ++hash;
  }
  if (hash == length) {
    return frame_fault(LogFault::bad_id, "no '#' after the CAN ID");
  }
  FrameParse result = parse_id(text, hash, frame);
  if (result.fault != LogFault::none) {
    return result;
  }
  std::size_t pos = hash + 1U;
  const bool error_frame = (frame.flags & hal::kFlagError) != 0U;
  std::size_t max_bytes = hal::kClassicMaxPayload;
  fdf = false;
  frame.len = 0U;
  frame.data = {};

  if (pos < length && (text[pos] == 'R' || text[pos] == 'r')) {
    if (error_frame) {
      return frame_fault(LogFault::bad_remote, "remote request on an error frame");
    }
    frame.flags = static_cast<std::uint8_t>(frame.flags | hal::kFlagRemote);
    ++pos;
    if (pos == length) {
      return FrameParse{};
    }
    if (length - pos != 1U || text[pos] < '0' || text[pos] > '8') {
      return frame_fault(LogFault::bad_remote, "remote frame DLC must be one digit 0..8");
    }
    frame.len = static_cast<std::uint8_t>(text[pos] - '0');
    return FrameParse{};
  }

  if (pos < length && text[pos] == '#') {
    if (error_frame) {
      return frame_fault(LogFault::bad_error_frame, "error frame written as CAN FD");
    }
    ++pos;
    if (pos == length) {
      return frame_fault(LogFault::bad_fd_flags, "missing CAN FD flags digit after '##'");
    }
    const std::uint8_t nibble = hex_value(text[pos]);
    if (nibble == kNotHex) {
      return frame_fault(LogFault::bad_fd_flags, "bad CAN FD flags digit");
    }
    if ((nibble & static_cast<std::uint8_t>(~kFdNibbleKnown)) != 0U) {
      return frame_fault(LogFault::bad_fd_flags, "unknown CAN FD flag 8 in the flags digit");
    }
    std::uint32_t flags = frame.flags | hal::kFlagFd;
    if ((nibble & kFdNibbleBrs) != 0U) {
      flags |= hal::kFlagFdBrs;
    }
    if ((nibble & kFdNibbleEsi) != 0U) {
      flags |= hal::kFlagFdEsi;
    }
    frame.flags = static_cast<std::uint8_t>(flags);
    fdf = (nibble & kFdNibbleFdf) != 0U;
    max_bytes = hal::kMaxPayload;
    ++pos;
  }

  const std::size_t digits = length - pos;
  for (std::size_t i = pos; i < length; ++i) {
    if (hex_value(text[i]) == kNotHex) {
      return frame_fault(LogFault::bad_data, "bad hex digit in data");
    }
  }
  if ((digits % 2U) != 0U) {
    return frame_fault(LogFault::odd_digit_count, "odd number of hex digits in data");
  }
  const std::size_t bytes = digits / 2U;
  if (bytes > max_bytes) {
    return max_bytes == hal::kMaxPayload
               ? frame_fault(LogFault::bad_fd_length, "CAN FD frame with more than 64 data bytes")
               : frame_fault(LogFault::classic_too_long,
                             "classic frame with more than 8 data bytes");
  }
  if (max_bytes == hal::kMaxPayload && !is_valid_fd_length(bytes)) {
    return frame_fault(LogFault::bad_fd_length,
                       "CAN FD length must be 0..8, 12, 16, 20, 24, 32, 48 or 64 bytes");
  }
  for (std::size_t i = 0U; i < bytes; ++i) {
    const std::uint8_t hi = hex_value(text[pos + 2U * i]);
    const std::uint8_t lo = hex_value(text[pos + 2U * i + 1U]);
    frame.data[i] = static_cast<std::uint8_t>((hi << 4U) | lo);
  }
  frame.len = static_cast<std::uint8_t>(bytes);
  return FrameParse{};
}

/// Appends characters to a fixed buffer; remembers an overflow.
class LineBuilder {
 public:
  void put(char c) {
    if (used_ < buf_.size()) {
      buf_[used_] = c;
      ++used_;
    } else {
      overflow_ = true;
    }
  }
  void put_hex_digits(std::uint32_t value, std::size_t digits) {
    for (std::size_t i = digits; i > 0U; --i) {
      put(kHexUpper[(value >> (4U * (i - 1U))) & 0xFU]);
    }
  }
  /// Decimal, zero-padded to at least @p min_digits.
  void put_decimal(std::uint64_t value, std::size_t min_digits) {
    std::array<char, kMaxSecondsDigits> rev{};
    std::size_t n = 0U;
    do {
      rev[n] = static_cast<char>('0' + static_cast<int>(value % 10U));
      value /= 10U;
      ++n;
    } while (value != 0U && n < rev.size());
    for (std::size_t i = n; i < min_digits && i < rev.size(); ++i) {
      put('0');
    }
    for (std::size_t i = n; i > 0U; --i) {
      put(rev[i - 1U]);
    }
  }
  [[nodiscard]] bool overflow() const { return overflow_; }
  [[nodiscard]] std::size_t size() const { return used_; }
  [[nodiscard]] const char* data() const { return buf_.data(); }

 private:
  std::array<char, kLineBufferSize> buf_{};
  std::size_t used_{0U};
  bool overflow_{false};
};

/// Length of a NUL-terminated interface name, 0 if empty, unterminated or bad.
std::size_t checked_interface_length(const LogRecord& record) {
  std::size_t n = 0U;
  while (n < record.iface.size() && record.iface[n] != '\0') {
    if (!is_name_char(record.iface[n])) {
      return 0U;
    }
    ++n;
  }
  return n < record.iface.size() ? n : 0U;
}

/// True when the frame has exactly one log representation that reads back as itself.
bool is_loggable(const LogRecord& record) {
  const hal::CanFrame& f = record.frame;
  const auto has = [&f](std::uint8_t flag) { return (f.flags & flag) != 0U; };
  if ((f.flags & static_cast<std::uint8_t>(~kKnownFrameFlags)) != 0U) {
    return false;
  }
  if (has(hal::kFlagError)) {
    return f.flags == hal::kFlagError && f.id <= kExtendedIdMax &&
           f.len <= hal::kClassicMaxPayload && !record.fd_fdf_flag;
  }
  if (f.id > (has(hal::kFlagExtended) ? kExtendedIdMax : kStandardIdMax)) {
    return false;
  }
  if (has(hal::kFlagFd)) {
    return !has(hal::kFlagRemote) && is_valid_fd_length(f.len);
  }
  return !has(hal::kFlagFdBrs) && !has(hal::kFlagFdEsi) && !record.fd_fdf_flag &&
         f.len <= hal::kClassicMaxPayload;
}

void put_frame(LineBuilder& out, const LogRecord& record) {
  const hal::CanFrame& f = record.frame;
  if ((f.flags & hal::kFlagError) != 0U) {
    out.put_hex_digits(f.id | kCanErrFlag, kExtendedIdDigits);
  } else if ((f.flags & hal::kFlagExtended) != 0U) {
    out.put_hex_digits(f.id, kExtendedIdDigits);
  } else {
    out.put_hex_digits(f.id, kStandardIdDigits);
  }
  out.put('#');
  if ((f.flags & hal::kFlagRemote) != 0U) {
    out.put('R');
    if (f.len > 0U) {
      out.put(static_cast<char>('0' + f.len));
    }
    return;
  }
  if ((f.flags & hal::kFlagFd) != 0U) {
    std::uint32_t nibble = 0U;
    if ((f.flags & hal::kFlagFdBrs) != 0U) {
      nibble |= kFdNibbleBrs;
    }
    if ((f.flags & hal::kFlagFdEsi) != 0U) {
      nibble |= kFdNibbleEsi;
    }
    if (record.fd_fdf_flag) {
      nibble |= kFdNibbleFdf;
    }
    out.put('#');
    out.put_hex_digits(nibble, 1U);
  }
  for (std::size_t i = 0U; i < f.len && i < f.data.size(); ++i) {
    out.put_hex_digits(f.data[i], 2U);
  }
}

bool is_valid_format(const LogFormat& format) {
  return (format.fraction_digits == FractionDigits::micro ||
          format.fraction_digits == FractionDigits::nano) &&
         format.interface_width <= kMaxInterfaceChars;
}

}  // namespace

bool is_valid_fd_length(std::size_t length_bytes) {
  if (length_bytes <= hal::kClassicMaxPayload) {
    return true;
  }
  switch (length_bytes) {
    case 12U:
    case 16U:
    case 20U:
    case 24U:
    case 32U:
    case 48U:
    case 64U:
      return true;
    default:
      return false;
  }
}

LineResult parse_log_line(const char* line, std::size_t length, std::uint32_t line_number,
                          LogRecord& record, LogError& error) {
  if (line == nullptr) {
    length = 0U;
  }
  if (length > 0U && line[length - 1U] == '\n') {
    --length;
  }
  if (length > kMaxLineChars) {
    fill_error(error, LogFault::line_too_long, line_number, "line longer than 256 characters");
    return LineResult::error;
  }
  if (length > 0U && std::memchr(line, '\0', length) != nullptr) {
    fill_error(error, LogFault::nul_character, line_number, "NUL character in the line");
    return LineResult::error;
  }
  if (length == 0U || line[0] != '(') {
    return LineResult::skipped;
  }

  LogRecord parsed{};
  Cursor cur{line, length};
  const char* reason = "";
  if (!parse_timestamp(cur, parsed, reason)) {
    fill_error(error, LogFault::bad_timestamp, line_number, reason);
    return LineResult::error;
  }
  if (!cur.at_end() && cur.peek() != ' ') {
    fill_error(error, LogFault::bad_timestamp, line_number, "no space after the timestamp");
    return LineResult::error;
  }
  (void)cur.skip_spaces();
  const char* name = cur.here();
  const std::size_t name_length = cur.skip_token();
  (void)cur.skip_spaces();
  const char* field = cur.here();
  const std::size_t field_length = cur.skip_token();

  if (name_length == 0U) {
    fill_error(error, LogFault::missing_interface, line_number,
               "missing interface name and CAN frame");
    return LineResult::error;
  }
  if (field_length == 0U) {
    if (std::memchr(name, '#', name_length) != nullptr) {
      fill_error(error, LogFault::missing_interface, line_number,
                 "missing interface name before the CAN frame");
    } else {
      fill_error(error, LogFault::missing_frame, line_number,
                 "missing CAN frame after the interface name");
    }
    return LineResult::error;
  }
  if (name_length > kMaxInterfaceChars) {
    fill_error(error, LogFault::bad_interface, line_number,
               "interface name longer than 15 characters");
    return LineResult::error;
  }
  for (std::size_t i = 0U; i < name_length; ++i) {
    if (!is_name_char(name[i])) {
      fill_error(error, LogFault::bad_interface, line_number,
                 "interface name with a non-printable character");
      return LineResult::error;
    }
    parsed.iface[i] = name[i];
  }

  const FrameParse frame = parse_frame(field, field_length, parsed.frame, parsed.fd_fdf_flag);
  if (frame.fault != LogFault::none) {
    fill_error(error, frame.fault, line_number, frame.reason);
    return LineResult::error;
  }

  // What may follow the frame: nothing, or candump -x's " R" / " T".
  const std::size_t rest = cur.remaining();
  const char* tail = cur.here();
  if (rest == 2U && tail[0] == ' ' && tail[1] == 'R') {
    parsed.direction = LogDirection::received;
  } else if (rest == 2U && tail[0] == ' ' && tail[1] == 'T') {
    parsed.direction = LogDirection::sent;
  } else if (rest != 0U) {
    fill_error(error, LogFault::trailing_garbage, line_number,
               "unexpected characters after the CAN frame");
    return LineResult::error;
  }
  record = parsed;
  return LineResult::record;
}

std::size_t format_log_line(const LogRecord& record, const LogFormat& format, char* out,
                            std::size_t capacity) {
  const bool micro = format.fraction_digits == FractionDigits::micro;
  if (out == nullptr || (!micro && format.fraction_digits != FractionDigits::nano) ||
      format.interface_width > kMaxInterfaceChars || record.nanoseconds >= kNanosPerSecond) {
    return 0U;
  }
  const std::size_t name_length = checked_interface_length(record);
  if (name_length == 0U || !is_loggable(record)) {
    return 0U;
  }
  LineBuilder line;
  line.put('(');
  line.put_decimal(record.seconds, kMinSecondsDigits);
  line.put('.');
  if (micro) {
    line.put_decimal(record.nanoseconds / kNanosPerMicro, 6U);
  } else {
    line.put_decimal(record.nanoseconds, 9U);
  }
  line.put(')');
  line.put(' ');
  for (std::size_t i = name_length; i < format.interface_width; ++i) {
    line.put(' ');
  }
  for (std::size_t i = 0U; i < name_length; ++i) {
    line.put(record.iface[i]);
  }
  line.put(' ');
  put_frame(line, record);
  switch (record.direction) {
    case LogDirection::none:
      break;
    case LogDirection::received:
      line.put(' ');
      line.put('R');
      break;
    case LogDirection::sent:
      line.put(' ');
      line.put('T');
      break;
    default:
      return 0U;
  }
  line.put('\n');
  if (line.overflow() || line.size() + 1U > capacity) {
    return 0U;
  }
  std::memcpy(out, line.data(), line.size());
  out[line.size()] = '\0';
  return line.size();
}

// ---------------------------------------------------------------- LogReader

LogReader::~LogReader() {
  if (owned_ && stream_ != nullptr) {
    (void)std::fclose(stream_);
  }
}

void LogReader::set_error(LogFault fault, const char* reason) {
  failed_ = true;
  fill_error(error_, fault, line_number_, reason);
}

bool LogReader::open(const char* path) {
  if (stream_ != nullptr) {
    fill_error(error_, LogFault::io_error, 0U, "reader is already open");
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
    fill_error(error_, LogFault::io_error, 0U, "reader is already open");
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
  fill_error(error_, fault, 0U, reason);
}

void LogWriter::set_line_error(LogFault fault, const char* reason) {
  // lines_written_ < kMaxLogLines here, so the next line number does not wrap.
  fill_error(error_, fault, lines_written_ + 1U, reason);
}

bool LogWriter::open(const char* path, const LogFormat& format) {
  if (stream_ != nullptr) {
    set_error(LogFault::io_error, "writer is already open");
    return false;
  }
  error_ = LogError{};
  io_failed_ = false;
  lines_written_ = 0U;
  if (path == nullptr || !is_valid_format(format)) {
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
  if (stream_ != nullptr || stream == nullptr || !is_valid_format(format)) {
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

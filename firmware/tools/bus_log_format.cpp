/**
 * @file bus_log_format.cpp
 * @brief candump log format: the exact formatter.
 *
 * Format facts, as read in linux-can/can-utils (lib.c, candump.c at the
 * revision whose usage texts and format strings match the installed can-utils
 * 2020.11 binaries: `strings /usr/bin/candump` shows "(%010lu.%06lu) %*s %s%s"
 * and the -H/-D/-x options); what the readers accept is at the top of
 * bus_log_parse.cpp:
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
 */
#include "firmware/tools/bus_log_format.hpp"

#include <cstring>

namespace canp {
namespace {

constexpr std::uint32_t kNanosPerSecond = 1000000000U;
constexpr std::size_t kMinSecondsDigits = 10U;  // candump's %010lu
constexpr std::size_t kMaxSecondsDigits = 20U;  // UINT64_MAX has 20 digits
constexpr std::uint8_t kKnownFrameFlags = hal::kFlagExtended | hal::kFlagRemote | hal::kFlagError |
                                          hal::kFlagFd | hal::kFlagFdBrs | hal::kFlagFdEsi;
constexpr std::array<char, 16> kHexUpper{'0', '1', '2', '3', '4', '5', '6', '7',
                                         '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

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
    if (!candump::is_name_char(record.iface[n])) {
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
    return f.flags == hal::kFlagError && f.id <= candump::kExtendedIdMax &&
           f.len <= hal::kClassicMaxPayload && !record.fd_fdf_flag;
  }
  if (f.id > (has(hal::kFlagExtended) ? candump::kExtendedIdMax : candump::kStandardIdMax)) {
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
    out.put_hex_digits(f.id | candump::kCanErrFlag, candump::kExtendedIdDigits);
  } else if ((f.flags & hal::kFlagExtended) != 0U) {
    out.put_hex_digits(f.id, candump::kExtendedIdDigits);
  } else {
    out.put_hex_digits(f.id, candump::kStandardIdDigits);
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
      nibble |= candump::kFdNibbleBrs;
    }
    if ((f.flags & hal::kFlagFdEsi) != 0U) {
      nibble |= candump::kFdNibbleEsi;
    }
    if (record.fd_fdf_flag) {
      nibble |= candump::kFdNibbleFdf;
    }
    out.put('#');
    out.put_hex_digits(nibble, 1U);
  }
  for (std::size_t i = 0U; i < f.len && i < f.data.size(); ++i) {
    out.put_hex_digits(f.data[i], 2U);
  }
}

}  // namespace

bool is_valid_log_format(const LogFormat& format) {
  return (format.fraction_digits == FractionDigits::micro ||
          format.fraction_digits == FractionDigits::nano) &&
         format.interface_width <= kMaxInterfaceChars;
}

std::size_t format_log_line(const LogRecord& record, const LogFormat& format, char* out,
                            std::size_t capacity) {
  const bool micro = format.fraction_digits == FractionDigits::micro;
  if (out == nullptr || !is_valid_log_format(format) || record.nanoseconds >= kNanosPerSecond) {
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
    line.put_decimal(record.nanoseconds / candump::kNanosPerMicro, 6U);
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

}  // namespace canp

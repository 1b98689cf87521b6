/**
 * @file bus_log_types.hpp
 * @brief Bus logs in candump's log format (`candump -l`, `canplayer -I`): the
 * record of one line and the error of a refused one, shared by the parser
 * (bus_log_parse.hpp), the formatter (bus_log_format.hpp) and the file reader
 * and writer (bus_log_file.hpp).
 *
 * One frame per line: `(SECONDS.FRACTION) IFACE CANFRAME[ R| T]`, for example
 * `(1700000000.123456) vcan0 103#ECF717002EFB07EC`. CANFRAME is one of
 *  - `ID#DATA`   classic data frame, 0..8 bytes as pairs of hex digits
 *  - `ID#R[d]`   classic remote frame, optional DLC digit 0..8
 *  - `ID##fDATA` CAN FD frame, flags nibble f (bit 0 BRS, bit 1 ESI, bit 2 FDF),
 *                0..8, 12, 16, 20, 24, 32, 48 or 64 bytes
 * where ID has 3 hex digits (11-bit identifier) or 8 (29-bit identifier, or an
 * error frame when the CAN_ERR_FLAG bit 0x20000000 is set). Lines that do not
 * start with `(` are skipped, as canplayer does. The trailing ` R` / ` T` is
 * what `candump -l -x` appends (received / transmitted).
 *
 * Everything is checked; a line that is not understood is refused with its
 * 1-based line number and the reason. No heap, no exceptions, fixed buffers.
 * The parser and formatter are pure; LogReader and LogWriter add a `std::FILE*`
 * (opening a file allocates inside the C library: off-line and start-up use,
 * not the cyclic part). The format facts and their sources in can-utils are
 * listed at the top of bus_log_parse.cpp (what is read) and bus_log_format.cpp
 * (what is written).
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can_frame.hpp"

namespace canp {

/// Longest line accepted or written, in characters, not counting the '\n'.
inline constexpr std::size_t kMaxLineChars = 256U;
/// Buffer size that holds any formatted line: the characters, '\n' and NUL.
inline constexpr std::size_t kLineBufferSize = kMaxLineChars + 2U;
/// Longest interface name (Linux IFNAMSIZ - 1).
inline constexpr std::size_t kMaxInterfaceChars = 15U;
/// Capacity of LogError::message, NUL included.
inline constexpr std::size_t kLogMessageCapacity = 128U;
/// The reader gives up after this many lines (keeps every loop bounded).
inline constexpr std::uint32_t kMaxLogLines = 0xFFFFFFF0U;

/// Direction marker that `candump -l -x` appends to a line.
enum class LogDirection : std::uint8_t {
  none,      ///< no marker (plain `candump -l`)
  received,  ///< ` R`
  sent,      ///< ` T`
};

/// One logged frame: when, on which interface, what.
struct LogRecord {
  std::uint64_t seconds{0U};      ///< whole seconds of the timestamp
  std::uint32_t nanoseconds{0U};  ///< fraction of the timestamp, 0..999999999 ns
  std::array<char, kMaxInterfaceChars + 1U> iface{};  ///< NUL-terminated interface name
  hal::CanFrame frame{};
  /// CAN FD only: the flags nibble also had CANFD_FDF (0x4) set, as Linux 6.x
  /// reports it; kept so that such a line is written back unchanged.
  bool fd_fdf_flag{false};
  LogDirection direction{LogDirection::none};
};

/// What kind of problem made a line (or the file) unreadable.
enum class LogFault : std::uint8_t {
  none,
  line_too_long,      ///< more than kMaxLineChars characters
  nul_character,      ///< a NUL byte inside the line
  bad_timestamp,      ///< not `(digits.dddddd)` / `(digits.ddddddddd)` then a space
  missing_interface,  ///< no interface name before the frame
  bad_interface,      ///< name longer than 15 characters or with a non-printable character
  missing_frame,      ///< no CAN frame after the interface name
  bad_id,             ///< not 3/8 hex digits, out of range, or wrong flag bits
  bad_data,           ///< a character that is not a hex digit in the data
  odd_digit_count,    ///< data with an odd number of hex digits
  classic_too_long,   ///< classic frame with more than 8 data bytes
  bad_fd_length,      ///< CAN FD length not in 0..8, 12, 16, 20, 24, 32, 48, 64
  bad_fd_flags,       ///< missing or unknown CAN FD flags nibble
  bad_remote,         ///< remote frame with a DLC other than 0..8, or on an error frame
  bad_error_frame,    ///< an error frame written as CAN FD
  trailing_garbage,   ///< characters after the frame (other than ` R` / ` T`)
  too_many_lines,     ///< more than kMaxLogLines lines
  io_error,           ///< the file could not be opened, read, written or closed
  not_representable,  ///< the writer was given a record that has no log line
};

/// Why reading or writing failed: a kind, the 1-based line (0 if none) and a message
/// such as "bus log line 12: bad hex digit in data".
struct LogError {
  LogFault fault{LogFault::none};
  std::uint32_t line_number{0U};
  std::array<char, kLogMessageCapacity> message{};
};

/// What the parser and the formatter both know of a candump line.
namespace candump {
inline constexpr std::uint32_t kCanErrFlag = 0x20000000U;  ///< CAN_ERR_FLAG in a printed ID
inline constexpr std::uint32_t kStandardIdMax = 0x7FFU;
inline constexpr std::uint32_t kExtendedIdMax = 0x1FFFFFFFU;
inline constexpr std::size_t kStandardIdDigits = 3U;
inline constexpr std::size_t kExtendedIdDigits = 8U;
inline constexpr std::uint8_t kFdNibbleBrs = 0x1U;  ///< flags digit after "##": CANFD_BRS
inline constexpr std::uint8_t kFdNibbleEsi = 0x2U;  ///< CANFD_ESI
inline constexpr std::uint8_t kFdNibbleFdf = 0x4U;  ///< CANFD_FDF (Linux 6.x sets it)
inline constexpr std::uint32_t kNanosPerMicro = 1000U;

/// Printable, not a space: what an interface name may hold in a log line.
[[nodiscard]] constexpr bool is_name_char(char c) {
  return c > ' ' && c <= '~';
}
}  // namespace candump

/// True for the payload lengths a CAN FD frame can have (0..8, 12, 16, 20, 24, 32, 48, 64).
[[nodiscard]] bool is_valid_fd_length(std::size_t length_bytes);

/// Fill @p error: "bus log line N: reason", or "bus log: reason" when no line
/// is concerned (@p line_number 0).
void fill_log_error(LogError& error, LogFault fault, std::uint32_t line_number, const char* reason);

}  // namespace canp

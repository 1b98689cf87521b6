/**
 * @file bus_log_format.hpp
 * @brief One LogRecord written as candump -l writes it (the format in
 * bus_log_types.hpp; candump's own format strings in bus_log_format.cpp).
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/tools/bus_log_types.hpp"

namespace canp {

/// Number of fraction digits of the written timestamp.
enum class FractionDigits : std::uint8_t {
  micro = 6U,  ///< candump -l (and what canplayer 2020.11 requires)
  nano = 9U,   ///< full nanoseconds (readable by this reader only)
};

/// How the writer lays out a line.
struct LogFormat {
  FractionDigits fraction_digits{FractionDigits::micro};
  /// Right-align the interface name in this many columns (0..15), as candump does
  /// with the longest name it has seen (`%*s`); 0 writes the name unpadded, which
  /// is what candump writes when it logs one interface.
  std::size_t interface_width{0U};
};

/// True when @p format is one format_log_line accepts (known digits, width 0..15).
[[nodiscard]] bool is_valid_log_format(const LogFormat& format);

/**
 * @brief Format one record as candump -l writes it, '\n' included, NUL-terminated.
 *
 * With FractionDigits::micro the nanoseconds are truncated to microseconds (as
 * the kernel does for SO_TIMESTAMP). Records that have no faithful log line are
 * refused: bad identifier, length or flag combination, empty or bad interface
 * name, nanoseconds above 999999999, interface_width above 15.
 * @param capacity size of @p out; kLineBufferSize always suffices
 * @return the number of characters written (without the NUL), 0 on refusal
 */
[[nodiscard]] std::size_t format_log_line(const LogRecord& record, const LogFormat& format,
                                          char* out, std::size_t capacity);

}  // namespace canp

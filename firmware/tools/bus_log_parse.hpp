/**
 * @file bus_log_parse.hpp
 * @brief One line of a candump log read into a LogRecord, strictly (the format
 * in bus_log_types.hpp; what is accepted and why in bus_log_parse.cpp).
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/tools/bus_log_types.hpp"

namespace canp {

/// Result of parsing one line.
enum class LineResult : std::uint8_t {
  record,   ///< the line held a frame; the record is filled
  skipped,  ///< the line does not start with '(' (comment, blank): nothing filled
  error,    ///< the line is malformed; the error is filled, the record untouched
};

/**
 * @brief Parse one line of a bus log.
 * @param line        the characters of the line, with or without its final '\n'
 * @param length      number of characters in @p line (need not be NUL-terminated)
 * @param line_number 1-based line number, used in the error message
 * @param[out] record filled only when the result is LineResult::record
 * @param[out] error  filled only when the result is LineResult::error
 */
[[nodiscard]] LineResult parse_log_line(const char* line, std::size_t length,
                                        std::uint32_t line_number, LogRecord& record,
                                        LogError& error);

}  // namespace canp

/**
 * @file bus_log_types.cpp
 * @brief What the parser, the formatter and the file reader and writer share:
 * the CAN FD lengths and the form of an error message.
 */
#include "firmware/tools/bus_log_types.hpp"

#include <cstdio>

namespace canp {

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

void fill_log_error(LogError& error, LogFault fault, std::uint32_t line_number,
                    const char* reason) {
  error.fault = fault;
  error.line_number = line_number;
  if (line_number == 0U) {
    (void)std::snprintf(error.message.data(), error.message.size(), "bus log: %s", reason);
  } else {
    (void)std::snprintf(error.message.data(), error.message.size(), "bus log line %u: %s",
                        static_cast<unsigned>(line_number), reason);
  }
}

}  // namespace canp

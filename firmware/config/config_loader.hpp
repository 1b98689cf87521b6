/**
 * @file config_loader.hpp
 * @brief Strict loader of the TOML cell file (docs/CONFIG.md), start-up only.
 *
 * Runs once before the cyclic part starts (it allocates while parsing). Any
 * unknown key, missing required key, wrong type, wrong array length, non-finite
 * or out-of-range value is refused with a reason that names the key, the value
 * and the limit it broke: a safety device never starts on a configuration it
 * did not fully understand.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/config/cell_config.hpp"
#include "hal/expected.hpp"

namespace plc {

inline constexpr std::size_t kLoadMessageCapacity = 400U;
inline constexpr std::size_t kLoadKeyCapacity = 96U;

/// What kind of problem refused a cell file (docs/CONFIG.md lists them).
enum class LoadFault : std::uint8_t {
  kCannotOpen,    ///< the file cannot be opened
  kReadError,     ///< reading it failed
  kTooLarge,      ///< larger than 1 MiB
  kNotAscii,      ///< a byte above 0x7F
  kTooManyDots,   ///< more than kMaxTomlDots '.' (they bound the parser's recursion)
  kNotToml,       ///< the TOML parser refused it
  kUnknownKey,    ///< a key or table the schema does not list
  kMissingKey,    ///< a required key left out
  kMissingTable,  ///< a required table left out
  kWrongType,     ///< e.g. a string where a number belongs
  kWrongLength,   ///< an array with another number of elements than the schema's
  kNotFinite,     ///< a NaN or an infinity
  kOutOfRange,    ///< a number outside the key's range
  kBadValue,      ///< a value the key does not take (a name, a frame, a capsule)
  kInconsistent,  ///< a value that contradicts another key of the same joint
};

/// Why a cell file was refused.
struct LoadError {
  LoadFault fault{LoadFault::kCannotOpen};
  std::uint32_t line{0U};  ///< line of the offending value; 0 when there is none
  /// The offending key, e.g. "robot.qdot_max_deg_s[2]"; empty when the file as
  /// a whole is refused (cannot open, not ASCII, not TOML).
  std::array<char, kLoadKeyCapacity> key{};
  /// "<file>:<line>: <key>: <reason>", the reason naming the value and the
  /// limit it broke (":<line>" left out when there is no line).
  std::array<char, kLoadMessageCapacity> message{};
};

/**
 * @brief Parse and validate a cell given as text.
 * @param text        whole TOML document (need not be NUL-terminated)
 * @param length      number of bytes in @p text
 * @param source_name shown in messages (usually the path)
 * @return the cell, or why it was refused (the first problem found)
 */
[[nodiscard]] hal::Expected<CellConfig, LoadError> load_cell_text(const char* text,
                                                                  std::size_t length,
                                                                  const char* source_name);

/// Read a cell file from disk and validate it (see load_cell_text).
[[nodiscard]] hal::Expected<CellConfig, LoadError> load_cell_file(const char* path);

}  // namespace plc

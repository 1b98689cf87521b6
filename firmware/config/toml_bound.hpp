/**
 * @file toml_bound.hpp
 * @brief A bound on the TOML texts the project parses (cell and scenario
 * files) that toml++ 3.3 does not keep itself.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace plc {

/// The most '.' a TOML text may hold. toml++ 3.3 recurses once per part of a
/// dotted key or table header, with no limit (upstream 3.4 added one,
/// TOML_MAX_DOTTED_KEYS_DEPTH): a key of some 100,000 parts overflows the
/// stack. A cell file holds under a hundred dots (one per decimal number, a
/// few in its comments), so no real file comes near the bound, and the
/// parser's recursion stays under a thousand levels.
inline constexpr std::size_t kMaxTomlDots = 1024U;

/// The line (from 1) of the first '.' past kMaxTomlDots; 0 when there is none.
[[nodiscard]] constexpr std::uint32_t line_of_dot_past_bound(std::string_view text) {
  std::size_t dots = 0U;
  std::uint32_t line = 1U;
  for (const char c : text) {
    if (c == '\n') {
      ++line;
    } else if (c == '.' && ++dots > kMaxTomlDots) {
      return line;
    }
  }
  return 0U;
}

}  // namespace plc

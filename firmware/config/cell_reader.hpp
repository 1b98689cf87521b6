/**
 * @file cell_reader.hpp
 * @brief Reading the keys, values and ranges of the cell file (docs/CONFIG.md).
 *
 * Each reader takes one key of a toml++ table, checks its presence, type,
 * array length, finiteness and range, and either stores the value or records
 * the problem in a Checker. Only the first problem is kept, with the key's
 * dotted path, the line, the value as the file holds it and the limit it
 * broke; every later check then returns false, so a section loader can chain
 * its reads with && and still report the first thing that was wrong.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string_view>

#include "firmware/config/cell_config.hpp"
#include "firmware/config/config_loader.hpp"

// toml++ follows the compiler: with -fno-exceptions it reports parse errors
// through toml::parse_result, and nothing is thrown into the firmware.
// toml++ 3.3's own assertion in parse_key() fires on input as short as "[,"
// (marzer/tomlplusplus#301; its error path follows the assertion): off, as
// toml++ itself does under NDEBUG, so a bad file is refused, not aborted on.
#define TOML_ASSERT(expr) static_assert(true)
#include <toml++/toml.h>
#if TOML_EXCEPTIONS
#error "the loader must be built with -fno-exceptions: toml++ then reports errors by value"
#endif

namespace plc::cellfile {

inline constexpr std::size_t kReasonCapacity = 288U;
inline constexpr std::size_t kValueCapacity = 80U;
inline constexpr std::size_t kQuotedCapacity = 48U;
inline constexpr std::size_t kNumberCapacity = 32U;
/// Longest string quoted in a message; the rest is cut off ("...").
inline constexpr int kQuotedStringMax = 32;
static_assert(kQuotedCapacity > kQuotedStringMax + sizeof "\"...\"");

using Reason = std::array<char, kReasonCapacity>;
using ValueText = std::array<char, kValueCapacity>;
using QuotedText = std::array<char, kQuotedCapacity>;
using NumberText = std::array<char, kNumberCapacity>;

/// A dotted key path such as "robot.dh[2].a_m", built without allocation.
class KeyPath {
 public:
  explicit KeyPath(const char* name);
  KeyPath(const KeyPath& parent, const char* key);
  KeyPath(const KeyPath& parent, std::size_t index);
  [[nodiscard]] const char* c_str() const { return buf_.data(); }

 private:
  std::array<char, kLoadKeyCapacity> buf_{};
};

using plc::Range;  // the one of cell_config.hpp, which the parameter image checks too

/// The shortest text that reads back as @p v ("0.35", "3600.0001", "nan").
void number_text(double v, NumberText& out);

/// A string as a message quotes it: at most kQuotedStringMax characters,
/// anything unprintable as '?'.
void quoted(std::string_view s, QuotedText& out);

/// The number a node holds as written (integer or float; already validated).
double number_of(const toml::node* node);

/// Holds the first error; every check returns false once it has failed.
class Checker {
 public:
  explicit Checker(const char* source) : source_{source} {}

  /// Record the first failure: "<file>:<line>: <key>: <reason>".
  bool fail(LoadFault fault, const char* key, const toml::node* where, const char* reason);

  /// A problem of the file as a whole (no key): "<file>[:<line>]: <reason>".
  bool fail_file(LoadFault fault, std::uint32_t line, const char* reason);

  /// "wrong type: expected <expected>, got <what the node holds>".
  bool fail_type(const char* key, const toml::node* node, const char* expected);

  /// "<value> is out of range [lo, hi]<note>" ('(' for an open lower end).
  bool fail_range(const char* key, const toml::node* node, const char* value, const Range& range,
                  const char* note);

  [[nodiscard]] bool ok() const { return !failed_; }
  [[nodiscard]] const LoadError& error() const { return error_; }

 private:
  const char* source_;
  LoadError error_{};
  bool failed_{false};
};

/// Refuse any key of @p table that is not in @p allowed (the message lists them).
[[nodiscard]] bool no_unknown_keys(Checker& chk, const toml::table& table, const char* table_name,
                                   std::initializer_list<std::string_view> allowed);

/// The node under @p key, or nullptr with "missing required key" recorded.
[[nodiscard]] const toml::node* require(Checker& chk, const toml::table& table, const KeyPath& path,
                                        const char* key);

/// The array under @p key, which must hold exactly @p length elements.
[[nodiscard]] const toml::array* require_array(Checker& chk, const toml::table& table,
                                               const KeyPath& path, const char* key,
                                               std::size_t length);

/// A real value: TOML integer or float, finite, inside @p range, and
/// still inside it once converted by @p unit (file units to SI) into @p out.
[[nodiscard]] bool read_real(Checker& chk, const toml::node* node, const KeyPath& path,
                             const Range& range, double& out, double unit = 1.0);

/// A whole number of milliseconds inside [lo, hi], converted to microseconds;
/// @p note says where a bound comes from ("" when it is the key's own).
[[nodiscard]] bool read_ms(Checker& chk, const toml::table& table, const KeyPath& parent,
                           const char* key, std::int64_t lo, std::int64_t hi, const char* note,
                           std::uint32_t& out_us);

/// The real under @p key (see read_real).
[[nodiscard]] bool read_real_key(Checker& chk, const toml::table& table, const KeyPath& parent,
                                 const char* key, const Range& range, double& out);

/// A fixed-length array of reals; @p scale converts file units to SI.
template <std::size_t N>
[[nodiscard]] bool read_real_array(Checker& chk, const toml::table& table, const KeyPath& parent,
                                   const char* key, const Range& range, double scale,
                                   std::array<double, N>& out) {
  const KeyPath path{parent, key};
  const toml::array* arr = require_array(chk, table, path, key, N);
  if (arr == nullptr) {
    return false;
  }
  for (std::size_t k = 0U; k < N; ++k) {
    if (!read_real(chk, arr->get(k), KeyPath{path, k}, range, out[k], scale)) {
      return false;
    }
  }
  return true;
}

/// A network interface name: 1 to kIfNameCapacity - 1 bytes of [A-Za-z0-9_.-].
[[nodiscard]] bool read_ifname(Checker& chk, const toml::table& table, const KeyPath& parent,
                               const char* key, std::array<char, kIfNameCapacity>& out);

/// The table under @p key of the root, or nullptr with the problem recorded.
[[nodiscard]] const toml::table* require_table(Checker& chk, const toml::table& root,
                                               const char* key);

}  // namespace plc::cellfile

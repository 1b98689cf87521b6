/**
 * @file ram_test.hpp
 * @brief The flashed images' start-up RAM test: March C- on 64-bit words,
 * once for each of seven data backgrounds.
 *
 * March C- (10 operations a word) with background D and its inverse ~D:
 *
 *   M0 any order   write D
 *   M1 ascending   read D,  write ~D
 *   M2 ascending   read ~D, write D
 *   M3 descending  read D,  write ~D
 *   M4 descending  read ~D, write D
 *   M5 any order   read D
 *
 * finds every stuck-at and transition fault, every address decoder fault
 * (an address that reaches no word, an address reaching two words, two
 * addresses reaching one word) and every inversion, idempotent and state
 * coupling between two words, with the aggressor above or below the
 * victim (A.J. van de Goor, "Testing Semiconductor Memories"). Between
 * bits of one word it takes more than one background: in 0x5555... bit p
 * of the word holds the inverse of bit 0 of p, in 0x3333... of bit 1, and
 * so on to 0x00000000FFFFFFFF and bit 5, so any two bits of a word
 * hold opposite values in at least one background and equal ones in the
 * all-zero background, each read in both polarities: a state coupling
 * between them shows in one of the reads. The all-zero background runs
 * last, so a passed region is left zeroed.
 *
 * The test is destructive and runs before anything is kept in the memory
 * it tests (start.S, with the MMU off: every access goes to the RAM, past
 * any cache). The algorithm is a template over the memory so that the
 * host's tests can run it on a model with faults in it; @c Memory has
 * `std::uint64_t read(std::size_t word)` and `void write(std::size_t word,
 * std::uint64_t value)`. Every loop is bounded by the word count.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace target {

/// What a march found: passed, or the first word that read back other
/// than what was written last, with both values.
struct [[nodiscard]] MarchResult {
  bool passed;
  std::size_t word;
  std::uint64_t expected;
  std::uint64_t read;
};

/// The data backgrounds, in the order they run (all-zero last).
inline constexpr std::array<std::uint64_t, 7U> kMarchBackgrounds{
    0x5555555555555555ULL, 0x3333333333333333ULL, 0x0F0F0F0F0F0F0F0FULL, 0x00FF00FF00FF00FFULL,
    0x0000FFFF0000FFFFULL, 0x00000000FFFFFFFFULL, 0x0000000000000000ULL};

/// Operations of March C- for each word of each background: the test's cost.
inline constexpr std::size_t kMarchOperationsPerWord = 10U * kMarchBackgrounds.size();

namespace march_detail {

enum class Order : std::uint8_t { kAscending, kDescending };

/// One march element: over every word in @p order, a read that must give
/// @p expected (when @p check), then a write of @p value (when @p write).
template <typename Memory>
[[nodiscard]] MarchResult element(Memory& memory, std::size_t words, Order order, bool check,
                                  std::uint64_t expected, bool write, std::uint64_t value) {
  for (std::size_t k = 0U; k < words; ++k) {
    const std::size_t word = order == Order::kAscending ? k : words - 1U - k;
    if (check) {
      const std::uint64_t got = memory.read(word);
      if (got != expected) {
        return MarchResult{false, word, expected, got};
      }
    }
    if (write) {
      memory.write(word, value);
    }
  }
  return MarchResult{true, 0U, 0U, 0U};
}

}  // namespace march_detail

/// March C- over words [0, @p words) of @p memory with @p background.
template <typename Memory>
[[nodiscard]] MarchResult march_c_minus(Memory& memory, std::size_t words,
                                        std::uint64_t background) {
  using march_detail::element;
  using march_detail::Order;
  const std::uint64_t d = background;
  const std::uint64_t inverse = ~background;
  MarchResult r = element(memory, words, Order::kAscending, false, 0U, true, d);
  if (r.passed) {
    r = element(memory, words, Order::kAscending, true, d, true, inverse);
  }
  if (r.passed) {
    r = element(memory, words, Order::kAscending, true, inverse, true, d);
  }
  if (r.passed) {
    r = element(memory, words, Order::kDescending, true, d, true, inverse);
  }
  if (r.passed) {
    r = element(memory, words, Order::kDescending, true, inverse, true, d);
  }
  if (r.passed) {
    r = element(memory, words, Order::kAscending, true, d, false, 0U);
  }
  return r;
}

/// March C- with every background of kMarchBackgrounds, stopping at the
/// first fault; a passed region holds zeros.
template <typename Memory>
[[nodiscard]] MarchResult march_all_backgrounds(Memory& memory, std::size_t words) {
  for (const std::uint64_t background : kMarchBackgrounds) {
    const MarchResult r = march_c_minus(memory, words, background);
    if (!r.passed) {
      return r;
    }
  }
  return MarchResult{true, 0U, 0U, 0U};
}

/// The words from @p begin to @p end (addresses), in @p words: false for
/// bounds the test refuses, unaligned to a word, reversed or empty (a
/// range that tests nothing must not pass as tested).
[[nodiscard]] constexpr bool ram_range_words(std::uintptr_t begin, std::uintptr_t end,
                                             std::size_t& words) {
  constexpr std::uintptr_t kWordBytes = sizeof(std::uint64_t);
  if (begin % kWordBytes != 0U || end % kWordBytes != 0U || end <= begin) {
    return false;
  }
  words = static_cast<std::size_t>((end - begin) / kWordBytes);
  return true;
}

/// The RAM test's verdicts, as start.S hands them on: a half returns 0
/// when it passed, else the first failing word's address, or
/// kRamTestBadRange. The image's record of them (a word of .data, written
/// after the test and covered by nothing after) holds kRamTestPassed for a
/// pass, so that a record cleared to 0 or never written reads as no pass.
/// None of the three is a word's address: words are 8-byte aligned.
inline constexpr std::uintptr_t kRamTestBadRange = 1U;  ///< bounds unaligned, reversed or empty
inline constexpr std::uintptr_t kRamTestNotRun = 3U;    ///< the record's initial value (.data)
inline constexpr std::uintptr_t kRamTestPassed = 0xA11C1EA5A11C1EA5U;  ///< odd: no address
static_assert(kRamTestPassed % sizeof(std::uint64_t) != 0U);

/// What the record holds for a half's @p verdict (0: passed).
[[nodiscard]] constexpr std::uintptr_t ram_record(std::uintptr_t verdict) {
  return verdict == 0U ? kRamTestPassed : verdict;
}

/// What the RAM test found, read from its record.
enum class RamVerdict : std::uint8_t {
  kPassed,
  kFailed,      ///< a word read back wrong: the record is its address
  kBadRange,    ///< start.S gave bounds the test refused
  kNotRun,      ///< start.S recorded nothing
  kUnreadable,  ///< the record holds none of the values the test stores
};

/// @p verdict's name: the detail of the image's refusal (`ram`/name) and
/// the smoke image's console line.
[[nodiscard]] constexpr const char* ram_verdict_name(RamVerdict verdict) {
  switch (verdict) {
    case RamVerdict::kPassed:
      return "passed";
    case RamVerdict::kFailed:
      return "march";
    case RamVerdict::kBadRange:
      return "range";
    case RamVerdict::kNotRun:
      return "not_run";
    case RamVerdict::kUnreadable:
      return "unreadable";
  }
  return "unknown";
}

/// The verdict a @p record holds; anything not written by ram_record() is
/// no pass.
[[nodiscard]] constexpr RamVerdict ram_verdict(std::uintptr_t record) {
  if (record == kRamTestPassed) {
    return RamVerdict::kPassed;
  }
  if (record == kRamTestNotRun) {
    return RamVerdict::kNotRun;
  }
  if (record == kRamTestBadRange) {
    return RamVerdict::kBadRange;
  }
  if (record != 0U && record % sizeof(std::uint64_t) == 0U) {
    return RamVerdict::kFailed;
  }
  return RamVerdict::kUnreadable;
}

}  // namespace target

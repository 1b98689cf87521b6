/**
 * @file test_ram_test.cpp
 * @brief The flashed images' start-up RAM test (March C- with seven data
 * backgrounds, firmware/target/ram_test.hpp), run on a model of a memory
 * with one fault in it: each fault class the test claims to find is found
 * wherever it sits, and fault-free memory passes; and the record start.S
 * keeps of the verdict, which reads as a pass only when a pass wrote it.
 */
#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/target/ram_test.hpp"
#include "tests/support/cmocka.hpp"

namespace {

constexpr std::size_t kWords = 32U;

enum class Kind : std::uint8_t {
  kNone,
  kStuckAt,             ///< victim bit always reads `value`
  kTransition,          ///< victim bit cannot make the transition to `value`
  kNoCell,              ///< victim word's address reaches no cell: reads give `pattern`
  kAlias,               ///< aggressor word's address reaches the victim's cell
  kTwoCells,            ///< victim word's address reaches the aggressor's cell too: writes both,
                        ///< reads their AND (`value` false) or OR (`value` true)
  kCouplingInversion,   ///< aggressor bit's transition to `trigger` inverts the victim bit
  kCouplingIdempotent,  ///< aggressor bit's transition to `trigger` sets the victim bit to `value`
  kCouplingState,       ///< while the aggressor bit is `trigger`, the victim bit is `value`
};

struct Fault {
  Kind kind = Kind::kNone;
  std::size_t victim_word = 0U;
  unsigned victim_bit = 0U;
  std::size_t aggressor_word = 0U;
  unsigned aggressor_bit = 0U;
  bool value = false;
  bool trigger = false;
  std::uint64_t pattern = 0U;
};

std::uint64_t bit(unsigned b) {
  return std::uint64_t{1U} << b;
}

bool bit_of(std::uint64_t word, unsigned b) {
  return (word & bit(b)) != 0U;
}

std::uint64_t with_bit(std::uint64_t word, unsigned b, bool value) {
  return value ? word | bit(b) : word & ~bit(b);
}

/// kWords words of memory with @p fault in them, counting every access.
class FaultyMemory {
 public:
  explicit FaultyMemory(const Fault& fault, std::uint64_t fill = 0xDEADBEEFCAFEF00DULL)
      : fault_{fault} {
    cells_.fill(fill);
  }

  std::uint64_t read(std::size_t word) {
    ++reads_;
    ++reads_of_.at(word);
    if (fault_.kind == Kind::kNoCell && word == fault_.victim_word) {
      return fault_.pattern;
    }
    if (fault_.kind == Kind::kTwoCells && word == fault_.victim_word) {
      const std::uint64_t a = cells_.at(fault_.victim_word);
      const std::uint64_t b = cells_.at(fault_.aggressor_word);
      return fault_.value ? a | b : a & b;
    }
    std::uint64_t v = cells_.at(cell(word));
    if (fault_.kind == Kind::kStuckAt && cell(word) == fault_.victim_word) {
      v = with_bit(v, fault_.victim_bit, fault_.value);
    }
    return v;
  }

  void write(std::size_t word, std::uint64_t value) {
    ++writes_;
    ++writes_of_.at(word);
    if (fault_.kind == Kind::kNoCell && word == fault_.victim_word) {
      return;
    }
    if (fault_.kind == Kind::kTwoCells && word == fault_.victim_word) {
      cells_.at(fault_.aggressor_word) = value;
    }
    const std::size_t c = cell(word);
    const std::uint64_t old = cells_.at(c);
    std::uint64_t now = value;
    if (fault_.kind == Kind::kTransition && c == fault_.victim_word &&
        bit_of(old, fault_.victim_bit) != fault_.value &&
        bit_of(now, fault_.victim_bit) == fault_.value) {
      now = with_bit(now, fault_.victim_bit, bit_of(old, fault_.victim_bit));
    }
    cells_.at(c) = now;
    const bool aggressor_went = c == fault_.aggressor_word &&
                                bit_of(old, fault_.aggressor_bit) != fault_.trigger &&
                                bit_of(now, fault_.aggressor_bit) == fault_.trigger;
    std::uint64_t& victim = cells_.at(fault_.victim_word);
    if (fault_.kind == Kind::kCouplingInversion && aggressor_went) {
      victim ^= bit(fault_.victim_bit);
    }
    if (fault_.kind == Kind::kCouplingIdempotent && aggressor_went) {
      victim = with_bit(victim, fault_.victim_bit, fault_.value);
    }
    if (fault_.kind == Kind::kCouplingState &&
        bit_of(cells_.at(fault_.aggressor_word), fault_.aggressor_bit) == fault_.trigger) {
      victim = with_bit(victim, fault_.victim_bit, fault_.value);
    }
  }

  [[nodiscard]] std::uint64_t cell_value(std::size_t word) const { return cells_.at(word); }
  [[nodiscard]] std::size_t reads() const { return reads_; }
  [[nodiscard]] std::size_t writes() const { return writes_; }
  [[nodiscard]] std::size_t reads_of(std::size_t word) const { return reads_of_.at(word); }
  [[nodiscard]] std::size_t writes_of(std::size_t word) const { return writes_of_.at(word); }

 private:
  [[nodiscard]] std::size_t cell(std::size_t word) const {
    return fault_.kind == Kind::kAlias && word == fault_.aggressor_word ? fault_.victim_word : word;
  }

  Fault fault_;
  std::array<std::uint64_t, kWords> cells_{};
  std::size_t reads_ = 0U;
  std::size_t writes_ = 0U;
  std::array<std::size_t, kWords> reads_of_{};
  std::array<std::size_t, kWords> writes_of_{};
};

target::MarchResult march(const Fault& fault) {
  FaultyMemory memory{fault};
  return target::march_all_backgrounds(memory, kWords);
}

/// The march found @p fault, reporting a word that read back other than written.
void assert_found(const Fault& fault) {
  const target::MarchResult r = march(fault);
  assert_false(r.passed);
  assert_true(r.word < kWords);
  assert_true(r.expected != r.read);
}

void memory_without_a_fault_passes_and_is_left_zeroed(void** /*state*/) {
  FaultyMemory memory{Fault{}};
  const target::MarchResult r = target::march_all_backgrounds(memory, kWords);
  assert_true(r.passed);
  for (std::size_t w = 0U; w < kWords; ++w) {
    assert_int_equal(memory.cell_value(w), 0U);
  }
}

void each_word_is_read_five_times_and_written_five_times_per_background(void** /*state*/) {
  FaultyMemory memory{Fault{}};
  assert_true(target::march_all_backgrounds(memory, kWords).passed);
  const std::size_t backgrounds = target::kMarchBackgrounds.size();
  for (std::size_t w = 0U; w < kWords; ++w) {
    assert_int_equal(memory.reads_of(w), 5U * backgrounds);
    assert_int_equal(memory.writes_of(w), 5U * backgrounds);
  }
  assert_int_equal(memory.reads() + memory.writes(), target::kMarchOperationsPerWord * kWords);
}

void any_two_bits_of_a_word_differ_in_one_background_and_agree_in_another(void** /*state*/) {
  for (unsigned a = 0U; a < 64U; ++a) {
    for (unsigned b = a + 1U; b < 64U; ++b) {
      bool differ = false;
      bool agree = false;
      for (const std::uint64_t d : target::kMarchBackgrounds) {
        (bit_of(d, a) == bit_of(d, b) ? agree : differ) = true;
      }
      assert_true(differ && agree);
    }
  }
}

void a_stuck_bit_is_found_at_its_word_for_every_bit_and_both_values(void** /*state*/) {
  for (unsigned b = 0U; b < 64U; ++b) {
    for (const bool value : {false, true}) {
      Fault f{};
      f.kind = Kind::kStuckAt;
      f.victim_word = 17U;
      f.victim_bit = b;
      f.value = value;
      const target::MarchResult r = march(f);
      assert_false(r.passed);
      assert_int_equal(r.word, 17U);
      assert_int_equal(r.expected ^ r.read, bit(b));
    }
  }
}

void a_bit_that_cannot_rise_or_cannot_fall_is_found_at_its_word(void** /*state*/) {
  for (const std::size_t word : {std::size_t{0U}, std::size_t{9U}, kWords - 1U}) {
    for (const bool to : {false, true}) {
      Fault f{};
      f.kind = Kind::kTransition;
      f.victim_word = word;
      f.victim_bit = 41U;
      f.value = to;
      const target::MarchResult r = march(f);
      assert_false(r.passed);
      assert_int_equal(r.word, word);
    }
  }
}

void an_address_that_reaches_no_word_is_found_whatever_it_reads(void** /*state*/) {
  for (const std::uint64_t pattern :
       {std::uint64_t{0U}, ~std::uint64_t{0U}, std::uint64_t{0x5555555555555555ULL}}) {
    Fault f{};
    f.kind = Kind::kNoCell;
    f.victim_word = 5U;
    f.pattern = pattern;
    const target::MarchResult r = march(f);
    assert_false(r.passed);
    assert_int_equal(r.word, 5U);
  }
}

void two_addresses_reaching_one_word_are_found_whichever_is_higher(void** /*state*/) {
  for (const auto& [victim, aggressor] :
       {std::array<std::size_t, 2>{3U, 28U}, std::array<std::size_t, 2>{28U, 3U},
        std::array<std::size_t, 2>{10U, 11U}, std::array<std::size_t, 2>{11U, 10U}}) {
    Fault f{};
    f.kind = Kind::kAlias;
    f.victim_word = victim;
    f.aggressor_word = aggressor;
    assert_found(f);
  }
}

/// March C- alone, with @p background only, found @p fault: the coupling
/// faults between words are found without the other backgrounds' help.
void assert_found_by_one_background(const Fault& fault, std::uint64_t background) {
  FaultyMemory memory{fault};
  const target::MarchResult r = target::march_c_minus(memory, kWords, background);
  assert_false(r.passed);
  assert_true(r.expected != r.read);
}

void an_address_that_reaches_two_words_is_found_whichever_is_higher_and_however_they_combine(
    void** /*state*/) {
  for (const auto& [victim, aggressor] :
       {std::array<std::size_t, 2>{3U, 28U}, std::array<std::size_t, 2>{28U, 3U}}) {
    for (const bool value : {false, true}) {
      Fault f{};
      f.kind = Kind::kTwoCells;
      f.victim_word = victim;
      f.aggressor_word = aggressor;
      f.value = value;
      assert_found(f);
    }
  }
}

/// Every coupling of @p kind between bit 7 of one word and bit 50 of
/// another, for each trigger and value, with the aggressor below and above:
/// by March C- with the all-zero and with the all-one background alone, and
/// by the whole test.
void assert_every_coupling_between_words_found(Kind kind) {
  for (const auto& [victim, aggressor] :
       {std::array<std::size_t, 2>{4U, 20U}, std::array<std::size_t, 2>{20U, 4U},
        std::array<std::size_t, 2>{0U, kWords - 1U}, std::array<std::size_t, 2>{kWords - 1U, 0U}}) {
    for (const bool trigger : {false, true}) {
      for (const bool value : {false, true}) {
        Fault f{};
        f.kind = kind;
        f.victim_word = victim;
        f.victim_bit = 7U;
        f.aggressor_word = aggressor;
        f.aggressor_bit = 50U;
        f.trigger = trigger;
        f.value = value;
        assert_found_by_one_background(f, 0U);
        assert_found_by_one_background(f, ~std::uint64_t{0U});
        assert_found(f);
      }
    }
  }
}

void an_inversion_coupling_between_words_is_found_with_the_aggressor_above_or_below(
    void** /*state*/) {
  assert_every_coupling_between_words_found(Kind::kCouplingInversion);
}

void an_idempotent_coupling_between_words_is_found_with_the_aggressor_above_or_below(
    void** /*state*/) {
  assert_every_coupling_between_words_found(Kind::kCouplingIdempotent);
}

void a_state_coupling_between_words_is_found_with_the_aggressor_above_or_below(void** /*state*/) {
  assert_every_coupling_between_words_found(Kind::kCouplingState);
}

void a_state_coupling_between_two_bits_of_one_word_is_found_for_every_pair(void** /*state*/) {
  for (unsigned a = 0U; a < 64U; ++a) {
    for (unsigned v = 0U; v < 64U; ++v) {
      if (a == v) {
        continue;
      }
      for (const bool trigger : {false, true}) {
        for (const bool value : {false, true}) {
          Fault f{};
          f.kind = Kind::kCouplingState;
          f.victim_word = 12U;
          f.victim_bit = v;
          f.aggressor_word = 12U;
          f.aggressor_bit = a;
          f.trigger = trigger;
          f.value = value;
          assert_found(f);
        }
      }
    }
  }
}

void a_fault_of_any_class_at_random_places_is_found(void** /*state*/) {
  std::uint64_t x = 0x9E3779B97F4A7C15ULL;
  const auto next = [&x](std::uint64_t bound) {
    x ^= x << 13U;
    x ^= x >> 7U;
    x ^= x << 17U;
    return x % bound;
  };
  constexpr std::array<Kind, 8> kKinds{
      Kind::kTwoCells, Kind::kStuckAt,           Kind::kTransition,         Kind::kNoCell,
      Kind::kAlias,    Kind::kCouplingInversion, Kind::kCouplingIdempotent, Kind::kCouplingState};
  for (int i = 0; i < 5000; ++i) {
    Fault f{};
    f.kind = kKinds.at(next(kKinds.size()));
    f.victim_word = next(kWords);
    f.victim_bit = static_cast<unsigned>(next(64U));
    f.aggressor_word = next(kWords);
    f.aggressor_bit = static_cast<unsigned>(next(64U));
    f.value = next(2U) == 1U;
    f.trigger = next(2U) == 1U;
    f.pattern = next(~std::uint64_t{0U});
    const bool same_cell = f.aggressor_word == f.victim_word;
    if (((f.kind == Kind::kAlias || f.kind == Kind::kTwoCells) && same_cell) ||
        (f.kind >= Kind::kCouplingInversion && same_cell && f.aggressor_bit == f.victim_bit)) {
      continue;  // not a fault: an address aliasing itself, a bit coupled to itself
    }
    if ((f.kind == Kind::kCouplingInversion || f.kind == Kind::kCouplingIdempotent) && same_cell) {
      continue;  // inside one word only the state coupling is claimed
    }
    assert_found(f);
  }
}

void a_stuck_word_is_reported_at_its_first_wrong_read_and_the_march_stops_there(void** /*state*/) {
  // Word 6 stuck-at-1 in bit 0 is read first (the first read element goes upwards).
  Fault f{};
  f.kind = Kind::kStuckAt;
  f.victim_word = 6U;
  f.victim_bit = 0U;
  f.value = true;
  FaultyMemory memory{f};
  const target::MarchResult r = target::march_all_backgrounds(memory, kWords);
  assert_false(r.passed);
  assert_int_equal(r.word, 6U);
  // 0x5555... has bit 0 set already: found in its inverse's read, element M2.
  assert_int_equal(r.expected, ~target::kMarchBackgrounds.front());
  assert_int_equal(r.read, ~target::kMarchBackgrounds.front() | 1U);
  // M0 and M1 over every word, then M2's reads up to and including word 6.
  assert_int_equal(memory.reads(), kWords + 7U);
  assert_int_equal(memory.writes(), 2U * kWords + 6U);
}

void a_region_of_one_word_is_tested(void** /*state*/) {
  Fault f{};
  f.kind = Kind::kStuckAt;
  f.victim_word = 0U;
  f.victim_bit = 63U;
  FaultyMemory memory{f};
  const target::MarchResult r = target::march_all_backgrounds(memory, 1U);
  assert_false(r.passed);
  assert_int_equal(r.word, 0U);
}

void word_aligned_bounds_give_their_word_count(void** /*state*/) {
  std::size_t words = 99U;
  assert_true(target::ram_range_words(0x40201000U, 0x4020A000U, words));
  assert_int_equal(words, 0x9000U / 8U);
  assert_true(target::ram_range_words(0x40201000U, 0x40201008U, words));
  assert_int_equal(words, 1U);
}

void unaligned_reversed_or_empty_bounds_are_refused(void** /*state*/) {
  std::size_t words = 99U;
  assert_false(target::ram_range_words(0x40201004U, 0x4020A000U, words));
  assert_false(target::ram_range_words(0x40201000U, 0x4020A001U, words));
  assert_false(target::ram_range_words(0x4020A000U, 0x40201000U, words));
  assert_false(target::ram_range_words(0x40201000U, 0x40201000U, words));
  assert_int_equal(words, 99U);
}

void the_verdicts_that_are_no_address_cannot_be_a_words_address(void** /*state*/) {
  assert_int_not_equal(target::kRamTestBadRange % 8U, 0U);
  assert_int_not_equal(target::kRamTestNotRun % 8U, 0U);
  assert_int_not_equal(target::kRamTestPassed % 8U, 0U);
  assert_int_not_equal(target::kRamTestBadRange, target::kRamTestNotRun);
}

void a_pass_is_recorded_as_the_pass_pattern_and_read_back_as_passed(void** /*state*/) {
  assert_int_equal(target::ram_record(0U), target::kRamTestPassed);
  assert_int_equal(target::ram_verdict(target::ram_record(0U)), target::RamVerdict::kPassed);
}

void a_failing_words_address_is_recorded_as_it_is_and_read_back_as_failed(void** /*state*/) {
  assert_int_equal(target::ram_record(0x40201208U), 0x40201208U);
  assert_int_equal(target::ram_verdict(0x40201208U), target::RamVerdict::kFailed);
}

void refused_bounds_are_read_back_as_a_bad_range(void** /*state*/) {
  assert_int_equal(target::ram_verdict(target::ram_record(target::kRamTestBadRange)),
                   target::RamVerdict::kBadRange);
}

void the_records_value_from_the_load_is_read_as_not_run(void** /*state*/) {
  assert_int_equal(target::ram_verdict(target::kRamTestNotRun), target::RamVerdict::kNotRun);
}

void a_record_cleared_to_zero_or_holding_another_value_is_no_pass(void** /*state*/) {
  for (const std::uintptr_t record :
       {std::uintptr_t{0U}, std::uintptr_t{5U}, std::uintptr_t{7U}, target::kRamTestPassed ^ 1U,
        target::kRamTestPassed ^ (std::uintptr_t{1U} << 40U)}) {
    assert_int_equal(target::ram_verdict(record), target::RamVerdict::kUnreadable);
  }
}

void each_verdict_is_named_as_the_refusal_logs_it(void** /*state*/) {
  using target::RamVerdict;
  assert_string_equal(target::ram_verdict_name(RamVerdict::kPassed), "passed");
  assert_string_equal(target::ram_verdict_name(RamVerdict::kFailed), "march");
  assert_string_equal(target::ram_verdict_name(RamVerdict::kBadRange), "range");
  assert_string_equal(target::ram_verdict_name(RamVerdict::kNotRun), "not_run");
  assert_string_equal(target::ram_verdict_name(RamVerdict::kUnreadable), "unreadable");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(memory_without_a_fault_passes_and_is_left_zeroed),
      cmocka_unit_test(each_word_is_read_five_times_and_written_five_times_per_background),
      cmocka_unit_test(any_two_bits_of_a_word_differ_in_one_background_and_agree_in_another),
      cmocka_unit_test(a_stuck_bit_is_found_at_its_word_for_every_bit_and_both_values),
      cmocka_unit_test(a_bit_that_cannot_rise_or_cannot_fall_is_found_at_its_word),
      cmocka_unit_test(an_address_that_reaches_no_word_is_found_whatever_it_reads),
      cmocka_unit_test(two_addresses_reaching_one_word_are_found_whichever_is_higher),
      cmocka_unit_test(
          an_address_that_reaches_two_words_is_found_whichever_is_higher_and_however_they_combine),
      cmocka_unit_test(
          an_inversion_coupling_between_words_is_found_with_the_aggressor_above_or_below),
      cmocka_unit_test(
          an_idempotent_coupling_between_words_is_found_with_the_aggressor_above_or_below),
      cmocka_unit_test(a_state_coupling_between_words_is_found_with_the_aggressor_above_or_below),
      cmocka_unit_test(a_state_coupling_between_two_bits_of_one_word_is_found_for_every_pair),
      cmocka_unit_test(a_fault_of_any_class_at_random_places_is_found),
      cmocka_unit_test(a_stuck_word_is_reported_at_its_first_wrong_read_and_the_march_stops_there),
      cmocka_unit_test(a_region_of_one_word_is_tested),
      cmocka_unit_test(word_aligned_bounds_give_their_word_count),
      cmocka_unit_test(unaligned_reversed_or_empty_bounds_are_refused),
      cmocka_unit_test(the_verdicts_that_are_no_address_cannot_be_a_words_address),
      cmocka_unit_test(a_pass_is_recorded_as_the_pass_pattern_and_read_back_as_passed),
      cmocka_unit_test(a_failing_words_address_is_recorded_as_it_is_and_read_back_as_failed),
      cmocka_unit_test(refused_bounds_are_read_back_as_a_bad_range),
      cmocka_unit_test(the_records_value_from_the_load_is_read_as_not_run),
      cmocka_unit_test(a_record_cleared_to_zero_or_holding_another_value_is_no_pass),
      cmocka_unit_test(each_verdict_is_named_as_the_refusal_logs_it),
  };
  return cmocka_run_group_tests_name("the flashed images' start-up RAM test", tests, nullptr,
                                     nullptr);
}

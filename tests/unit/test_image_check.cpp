/**
 * @file test_image_check.cpp
 * @brief The flashed image's code and constants against their recorded
 * CRC-32: whole at boot, and in slices from the loop (ImageCheck).
 */
#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/config/param_image.hpp"
#include "firmware/flashed/image_check.hpp"
#include "tests/support/cmocka.hpp"

namespace {

using Result = plc::ImageCheck::Result;

constexpr std::size_t kImageBytes = 1000U;
constexpr std::size_t kSliceBytes = 64U;
// Slices in a sweep: 15 of 64 bytes, then the last 40.
constexpr std::size_t kSlicesPerSweep = (kImageBytes + kSliceBytes - 1U) / kSliceBytes;

std::array<std::uint8_t, kImageBytes> image() {
  std::array<std::uint8_t, kImageBytes> bytes{};
  std::uint32_t x = 0x2545F491U;
  for (auto& b : bytes) {
    x ^= x << 13U;
    x ^= x >> 17U;
    x ^= x << 5U;
    b = static_cast<std::uint8_t>(x);
  }
  return bytes;
}

std::uint32_t recorded(const std::array<std::uint8_t, kImageBytes>& bytes) {
  return plc::param_crc32(bytes.data(), bytes.size());
}

/// Slices until a sweep ends; the number of slices it took in @p slices.
Result sweep(plc::ImageCheck& check, std::size_t& slices) {
  slices = 0U;
  for (std::size_t i = 0U; i <= kImageBytes; ++i) {  // a slice reads at least a byte
    const Result r = check.slice();
    ++slices;
    if (r != Result::kRunning) {
      return r;
    }
  }
  return Result::kRunning;
}

void the_crc_continued_over_two_parts_is_the_crc_of_the_whole(void** /*state*/) {
  const auto bytes = image();
  for (const std::size_t cut : {std::size_t{0U}, std::size_t{1U}, std::size_t{333U}, kImageBytes}) {
    const std::uint32_t first = plc::param_crc32(bytes.data(), cut);
    assert_int_equal(plc::crc32_continue(first, bytes.data() + cut, kImageBytes - cut),
                     recorded(bytes));
  }
}

void an_intact_image_passes_the_boot_check(void** /*state*/) {
  const auto bytes = image();
  const plc::ImageCheck check{bytes.data(), bytes.size(), recorded(bytes), kSliceBytes};
  assert_true(check.whole_intact());
}

void a_flipped_bit_anywhere_fails_the_boot_check(void** /*state*/) {
  auto bytes = image();
  const std::uint32_t crc = recorded(bytes);
  for (std::size_t at = 0U; at < kImageBytes; ++at) {
    bytes[at] ^= 0x10U;
    const plc::ImageCheck check{bytes.data(), bytes.size(), crc, kSliceBytes};
    assert_false(check.whole_intact());
    bytes[at] ^= 0x10U;
  }
}

void another_recorded_value_fails_the_boot_check(void** /*state*/) {
  const auto bytes = image();
  const plc::ImageCheck check{bytes.data(), bytes.size(), recorded(bytes) ^ 1U, kSliceBytes};
  assert_false(check.whole_intact());
}

void a_sweep_takes_the_image_in_slices_and_ends_intact(void** /*state*/) {
  const auto bytes = image();
  plc::ImageCheck check{bytes.data(), bytes.size(), recorded(bytes), kSliceBytes};
  std::size_t slices = 0U;
  assert_int_equal(sweep(check, slices), Result::kIntact);
  assert_int_equal(slices, kSlicesPerSweep);
  assert_int_equal(check.sweeps(), 1U);
}

void the_next_sweep_starts_again_from_the_beginning(void** /*state*/) {
  const auto bytes = image();
  plc::ImageCheck check{bytes.data(), bytes.size(), recorded(bytes), kSliceBytes};
  std::size_t slices = 0U;
  for (std::uint32_t n = 1U; n <= 3U; ++n) {
    assert_int_equal(sweep(check, slices), Result::kIntact);
    assert_int_equal(slices, kSlicesPerSweep);
    assert_int_equal(check.sweeps(), n);
  }
}

void a_bit_flipped_while_running_is_found_by_the_end_of_the_next_sweep(void** /*state*/) {
  auto bytes = image();
  const std::uint32_t crc = recorded(bytes);
  // Flipped after each slice count into the sweep: behind the slice just
  // read (found only by the next sweep) and ahead of it (found by this one).
  for (std::size_t after = 0U; after < kSlicesPerSweep; ++after) {
    for (const std::size_t at : {std::size_t{0U}, kImageBytes / 2U, kImageBytes - 1U}) {
      auto copy = bytes;
      plc::ImageCheck check{copy.data(), copy.size(), crc, kSliceBytes};
      for (std::size_t i = 0U; i < after; ++i) {
        assert_int_equal(check.slice(), Result::kRunning);
      }
      copy[at] ^= 0x01U;
      std::size_t slices = 0U;
      Result r = sweep(check, slices);
      if (r == Result::kIntact) {
        assert_true(at < after * kSliceBytes);  // only bytes already read are missed
        r = sweep(check, slices);
      }
      assert_int_equal(r, Result::kCorrupt);
    }
  }
}

void a_slice_larger_than_the_image_sweeps_it_in_one(void** /*state*/) {
  const auto bytes = image();
  plc::ImageCheck check{bytes.data(), bytes.size(), recorded(bytes), kImageBytes + 1U};
  assert_int_equal(check.slice(), Result::kIntact);
}

void a_slice_of_zero_bytes_still_reads_one(void** /*state*/) {
  const auto bytes = image();
  plc::ImageCheck check{bytes.data(), bytes.size(), recorded(bytes), 0U};
  std::size_t slices = 0U;
  assert_int_equal(sweep(check, slices), Result::kIntact);
  assert_int_equal(slices, kImageBytes);
}

void an_empty_range_is_no_check_and_counts_as_corrupt(void** /*state*/) {
  const auto bytes = image();
  plc::ImageCheck none{bytes.data(), 0U, plc::param_crc32(bytes.data(), 0U), kSliceBytes};
  assert_false(none.whole_intact());
  assert_int_equal(none.slice(), Result::kCorrupt);
  plc::ImageCheck null{nullptr, kImageBytes, 0U, kSliceBytes};
  assert_false(null.whole_intact());
  assert_int_equal(null.slice(), Result::kCorrupt);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_crc_continued_over_two_parts_is_the_crc_of_the_whole),
      cmocka_unit_test(an_intact_image_passes_the_boot_check),
      cmocka_unit_test(a_flipped_bit_anywhere_fails_the_boot_check),
      cmocka_unit_test(another_recorded_value_fails_the_boot_check),
      cmocka_unit_test(a_sweep_takes_the_image_in_slices_and_ends_intact),
      cmocka_unit_test(the_next_sweep_starts_again_from_the_beginning),
      cmocka_unit_test(a_bit_flipped_while_running_is_found_by_the_end_of_the_next_sweep),
      cmocka_unit_test(a_slice_larger_than_the_image_sweeps_it_in_one),
      cmocka_unit_test(a_slice_of_zero_bytes_still_reads_one),
      cmocka_unit_test(an_empty_range_is_no_check_and_counts_as_corrupt),
  };
  return cmocka_run_group_tests_name("the flashed image's code and constants check", tests, nullptr,
                                     nullptr);
}

/**
 * @file fuzz_support.hpp
 * @brief What every harness of tests/fuzz shares: a bounded reader of the fuzz
 * input, a check that aborts, and an independent CRC-8/AUTOSAR.
 *
 * A failed invariant must stop the run where libFuzzer (and the replay driver)
 * can see it: abort() is a crash to libFuzzer, which then saves the input as a
 * reproducer, and a non-zero exit to the replay driver. assert() would vanish
 * under -DNDEBUG, so the harnesses use FUZZ_CHECK instead.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "hal/can_frame.hpp"

/// Abort with file:line and the condition's text when @p cond is false.
#define FUZZ_CHECK(cond)                                                                     \
  do {                                                                                       \
    if (!(cond)) {                                                                           \
      std::fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                          \
    }                                                                                        \
  } while (false)

namespace fuzz {

/**
 * @brief Consumes the fuzz input front to back. Reading past the end yields
 * zeros, so a harness never needs to check the length before a field: a short
 * input simply means "the rest is zero", and every input is meaningful.
 */
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : data_{data}, size_{size} {}

  [[nodiscard]] bool empty() const { return pos_ >= size_; }
  [[nodiscard]] std::size_t remaining() const { return empty() ? 0U : size_ - pos_; }

  std::uint8_t u8() {
    if (empty()) {
      return 0U;
    }
    const std::uint8_t v = data_[pos_];
    ++pos_;
    return v;
  }
  std::uint16_t u16() {
    const auto lo = static_cast<std::uint16_t>(u8());
    const auto hi = static_cast<std::uint16_t>(u8());
    return static_cast<std::uint16_t>(lo | static_cast<std::uint16_t>(hi << 8U));
  }
  std::uint32_t u32() {
    const auto lo = static_cast<std::uint32_t>(u16());
    const auto hi = static_cast<std::uint32_t>(u16());
    return lo | (hi << 16U);
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_{0U};
};

/**
 * @brief CRC-8/AUTOSAR written again, bit by bit, from can_protocol/ICD.md
 * (polynomial 0x2F, init 0xFF, no reflection, final XOR 0xFF) over the COB-ID
 * (low byte first) and @p length payload bytes. The project's table-driven
 * icd_crc() is checked against it, so a harness does not trust the code it
 * tests for its own oracle.
 */
[[nodiscard]] inline std::uint8_t reference_crc(std::uint16_t cob_id, const std::uint8_t* payload,
                                                std::size_t length) {
  std::uint32_t crc = 0xFFU;
  const auto feed = [&crc](std::uint8_t byte) {
    crc ^= byte;
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x80U) != 0U ? ((crc << 1U) ^ 0x2FU) & 0xFFU : (crc << 1U) & 0xFFU;
    }
  };
  feed(static_cast<std::uint8_t>(cob_id & 0xFFU));
  feed(static_cast<std::uint8_t>(cob_id >> 8U));
  for (std::size_t i = 0U; i < length; ++i) {
    feed(payload[i]);
  }
  return static_cast<std::uint8_t>(crc ^ 0xFFU);
}

}  // namespace fuzz

/// The libFuzzer entry point every harness defines (and the replay driver calls).
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

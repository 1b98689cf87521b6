/**
 * @file pl011.cpp
 * @brief PL011 transmit side (ARM PrimeCell UART PL011 TRM, registers DR, FR,
 * IBRD, FBRD, LCR_H, CR).
 */
#include "hal/target/pl011.hpp"

#include "hal/target/mmio.hpp"

namespace hal::target {

namespace {

constexpr std::uintptr_t kDr = 0x000U;
constexpr std::uintptr_t kFr = 0x018U;
constexpr std::uintptr_t kIbrd = 0x024U;
constexpr std::uintptr_t kFbrd = 0x028U;
constexpr std::uintptr_t kLcrH = 0x02CU;
constexpr std::uintptr_t kCr = 0x030U;
constexpr std::uint32_t kFrTxFull = 1U << 5U;
constexpr std::uint32_t kLcrH8N1Fifo = (3U << 5U) | (1U << 4U);  // WLEN 8 bits, FEN
constexpr std::uint32_t kCrEnable = (1U << 0U) | (1U << 8U);     // UARTEN, TXE
// 24 MHz / (16 * 115200) = 13.02: IBRD 13, FBRD round(0.02 * 64) = 1.
constexpr std::uint32_t kIbrd115200At24MHz = 13U;
constexpr std::uint32_t kFbrd115200At24MHz = 1U;
// At 115200 baud a byte takes ~87 us; the bound is far above what any
// healthy UART needs for one byte at any usual rate, even on slow emulation.
constexpr std::uint32_t kMaxPollsPerByte = 1'000'000U;

}  // namespace

void Pl011::init() {
  mmio_write32(base_ + kCr, 0U);
  mmio_write32(base_ + kIbrd, kIbrd115200At24MHz);
  mmio_write32(base_ + kFbrd, kFbrd115200At24MHz);
  mmio_write32(base_ + kLcrH, kLcrH8N1Fifo);
  mmio_write32(base_ + kCr, kCrEnable);
}

std::size_t Pl011::try_write(const char* text, std::size_t len) {
  std::size_t n = 0U;
  while (n < len && (mmio_read32(base_ + kFr) & kFrTxFull) == 0U) {
    mmio_write32(base_ + kDr, static_cast<std::uint8_t>(text[n]));
    ++n;
  }
  return n;
}

void Pl011::write_all(const char* text, std::size_t len) {
  std::size_t done = 0U;
  std::uint32_t polls = 0U;
  while (done < len && polls < kMaxPollsPerByte) {
    const std::size_t n = try_write(text + done, len - done);
    done += n;
    polls = n > 0U ? 0U : polls + 1U;
  }
}

void Pl011::write_all(const char* text) {
  std::size_t len = 0U;
  // Bounded: console messages are short; a missing NUL stops at 4 KiB.
  constexpr std::size_t kMaxMessage = 4096U;
  while (len < kMaxMessage && text[len] != '\0') {
    ++len;
  }
  write_all(text, len);
}

}  // namespace hal::target

/**
 * @file pl011.hpp
 * @brief The ARM PL011 UART as a console: transmit only. On QEMU's `virt`
 * board it is at 0x09000000 and needs no set-up; a real board programs the
 * baud rate divisors (IBRD/FBRD) from its UART clock and the line control
 * (8N1, FIFOs on) first, which init() does for a 24 MHz clock at 115200 baud.
 */
#pragma once

#include <cstddef>
#include <cstdint>

namespace hal::target {

/// QEMU `virt`: the first PL011.
inline constexpr std::uintptr_t kVirtUart0Base = 0x09000000U;

class Pl011 {
 public:
  constexpr explicit Pl011(std::uintptr_t base) : base_{base} {}

  /// Line settings and enable (harmless on QEMU, which ignores the divisors).
  void init();

  /**
   * @brief Put as much of @p text into the transmit FIFO as fits now, never
   * waiting. @return the number of bytes taken (0 when the FIFO is full)
   */
  [[nodiscard]] std::size_t try_write(const char* text, std::size_t len);

  /**
   * @brief Write all of @p text, waiting for room: for boot and panic
   * messages only (the cyclic code uses try_write). The wait per byte is
   * bounded; a UART that never drains loses the rest of the text.
   */
  void write_all(const char* text, std::size_t len);

  /// write_all of a NUL-terminated string.
  void write_all(const char* text);

 private:
  std::uintptr_t base_;
};

}  // namespace hal::target

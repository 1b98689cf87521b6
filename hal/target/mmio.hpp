/**
 * @file mmio.hpp
 * @brief Volatile 32-bit register access for the bare-metal target. Every
 * device register of the board (PCIe configuration space, the CAN
 * controller, the UART, the interrupt controller) is read and written 32 bits
 * at a time at an aligned address: the devices are mapped Device-nGnRE, where
 * an unaligned or split access would fault or be torn.
 */
#pragma once

#include <cstdint>

namespace hal::target {

/// Read the 32-bit register at @p address.
[[nodiscard]] inline std::uint32_t mmio_read32(std::uintptr_t address) {
  // NOLINTNEXTLINE(performance-no-int-to-ptr): a device register has a fixed address
  return *reinterpret_cast<const volatile std::uint32_t*>(address);
}

/// Write @p value to the 32-bit register at @p address.
inline void mmio_write32(std::uintptr_t address, std::uint32_t value) {
  // NOLINTNEXTLINE(performance-no-int-to-ptr): a device register has a fixed address
  *reinterpret_cast<volatile std::uint32_t*>(address) = value;
}

}  // namespace hal::target

/**
 * @file pci_ecam.hpp
 * @brief Just enough PCI Express for a board whose CAN controller sits on
 * PCIe: find a function on bus 0 through the ECAM (memory-mapped
 * configuration space), give its memory BARs addresses from a window, and
 * turn on memory decoding, and tell which of the host's INTx lines the
 * function's interrupt pin reaches. No bridges, no I/O BARs, no MSI. A board with the controller on
 * its own bus (an FPGA's AXI port, say) has no use for this file: its register base is a constant.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/expected.hpp"

namespace hal::target {

/// Why the device could not be made usable.
enum class PciError : std::uint8_t {
  kNotFound = 1U,  ///< no function with that vendor and device on bus 0
  kWindowFull,     ///< the window has no room left for a BAR
  kBarAbove4GiB,   ///< a 64-bit BAR that wants more than 32 bits (not assigned)
};

/// Stable lower-case name of an error, for messages.
[[nodiscard]] const char* pci_error_name(PciError error);

/// The CPU-side window of PCI memory space BARs are placed in, [base, end).
struct PciWindow {
  std::uint64_t base{0U};
  std::uint64_t end{0U};
};

inline constexpr std::size_t kPciBarCount = 6U;

/// A function found and enabled: where its BARs now are (0: not implemented).
struct PciDevice {
  std::uint8_t slot{0U};
  /// Interrupt Pin register (0x3D): 1..4 for INTA..INTD, 0 for none.
  std::uint8_t interrupt_pin{0U};
  std::array<std::uint64_t, kPciBarCount> bar_address{};
  std::array<std::uint64_t, kPciBarCount> bar_size{};
};

/**
 * @brief Find function 0 of @p vendor:@p device on bus 0 of the ECAM at
 * @p ecam_base, assign its memory BARs from @p window (advanced past what
 * was taken; each BAR aligned to its size) and set the memory-space enable
 * bit (the INTx disable bit cleared). The window's addresses are used as PCI bus addresses too (the
 * QEMU `virt` board maps its 32-bit window one to one).
 */
[[nodiscard]] hal::Expected<PciDevice, PciError> pci_enable_device(std::uintptr_t ecam_base,
                                                                   std::uint16_t vendor,
                                                                   std::uint16_t device,
                                                                   PciWindow& window);

/// pci_host_intx() of a function without an interrupt pin.
inline constexpr std::uint8_t kPciNoIntx = 0xFFU;

/**
 * @brief The host bridge's INTx line (0 = INTA .. 3 = INTD) that
 * @p device's interrupt pin reaches on bus 0: (slot + pin - 1) % 4. kPciNoIntx
 * when the function has no (or no valid) interrupt pin.
 */
[[nodiscard]] std::uint8_t pci_host_intx(const PciDevice& device);

}  // namespace hal::target

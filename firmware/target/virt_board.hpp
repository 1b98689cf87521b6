/**
 * @file virt_board.hpp
 * @brief The emulated board both images run on: QEMU `virt` (highmem=off),
 * Cortex-A53, the CTU CAN FD controller (ctucan_pci) on its PCIe, a PL011.
 *
 * A real board (e.g. a Zynq with the CTU CAN FD core in its fabric) replaces
 * these addresses with its own, states its controller's clock and adds the
 * CAN transceivers, the STO relay outputs and an external watchdog.
 */
#pragma once

#include <cstddef>
#include <cstdint>

namespace target {

/// PCIe ECAM and the 32-bit PCI memory window of `virt` with highmem=off.
inline constexpr std::uintptr_t kEcamBase = 0x3F000000U;
inline constexpr std::uint64_t kPciWindowBase = 0x10000000U;
inline constexpr std::uint64_t kPciWindowEnd = 0x3EFF0000U;
/// QEMU's ctucan_pci: CTU's vendor id, two cores in BAR1, 16 KiB apart.
inline constexpr std::uint16_t kCtuVendor = 0x1760U;
inline constexpr std::uint16_t kCtuCanDevice = 0xFF00U;
inline constexpr std::size_t kCoresBar = 1U;
inline constexpr std::uintptr_t kCoreStride = 0x4000U;
/// The PCIe host's INTA..INTD: SPIs 3..6 of `virt` (hw/arm/virt.c,
/// VIRT_PCIE), level-triggered; INTID = 32 + SPI.
inline constexpr std::uint32_t kPcieIntaIntid = 35U;
/// The field bus and the internal link, both classic CAN at 1 Mbit/s (ICD).
inline constexpr std::uint32_t kBitrateBps = 1'000'000U;

}  // namespace target

/**
 * @file pci_ecam.cpp
 * @brief Bus-0 enumeration and BAR assignment over ECAM (see pci_ecam.hpp).
 */
#include "hal/target/pci_ecam.hpp"

#include "hal/target/mmio.hpp"

namespace hal::target {

namespace {

// Configuration space registers (PCI Local Bus 3.0, type 0 header).
constexpr std::uintptr_t kCfgVendorDevice = 0x00U;
constexpr std::uintptr_t kCfgCommand = 0x04U;
constexpr std::uintptr_t kCfgBar0 = 0x10U;
constexpr std::uintptr_t kCfgInterrupt = 0x3CU;  // line (0x3C), pin (0x3D)
constexpr std::uint32_t kCommandMemory = 1U << 1U;
constexpr std::uint32_t kCommandIntxDisable = 1U << 10U;
constexpr std::uint32_t kPinShift = 8U;
constexpr std::uint8_t kPinsPerSlot = 4U;  // INTA..INTD
constexpr std::uint32_t kBarIo = 1U << 0U;
constexpr std::uint32_t kBarType64 = 0x4U;  // bits 2:1 == 0b10
constexpr std::uint32_t kBarTypeMask = 0x6U;
constexpr std::uint32_t kBarMemMask = 0xFFFFFFF0U;
constexpr std::uint32_t kNoDevice = 0xFFFFU;
constexpr std::uint8_t kSlotsPerBus = 32U;

/// ECAM: bus << 20 | device << 15 | function << 12 | register (bus 0, function 0).
std::uintptr_t config_address(std::uintptr_t ecam_base, std::uint8_t slot, std::uintptr_t reg) {
  return ecam_base + (static_cast<std::uintptr_t>(slot) << 15U) + reg;
}

/// Size one memory BAR the standard way: all ones, read back what sticks.
std::uint32_t probe_bar(std::uintptr_t bar_address) {
  const std::uint32_t original = mmio_read32(bar_address);
  mmio_write32(bar_address, 0xFFFFFFFFU);
  const std::uint32_t probed = mmio_read32(bar_address);
  mmio_write32(bar_address, original);
  return probed;
}

}  // namespace

const char* pci_error_name(PciError error) {
  switch (error) {
    case PciError::kNotFound:
      return "device not found on bus 0";
    case PciError::kWindowFull:
      return "no room left in the memory window";
    case PciError::kBarAbove4GiB:
      return "a 64-bit BAR larger than 4 GiB";
  }
  return "unknown PCI error";
}

hal::Expected<PciDevice, PciError> pci_enable_device(std::uintptr_t ecam_base, std::uint16_t vendor,
                                                     std::uint16_t device, PciWindow& window) {
  const std::uint32_t wanted =
      static_cast<std::uint32_t>(vendor) | (static_cast<std::uint32_t>(device) << 16U);
  PciDevice found{};
  bool present = false;
  for (std::uint8_t slot = 0U; slot < kSlotsPerBus && !present; ++slot) {
    const std::uint32_t id = mmio_read32(config_address(ecam_base, slot, kCfgVendorDevice));
    if ((id & 0xFFFFU) != kNoDevice && id == wanted) {
      found.slot = slot;
      present = true;
    }
  }
  if (!present) {
    return hal::make_error(PciError::kNotFound);
  }

  // Decoding off while the BARs hold all-ones probes.
  const std::uintptr_t command = config_address(ecam_base, found.slot, kCfgCommand);
  const std::uint32_t command_bits = mmio_read32(command) & 0xFFFFU;
  mmio_write32(command, command_bits & ~kCommandMemory);

  std::uint64_t next = window.base;
  for (std::size_t i = 0U; i < kPciBarCount; ++i) {
    const std::uintptr_t bar = config_address(ecam_base, found.slot, kCfgBar0 + 4U * i);
    const std::uint32_t probed = probe_bar(bar);
    if (probed == 0U || (probed & kBarIo) != 0U) {
      continue;  // not implemented, or I/O space (none on this board)
    }
    const bool is64 = (probed & kBarTypeMask) == kBarType64;
    if (is64 && i + 1U < kPciBarCount) {
      // The upper half must take all ones too, or the BAR wants more than 4 GiB.
      const std::uint32_t upper = probe_bar(bar + 4U);
      if (upper != 0xFFFFFFFFU) {
        return hal::make_error(PciError::kBarAbove4GiB);
      }
    }
    const std::uint64_t size = static_cast<std::uint64_t>(~(probed & kBarMemMask)) + 1U;
    const std::uint64_t address = (next + size - 1U) & ~(size - 1U);
    if (address + size > window.end || address + size < address) {
      return hal::make_error(PciError::kWindowFull);
    }
    mmio_write32(bar, static_cast<std::uint32_t>(address));
    found.bar_address[i] = address;
    found.bar_size[i] = size;
    next = address + size;
    if (is64) {
      ++i;
      mmio_write32(bar + 4U, static_cast<std::uint32_t>(address >> 32U));
    }
  }
  window.base = next;
  found.interrupt_pin = static_cast<std::uint8_t>(
      (mmio_read32(config_address(ecam_base, found.slot, kCfgInterrupt)) >> kPinShift) & 0xFFU);
  // Memory decoding on and INTx allowed; no bus mastering (no DMA).
  mmio_write32(command, (command_bits | kCommandMemory) & ~kCommandIntxDisable);
  return found;
}

std::uint8_t pci_host_intx(const PciDevice& device) {
  if (device.interrupt_pin == 0U || device.interrupt_pin > kPinsPerSlot) {
    return kPciNoIntx;
  }
  // The standard swizzle of a slot's pins onto the host's four lines
  // (PCI-to-PCI Bridge Architecture 1.2, 9.1), which `virt` uses for bus 0.
  return static_cast<std::uint8_t>((device.slot + device.interrupt_pin - 1U) % kPinsPerSlot);
}

}  // namespace hal::target

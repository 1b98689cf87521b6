/**
 * @file gic.cpp
 * @brief GICv2 distributor and CPU interface set-up (see gic.hpp).
 */
#include "hal/target/gic.hpp"

#include "hal/target/mmio.hpp"

namespace hal::target {

namespace {

constexpr std::uintptr_t kGicdCtlr = 0x000U;
constexpr std::uintptr_t kGicdIsenabler = 0x100U;
constexpr std::uintptr_t kGicdIpriorityr = 0x400U;
constexpr std::uintptr_t kGicdItargetsr = 0x800U;
constexpr std::uintptr_t kGicdIcfgr = 0xC00U;
constexpr std::uintptr_t kGiccCtlr = 0x000U;
constexpr std::uintptr_t kGiccPmr = 0x004U;
constexpr std::uint32_t kEnableBothGroups = 0x3U;
constexpr std::uint32_t kOpenMask = 0xFFU;
constexpr std::uint32_t kCpu0 = 0x01U;
constexpr std::uint32_t kIcfgrEdge = 0x2U;  // bit 1 of the interrupt's two-bit field

/// Replace byte @p intid % 4 of the byte-per-interrupt register bank at @p bank.
void set_byte_field(std::uintptr_t bank, std::uint32_t intid, std::uint32_t value) {
  // Word access: the registers are byte-accessible too, but every device
  // register on this board is accessed 32 bits at a time (mmio.hpp).
  const std::uintptr_t word = bank + (intid & ~3U);
  const std::uint32_t shift = 8U * (intid & 3U);
  const std::uint32_t old = mmio_read32(word);
  mmio_write32(word, (old & ~(0xFFU << shift)) | ((value & 0xFFU) << shift));
}

}  // namespace

void gic_enable(std::uintptr_t gicd_base, std::uintptr_t gicc_base) {
  mmio_write32(gicd_base + kGicdCtlr, kEnableBothGroups);
  mmio_write32(gicc_base + kGiccPmr, kOpenMask);
  mmio_write32(gicc_base + kGiccCtlr, kEnableBothGroups);
}

bool gic_enable_interrupt(std::uintptr_t gicd_base, std::uint32_t intid, std::uint8_t priority,
                          GicTrigger trigger) {
  if (intid > kGicMaxIntid) {
    return false;
  }
  set_byte_field(gicd_base + kGicdIpriorityr, intid, priority);
  if (intid >= kGicFirstSpi) {
    set_byte_field(gicd_base + kGicdItargetsr, intid, kCpu0);
    const std::uintptr_t cfg_word =
        gicd_base + kGicdIcfgr + static_cast<std::uintptr_t>(4U * (intid / 16U));
    const std::uint32_t shift = 2U * (intid % 16U);
    const std::uint32_t cfg = mmio_read32(cfg_word) & ~(kIcfgrEdge << shift);
    mmio_write32(cfg_word, cfg | (trigger == GicTrigger::kEdge ? kIcfgrEdge << shift : 0U));
  }
  // ISENABLER is write-one-to-set: the other interrupts' bits are left alone.
  mmio_write32(gicd_base + kGicdIsenabler + static_cast<std::uintptr_t>(4U * (intid / 32U)),
               1U << (intid % 32U));
  return true;
}

}  // namespace hal::target

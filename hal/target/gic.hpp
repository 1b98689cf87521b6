/**
 * @file gic.hpp
 * @brief The few GICv2 registers the firmware uses (GIC architecture
 * specification v2, 4.3 and 4.4): turn the distributor and CPU interface on
 * and forward single interrupts to CPU 0, so that they wake WFI.
 *
 * The firmware never takes an interrupt: PSTATE.I stays masked and no
 * handler is installed. WFI still wakes on an interrupt the CPU interface
 * signals, so a forwarded interrupt is a wake-up only. Nothing reads
 * GICC_IAR: a level-triggered interrupt is pending exactly while its line is
 * high (there is no active state to leave), and its source is cleared at the
 * device.
 */
#pragma once

#include <cstdint>

namespace hal::target {

/// How an interrupt's line is sampled (GICD_ICFGR).
enum class GicTrigger : std::uint8_t {
  kLevel = 0U,  ///< pending while the line is high
  kEdge,        ///< pending from a rising edge until acknowledged
};

/// First shared peripheral interrupt: INTIDs below are SGIs and PPIs.
inline constexpr std::uint32_t kGicFirstSpi = 32U;
/// GICv2 has at most 1020 interrupts (1020..1023 are special).
inline constexpr std::uint32_t kGicMaxIntid = 1019U;
/// The priority the firmware gives its wake-up sources: numerically below
/// (more urgent than) the open mask it sets in GICC_PMR.
inline constexpr std::uint8_t kGicWakePriority = 0x80U;

/**
 * @brief Enable the distributor (GICD_CTLR) and the CPU interface
 * (GICC_CTLR) for both groups, priority mask fully open (GICC_PMR 0xFF).
 */
void gic_enable(std::uintptr_t gicd_base, std::uintptr_t gicc_base);

/**
 * @brief Forward interrupt @p intid to CPU 0: priority (GICD_IPRIORITYR),
 * target (GICD_ITARGETSR, SPIs only: SGI/PPI targets are fixed), trigger
 * (GICD_ICFGR, SPIs only: a PPI's is fixed on this GIC), then the enable
 * bit (GICD_ISENABLER) last.
 * @return false, and nothing written, when @p intid is beyond kGicMaxIntid
 */
[[nodiscard]] bool gic_enable_interrupt(std::uintptr_t gicd_base, std::uint32_t intid,
                                        std::uint8_t priority, GicTrigger trigger);

}  // namespace hal::target

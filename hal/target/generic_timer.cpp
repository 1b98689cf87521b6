/**
 * @file generic_timer.cpp
 * @brief The generic timer's virtual counter and timer (ARMv8-A ARM, D11),
 * and the few GICv2 registers that route its interrupt (GIC architecture
 * specification v2, 4.3 and 4.4).
 */
#include "hal/target/generic_timer.hpp"

#include "hal/target/mmio.hpp"

namespace hal::target {

namespace {

constexpr std::uint64_t kUsPerSecond = 1'000'000U;

// CNTV_CTL_EL0
constexpr std::uint64_t kTimerEnable = 1U << 0U;
constexpr std::uint64_t kTimerMask = 1U << 1U;

// GICv2
constexpr std::uint32_t kVirtualTimerPpi = 27U;
constexpr std::uintptr_t kGicdCtlr = 0x000U;
constexpr std::uintptr_t kGicdIsenabler0 = 0x100U;
constexpr std::uintptr_t kGicdIpriorityr = 0x400U;
constexpr std::uintptr_t kGiccCtlr = 0x000U;
constexpr std::uintptr_t kGiccPmr = 0x004U;
constexpr std::uint32_t kEnableBothGroups = 0x3U;
constexpr std::uint32_t kLowestMask = 0xFFU;
constexpr std::uint32_t kTimerPriority = 0x80U;

std::uint64_t read_counter() {
  std::uint64_t value = 0U;
  // The ISB keeps the read from being done early, out of program order.
  asm volatile("isb\n\tmrs %0, cntvct_el0" : "=r"(value) : : "memory");
  return value;
}

std::uint64_t read_frequency() {
  std::uint64_t value = 0U;
  asm volatile("mrs %0, cntfrq_el0" : "=r"(value));
  return value;
}

void set_compare(std::uint64_t ticks) {
  asm volatile("msr cntv_cval_el0, %0\n\tisb" : : "r"(ticks) : "memory");
}

void set_control(std::uint64_t bits) {
  asm volatile("msr cntv_ctl_el0, %0\n\tisb" : : "r"(bits) : "memory");
}

void wait_for_interrupt() {
  asm volatile("dsb sy\n\twfi" : : : "memory");
}

}  // namespace

GenericTimerClock::GenericTimerClock() : frequency_hz_{read_frequency()} {
  // A counter without a frequency would make every time 0: take QEMU's
  // 62.5 MHz rather than divide by zero (a real board's boot code sets it).
  if (frequency_hz_ == 0U) {
    frequency_hz_ = 62'500'000U;
  }
}

std::uint64_t GenericTimerClock::now_us() const {
  const std::uint64_t ticks = read_counter();
  return (ticks / frequency_hz_) * kUsPerSecond +
         (ticks % frequency_hz_) * kUsPerSecond / frequency_hz_;
}

std::uint64_t GenericTimerClock::ticks_at(std::uint64_t time_us) const {
  // Rounded up: the timer must not fire before the deadline.
  return (time_us / kUsPerSecond) * frequency_hz_ +
         ((time_us % kUsPerSecond) * frequency_hz_ + kUsPerSecond - 1U) / kUsPerSecond;
}

void GenericTimerClock::enable_wakeup(std::uintptr_t gicd_base, std::uintptr_t gicc_base) {
  set_control(kTimerMask);  // no output until a wait arms it
  const std::uintptr_t priority_word = gicd_base + kGicdIpriorityr + (kVirtualTimerPpi & ~3U);
  const std::uint32_t shift = 8U * (kVirtualTimerPpi & 3U);
  const std::uint32_t priorities = mmio_read32(priority_word);
  mmio_write32(priority_word, (priorities & ~(0xFFU << shift)) | (kTimerPriority << shift));
  mmio_write32(gicd_base + kGicdIsenabler0, 1U << kVirtualTimerPpi);
  mmio_write32(gicd_base + kGicdCtlr, kEnableBothGroups);
  mmio_write32(gicc_base + kGiccPmr, kLowestMask);
  mmio_write32(gicc_base + kGiccCtlr, kEnableBothGroups);
  wakeup_ = true;
}

bool GenericTimerClock::wait_until(std::uint64_t deadline_us) const {
  const std::uint64_t start_us = now_us();
  const bool cut = deadline_us > start_us + kMaxWaitUs;
  const std::uint64_t until_us = cut ? start_us + kMaxWaitUs : deadline_us;
  if (!wakeup_) {
    // Bounded by the counter: it advances whatever the core does.
    while (now_us() < until_us) {
      asm volatile("yield");
    }
    return !cut;
  }
  set_compare(ticks_at(until_us));
  set_control(kTimerEnable);  // output unmasked: ISTATUS raises PPI 27 at the deadline
  std::uint32_t wakeups = 0U;
  while (now_us() < until_us && wakeups < kMaxWakeups) {
    wait_for_interrupt();
    ++wakeups;
  }
  // Masked again, so that the level-triggered PPI drops and the next WFI sleeps.
  set_control(kTimerMask);
  return !cut && now_us() >= until_us;
}

}  // namespace hal::target

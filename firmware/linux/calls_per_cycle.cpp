/**
 * @file calls_per_cycle.cpp
 * @brief The histogram of system calls per cycle.
 */
#include "firmware/linux/calls_per_cycle.hpp"

#include <cstdint>

namespace plc {

void CallsPerCycle::note(std::uint32_t voted, std::uint64_t calls) {
  if (!started_) {
    if (voted == 0U) {
      return;  // still starting up
    }
    started_ = true;
    last_voted_ = voted;
    last_calls_ = calls;
    return;
  }
  const std::uint32_t voted_now = voted - last_voted_;  // wraps like the engine's count
  if (voted_now == 0U) {
    return;  // this wake-up's calls belong to the cycle being made
  }
  const std::uint64_t spent = calls >= last_calls_ ? calls - last_calls_ : 0U;
  const std::uint64_t each = spent / voted_now;
  bins_[each < kBins ? each : kBins - 1U] += voted_now;
  const std::uint32_t per = each < UINT32_MAX ? static_cast<std::uint32_t>(each) : UINT32_MAX;
  max_ = per > max_ ? per : max_;
  cycles_ += voted_now;
  calls_ += spent;
  last_voted_ = voted;
  last_calls_ = calls;
}

std::uint32_t CallsPerCycle::percentile(std::uint32_t percent) const {
  if (cycles_ == 0U) {
    return 0U;
  }
  const std::uint64_t p = percent > 100U ? 100U : percent;
  // The smallest count with at least p % of the cycles at or below it.
  const std::uint64_t need = (cycles_ * p + 99U) / 100U;
  std::uint64_t seen = 0U;
  for (std::uint32_t n = 0U; n < kBins; ++n) {
    seen += bins_[n];
    if (seen >= need && seen > 0U) {
      return n;
    }
  }
  return kBins - 1U;
}

double CallsPerCycle::mean() const {
  return cycles_ == 0U ? 0.0 : static_cast<double>(calls_) / static_cast<double>(cycles_);
}

}  // namespace plc

/**
 * @file bench_timing.hpp
 * @brief Per-call timing by the time-stamp counter, fenced so the timed code
 * cannot drift across the reads; the cost of an empty measurement is
 * subtracted. steady_clock calibrates the counter (constant_tsc assumed).
 */
#pragma once

#include <x86intrin.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

namespace bench {

inline std::uint64_t ticks() {
  _mm_lfence();
  const std::uint64_t t = __rdtsc();
  _mm_lfence();
  return t;
}

struct TickClock {
  double ns_per_tick{1.0};
  double overhead_ticks{0.0};
};

/// Measure the counter's rate over 200 ms and the median empty measurement.
inline TickClock calibrate() {
  TickClock c;
  const auto w0 = std::chrono::steady_clock::now();
  const std::uint64_t t0 = ticks();
  while (std::chrono::steady_clock::now() - w0 < std::chrono::milliseconds(200)) {
  }
  const auto w1 = std::chrono::steady_clock::now();
  const std::uint64_t t1 = ticks();
  c.ns_per_tick =
      static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(w1 - w0).count()) /
      static_cast<double>(t1 - t0);
  std::vector<std::uint64_t> empty(100000U);
  for (auto& e : empty) {
    const std::uint64_t a = ticks();
    const std::uint64_t b = ticks();
    e = b - a;
  }
  std::nth_element(empty.begin(), empty.begin() + 50000, empty.end());
  c.overhead_ticks = static_cast<double>(empty[50000]);
  return c;
}

/// Quantile @p q (0..1) of @p v (sorted in place).
inline double quantile(std::vector<double>& v, double q) {
  if (v.empty()) {
    return 0.0;
  }
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1U));
  return v[i];
}

}  // namespace bench

/**
 * @file random_source.hpp
 * @brief The random numbers of can-inject's random mode: SplitMix64 (Steele,
 * Lea, Flood 2014), with its own mappings to [0, 1) and to 0..n-1, so that a
 * seed gives the same sequence with any compiler and standard library
 * (std::uniform_*_distribution are implementation-defined).
 */
#pragma once

#include <cstdint>

namespace inject {

/// A deterministic 64-bit generator.
class RandomSource {
 public:
  explicit RandomSource(std::uint64_t seed) : state_(seed) {}

  /// The next 64 random bits.
  std::uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31U);
  }

  /// Uniform in [0, 1), 53 bits.
  double uniform() { return static_cast<double>(next() >> 11U) * 0x1.0p-53; }

  /// Uniform in 0..n-1 (0 when n is 0).
  std::uint64_t below(std::uint64_t n) {
    if (n == 0U) {
      return 0U;
    }
    const auto k = static_cast<std::uint64_t>(uniform() * static_cast<double>(n));
    return k < n ? k : n - 1U;
  }

 private:
  std::uint64_t state_;
};

}  // namespace inject

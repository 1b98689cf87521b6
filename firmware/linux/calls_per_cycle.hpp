/**
 * @file calls_per_cycle.hpp
 * @brief How many system calls a channel process makes per cycle: the cost
 * of the reaction path on Linux, counted by the process itself.
 *
 * The front end tells it, after each wake-up, how many cycles the engine
 * has voted in all and how many system calls the process has made in all;
 * the calls since the previous vote belong to the cycles voted since (split
 * evenly when one wake-up voted several). Start-up calls, before the first
 * vote, are not counted. A fixed histogram, no heap.
 */
#pragma once

#include <array>
#include <cstdint>

namespace plc {

class CallsPerCycle {
 public:
  /// Per-cycle counts 0..kBins-2 have a bin each; the last bin holds the rest.
  static constexpr std::uint32_t kBins = 64U;

  /// After a wake-up: @p voted cycles voted in all, @p calls system calls in all.
  void note(std::uint32_t voted, std::uint64_t calls);

  /// Cycles counted.
  [[nodiscard]] std::uint64_t cycles() const { return cycles_; }
  /// Calls per cycle that @p percent percent of the cycles did not exceed
  /// (50: the median; the last bin's cycles count as kBins - 1); 0 when none.
  [[nodiscard]] std::uint32_t percentile(std::uint32_t percent) const;
  /// The most calls one cycle took.
  [[nodiscard]] std::uint32_t max() const { return max_; }
  /// Calls per cycle on average.
  [[nodiscard]] double mean() const;

 private:
  bool started_{false};
  std::uint32_t last_voted_{0U};
  std::uint64_t last_calls_{0U};
  std::uint64_t cycles_{0U};
  std::uint64_t calls_{0U};
  std::uint32_t max_{0U};
  std::array<std::uint64_t, kBins> bins_{};
};

}  // namespace plc

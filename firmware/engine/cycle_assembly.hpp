/**
 * @file cycle_assembly.hpp
 * @brief Cycle assembly: the six encoder pairs of one counter collected into
 * one cycle of data, and the freshest handle sample held beside them.
 *
 * A cycle is complete when every axis has an accepted pair with its counter.
 * Two counters are assembled at a time (the current one and a head start on
 * the next); a third evicts the older. Once a cycle has been decided from
 * data, a sample of a counter at most a few counters up to the last decided
 * one, from data or by the watchdog, is late: it is dropped, and no counter
 * is decided twice. Anything else is a producer (re)starting with its own
 * counter, which is followed.
 * No allocation, fixed storage.
 */
#pragma once

#include <array>
#include <cstdint>

#include "can_protocol/icd.hpp"
#include "firmware/adapt/channel_cores.hpp"

namespace plc {

/// True when counter @p a is at or before @p b in the 8-bit sequence.
[[nodiscard]] constexpr bool counter_not_after(std::uint8_t a, std::uint8_t b) {
  return static_cast<std::uint8_t>(b - a) < 128U;
}

class CycleAssembly {
 public:
  /// A sample this many counters up to the last decided one is late.
  static constexpr std::uint8_t kLateWindow = 8U;

  /// What one axis's sample did.
  enum class Added : std::uint8_t {
    kPartial,   ///< taken; its cycle still misses an axis
    kComplete,  ///< it completed the cycle of its counter: decide it
    kLate,      ///< its counter was decided already: dropped
  };

  /**
   * @brief Take axis @p axis_index (0..5) of @p s.
   * @return kComplete when this completed the cycle of s.counter: @p
   * complete holds it (complete = true)
   */
  [[nodiscard]] Added add(std::size_t axis_index, const canp::EncoderSample& s,
                          EncoderCycle& complete);

  /// Cycle @p counter was decided (from data when @p from_data): older
  /// partial cycles are given up, and samples for it from now on are late.
  void decided(std::uint8_t counter, bool from_data);

  /// The handle producer's latest accepted sample.
  void take_handle(const canp::HandleSample& h) {
    handle_ = h;
    have_handle_ = true;
  }
  /// After the handle producer's outage: a stale sample must not count.
  void forget_handle() { have_handle_ = false; }
  [[nodiscard]] bool have_handle() const { return have_handle_; }
  [[nodiscard]] const canp::HandleSample& handle() const { return handle_; }

 private:
  struct Slot {
    bool used{false};
    std::uint8_t counter{0U};
    std::uint8_t have{0U};  ///< bit i: axis i+1 accepted for this counter
    EncoderCycle data{};
  };

  [[nodiscard]] Slot& slot_for(std::uint8_t counter);

  std::array<Slot, 2> slots_{};
  bool have_data_decision_{false};
  std::uint8_t last_decided_{0U};
  bool have_handle_{false};
  canp::HandleSample handle_{};
};

}  // namespace plc

/**
 * @file cycle_assembly.hpp
 * @brief Cycle assembly: the six encoder pairs of one counter collected into
 * one cycle of data, and the freshest handle sample held beside them.
 *
 * A cycle is complete when every axis has an accepted pair with its counter.
 * Two counters are assembled at a time (the current one and a head start on
 * the next); a third evicts the older. Late data of a counter already decided
 * from data is dropped; only a few counters back count as late, anything else
 * is a producer (re)starting with its own counter, which is followed.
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
  /// Counters this far behind the last data-based decision are late data.
  static constexpr std::uint8_t kLateWindow = 8U;

  /**
   * @brief Take axis @p axis_index (0..5) of @p s.
   * @return true when this completed the cycle of s.counter: @p complete
   * holds it (complete = true)
   */
  [[nodiscard]] bool add(std::size_t axis_index, const canp::EncoderSample& s,
                         EncoderCycle& complete);

  /// Cycle @p counter was decided (from data when @p from_data): older
  /// partial cycles are given up, and data for it from now on is late.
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
  std::uint8_t last_data_counter_{0U};
  bool have_handle_{false};
  canp::HandleSample handle_{};
};

}  // namespace plc

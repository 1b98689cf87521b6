/**
 * @file cycle_assembly.hpp
 * @brief Cycle assembly: the six encoder pairs of one counter collected into
 * one cycle of data, and the freshest handle sample held beside them.
 *
 * A cycle is complete when every axis has an accepted pair with its counter.
 * Two counters are assembled at a time (the current one and a head start on
 * the next); a third evicts the older. Late data is dropped, never decided a
 * second time: data of a counter already decided from data (a few counters
 * back), and data of a counter the watchdog decided without data since then
 * (its producers were late, not restarted). Anything else, and anything after
 * a producer's restart, is a producer (re)starting with its own counter,
 * which is followed.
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
  /// Counters this far behind the last data-based decision are late data;
  /// as many decided without data after it are too.
  static constexpr std::uint8_t kLateWindow = 8U;

  /// What one axis's sample did.
  enum class Added : std::uint8_t {
    kPartial,   ///< taken; its cycle still misses an axis (or the sample is late)
    kComplete,  ///< it completed the cycle of its counter: decide it
    kLate,      ///< it completed a cycle the watchdog decided already: dropped
  };

  /**
   * @brief Take axis @p axis_index (0..5) of @p s.
   * @return kComplete when this completed the cycle of s.counter: @p
   * complete holds it (complete = true)
   */
  [[nodiscard]] Added add(std::size_t axis_index, const canp::EncoderSample& s,
                          EncoderCycle& complete);

  /// Cycle @p counter was decided (from data when @p from_data): older
  /// partial cycles are given up, and data for it from now on is late.
  void decided(std::uint8_t counter, bool from_data);

  /// An encoder's producer restarted (its receiver was reset after SCT):
  /// the counters decided without data are no longer its sequence, and its
  /// data for them is followed, not dropped.
  void producer_restarted() {
    ahead_ = 0U;
    ahead_closed_ = true;
  }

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
  /// Counters the watchdog decided since the last data-based decision, at
  /// most kLateWindow, none counted after a producer restarted.
  std::uint8_t ahead_{0U};
  bool ahead_closed_{false};
  bool have_handle_{false};
  canp::HandleSample handle_{};
};

}  // namespace plc

/**
 * @file channel.hpp
 * @brief Channel A as the firmware drives it: one call per cycle, from the
 * cycle's validated axis data to the channel's result.
 */
#pragma once

#include "channel_a/checks.hpp"
#include "channel_a/input_stage.hpp"
#include "channel_a/params.hpp"

namespace cha {

/// Channel A's per-cycle result: the five checks, inputs_ok and the values.
struct CycleResult {
  CheckResult checks{};
  bool inputs_ok{false};
  InputFault input_fault{InputFault::kWarmingUp};
  std::uint8_t input_fault_joint{0U};
  /// The cycle may run: inputs usable and all five checks passed.
  [[nodiscard]] bool safe() const { return inputs_ok && checks.all_ok(); }
};

/// Channel A: checks and input stage together; fixed storage.
class ChannelA {
 public:
  /// @return false when the parameters are refused (every cycle is then unsafe)
  [[nodiscard]] bool init(const Params& params);
  /// Forget the input history: the next cycles warm up again, as after init().
  void reset() { stage_.reset(); }
  /// Evaluate one cycle. Never allocates.
  [[nodiscard]] CycleResult cycle(const CycleInput& input);
  [[nodiscard]] const Checker& checker() const { return checker_; }

 private:
  Checker checker_{};
  InputStage stage_{};
};

}  // namespace cha

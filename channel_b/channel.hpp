/**
 * @file channel.hpp
 * @brief Channel B as the firmware drives it: one call per cycle, from the
 * cycle's readings to channel B's verdict.
 */
#pragma once

#include "channel_b/intake.hpp"
#include "channel_b/monitor.hpp"
#include "channel_b/params.hpp"

namespace chb {

/// Channel B's per-cycle outcome.
struct Outcome {
  Verdict verdict{};
  bool inputs_trusted{false};
  IntakeIssue issue{IntakeIssue::kNoHistory};
  std::uint8_t issue_axis{0U};
  [[nodiscard]] bool safe() const { return inputs_trusted && verdict.safe(); }
};

/// Channel B: intake and monitor together; fixed storage.
class ChannelB {
 public:
  /// @return false when the configuration is refused (every cycle is then unsafe)
  [[nodiscard]] bool configure(const Config& config);
  /// Forget the intake's memory: the next cycle warms up again, as after configure().
  void restart() { intake_.restart(); }
  /// Judge one cycle. Never allocates.
  [[nodiscard]] Outcome cycle(const Readings& readings);
  [[nodiscard]] const Monitor& monitor() const { return monitor_; }

 private:
  Monitor monitor_{};
  IntakeStage intake_{};
  bool configured_{false};
};

}  // namespace chb

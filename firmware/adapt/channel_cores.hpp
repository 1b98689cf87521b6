/**
 * @file channel_cores.hpp
 * @brief One firmware-side face for both channels: the cycle engine drives
 * channel A or channel B through this interface, without knowing which.
 */
#pragma once

#include <array>
#include <cstdint>

#include "channel_a/channel.hpp"
#include "channel_b/channel.hpp"
#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/adapt/channel_verdict.hpp"
#include "firmware/config/cell_config.hpp"
#include "hal/expected.hpp"

namespace plc {

/// One cycle of encoder data as the cycle assembly collected it.
struct EncoderCycle {
  std::array<std::int32_t, kJointCount> position_urad{};
  std::array<std::int16_t, kJointCount> velocity_mrad_s{};
  std::uint8_t counter{0U};
  bool complete{false};  ///< false: some axis had no accepted pair for this counter
};

/// A channel's result for one cycle, in the firmware's form.
struct CoreResult {
  ChannelVerdict verdict{};
  bool inputs_ok{false};
  const char* input_fault{"warming_up"};  ///< stable name, "none" when inputs_ok
  std::uint8_t input_fault_joint{0U};
};

/// A channel behind the cycle engine.
class ChannelCore {
 public:
  ChannelCore() = default;
  ChannelCore(const ChannelCore&) = delete;
  ChannelCore& operator=(const ChannelCore&) = delete;
  ChannelCore(ChannelCore&&) = delete;
  ChannelCore& operator=(ChannelCore&&) = delete;
  virtual ~ChannelCore() = default;

  /// Take the cell; derive limits and signature. @return why the channel
  /// refused the cell, if it did (it then judges every cycle unsafe)
  [[nodiscard]] virtual hal::Expected<void, ChannelRefusal> init(const CellConfig& cell) = 0;
  /// Forget the input history, as at start-up. The cycle engine never calls
  /// it (a reset of the PLC keeps the channels' history: the inputs stay
  /// continuous); the benchmarks do, to time each state from a known history.
  virtual void reset() = 0;
  /// Evaluate one cycle (never allocates).
  [[nodiscard]] virtual CoreResult cycle(const EncoderCycle& in) = 0;
  /// The configuration signature this channel computed.
  [[nodiscard]] virtual std::uint32_t signature() const = 0;
  /// The channel's derived limits (for event logs).
  [[nodiscard]] virtual const ChannelLimits& limits() const = 0;
};

/// Channel A behind ChannelCore.
class CoreA final : public ChannelCore {
 public:
  [[nodiscard]] hal::Expected<void, ChannelRefusal> init(const CellConfig& cell) override;
  void reset() override { channel_.reset(); }
  [[nodiscard]] CoreResult cycle(const EncoderCycle& in) override;
  [[nodiscard]] std::uint32_t signature() const override { return limits_.signature; }
  [[nodiscard]] const ChannelLimits& limits() const override { return limits_; }

 private:
  cha::ChannelA channel_{};
  ChannelLimits limits_{};
};

/// Channel B behind ChannelCore.
class CoreB final : public ChannelCore {
 public:
  [[nodiscard]] hal::Expected<void, ChannelRefusal> init(const CellConfig& cell) override;
  void reset() override { channel_.restart(); }
  [[nodiscard]] CoreResult cycle(const EncoderCycle& in) override;
  [[nodiscard]] std::uint32_t signature() const override { return limits_.signature; }
  [[nodiscard]] const ChannelLimits& limits() const override { return limits_; }

 private:
  chb::ChannelB channel_{};
  ChannelLimits limits_{};
};

}  // namespace plc

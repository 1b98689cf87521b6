/**
 * @file channel_adapters.hpp
 * @brief Firmware glue: the loaded cell into each channel's own parameter type,
 * and each channel's derived limits back into one firmware record.
 *
 * The channels are leaves with their own types and number formats; this is
 * the only place that knows both sides.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "channel_a/params.hpp"
#include "channel_b/params.hpp"
#include "firmware/config/cell_config.hpp"
#include "hal/expected.hpp"

namespace plc {

/// @brief Channel A's parameters for @p cell (double, SI).
[[nodiscard]] cha::Params to_channel_a(const CellConfig& cell);

/// @brief Channel B's parameters for @p cell (long double, per-joint layout).
[[nodiscard]] chb::Config to_channel_b(const CellConfig& cell);

/// One channel's derived limits and signature, as the firmware compares them.
struct ChannelLimits {
  std::array<double, kJointCount> qdot_ub_rad_s{};
  std::array<double, kJointCount> qddot_ub_rad_s2{};
  double min_distance_m{0.0};
  double max_rel_velocity_m_s{0.0};
  std::array<double, 3> tcp_ref_m{};
  std::uint32_t signature{0U};
};

/// What a channel refused in a cell: a setting, or a limit it derived from them.
enum class Refused : std::uint8_t {
  kStopTime,                ///< limits.stop_time_s
  kTcpSpeed,                ///< limits.tcp_speed_max_m_s
  kJointVelocityBound,      ///< a joint's eq. (1) bound qdot_ub
  kJointAccelerationBound,  ///< a joint's eq. (2) bound qddot_ub
  kTcpAtReference,          ///< the TCP at robot.q_ref_deg
  kSignature,               ///< the configuration signature cannot encode a value
  kChecks,                  ///< the channel's checks refused their parameters
};

/// Why a channel refused a cell (the first problem it found).
struct ChannelRefusal {
  char channel{'A'};  ///< 'A' or 'B'
  Refused what{Refused::kChecks};
  std::uint8_t joint{0U};  ///< 1..6 for a joint's bound, 0 otherwise
  double value{0.0};       ///< the refused value (NaN when there is none)
};

inline constexpr std::size_t kRefusalTextCapacity = 256U;

/// One sentence naming the channel, what it refused, the value and the rule,
/// e.g. "channel A refuses limits.stop_time_s = 0: it must be positive and finite".
void describe(const ChannelRefusal& refusal, std::array<char, kRefusalTextCapacity>& out);

/// Channel A's derived limits and signature for @p cell, or why it refuses them.
[[nodiscard]] hal::Expected<ChannelLimits, ChannelRefusal> channel_a_limits(const CellConfig& cell);

/// Channel B's derived limits and signature for @p cell, or why it refuses them.
[[nodiscard]] hal::Expected<ChannelLimits, ChannelRefusal> channel_b_limits(const CellConfig& cell);

}  // namespace plc

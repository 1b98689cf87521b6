/**
 * @file bus_timing.hpp
 * @brief Worst-case frame lengths and response times of CAN messages, after
 * Davis, Burns, Bril and Lukkien, "Controller Area Network (CAN) schedulability
 * analysis: Refuted, revisited and revised", Real-Time Systems 35 (2007).
 *
 * Fixed-priority non-preemptive scheduling by identifier (lower wins), worst-
 * case bit stuffing, blocking by the longest lower-priority frame, and the
 * revised test over every instance in the priority level-m busy period.
 * Integer arithmetic in nanoseconds; no allocation.
 */
#pragma once

#include <cstddef>
#include <cstdint>

namespace canp {

/// One periodic message on a bus.
struct BusMessage {
  std::uint32_t id{0U};
  std::uint8_t dlc{0U};
  bool extended{false};
  std::uint32_t period_us{0U};
  std::uint32_t deadline_us{0U};
  std::uint32_t jitter_us{0U};  ///< queuing jitter
  const char* name{""};
};

/**
 * @brief Worst-case length in bits of a classic frame with @p dlc data bytes,
 * stuff bits and the 3-bit interframe space included:
 * g + 8n + 13 + floor((g + 8n - 1) / 4), g = 34 (standard) or 54 (extended);
 * for standard frames that is 55 + 10n.
 */
[[nodiscard]] std::uint32_t worst_case_frame_bits(std::uint8_t dlc, bool extended);

/// Result of the analysis for one message.
struct ResponseTime {
  bool converged{false};              ///< false: the busy period does not end (overload)
  std::uint64_t worst_ns{0U};         ///< worst-case response time R_m
  std::uint64_t transmission_ns{0U};  ///< C_m
  std::uint32_t instances{0U};        ///< Q_m, instances examined in the busy period
  [[nodiscard]] bool meets(std::uint32_t deadline_us) const {
    return converged && worst_ns <= std::uint64_t{deadline_us} * 1000U;
  }
};

/**
 * @brief Worst-case response time of every message.
 * @param messages  the bus's messages (distinct identifiers)
 * @param count     number of messages
 * @param bitrate_bps nominal bit rate
 * @param[out] out  one result per message, in the same order
 * @return false for an empty set, a zero period or bit rate, or duplicate IDs
 */
[[nodiscard]] bool analyse_response_times(const BusMessage* messages, std::size_t count,
                                          std::uint32_t bitrate_bps, ResponseTime* out);

/// Bits per second that all messages need on average (sum of C_m / T_m, in bits).
[[nodiscard]] double bus_load(const BusMessage* messages, std::size_t count,
                              std::uint32_t bitrate_bps);

inline constexpr std::size_t kFieldBusMessages = 16U;

/**
 * @brief The field bus of can_protocol/ICD.md for a cycle of @p period_us:
 * STO pair, six encoder pairs, handle pair; deadline = period.
 */
void field_bus_messages(std::uint32_t period_us, BusMessage (&out)[kFieldBusMessages]);

inline constexpr std::size_t kLinkBusMessages = 2U;

/// The internal link (can_protocol/ICD.md): one verdict frame per channel per cycle.
void link_bus_messages(std::uint32_t period_us, BusMessage (&out)[kLinkBusMessages]);

}  // namespace canp

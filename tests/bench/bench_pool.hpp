/**
 * @file bench_pool.hpp
 * @brief The benchmarks' input: a fixed-seed pool of joint states across the
 * regimes that matter (far from the operator, near each threshold, touching),
 * each as the three consecutive encoder cycles a channel needs to judge it.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "firmware/adapt/channel_cores.hpp"
#include "firmware/config/cell_config.hpp"

namespace bench {

/// 40 x 256: a whole number of counter wraps, so cycling through the pool
/// keeps the SRDO counters consecutive.
inline constexpr std::size_t kPoolSize = 10240U;
inline constexpr std::uint32_t kPoolSeed = 20260812U;

enum class Regime : std::uint8_t { kFar, kNearDistance, kTouching, kNearApproach };
inline constexpr std::size_t kRegimes = 4U;

/// One state: after a reset, prime[0], prime[1], then cycle are consecutive
/// cycles at constant joint velocity; `cycle` is the one judged.
struct PoolState {
  std::array<plc::EncoderCycle, 2> prime{};
  plc::EncoderCycle cycle{};
  /// The joint state the channels derive from `cycle` (quantised as on the bus).
  std::array<double, plc::kJointCount> q_rad{};
  std::array<double, plc::kJointCount> qd_rad_s{};
  Regime regime{Regime::kFar};
};

struct Pool {
  std::vector<PoolState> states;
  std::array<std::size_t, kRegimes> count{};
  std::size_t attempts{0U};
};

/// Build the pool for @p cell (deterministic for a given seed).
Pool make_pool(const plc::CellConfig& cell, std::uint32_t seed);

const char* regime_name(Regime r);

}  // namespace bench

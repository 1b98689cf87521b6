/**
 * @file fault_injection.hpp
 * @brief Deliberate channel faults for the fault-injection campaign
 * (`make faults`), compiled only into `build/bin/plc-fi`
 * (-DPLC_FAULT_INJECTION); the production `plc` has none of this.
 *
 * `--fi MODE:AFTER[:PARAM]` wraps the channel's core from cycle AFTER on:
 * - `wrong-result:N`  the core reports a TCP speed of 9.99 m/s (its TCP
 *   check fails) while the motion is safe: the channels disagree;
 * - `stuck-safe:N`    the core reports every check passing whatever the
 *   inputs (the dangerous wrong result): only the peer can catch it;
 * - `slow:N:US`       each cycle's computation takes US microseconds more
 *   (the channel overruns its deadline).
 */
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "firmware/adapt/channel_cores.hpp"
#include "firmware/voter/voter.hpp"

namespace plc {

/// What to do to the channel's results.
enum class InjectedFault : std::uint8_t { kNone, kWrongResult, kStuckSafe, kSlow };

/// A parsed `--fi` option.
struct FaultPlan {
  InjectedFault fault{InjectedFault::kNone};
  std::uint32_t after_cycles{0U};
  std::uint32_t param_us{0U};
};

/// Parse `MODE:AFTER[:PARAM]`; false on anything else.
[[nodiscard]] inline bool parse_fault_plan(const char* text, FaultPlan& plan) {
  char mode[16] = {};
  unsigned after = 0U;
  unsigned param = 0U;
  const int n = std::sscanf(text, "%15[a-z-]:%u:%u", mode, &after, &param);
  if (n < 2) {
    return false;
  }
  plan.after_cycles = after;
  plan.param_us = param;
  if (std::strcmp(mode, "wrong-result") == 0 && n == 2) {
    plan.fault = InjectedFault::kWrongResult;
  } else if (std::strcmp(mode, "stuck-safe") == 0 && n == 2) {
    plan.fault = InjectedFault::kStuckSafe;
  } else if (std::strcmp(mode, "slow") == 0 && n == 3) {
    plan.fault = InjectedFault::kSlow;
  } else {
    return false;
  }
  return true;
}

/// A channel core with a fault injected from a given cycle on.
class FaultyCore final : public ChannelCore {
 public:
  FaultyCore(ChannelCore& inner, const FaultPlan& plan) : inner_{inner}, plan_{plan} {}

  [[nodiscard]] hal::Expected<void, ChannelRefusal> init(const CellConfig& cell) override {
    return inner_.init(cell);
  }
  void reset() override { inner_.reset(); }
  [[nodiscard]] CoreResult cycle(const EncoderCycle& in) override {
    CoreResult r = inner_.cycle(in);
    if (++cycles_ <= plan_.after_cycles) {
      return r;
    }
    if (!announced_) {
      announced_ = true;
      // CLOCK_REALTIME, as candump's timestamps: the campaign correlates them.
      timespec now{};
      (void)clock_gettime(CLOCK_REALTIME, &now);
      (void)std::fprintf(stderr, "plc-fi: fault injected from cycle %u on, t_real_us %lld\n",
                         cycles_,
                         static_cast<long long>(now.tv_sec) * 1000000LL + now.tv_nsec / 1000L);
    }
    switch (plan_.fault) {
      case InjectedFault::kWrongResult:
        r.verdict.tcp_speed_m_s = 9.99;
        r.verdict.bits = static_cast<std::uint8_t>(r.verdict.bits & ~canp::kVerdictTcp);
        break;
      case InjectedFault::kStuckSafe:
        r.verdict.bits = static_cast<std::uint8_t>(canp::kVerdictTcp | canp::kVerdictJointVel |
                                                   canp::kVerdictJointAcc | canp::kVerdictRelDist |
                                                   canp::kVerdictRelVel);
        r.inputs_ok = true;
        r.input_fault = "none";
        break;
      case InjectedFault::kSlow: {
        const timespec d{static_cast<time_t>(plan_.param_us / 1000000U),
                         static_cast<long>(plan_.param_us % 1000000U) * 1000L};
        (void)nanosleep(&d, nullptr);
        break;
      }
      case InjectedFault::kNone:
        break;
    }
    return r;
  }
  [[nodiscard]] std::uint32_t signature() const override { return inner_.signature(); }
  [[nodiscard]] const ChannelLimits& limits() const override { return inner_.limits(); }

 private:
  ChannelCore& inner_;
  FaultPlan plan_;
  std::uint32_t cycles_{0U};
  bool announced_{false};
};

}  // namespace plc

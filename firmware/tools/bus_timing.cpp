/**
 * @file bus_timing.cpp
 * @brief Davis et al. (2007) response-time analysis for CAN.
 */
#include "firmware/tools/bus_timing.hpp"

#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"

namespace canp {
namespace {

constexpr std::uint64_t kNsPerUs = 1000U;
constexpr std::uint64_t kNsPerS = 1000000000U;
constexpr int kMaxIterations = 10000;
/// A busy period longer than this many periods of the message is overload.
constexpr std::uint64_t kBusyLimitPeriods = 1000U;

std::uint64_t ceil_div(std::uint64_t a, std::uint64_t b) {
  return (a + b - 1U) / b;
}

struct Timing {
  std::uint64_t c_ns;
  std::uint64_t t_ns;
  std::uint64_t j_ns;
};

Timing timing_of(const BusMessage& m, std::uint64_t bit_ns) {
  const std::uint64_t bits = worst_case_frame_bits(m.dlc, m.extended);
  Timing t{};
  t.c_ns = bits * bit_ns;
  t.t_ns = std::uint64_t{m.period_us} * kNsPerUs;
  t.j_ns = std::uint64_t{m.jitter_us} * kNsPerUs;
  return t;
}

/// Identifier order as arbitration sees it (standard before extended of equal base).
std::uint64_t priority_key(const BusMessage& m) {
  const std::uint64_t id = m.id;
  return m.extended ? ((id << 1U) | 1U) : (id << 19U);
}

/// The longest frame of lower priority than @p key: the blocking B_m.
std::uint64_t blocking_ns(const BusMessage* msgs, std::size_t count, std::uint64_t key,
                          std::uint64_t bit_ns) {
  std::uint64_t blocking = 0U;
  for (std::size_t k = 0U; k < count; ++k) {
    const std::uint64_t ck = timing_of(msgs[k], bit_ns).c_ns;
    if (priority_key(msgs[k]) > key && ck > blocking) {
      blocking = ck;
    }
  }
  return blocking;
}

/// The messages that delay message m within a window: hp(m), or hep(m) with
/// m itself for the busy period.
struct Interferers {
  const BusMessage* msgs;
  std::size_t count;
  std::uint64_t key;       ///< priority_key of m
  bool with_m;             ///< hep(m) (busy period) rather than hp(m) (queuing delay)
  std::uint64_t extra_ns;  ///< added to every window: tau_bit for a queuing delay
  std::uint64_t bit_ns;
};

/// Sum over the interferers k of ceil((window + J_k + extra) / T_k) C_k.
std::uint64_t interference_ns(const Interferers& in, std::uint64_t window_ns) {
  std::uint64_t sum = 0U;
  for (std::size_t k = 0U; k < in.count; ++k) {
    const std::uint64_t key = priority_key(in.msgs[k]);
    if (key < in.key || (in.with_m && key == in.key)) {
      const Timing tk = timing_of(in.msgs[k], in.bit_ns);
      sum += ceil_div(window_ns + tk.j_ns + in.extra_ns, tk.t_ns) * tk.c_ns;
    }
  }
  return sum;
}

/// Iterate x = base + interference(x) from @p x until it stands still.
/// @return false when it does not within kMaxIterations or before @p limit_ns
bool settle(const Interferers& in, std::uint64_t base_ns, std::uint64_t limit_ns,
            std::uint64_t& x) {
  bool settled = false;
  for (int it = 0; it < kMaxIterations && !settled && x <= limit_ns; ++it) {
    const std::uint64_t next = base_ns + interference_ns(in, x);
    settled = next == x;
    x = next;
  }
  return settled;
}

ResponseTime analyse_one(const BusMessage* msgs, std::size_t count, std::size_t m,
                         std::uint64_t bit_ns) {
  const Timing tm = timing_of(msgs[m], bit_ns);
  const std::uint64_t key = priority_key(msgs[m]);
  const std::uint64_t blocking = blocking_ns(msgs, count, key, bit_ns);
  const std::uint64_t limit = kBusyLimitPeriods * tm.t_ns;
  // Level-m busy period: t = B + sum over hep(m) of ceil((t + J_k) / T_k) C_k.
  std::uint64_t t = blocking + tm.c_ns;
  if (!settle(Interferers{msgs, count, key, true, 0U, bit_ns}, blocking, limit, t)) {
    return ResponseTime{};
  }
  ResponseTime r;
  r.instances = static_cast<std::uint32_t>(ceil_div(t + tm.j_ns, tm.t_ns));
  r.transmission_ns = tm.c_ns;
  const Interferers higher{msgs, count, key, false, bit_ns, bit_ns};
  for (std::uint32_t q = 0U; q < r.instances; ++q) {
    // Queuing delay of instance q: w = B + q C_m + sum over hp(m) of
    // ceil((w + J_k + tau_bit) / T_k) C_k.
    const std::uint64_t base = blocking + q * tm.c_ns;
    std::uint64_t w = base;
    if (!settle(higher, base, limit, w)) {
      return ResponseTime{};
    }
    const std::uint64_t response = tm.j_ns + w + tm.c_ns - q * tm.t_ns;
    if (response > r.worst_ns) {
      r.worst_ns = response;
    }
  }
  r.converged = true;
  return r;
}

}  // namespace

std::uint32_t worst_case_frame_bits(std::uint8_t dlc, bool extended) {
  const std::uint32_t g = extended ? 54U : 34U;
  const std::uint32_t data_bits = 8U * dlc;
  return g + data_bits + 13U + (g + data_bits - 1U) / 4U;
}

bool analyse_response_times(const BusMessage* messages, std::size_t count,
                            std::uint32_t bitrate_bps, ResponseTime* out) {
  if (count == 0U || bitrate_bps == 0U || kNsPerS % bitrate_bps != 0U) {
    return false;  // a bit time must be a whole number of nanoseconds
  }
  for (std::size_t i = 0U; i < count; ++i) {
    if (messages[i].period_us == 0U) {
      return false;
    }
    for (std::size_t j = i + 1U; j < count; ++j) {
      if (priority_key(messages[i]) == priority_key(messages[j])) {
        return false;
      }
    }
  }
  const std::uint64_t bit_ns = kNsPerS / bitrate_bps;
  for (std::size_t m = 0U; m < count; ++m) {
    out[m] = analyse_one(messages, count, m, bit_ns);
  }
  return true;
}

double bus_load(const BusMessage* messages, std::size_t count, std::uint32_t bitrate_bps) {
  double load = 0.0;
  for (std::size_t i = 0U; i < count; ++i) {
    const double bits = worst_case_frame_bits(messages[i].dlc, messages[i].extended);
    load += bits / (messages[i].period_us * 1e-6) / bitrate_bps;
  }
  return load;
}

void field_bus_messages(std::uint32_t period_us, BusMessage (&out)[kFieldBusMessages]) {
  static constexpr const char* kNames[kFieldBusMessages] = {
      "STO normal (channel A)", "STO inverted (channel B)", "axis 1 normal", "axis 1 inverted",
      "axis 2 normal",          "axis 2 inverted",          "axis 3 normal", "axis 3 inverted",
      "axis 4 normal",          "axis 4 inverted",          "axis 5 normal", "axis 5 inverted",
      "axis 6 normal",          "axis 6 inverted",          "handle normal", "handle inverted"};
  for (std::size_t i = 0U; i < kFieldBusMessages; ++i) {
    const auto id = static_cast<std::uint32_t>(kStoCobId + i);
    const bool encoder = id >= kFirstEncoderCobId && id < kHandleCobId;
    out[i] =
        BusMessage{id, encoder ? kEncoderDlc : kStoDlc, false, period_us, period_us, 0U, kNames[i]};
  }
}

void link_bus_messages(std::uint32_t period_us, BusMessage (&out)[kLinkBusMessages]) {
  out[0] =
      BusMessage{kLinkVerdictA, kLinkDlc, false, period_us, period_us, 0U, "verdict of channel A"};
  out[1] =
      BusMessage{kLinkVerdictB, kLinkDlc, false, period_us, period_us, 0U, "verdict of channel B"};
}

}  // namespace canp

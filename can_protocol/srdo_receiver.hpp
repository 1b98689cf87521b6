/**
 * @file srdo_receiver.hpp
 * @brief The SRDO pair receiver of can_protocol/ICD.md, one per data object.
 *
 * A small state machine fed with (frame, receive time) and with the current
 * time; it never reads a clock and never allocates. A pair is accepted only
 * when: both frames are classic data frames of the object's DLC; they arrived
 * in either order no more than SRVT apart; every inverted byte is the NOT of
 * the normal byte; the normal frame's CRC-8 is right; the counter is the
 * previous accepted counter + 1 (mod 256), any counter being accepted first
 * after start-up or reset(); the content obeys the ICD. SCT: a producer whose
 * last accepted pair is older than SCT has timed out.
 *
 * Halves of several cycles may be in flight at once (a producer that sends
 * its halves of two cycles before the other producer's halves of them, as
 * the two PLC channels do after a stall): up to kMaxWaitingHalves halves of
 * one kind wait, each for the partner that is its bitwise NOT, so that the
 * pairs of cycles in flight together are each taken. The one exception (see
 * can_protocol/ICD.md): a half that inverts no waiting half is rejected
 * together with the oldest, whose genuine partner, if it still comes, then
 * waits alone; the stray half has tripped the PLC by then anyway.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hal/can_frame.hpp"

namespace canp {

/// Why a frame or a pair was not accepted. Each has a diagnostic counter.
enum class Rejection : std::uint8_t {
  kWrongDlc = 0U,         ///< a frame of the pair has another length than the ICD's
  kWrongFormat,           ///< remote, FD or error frame on an SRDO's COB-ID
  kNotInverted,           ///< inverted[i] != ~normal[i] for some byte
  kCrc,                   ///< CRC-8 of the normal frame wrong
  kCounterRepeated,       ///< same counter as the last accepted pair
  kCounterSkipped,        ///< any other counter than last + 1
  kSrvtTimeout,           ///< the other half did not arrive within SRVT
  kDuplicateHalf,         ///< the same half again within SRVT, the first discarded
  kInvalidContent,        ///< a field value the ICD does not define
  kSctTimeout,            ///< no accepted pair within SCT (counted once per outage)
  kWaitingOverflow,       ///< more halves of one kind waiting than the receiver holds
  kUnknownCobId,          ///< a frame no receiver of the node is for (router only)
  kLast = kUnknownCobId,  ///< not a cause of its own: keep it naming the last one
};
inline constexpr std::size_t kRejectionCount = static_cast<std::size_t>(Rejection::kLast) + 1U;

/// Stable name of a rejection cause, for logs ("wrong_dlc", "crc", ...).
[[nodiscard]] constexpr const char* rejection_name(Rejection cause) {
  switch (cause) {
    case Rejection::kWrongDlc:
      return "wrong_dlc";
    case Rejection::kWrongFormat:
      return "wrong_format";
    case Rejection::kNotInverted:
      return "not_inverted";
    case Rejection::kCrc:
      return "crc";
    case Rejection::kCounterRepeated:
      return "counter_repeated";
    case Rejection::kCounterSkipped:
      return "counter_skipped";
    case Rejection::kSrvtTimeout:
      return "srvt_timeout";
    case Rejection::kDuplicateHalf:
      return "duplicate_half";
    case Rejection::kInvalidContent:
      return "invalid_content";
    case Rejection::kSctTimeout:
      return "sct_timeout";
    case Rejection::kWaitingOverflow:
      return "waiting_overflow";
    case Rejection::kUnknownCobId:
      return "unknown_cob_id";
  }
  return "unknown_cause";
}

namespace detail {

/// Every cause below kRejectionCount has a name, and the value after the
/// last has none: a cause appended after kLast without moving kLast (which
/// would leave it without a diagnostic counter) fails here.
[[nodiscard]] constexpr bool rejection_names_match_the_count() {
  for (std::size_t i = 0U; i <= kRejectionCount; ++i) {
    const bool named =
        std::string_view{rejection_name(static_cast<Rejection>(i))} != "unknown_cause";
    if (named != (i < kRejectionCount)) {
      return false;
    }
  }
  return true;
}
static_assert(rejection_names_match_the_count(), "kRejectionCount and rejection_name() disagree");

}  // namespace detail

/// Diagnostic counters of one receiver.
struct SrdoDiagnostics {
  std::uint32_t accepted{0U};
  std::array<std::uint32_t, kRejectionCount> rejected{};
  [[nodiscard]] std::uint32_t count(Rejection cause) const {
    return rejected[static_cast<std::size_t>(cause)];
  }
};

/// Halves of one kind a receiver holds while they wait for their partners:
/// one producer's halves of four cycles ahead of the other's, within SRVT.
inline constexpr std::size_t kMaxWaitingHalves = 4U;

/// Static description of one SRDO.
struct SrdoConfig {
  std::uint16_t normal_cob_id{0U};  ///< the inverted frame uses normal + 1
  std::uint8_t dlc{0U};             ///< 2..8; the CRC is the last byte
  std::uint32_t srvt_us{0U};
  std::uint32_t sct_us{0U};
};

/// What one call did.
struct PairEvent {
  enum class Kind : std::uint8_t { kNone, kAccepted, kRejected };
  Kind kind{Kind::kNone};
  Rejection cause{Rejection::kWrongDlc};  ///< meaningful when kRejected
  /// Normal frame's payload when kAccepted (CRC byte included).
  std::array<std::uint8_t, hal::kClassicMaxPayload> payload{};
  std::uint8_t counter{0U};   ///< the byte before the CRC when kAccepted
  std::uint64_t time_us{0U};  ///< receive time of the frame that completed the pair
  /// on_frame() only: a waiting half of this object expired (srvt_timeout)
  /// when time advanced to this frame, before the frame was taken.
  bool half_expired{false};
  /// kAccepted only: the counter followed the counter last taken (of an
  /// accepted pair, or of one refused only for its content, whose sequence
  /// is intact). False for the first pair after configure() or reset(),
  /// taken with any counter: it proves nothing about freshness (a stuck
  /// sender's one old pair looks the same), so a consumer that acts on it
  /// may wait for the next.
  bool in_sequence{false};
};

/// Receiver of one SRDO (see file comment for the rules).
class SrdoReceiver {
 public:
  /**
   * @brief Configure and reset. Invalid configurations (DLC outside 2..8,
   * SRVT or SCT zero, COB-ID beyond 11 bits) are refused: the receiver then
   * rejects everything and is always timed out.
   * @return false when refused
   */
  [[nodiscard]] bool configure(const SrdoConfig& config, std::uint64_t now_us);

  /// Forget the waiting halves and the counter; restart the SCT from @p now_us.
  void reset(std::uint64_t now_us);

  /// True for the two COB-IDs of this object.
  [[nodiscard]] bool owns(std::uint32_t id) const;

  /**
   * @brief Feed one frame of this object (owns(frame.id) must hold).
   * Time advances first to @p rx_time_us (SRVT expiry and SCT are evaluated),
   * then the frame is taken.
   */
  [[nodiscard]] PairEvent on_frame(const hal::CanFrame& frame, std::uint64_t rx_time_us);

  /**
   * @brief Advance time without a frame: every waiting half older than SRVT
   * is rejected (each counted); an SCT outage is counted once.
   * @return an SRVT rejection if one happened
   */
  [[nodiscard]] PairEvent poll(std::uint64_t now_us);

  /// True when poll(@p now_us) would reject or count something: a half
  /// waiting longer than SRVT, or an SCT outage not yet counted.
  [[nodiscard]] bool expiry_due(std::uint64_t now_us) const;

  /// The earliest time at which a waiting half is older than SRVT (its
  /// receive time + SRVT + 1 us), or UINT64_MAX when no half waits.
  [[nodiscard]] std::uint64_t next_srvt_expiry_us() const;

  /// Halves waiting for their partners.
  [[nodiscard]] std::size_t waiting_halves() const { return waiting_count_; }

  /// True when the last accepted pair (or the reset) is more than SCT before @p now_us.
  [[nodiscard]] bool timed_out(std::uint64_t now_us) const;

  /// True once a pair has been accepted since the last reset.
  [[nodiscard]] bool has_accepted() const { return has_counter_; }

  /// Time of the last accepted pair (or of the reset).
  [[nodiscard]] std::uint64_t last_accept_us() const { return last_accept_us_; }

  [[nodiscard]] const SrdoDiagnostics& diagnostics() const { return diag_; }
  [[nodiscard]] const SrdoConfig& config() const { return config_; }

 private:
  /// A half that waits for its partner, with its receive time.
  struct Waiting {
    hal::CanFrame frame{};
    std::uint64_t rx_us{0U};
  };

  /// Count @p cause in the diagnostics (an SCT outage has no pair to report).
  void count(Rejection cause);
  /// Count @p cause and report the rejection at @p time_us.
  [[nodiscard]] PairEvent reject(Rejection cause, std::uint64_t time_us);
  /// ICD rule 3: every byte of @p inverted is the NOT of @p normal's (the
  /// relation is symmetric, so either frame may be given first).
  [[nodiscard]] bool inverts(const hal::CanFrame& normal, const hal::CanFrame& inverted) const;
  [[nodiscard]] PairEvent complete(const hal::CanFrame& normal, const hal::CanFrame& inverted,
                                   std::uint64_t time_us);
  [[nodiscard]] PairEvent expire(std::uint64_t now_us);
  /// SCT passed since the last accepted pair (or reset), not yet counted.
  [[nodiscard]] bool outage_uncounted(std::uint64_t now_us) const;
  /// A half has waited for its partner longer than SRVT.
  [[nodiscard]] bool half_expired(std::uint64_t now_us) const;
  /// When @p half, still waiting, is older than SRVT.
  [[nodiscard]] std::uint64_t expiry_us(const Waiting& half) const;
  /// True when @p half, still waiting at @p now_us, is older than SRVT.
  [[nodiscard]] bool overdue(const Waiting& half, std::uint64_t now_us) const;
  [[nodiscard]] PairEvent take(const hal::CanFrame& frame, std::uint64_t rx_time_us);
  /// Take the opposite kind's waiting half that @p frame inverts, or reject.
  [[nodiscard]] PairEvent pair_with_waiting(const hal::CanFrame& frame, bool is_normal,
                                            std::uint64_t rx_time_us);
  /// Let @p frame wait for its partner beside the other waiting halves.
  [[nodiscard]] PairEvent wait(const hal::CanFrame& frame, std::uint64_t rx_time_us);
  /// Remove waiting half @p index, keeping the others in arrival order.
  void drop_waiting(std::size_t index);

  SrdoConfig config_{};
  bool valid_{false};
  /// Halves waiting, oldest first. All of one kind: a half of the other kind
  /// pairs with one of them or is rejected with one, and never waits beside them.
  std::array<Waiting, kMaxWaitingHalves> waiting_{};
  std::size_t waiting_count_{0U};
  bool waiting_are_normal_{false};
  bool has_counter_{false};
  std::uint8_t last_counter_{0U};
  std::uint64_t last_accept_us_{0U};
  bool outage_counted_{false};
  SrdoDiagnostics diag_{};
};

}  // namespace canp

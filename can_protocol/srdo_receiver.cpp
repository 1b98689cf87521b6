/**
 * @file srdo_receiver.cpp
 * @brief SRDO pair receiver: either order, SRVT, inversion, CRC, counter, SCT.
 */
#include "can_protocol/srdo_receiver.hpp"

#include "can_protocol/crc8.hpp"
#include "can_protocol/icd.hpp"

namespace canp {
namespace {

constexpr std::uint32_t kMaxStandardId = 0x7FFU;
/// Any flag at all: a classic data frame carries none (a BRS or ESI bit
/// without FD, or a bit hal does not define, is not a classic frame either).
constexpr std::uint8_t kNotClassicData = 0xFFU;

/// later - earlier, or 0 when time ran backwards (never an underflow).
std::uint64_t elapsed(std::uint64_t later, std::uint64_t earlier) {
  return later >= earlier ? later - earlier : 0U;
}

}  // namespace

bool SrdoReceiver::configure(const SrdoConfig& config, std::uint64_t now_us) {
  config_ = config;
  valid_ = config.dlc >= 2U && config.dlc <= hal::kClassicMaxPayload && config.srvt_us > 0U &&
           config.sct_us > 0U && config.normal_cob_id < kMaxStandardId;
  diag_ = SrdoDiagnostics{};
  reset(now_us);
  return valid_;
}

void SrdoReceiver::reset(std::uint64_t now_us) {
  waiting_count_ = 0U;
  has_counter_ = false;
  last_accept_us_ = now_us;
  outage_counted_ = false;
}

bool SrdoReceiver::owns(std::uint32_t id) const {
  return valid_ && (id == config_.normal_cob_id || id == config_.normal_cob_id + 1U);
}

bool SrdoReceiver::timed_out(std::uint64_t now_us) const {
  return !valid_ || elapsed(now_us, last_accept_us_) > config_.sct_us;
}

void SrdoReceiver::count(Rejection cause) {
  ++diag_.rejected[static_cast<std::size_t>(cause)];
}

PairEvent SrdoReceiver::reject(Rejection cause, std::uint64_t time_us) {
  count(cause);
  PairEvent e;
  e.kind = PairEvent::Kind::kRejected;
  e.cause = cause;
  e.time_us = time_us;
  return e;
}

bool SrdoReceiver::outage_uncounted(std::uint64_t now_us) const {
  return !outage_counted_ && timed_out(now_us);
}

std::uint64_t SrdoReceiver::expiry_us(const Waiting& half) const {
  // The first microsecond more than SRVT after it came; saturating, so that
  // a receive time near the end of the clock never wraps.
  const std::uint64_t wait_us = static_cast<std::uint64_t>(config_.srvt_us) + 1U;
  return half.rx_us > UINT64_MAX - wait_us ? UINT64_MAX : half.rx_us + wait_us;
}

bool SrdoReceiver::overdue(const Waiting& half, std::uint64_t now_us) const {
  return now_us >= expiry_us(half);
}

bool SrdoReceiver::half_expired(std::uint64_t now_us) const {
  return waiting_count_ > 0U && now_us >= next_srvt_expiry_us();
}

std::uint64_t SrdoReceiver::next_srvt_expiry_us() const {
  std::uint64_t earliest = UINT64_MAX;
  for (std::size_t i = 0U; i < waiting_count_; ++i) {
    const std::uint64_t at = expiry_us(waiting_[i]);
    earliest = at < earliest ? at : earliest;
  }
  return earliest;
}

void SrdoReceiver::drop_waiting(std::size_t index) {
  for (std::size_t i = index + 1U; i < waiting_count_; ++i) {
    waiting_[i - 1U] = waiting_[i];
  }
  --waiting_count_;
}

PairEvent SrdoReceiver::expire(std::uint64_t now_us) {
  if (outage_uncounted(now_us)) {
    outage_counted_ = true;
    count(Rejection::kSctTimeout);
  }
  // Each half that waited too long is a rejection of its own; the caller
  // hears of one (any rejection is the same doubt to it).
  bool any = false;
  for (std::size_t i = waiting_count_; i > 0U; --i) {
    if (overdue(waiting_[i - 1U], now_us)) {
      drop_waiting(i - 1U);
      if (any) {
        count(Rejection::kSrvtTimeout);
      }
      any = true;
    }
  }
  return any ? reject(Rejection::kSrvtTimeout, now_us) : PairEvent{};
}

PairEvent SrdoReceiver::poll(std::uint64_t now_us) {
  return expire(now_us);
}

bool SrdoReceiver::expiry_due(std::uint64_t now_us) const {
  return outage_uncounted(now_us) || half_expired(now_us);
}

PairEvent SrdoReceiver::on_frame(const hal::CanFrame& frame, std::uint64_t rx_time_us) {
  const bool expired = expire(rx_time_us).kind == PairEvent::Kind::kRejected;
  PairEvent e = take(frame, rx_time_us);
  e.half_expired = expired;
  return e;
}

PairEvent SrdoReceiver::take(const hal::CanFrame& frame, std::uint64_t rx_time_us) {
  if (!owns(frame.id)) {
    return PairEvent{};
  }
  // A malformed frame on this object's COB-ID spoils the pairs in flight.
  if ((frame.flags & kNotClassicData) != 0U) {
    waiting_count_ = 0U;
    return reject(Rejection::kWrongFormat, rx_time_us);
  }
  if (frame.len != config_.dlc) {
    waiting_count_ = 0U;
    return reject(Rejection::kWrongDlc, rx_time_us);
  }
  const bool is_normal = frame.id == config_.normal_cob_id;
  if (waiting_count_ > 0U && waiting_are_normal_ != is_normal) {
    return pair_with_waiting(frame, is_normal, rx_time_us);
  }
  return wait(frame, rx_time_us);
}

PairEvent SrdoReceiver::pair_with_waiting(const hal::CanFrame& frame, bool is_normal,
                                          std::uint64_t rx_time_us) {
  // The oldest waiting half this one inverts; if none does, the oldest
  // waiting half, whose partner it came in place of: the two are then
  // rejected together (not inverted).
  std::size_t partner = 0U;
  for (std::size_t w = 0U; w < waiting_count_; ++w) {
    if (inverts(frame, waiting_[w].frame)) {
      partner = w;
      break;
    }
  }
  // Judged where it waits: it leaves the waiting halves only afterwards.
  const hal::CanFrame& other = waiting_[partner].frame;
  const PairEvent e =
      is_normal ? complete(frame, other, rx_time_us) : complete(other, frame, rx_time_us);
  drop_waiting(partner);
  return e;
}

PairEvent SrdoReceiver::wait(const hal::CanFrame& frame, std::uint64_t rx_time_us) {
  bool duplicate = false;
  for (std::size_t w = 0U; w < waiting_count_ && !duplicate; ++w) {
    if (hal::same_frame(waiting_[w].frame, frame)) {
      // The same half twice within SRVT: keep the newer one, it may yet pair.
      drop_waiting(w);
      duplicate = true;
    }
  }
  const bool overflow = !duplicate && waiting_count_ == kMaxWaitingHalves;
  if (overflow) {
    drop_waiting(0U);
  }
  waiting_are_normal_ = frame.id == config_.normal_cob_id;
  waiting_[waiting_count_].frame = frame;
  waiting_[waiting_count_].rx_us = rx_time_us;
  ++waiting_count_;
  if (duplicate) {
    return reject(Rejection::kDuplicateHalf, rx_time_us);
  }
  if (overflow) {
    return reject(Rejection::kWaitingOverflow, rx_time_us);
  }
  return PairEvent{};
}

bool SrdoReceiver::inverts(const hal::CanFrame& normal, const hal::CanFrame& inverted) const {
  const std::uint8_t n = config_.dlc;
  for (std::uint8_t i = 0U; i < n; ++i) {
    if (inverted.data[i] != static_cast<std::uint8_t>(~normal.data[i])) {
      return false;
    }
  }
  return true;
}

PairEvent SrdoReceiver::complete(const hal::CanFrame& normal, const hal::CanFrame& inverted,
                                 std::uint64_t time_us) {
  if (!inverts(normal, inverted)) {
    return reject(Rejection::kNotInverted, time_us);
  }
  const std::uint8_t n = config_.dlc;
  const std::uint8_t crc_index = static_cast<std::uint8_t>(n - 1U);
  if (icd_crc(config_.normal_cob_id, normal.data.data(), crc_index) != normal.data[crc_index]) {
    return reject(Rejection::kCrc, time_us);
  }
  const std::uint8_t counter = normal.data[crc_index - 1U];
  if (has_counter_) {
    if (counter == last_counter_) {
      return reject(Rejection::kCounterRepeated, time_us);
    }
    if (counter != static_cast<std::uint8_t>(last_counter_ + 1U)) {
      return reject(Rejection::kCounterSkipped, time_us);
    }
  }
  const bool in_sequence = has_counter_;
  // A genuine frame with a field the ICD does not define: the sequence stays
  // intact (the counter advances), but the data are not accepted.
  has_counter_ = true;
  last_counter_ = counter;
  if (!content_valid(config_.normal_cob_id, normal.data.data())) {
    return reject(Rejection::kInvalidContent, time_us);
  }
  last_accept_us_ = time_us;
  outage_counted_ = false;
  ++diag_.accepted;
  PairEvent e;
  e.kind = PairEvent::Kind::kAccepted;
  for (std::uint8_t i = 0U; i < n; ++i) {
    e.payload[i] = normal.data[i];
  }
  e.counter = counter;
  e.time_us = time_us;
  e.in_sequence = in_sequence;
  return e;
}

}  // namespace canp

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
  pending_ = false;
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

bool SrdoReceiver::half_expired(std::uint64_t now_us) const {
  return pending_ && elapsed(now_us, pending_us_) > config_.srvt_us;
}

PairEvent SrdoReceiver::expire(std::uint64_t now_us) {
  if (outage_uncounted(now_us)) {
    outage_counted_ = true;
    count(Rejection::kSctTimeout);
  }
  if (half_expired(now_us)) {
    pending_ = false;
    return reject(Rejection::kSrvtTimeout, now_us);
  }
  return PairEvent{};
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
  // A malformed frame on this object's COB-ID spoils the pair it belongs to.
  if ((frame.flags & kNotClassicData) != 0U) {
    pending_ = false;
    return reject(Rejection::kWrongFormat, rx_time_us);
  }
  if (frame.len != config_.dlc) {
    pending_ = false;
    return reject(Rejection::kWrongDlc, rx_time_us);
  }
  const bool is_normal = frame.id == config_.normal_cob_id;
  if (!pending_) {
    pending_ = true;
    pending_is_normal_ = is_normal;
    pending_frame_ = frame;
    pending_us_ = rx_time_us;
    return PairEvent{};
  }
  if (pending_is_normal_ == is_normal) {
    // The same half twice within SRVT: keep the newer one, it may yet pair.
    pending_frame_ = frame;
    pending_us_ = rx_time_us;
    return reject(Rejection::kDuplicateHalf, rx_time_us);
  }
  pending_ = false;
  return is_normal ? complete(frame, pending_frame_, rx_time_us)
                   : complete(pending_frame_, frame, rx_time_us);
}

PairEvent SrdoReceiver::complete(const hal::CanFrame& normal, const hal::CanFrame& inverted,
                                 std::uint64_t time_us) {
  const std::uint8_t n = config_.dlc;
  for (std::uint8_t i = 0U; i < n; ++i) {
    if (inverted.data[i] != static_cast<std::uint8_t>(~normal.data[i])) {
      return reject(Rejection::kNotInverted, time_us);
    }
  }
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
  return e;
}

}  // namespace canp

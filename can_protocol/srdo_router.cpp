/**
 * @file srdo_router.cpp
 * @brief Routing of frames to SRDO receivers by COB-ID.
 */
#include "can_protocol/srdo_router.hpp"

#include "can_protocol/icd.hpp"

namespace canp {

bool SrdoRouter::add(const SrdoConfig& config, std::uint64_t now_us) {
  if (count_ >= kMaxSrdos) {
    return false;
  }
  for (std::size_t i = 0U; i < count_; ++i) {
    if (rx_[i].owns(config.normal_cob_id) || rx_[i].owns(config.normal_cob_id + 1U)) {
      return false;
    }
  }
  if (!rx_[count_].configure(config, now_us)) {
    return false;
  }
  ++count_;
  return true;
}

RoutedEvent SrdoRouter::on_frame(const hal::CanFrame& frame, std::uint64_t rx_time_us) {
  RoutedEvent out;
  if ((frame.flags & hal::kFlagError) != 0U) {
    ++errors_;
    return out;
  }
  // An extended identifier is a different identifier, whatever its value.
  if ((frame.flags & hal::kFlagExtended) == 0U) {
    for (std::size_t i = 0U; i < count_; ++i) {
      if (rx_[i].owns(frame.id)) {
        out.index = i;
        out.event = rx_[i].on_frame(frame, rx_time_us);
        return out;
      }
    }
  }
  ++unknown_;
  out.event.kind = PairEvent::Kind::kRejected;
  out.event.cause = Rejection::kUnknownCobId;
  out.event.time_us = rx_time_us;
  return out;
}

std::uint32_t SrdoRouter::poll(std::uint64_t now_us) {
  std::uint32_t expired = 0U;
  for (std::size_t i = 0U; i < count_; ++i) {
    // One event per receiver, but each half it expired is counted.
    const std::uint32_t before = rx_[i].diagnostics().count(Rejection::kSrvtTimeout);
    (void)rx_[i].poll(now_us);
    expired += rx_[i].diagnostics().count(Rejection::kSrvtTimeout) - before;
  }
  return expired;
}

bool SrdoRouter::expiry_due(std::uint64_t now_us) const {
  bool due = false;
  for (std::size_t i = 0U; i < count_; ++i) {
    due = due || rx_[i].expiry_due(now_us);
  }
  return due;
}

std::uint32_t SrdoRouter::rejections(Rejection cause) const {
  std::uint32_t n = 0U;
  for (std::size_t i = 0U; i < count_; ++i) {
    n += rx_[i].diagnostics().count(cause);
  }
  return n;
}

void SrdoRouter::reset_all(std::uint64_t now_us) {
  for (std::size_t i = 0U; i < count_; ++i) {
    rx_[i].reset(now_us);
  }
}

bool add_plc_inputs(SrdoRouter& router, std::uint32_t srvt_us, std::uint32_t sct_us,
                    std::uint64_t now_us) {
  bool ok = true;
  for (std::size_t axis = 1U; axis <= kAxisCount; ++axis) {
    ok = ok && router.add(SrdoConfig{encoder_cob_id(axis), kEncoderDlc, srvt_us, sct_us}, now_us);
  }
  return ok && router.add(SrdoConfig{kHandleCobId, kHandleDlc, srvt_us, sct_us}, now_us);
}

}  // namespace canp

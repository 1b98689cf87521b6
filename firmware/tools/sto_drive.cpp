/**
 * @file sto_drive.cpp
 * @brief STO logic of the drives (see sto_drive.hpp and can_protocol/ICD.md).
 */
#include "firmware/tools/sto_drive.hpp"

namespace canp {
namespace {

/// Timeouts handled in one advance_to() at most (each moves time by SCT).
constexpr int kMaxTimeoutsPerAdvance = 100000;

}  // namespace

bool StoDrive::configure(std::uint32_t srvt_us, std::uint32_t sct_us, std::uint64_t now_us) {
  sct_us_ = sct_us;
  permitted_ = false;
  last_ = StoSeen{};
  changes_ = TorqueChanges{};
  stats_ = DriveStats{};
  return rx_.configure(SrdoConfig{kStoCobId, kStoDlc, srvt_us, sct_us}, now_us);
}

void StoDrive::set_permitted(bool on, std::uint64_t t_us) {
  if (on == permitted_) {
    return;
  }
  permitted_ = on;
  if (on) {
    changes_.went_on = true;
    changes_.last_on_us = t_us;
  } else {
    ++stats_.torque_offs;
    if (!changes_.went_off) {
      changes_.went_off = true;
      changes_.first_off_us = t_us;
    }
  }
}

void StoDrive::note(const PairEvent& e) {
  if (e.kind == PairEvent::Kind::kAccepted) {
    ++stats_.accepted;
    last_.valid = true;
    last_.sample = decode_sto(e.payload.data());
    last_.time_us = e.time_us;
    last_.in_sequence = e.in_sequence;
    // The first pair after a resynchronisation only sets the counter: a
    // sender stuck on its last 0xA5 pair would otherwise release torque
    // once every SCT, its repetitions rejected in between.
    set_permitted(e.in_sequence && last_.sample.command == kTorquePermitted, e.time_us);
  } else if (e.kind == PairEvent::Kind::kRejected) {
    // ICD: a rejected pair means safe torque off, whatever was held before.
    ++stats_.rejected;
    lose_torque(rejection_name(e.cause), e.time_us);
  }
}

void StoDrive::lose_torque(const char* cause, std::uint64_t t_us) {
  if (permitted_) {
    if (stats_.torque_losses == 0U) {
      stats_.first_loss_us = t_us;
      stats_.first_loss_cause = cause;
    }
    ++stats_.torque_losses;
  }
  set_permitted(false, t_us);
}

void StoDrive::advance_to(std::uint64_t now_us) {
  for (int i = 0; i < kMaxTimeoutsPerAdvance; ++i) {
    // The earliest of: a waiting half's SRVT expiry, the held pair's SCT age.
    const std::uint64_t srvt_at = rx_.next_srvt_expiry_us();
    const std::uint64_t sct_at = rx_.last_accept_us() + sct_us_ + 1U;
    if (srvt_at <= now_us && srvt_at <= sct_at) {
      note(rx_.poll(srvt_at));
      continue;
    }
    if (sct_at > now_us) {
      break;
    }
    // SCT: the last accepted pair (or the last reset) is more than SCT old.
    lose_torque("sct_timeout", sct_at);
    ++stats_.timeouts;
    (void)rx_.poll(sct_at);  // the receiver counts the outage
    rx_.reset(sct_at);       // resynchronise: the next pair is accepted with any counter
  }
}

void StoDrive::on_frame(const hal::CanFrame& frame, std::uint64_t rx_time_us) {
  if (!rx_.owns(frame.id)) {
    return;
  }
  advance_to(rx_time_us);
  note(rx_.on_frame(frame, rx_time_us));
}

TorqueChanges StoDrive::take_changes() {
  const TorqueChanges out = changes_;
  changes_ = TorqueChanges{};
  return out;
}

}  // namespace canp

/**
 * @file cycle_engine.cpp
 * @brief One channel's cycle engine (see cycle_engine.hpp for the timeline).
 */
#include "firmware/engine/cycle_engine.hpp"

#include <algorithm>
#include <limits>

namespace plc {
namespace {

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint8_t kAllAxes = 0x3FU;
constexpr std::uint32_t kMaxRejectionEventsPerSecond = 100U;
/// Counters this far behind the last data-based decision are late data.
constexpr std::uint8_t kLateWindow = 8U;

/// Field-bus filters for exactly the PLC's inputs, 0x103..0x110.
constexpr hal::CanFilter kInputFilters[] = {
    {0x103U, 0x7FFU}, {0x104U, 0x7FCU}, {0x108U, 0x7F8U}, {0x110U, 0x7FFU}};

/// True when counter a is at or before b in the 8-bit sequence.
bool not_after(std::uint8_t a, std::uint8_t b) {
  return static_cast<std::uint8_t>(b - a) < 128U;
}

}  // namespace

const char* state_name(PlcState s) {
  switch (s) {
    case PlcState::kRun:
      return "run";
    case PlcState::kTripped:
      return "tripped";
    case PlcState::kFault:
      return "fault";
    case PlcState::kStartup:
      return "startup";
  }
  return "unknown";
}

bool CycleEngine::init(const CellConfig& cell, ChannelId id, ChannelCore& core, hal::CanPort& field,
                       hal::CanPort& link, EventSink* sink, std::uint64_t now_us) {
  id_ = id;
  core_ = &core;
  field_ = &field;
  link_ = &link;
  sink_ = sink;
  cell_ = cell;
  voter_ = Voter{cell.cycle.discrepancy_us};
  router_ = canp::SrdoRouter{};
  if (!core.init(cell) ||
      !canp::add_plc_inputs(router_, cell.cycle.srvt_us, cell.cycle.sct_us, now_us)) {
    return false;
  }
  const hal::CanFilter peer{id == ChannelId::kA ? canp::kLinkVerdictB : canp::kLinkVerdictA,
                            0x7FFU};
  if (field.set_filters(kInputFilters, 4U) != hal::CanStatus::kOk ||
      link.set_filters(&peer, 1U) != hal::CanStatus::kOk) {
    return false;
  }
  watchdog_us_ = now_us + cell.cycle.period_us + cell.cycle.period_us / 2U;
  emit(now_us, "start", id == ChannelId::kA ? "channel_a" : "channel_b", kNoValue, kNoValue,
       state_name(voter_.state()), core.signature());
  return true;
}

void CycleEngine::emit(std::uint64_t t, const char* event, const char* check, double value,
                       double bound, const char* detail, std::uint32_t number) {
  if (sink_ == nullptr) {
    return;
  }
  EngineEvent e;
  e.time_us = t;
  e.cycle = last_decided_;
  e.event = event;
  e.check = check;
  e.value = value;
  e.bound = bound;
  e.detail = detail;
  e.number = number;
  sink_->emit(e);
}

bool CycleEngine::may_log_rejection(std::uint64_t t_us) {
  const std::uint64_t second = t_us / 1000000U;
  if (second != event_second_) {
    event_second_ = second;
    events_this_second_ = 0U;
  }
  return ++events_this_second_ <= kMaxRejectionEventsPerSecond;
}

void CycleEngine::field_doubt(std::uint64_t t_us, const char* event, const char* cause,
                              const char* detail, std::uint32_t id) {
  field_doubt_ = field_doubt_ != nullptr ? field_doubt_ : cause;
  if (may_log_rejection(t_us)) {
    emit(t_us, event, cause, kNoValue, kNoValue, detail, id);
  }
}

void CycleEngine::link_doubt(std::uint64_t t_us, const char* cause, std::uint32_t id) {
  link_doubt_ = link_doubt_ != nullptr ? link_doubt_ : cause;
  if (may_log_rejection(t_us)) {
    emit(t_us, "rejected", cause, kNoValue, kNoValue, "", id);
  }
}

void CycleEngine::on_field_frame(const hal::RxFrame& rx) {
  // A half whose partner never came is rejected when time passes, inside the
  // receiver (srvt_timeout). A lone forged or repeated half is a doubt like
  // any other rejection; it counts from the next decision on, as before the
  // frame that revealed it was taken.
  if (on_field_frame_routed(rx)) {
    field_doubt(rx.rx_time_us, "rejected", "srvt_timeout", "", 0U);
  }
}

bool CycleEngine::on_field_frame_routed(const hal::RxFrame& rx) {
  if ((rx.frame.flags & hal::kFlagError) != 0U) {
    // A bus error is a doubt about every frame on the bus: the next cycle is
    // decided with its inputs not ok.
    (void)router_.on_frame(rx.frame, rx.rx_time_us);  // counted as a bus error
    field_doubt(rx.rx_time_us, "bus", "error_frame", "field", rx.frame.id);
    return false;
  }
  const canp::RoutedEvent ev = router_.on_frame(rx.frame, rx.rx_time_us);
  const bool expired = ev.event.half_expired;
  if (ev.event.kind == canp::PairEvent::Kind::kRejected) {
    // A rejected frame of a safety object means a faulty or hostile sender,
    // even when the object's genuine pair also arrived (a repetition, an
    // insertion, a masquerade): any doubt means safe torque off.
    field_doubt(rx.rx_time_us, "rejected", canp::rejection_name(ev.event.cause), "", rx.frame.id);
    return expired;
  }
  if (ev.event.kind != canp::PairEvent::Kind::kAccepted) {
    return expired;
  }
  outage_seen_[ev.index] = false;
  if (ev.index == canp::kHandleSrdoIndex) {
    if (const auto h = canp::decode_handle(ev.event.payload.data())) {
      handle_ = h.value();
      have_handle_ = true;
    }
    return expired;
  }
  const canp::EncoderSample s = canp::decode_encoder(ev.event.payload.data());
  // Late data of a cycle already decided from data is dropped. Only a few
  // counters back count as late: anything else is a producer (re)starting
  // with its own counter, which the engine follows (the watchdog's own
  // counters never block data).
  if (have_data_decision_ &&
      static_cast<std::uint8_t>(last_data_counter_ - s.counter) < kLateWindow) {
    return expired;
  }
  Slot* slot = std::find_if(slots_.begin(), slots_.end(),
                            [&](const Slot& c) { return c.used && c.counter == s.counter; });
  if (slot == slots_.end()) {
    // A new counter takes the free slot, or the one with the older counter.
    slot = !slots_[0].used ? &slots_[0] : (!slots_[1].used ? &slots_[1] : nullptr);
    if (slot == nullptr) {
      slot = not_after(slots_[0].counter, slots_[1].counter) ? &slots_[0] : &slots_[1];
    }
    *slot = Slot{};
    slot->used = true;
    slot->counter = s.counter;
    slot->data.counter = s.counter;
  }
  slot->data.position_urad[ev.index] = s.position_urad;
  slot->data.velocity_mrad_s[ev.index] = s.velocity_mrad_s;
  slot->have = static_cast<std::uint8_t>(slot->have | (1U << ev.index));
  if (slot->have == kAllAxes) {
    EncoderCycle data = slot->data;
    data.complete = true;
    decide(s.counter, data, rx.rx_time_us);
  }
  return expired;
}

void CycleEngine::decide(std::uint8_t counter, const EncoderCycle& data, std::uint64_t now_us) {
  if (vote_pending_) {
    vote(now_us);  // the previous cycle's peer verdict is overdue
  }
  CoreResult r = core_->cycle(data);
  bool encoders_fresh = true;
  for (std::size_t i = 0U; i < canp::kAxisCount; ++i) {
    encoders_fresh = encoders_fresh && !router_.receiver(i).timed_out(now_us);
  }
  const bool handle_present =
      have_handle_ && !router_.receiver(canp::kHandleSrdoIndex).timed_out(now_us);
  std::uint8_t bits = static_cast<std::uint8_t>(r.verdict.bits & kAllChecks);
  if (r.inputs_ok && data.complete && encoders_fresh && field_doubt_ == nullptr) {
    bits = static_cast<std::uint8_t>(bits | canp::kVerdictInputs);
  }
  if ((bits & canp::kVerdictInputs) == 0U && r.inputs_ok) {
    // The channel's own input stage passed: name what failed around it.
    r.input_fault = !data.complete            ? "incomplete_cycle"
                    : !encoders_fresh         ? "encoder_timeout"
                    : field_doubt_ != nullptr ? field_doubt_
                                              : "inputs";
  }
  if (field_doubt_ != nullptr && !field_doubt_episode_) {
    // Logged once per episode: the rejections themselves are logged too.
    emit(now_us, "doubt", field_doubt_, kNoValue, kNoValue, "field", counter);
  }
  field_doubt_episode_ = field_doubt_ != nullptr;
  field_doubt_ = nullptr;
  if (handle_present && handle_.enabling == canp::Enabling::kEnabled && handle_.estop_healthy) {
    bits = static_cast<std::uint8_t>(bits | canp::kVerdictHandle);
  }
  canp::LinkVerdict v;
  v.counter = counter;
  v.bits = bits;
  v.state = static_cast<std::uint8_t>(voter_.state());
  v.wants_torque = bits == canp::kVerdictAllSafe;
  v.signature = core_->signature();
  const hal::CanStatus sent = link_->send(canp::encode_link_verdict(id_ == ChannelId::kA, v));
  if (sent != hal::CanStatus::kOk) {
    // The peer will miss this verdict and trip; say why.
    emit(now_us, "link", "send_failed", kNoValue, kNoValue, hal::can_status_name(sent), counter);
  }

  vote_pending_ = true;
  pending_counter_ = counter;
  pending_bits_ = bits;
  pending_result_ = r;
  peer_deadline_us_ = now_us + peer_wait_us();
  decided_any_ = true;
  last_decided_ = counter;
  if (data.complete) {
    have_data_decision_ = true;
    last_data_counter_ = counter;
  }
  next_counter_ = static_cast<std::uint8_t>(counter + 1U);
  watchdog_us_ = now_us + cell_.cycle.period_us + cell_.cycle.period_us / 2U;
  for (Slot& slot : slots_) {
    if (slot.used && not_after(slot.counter, counter)) {
      slot.used = false;
    }
  }
  if (peer_for(counter) != nullptr) {
    vote(now_us);
  }
}

const CycleEngine::PeerVerdict* CycleEngine::peer_for(std::uint8_t counter) const {
  const auto* it = std::find_if(peer_.begin(), peer_.end(), [counter](const PeerVerdict& p) {
    return p.valid && p.v.counter == counter;
  });
  return it == peer_.end() ? nullptr : it;
}

void CycleEngine::on_link_frame(const hal::RxFrame& rx) {
  const auto decoded = canp::decode_link_verdict(id_ == ChannelId::kB, rx.frame);
  // A rejected link frame is a doubt about the peer's verdicts: the pending
  // vote counts the peer as missing (a latched trip).
  if (!decoded) {
    link_doubt(rx.rx_time_us, "link_frame", rx.frame.id);
    return;
  }
  const canp::LinkVerdict& v = decoded.value();
  if (peer_for(v.counter) != nullptr) {
    link_doubt(rx.rx_time_us, "link_counter_repeated", rx.frame.id);
    return;
  }
  peer_[peer_next_ % peer_.size()] = PeerVerdict{true, v, rx.rx_time_us};
  ++peer_next_;
  if (vote_pending_ && v.counter == pending_counter_) {
    vote(rx.rx_time_us);
  }
}

void CycleEngine::report_trip(const VoteOutput& out, std::uint64_t now_us) {
  const ChannelVerdict& v = pending_result_.verdict;
  const ChannelLimits& lim = core_->limits();
  const VoteCause c = voter_.latched_cause();
  const bool own = (pending_bits_ & canp::kVerdictAllSafe) != canp::kVerdictAllSafe;
  double value = kNoValue;
  double bound = kNoValue;
  std::uint32_t number = 0U;
  const char* detail = own ? "own" : "peer";
  switch (c) {
    case VoteCause::kTcpSpeed:
      value = v.tcp_speed_m_s;
      bound = cell_.limits.tcp_speed_max_m_s;
      break;
    case VoteCause::kJointVel:
      value = v.worst_joint_vel_ratio;  // |qd| / qdot_ub of the worst joint
      bound = 1.0;
      number = v.worst_joint_vel_joint;
      break;
    case VoteCause::kJointAcc:
      value = v.worst_joint_acc_ratio;
      bound = 1.0;
      number = v.worst_joint_acc_joint;
      break;
    case VoteCause::kRelDist:
      value = v.min_distance_m;  // NaN for channel B, which tests, not measures
      bound = lim.min_distance_m;
      number = v.distance_capsule;
      break;
    case VoteCause::kRelVel:
      value = v.max_approach_m_s;
      bound = lim.max_rel_velocity_m_s;
      number = v.approach_point;
      break;
    case VoteCause::kInputs:
      detail = pending_result_.input_fault;
      number = pending_result_.input_fault_joint;
      break;
    default:
      break;
  }
  emit(now_us, out.state == PlcState::kFault ? "fault" : "trip", vote_cause_name(c), value, bound,
       detail, number);
}

void CycleEngine::vote(std::uint64_t now_us) {
  if (!vote_pending_) {
    return;
  }
  vote_pending_ = false;
  const PeerVerdict* peer = link_doubt_ == nullptr ? peer_for(pending_counter_) : nullptr;
  if (link_doubt_ != nullptr && !link_doubt_episode_) {
    emit(now_us, "doubt", link_doubt_, kNoValue, kNoValue, "link", pending_counter_);
  }
  link_doubt_episode_ = link_doubt_ != nullptr;
  link_doubt_ = nullptr;
  VoteInput in;
  in.time_us = now_us;
  in.own_bits = pending_bits_;
  in.peer_present = peer != nullptr;
  in.peer_bits = peer != nullptr ? peer->v.bits : std::uint8_t{0U};
  in.signatures_equal = peer != nullptr && peer->v.signature == core_->signature();
  in.handle_present = have_handle_ && !router_.receiver(canp::kHandleSrdoIndex).timed_out(now_us);
  in.enabling = static_cast<EnablingPosition>(handle_.enabling);
  in.estop_healthy = handle_.estop_healthy;
  in.reset_pressed = handle_.reset_pressed;
  const PlcState before = voter_.state();
  const VoteOutput out = voter_.step(in);
  if (out.tripped_now) {
    report_trip(out, now_us);
  }
  if (out.state != before) {
    emit(now_us, "state", state_name(out.state), kNoValue, kNoValue, state_name(before), 0U);
  }
  if (peer == nullptr && peer_seen_) {
    // Logged once per episode: the trip (or the withheld torque) says the rest.
    emit(now_us, "link", "peer_verdict_missing", kNoValue, kNoValue, "", pending_counter_);
  }
  peer_seen_ = peer != nullptr;

  canp::StoSample sto;
  sto.command = out.torque_permitted ? canp::kTorquePermitted : canp::kSafeTorqueOff;
  sto.state = static_cast<std::uint8_t>(out.state);
  sto.counter = pending_counter_;
  canp::FramePair pair;
  canp::encode_sto(sto, pair);
  const hal::CanStatus sent = field_->send(id_ == ChannelId::kA ? pair.normal : pair.inverted);
  if (sent != hal::CanStatus::kOk) {
    // No STO half leaves: the drive times out into safe torque off.
    emit(now_us, "sto", "send_failed", kNoValue, kNoValue, hal::can_status_name(sent), sto.counter);
  }

  last_ = CycleRecord{pending_counter_, pending_bits_, in.peer_bits, in.peer_present,
                      sto.command,      out.state,     out.cause,    now_us};
  ++voted_;
  if (listener_ != nullptr) {
    listener_->on_vote(id_, last_);
  }
}

void CycleEngine::resync_timed_out(std::uint64_t now_us) {
  for (std::size_t i = 0U; i < router_.size(); ++i) {
    if (!outage_seen_[i] && router_.receiver(i).timed_out(now_us)) {
      outage_seen_[i] = true;
      if (i == canp::kHandleSrdoIndex) {
        have_handle_ = false;  // a stale handle sample must not count after the reset
      }
      router_.reset_one(i, now_us);
      emit(now_us, "resync", "sct_timeout", kNoValue, kNoValue, "",
           router_.receiver(i).config().normal_cob_id);
    }
  }
}

void CycleEngine::poll(std::uint64_t now_us) {
  if (router_.poll(now_us) > 0U) {
    field_doubt(now_us, "rejected", "srvt_timeout", "", 0U);
  }
  resync_timed_out(now_us);
  if (vote_pending_ && now_us >= peer_deadline_us_) {
    vote(now_us);
  }
  if (now_us >= watchdog_us_) {
    EncoderCycle missing;
    missing.counter = next_counter_;
    missing.complete = false;
    decide(next_counter_, missing, now_us);
  }
}

std::uint64_t CycleEngine::next_deadline_us() const {
  return vote_pending_ && peer_deadline_us_ < watchdog_us_ ? peer_deadline_us_ : watchdog_us_;
}

void CycleEngine::send_safe_stop(std::uint64_t now_us) {
  canp::StoSample sto;
  sto.command = canp::kSafeTorqueOff;
  sto.state = static_cast<std::uint8_t>(voter_.state());
  sto.counter = next_counter_;
  canp::FramePair pair;
  canp::encode_sto(sto, pair);
  const hal::CanStatus sent = field_->send(id_ == ChannelId::kA ? pair.normal : pair.inverted);
  emit(now_us, "stop", sent == hal::CanStatus::kOk ? "sto_sent" : "sto_send_failed", kNoValue,
       kNoValue, state_name(voter_.state()), 0U);
}

}  // namespace plc

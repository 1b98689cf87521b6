/**
 * @file cycle_engine.cpp
 * @brief One channel's cycle engine (see cycle_engine.hpp for the timeline
 * and the contexts). In every path that sends, the send comes first and the
 * events of that step are recorded after it.
 */
#include "firmware/engine/cycle_engine.hpp"

#include <cstdio>
#include <iterator>
#include <limits>

namespace plc {
namespace {

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

/// Field-bus filters for exactly the PLC's inputs, 0x103..0x110.
constexpr hal::CanFilter kInputFilters[] = {
    {0x103U, 0x7FFU}, {0x104U, 0x7FCU}, {0x108U, 0x7F8U}, {0x110U, 0x7FFU}};

/// True when the filters pass exactly the ICD's encoder and handle COB-IDs,
/// the first axis's normal frame to the handle's inverted one, of all 11-bit IDs.
constexpr bool filters_pass_exactly_the_inputs() {
  const std::uint32_t first = canp::encoder_cob_id(1U);
  const std::uint32_t last = canp::inverted_cob_id(canp::kHandleCobId);
  for (std::uint32_t id = 0U; id <= 0x7FFU; ++id) {
    bool passed = false;
    for (const hal::CanFilter& f : kInputFilters) {
      passed = passed || (id & f.mask) == (f.id & f.mask);
    }
    if (passed != (id >= first && id <= last)) {
      return false;
    }
  }
  return true;
}
static_assert(filters_pass_exactly_the_inputs(), "the field filters and the ICD's inputs disagree");

/// When the watchdog decides the next counter as incomplete: 1.5 T after
/// the last decision, late enough for a slow cycle, and early enough that a
/// drive's SCT at the defaults (2.5 T) does not run out between two STO
/// halves (1.5 T apart, and the up to 3T/4 a vote waits for the peer).
constexpr std::uint64_t watchdog_due_us(std::uint64_t decided_us, std::uint32_t period_us) {
  return decided_us + period_us + period_us / 2U;
}

}  // namespace

const char* state_name(PlcState s) {
  return canp::state_name(canp::state_byte(s));
}

hal::CanStatus send_sto_half(hal::CanPort& field, ChannelId id, const canp::StoSample& sto) {
  canp::FramePair pair;
  canp::encode_sto(sto, pair);
  return field.send(id == ChannelId::kA ? pair.normal : pair.inverted);
}

void describe(const StartRefusal& refusal, std::array<char, kRefusalTextCapacity>& out) {
  if (refusal.by_channel) {
    describe(refusal.channel, out);
  } else {
    (void)std::snprintf(out.data(), out.size(), "%s", refusal.part);
  }
}

hal::Expected<void, StartRefusal> CycleEngine::init(const CellConfig& cell, ChannelId id,
                                                    ChannelCore& core, hal::CanPort& field,
                                                    hal::CanPort& link, std::uint64_t now_us) {
  id_ = id;
  core_ = &core;
  field_ = &field;
  catch_up_ = field.stamps_on_arrival();
  cell_ = cell;
  voter_ = Voter{cell.cycle.discrepancy_us};
  router_ = canp::SrdoRouter{};
  peer_.init(id, link);
  if (const hal::Expected<void, ChannelRefusal> taken = core.init(cell); !taken) {
    return hal::Unexpected{StartRefusal{true, taken.error(), ""}};
  }
  if (!canp::add_plc_inputs(router_, cell.cycle.srvt_us, cell.cycle.sct_us, now_us)) {
    return hal::Unexpected{StartRefusal{
        false, ChannelRefusal{}, "the SRDO receivers refused cycle.srvt_ms or cycle.sct_ms"}};
  }
  const hal::CanFilter peer = peer_.peer_filter();
  if (field.set_filters(kInputFilters, std::size(kInputFilters)) != hal::CanStatus::kOk ||
      link.set_filters(&peer, 1U) != hal::CanStatus::kOk) {
    return hal::Unexpected{
        StartRefusal{false, ChannelRefusal{}, "a CAN port refused the input filters"}};
  }
  field_lost_seen_ = field.health().rx_overflows;
  link_lost_seen_ = link.health().rx_overflows;
  watchdog_us_ = watchdog_due_us(now_us, cell.cycle.period_us);
  emit(now_us, EventKind::kStart, id == ChannelId::kA ? "channel_a" : "channel_b", kNoValue,
       kNoValue, state_name(voter_.state()), core.signature());
  return {};
}

void CycleEngine::emit_for(std::uint8_t cycle, std::uint64_t t_us, EventKind kind,
                           const char* check, double value, double bound, const char* detail,
                           std::uint32_t number) {
  EngineEvent e;
  e.time_us = t_us;
  e.cycle = cycle;
  e.kind = kind;
  e.check = check;
  e.value = value;
  e.bound = bound;
  e.detail = detail;
  e.number = number;
  events_.push(e);
}

void CycleEngine::field_doubt(std::uint64_t t_us, EventKind kind, const char* cause,
                              const char* detail, std::uint32_t id) {
  field_doubt_.note(cause);
  if (rejection_log_.allow(t_us)) {
    emit(t_us, kind, cause, kNoValue, kNoValue, detail, id);
  }
}

void CycleEngine::link_doubt(std::uint64_t t_us, EventKind kind, const char* cause,
                             const char* detail, std::uint32_t id) {
  link_doubt_.note(cause);
  if (rejection_log_.allow(t_us)) {
    emit(t_us, kind, cause, kNoValue, kNoValue, detail, id);
  }
}

void CycleEngine::note_port_health(std::uint64_t now_us) {
  const std::uint32_t field_lost = field_->health().rx_overflows;
  if (field_lost != field_lost_seen_) {
    field_lost_seen_ = field_lost;
    field_doubt(now_us, EventKind::kBus, "rx_overflow", "field", field_lost);
  }
  const std::uint32_t link_lost = peer_.health().rx_overflows;
  if (link_lost != link_lost_seen_) {
    link_lost_seen_ = link_lost;
    link_doubt(now_us, EventKind::kBus, "rx_overflow", "link", link_lost);
  }
  // number: the port's status (hal::CanStatus), named by can_status_name().
  if (field_port_failure_ != hal::CanStatus::kOk) {
    const auto status = static_cast<std::uint32_t>(field_port_failure_);
    field_port_failure_ = hal::CanStatus::kOk;
    field_doubt(now_us, EventKind::kBus, "port_error", "field", status);
  }
  if (link_port_failure_ != hal::CanStatus::kOk) {
    const auto status = static_cast<std::uint32_t>(link_port_failure_);
    link_port_failure_ = hal::CanStatus::kOk;
    link_doubt(now_us, EventKind::kBus, "port_error", "link", status);
  }
}

void CycleEngine::on_field_frame(const hal::RxFrame& rx) {
  if (catch_up_) {
    catch_up(rx.rx_time_us);
  }
  note_port_health(rx.rx_time_us);
  // A half whose partner never came is rejected when time passes, inside the
  // receiver (srvt_timeout). A lone forged or repeated half is a doubt like
  // any other rejection; it counts from the next decision on, as before the
  // frame that revealed it was taken.
  if (on_field_frame_routed(rx)) {
    field_doubt(rx.rx_time_us, EventKind::kRejected, "srvt_timeout", "", 0U);
  }
}

bool CycleEngine::on_field_frame_routed(const hal::RxFrame& rx) {
  if ((rx.frame.flags & hal::kFlagError) != 0U) {
    // A bus error is a doubt about every frame on the bus: the next cycle is
    // decided with its inputs not ok.
    (void)router_.on_frame(rx.frame, rx.rx_time_us);  // counted as a bus error
    field_doubt(rx.rx_time_us, EventKind::kBus, "error_frame", "field", rx.frame.id);
    return false;
  }
  const canp::RoutedEvent ev = router_.on_frame(rx.frame, rx.rx_time_us);
  const bool expired = ev.event.half_expired;
  if (ev.event.kind == canp::PairEvent::Kind::kRejected) {
    // A rejected frame of a safety object means a faulty or hostile sender,
    // even when the object's genuine pair also arrived (a repetition, an
    // insertion, a masquerade): any doubt means safe torque off.
    field_doubt(rx.rx_time_us, EventKind::kRejected, canp::rejection_name(ev.event.cause), "",
                rx.frame.id);
    return expired;
  }
  if (ev.event.kind != canp::PairEvent::Kind::kAccepted) {
    return expired;
  }
  outage_seen_[ev.index] = false;
  if (ev.index == canp::kHandleSrdoIndex) {
    if (const auto h = canp::decode_handle(ev.event.payload.data())) {
      assembly_.take_handle(h.value());
    }
    return expired;
  }
  const canp::EncoderSample s = canp::decode_encoder(ev.event.payload.data());
  EncoderCycle complete;
  if (assembly_.add(ev.index, s, complete)) {
    decide(s.counter, complete, rx.rx_time_us);
  }
  return expired;
}

bool CycleEngine::handle_present(std::uint64_t now_us) const {
  return assembly_.have_handle() && !router_.receiver(canp::kHandleSrdoIndex).timed_out(now_us);
}

std::uint8_t CycleEngine::verdict_bits(const EncoderCycle& data, CoreResult& r, bool handle_present,
                                       std::uint64_t now_us) {
  bool encoders_fresh = true;
  for (std::size_t i = 0U; i < canp::kAxisCount; ++i) {
    encoders_fresh = encoders_fresh && !router_.receiver(i).timed_out(now_us);
  }
  std::uint8_t bits = static_cast<std::uint8_t>(r.verdict.bits & canp::kVerdictChecks);
  const char* doubt = field_doubt_.cause();
  if (r.inputs_ok && data.complete && encoders_fresh && doubt == nullptr) {
    bits = static_cast<std::uint8_t>(bits | canp::kVerdictInputs);
  } else if (r.inputs_ok) {
    // The channel's own input stage passed: name what failed around it.
    r.input_fault = !data.complete     ? "incomplete_cycle"
                    : !encoders_fresh  ? "encoder_timeout"
                    : doubt != nullptr ? doubt
                                       : "inputs";
  }
  const canp::HandleSample& h = assembly_.handle();
  if (handle_present && h.enabling == canp::Enabling::kEnabled && h.estop_healthy) {
    bits = static_cast<std::uint8_t>(bits | canp::kVerdictHandle);
  }
  return bits;
}

void CycleEngine::decide(std::uint8_t counter, const EncoderCycle& data, std::uint64_t now_us) {
  if (pending_count_ == kPendingCapacity && peer_.find(pending_[0].counter) == nullptr) {
    look_at_link();  // the peer's verdict may wait there: it would vote the oldest
  }
  if (pending_count_ == kPendingCapacity) {
    vote(now_us);  // no room: the oldest is voted as it stands
  }
  CoreResult r = core_->cycle(data);
  const bool handle_now = handle_present(now_us);
  const std::uint8_t bits = verdict_bits(data, r, handle_now, now_us);
  canp::LinkVerdict v;
  v.counter = counter;
  v.bits = bits;
  v.state = canp::state_byte(voter_.state());
  v.wants_torque = bits == canp::kVerdictAllSafe;
  v.signature = core_->signature();
  const hal::CanStatus sent = peer_.send(v);

  // The verdict is out; what follows only records and schedules.
  const Doubt::Taken doubt = field_doubt_.take();
  if (doubt.new_episode) {
    // Logged once per episode: the rejections themselves are logged too.
    emit(now_us, EventKind::kDoubt, doubt.cause, kNoValue, kNoValue, "field", counter);
  }
  if (sent != hal::CanStatus::kOk) {
    // The peer will miss this verdict and trip; say why.
    emit(now_us, EventKind::kLink, "send_failed", kNoValue, kNoValue, hal::can_status_name(sent),
         counter);
  }
  pending_[pending_count_] = PendingVote{
      counter,   bits, r, now_us + PeerLink::wait_us(cell_.cycle.period_us), assembly_.handle(),
      handle_now};
  ++pending_count_;
  last_decided_ = counter;
  assembly_.decided(counter, data.complete);
  next_counter_ = static_cast<std::uint8_t>(counter + 1U);
  watchdog_us_ = watchdog_due_us(now_us, cell_.cycle.period_us);
  vote_due(now_us);
}

void CycleEngine::on_link_frame(const hal::RxFrame& rx) {
  note_port_health(rx.rx_time_us);
  canp::LinkVerdict v;
  canp::LinkFault why = canp::LinkFault::kWrongId;
  // A rejected or repeated link frame is a doubt about the peer's verdicts:
  // the pending vote counts the peer as missing (a latched trip).
  switch (peer_.on_frame(rx.frame, v, why)) {
    case PeerLink::Received::kRefused:
      link_doubt(rx.rx_time_us, EventKind::kRejected, "link_frame", canp::link_fault_name(why),
                 rx.frame.id);
      return;
    case PeerLink::Received::kRepeated:
      link_doubt(rx.rx_time_us, EventKind::kRejected, "link_counter_repeated", "", rx.frame.id);
      return;
    case PeerLink::Received::kStored:
      break;
  }
  vote_due(rx.rx_time_us);
}

void CycleEngine::report_trip(const PendingVote& voted, const VoteOutput& out,
                              std::uint64_t now_us) {
  const ChannelVerdict& v = voted.result.verdict;
  const ChannelLimits& lim = core_->limits();
  const VoteCause c = voter_.latched_cause();
  const bool own = (voted.bits & canp::kVerdictAllSafe) != canp::kVerdictAllSafe;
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
      detail = voted.result.input_fault;
      number = voted.result.input_fault_joint;
      break;
    default:
      break;
  }
  emit_for(voted.counter, now_us,
           out.state == PlcState::kFault ? EventKind::kFault : EventKind::kTrip, vote_cause_name(c),
           value, bound, detail, number);
}

void CycleEngine::vote(std::uint64_t now_us) {
  if (pending_count_ == 0U) {
    return;
  }
  const PendingVote p = pending_[0];
  for (std::size_t i = 1U; i < pending_count_; ++i) {
    pending_[i - 1U] = pending_[i];
  }
  --pending_count_;
  const Doubt::Taken doubt = link_doubt_.take();
  const canp::LinkVerdict* peer = doubt.cause == nullptr ? peer_.find(p.counter) : nullptr;
  // A handle frame that arrived after the verdict counts in the next cycle,
  // as it would had the peer answered at once: the worst case is unchanged
  // and the vote does not depend on the link's timing.
  const canp::HandleSample& h = p.handle;
  VoteInput in;
  in.time_us = now_us;
  in.own_bits = p.bits;
  in.peer_present = peer != nullptr;
  in.peer_bits = peer != nullptr ? peer->bits : std::uint8_t{0U};
  in.signatures_equal = peer != nullptr && peer->signature == core_->signature();
  in.handle_present = p.handle_present;
  in.enabling = h.enabling;
  in.estop_healthy = h.estop_healthy;
  in.reset_pressed = h.reset_pressed;
  const PlcState before = voter_.state();
  const VoteOutput out = voter_.step(in);
  peer_.voted(p.counter);
  canp::StoSample sto;
  sto.command = out.torque_permitted ? canp::kTorquePermitted : canp::kSafeTorqueOff;
  sto.state = canp::state_byte(out.state);
  sto.counter = p.counter;
  const hal::CanStatus sent = send_sto_half(*field_, id_, sto);

  // The STO half is out; what follows only records.
  if (doubt.new_episode) {
    emit_for(p.counter, now_us, EventKind::kDoubt, doubt.cause, kNoValue, kNoValue, "link",
             p.counter);
  }
  if (out.tripped_now) {
    report_trip(p, out, now_us);
  }
  if (out.state != before) {
    emit_for(p.counter, now_us, EventKind::kState, state_name(out.state), kNoValue, kNoValue,
             state_name(before), 0U);
  }
  if (peer_.note_presence(peer != nullptr)) {
    // Logged once per episode: the trip (or the withheld torque) says the rest.
    emit_for(p.counter, now_us, EventKind::kLink, "peer_verdict_missing", kNoValue, kNoValue, "",
             p.counter);
  }
  if (sent != hal::CanStatus::kOk) {
    // No STO half leaves: the drive takes torque off (SRVT or SCT). The next
    // decision is a doubt and trips, so that a transmit path that comes back
    // does not give torque again without an operator reset.
    field_doubt_.note("sto_send_failed");
    emit_for(p.counter, now_us, EventKind::kSto, "send_failed", kNoValue, kNoValue,
             hal::can_status_name(sent), sto.counter);
  }
  last_ = CycleRecord{p.counter,   p.bits,    in.peer_bits, in.peer_present,
                      sto.command, out.state, out.cause,    now_us};
  ++voted_;
  if (listener_ != nullptr) {
    listener_->on_vote(id_, last_);
  }
}

void CycleEngine::vote_due(std::uint64_t now_us) {
  bool looked = false;
  // One pass per waiting vote, and one more after the look at the link.
  for (std::size_t i = 0U; i <= kPendingCapacity && pending_count_ > 0U; ++i) {
    const bool peer_in = peer_.find(pending_[0].counter) != nullptr;
    if (!peer_in && now_us < pending_[0].deadline_us) {
      return;  // still waiting for the peer: the younger ones wait behind it
    }
    if (!peer_in && !looked) {
      looked = true;
      look_at_link();  // its frames may vote (on_link_frame): judge the oldest again
      continue;
    }
    vote(now_us);
  }
}

void CycleEngine::look_at_link() {
  if (looking_) {
    return;  // on_link_frame's own votes, inside a look
  }
  looking_ = true;
  hold_port_failure(
      link_port_failure_,
      hal::receive_queued<1U>(peer_.port(), kLookFrames, [this](const hal::RxFrame& rx) {
        on_link_frame(rx);
      }).status);
  looking_ = false;
}

bool CycleEngine::resync_due(std::size_t i, std::uint64_t now_us) const {
  return !outage_seen_[i] && router_.receiver(i).timed_out(now_us);
}

void CycleEngine::resync_timed_out(std::uint64_t now_us) {
  for (std::size_t i = 0U; i < router_.size(); ++i) {
    if (resync_due(i, now_us)) {
      outage_seen_[i] = true;
      if (i == canp::kHandleSrdoIndex) {
        assembly_.forget_handle();  // a stale handle sample must not count after the reset
      }
      router_.reset_one(i, now_us);
      emit(now_us, EventKind::kResync, "sct_timeout", kNoValue, kNoValue, "",
           router_.receiver(i).config().normal_cob_id);
    }
  }
}

void CycleEngine::poll(std::uint64_t now_us) {
  note_port_health(now_us);
  if (router_.poll(now_us) > 0U) {
    field_doubt(now_us, EventKind::kRejected, "srvt_timeout", "", 0U);
  }
  resync_timed_out(now_us);
  vote_due(now_us);
  if (now_us >= watchdog_us_) {
    EncoderCycle missing;
    missing.counter = next_counter_;
    missing.complete = false;
    decide(next_counter_, missing, now_us);
  }
}

void CycleEngine::catch_up(std::uint64_t rx_time_us) {
  // Each poll at the next deadline votes a waiting cycle or decides one by
  // the watchdog, so each moves the next deadline on.
  for (std::size_t i = 0U; i < kCatchUpPolls && next_deadline_us() < rx_time_us; ++i) {
    poll(next_deadline_us());
  }
  if (next_deadline_us() < rx_time_us) {
    poll(rx_time_us);  // a longer hold-up: what is left, at once at the frame's time
  }
}

bool CycleEngine::due_at(std::uint64_t now_us) const {
  if (now_us >= next_deadline_us() || router_.expiry_due(now_us)) {
    return true;
  }
  for (std::size_t i = 0U; i < router_.size(); ++i) {
    if (resync_due(i, now_us)) {
      return true;
    }
  }
  return false;
}

std::uint64_t CycleEngine::next_deadline_us() const {
  return pending_count_ > 0U && pending_[0].deadline_us < watchdog_us_ ? pending_[0].deadline_us
                                                                       : watchdog_us_;
}

void CycleEngine::send_safe_stop(std::uint64_t now_us) {
  canp::StoSample sto;
  sto.command = canp::kSafeTorqueOff;
  sto.state = canp::state_byte(voter_.state());
  sto.counter = next_counter_;
  const hal::CanStatus sent = send_sto_half(*field_, id_, sto);
  emit(now_us, EventKind::kStop, sent == hal::CanStatus::kOk ? "sto_sent" : "sto_send_failed",
       kNoValue, kNoValue, state_name(voter_.state()), 0U);
}

}  // namespace plc

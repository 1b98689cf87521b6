/**
 * @file test_engine.cpp
 * @brief Both channels' cycle engines and the voter end to end in virtual
 * time: start-up, reset, trips on the cycle of the violating frames, the
 * enabling device, the e-stop, a lost channel, the peer deadline, a
 * configuration fault, missing inputs, and any rejected frame or bus error
 * (a doubt) tripping even when the genuine data arrived.
 */
#include <array>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include "firmware/tools/virtual_plc.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/frames.hpp"
#include "tests/support/producer.hpp"

namespace {

using testrig::Handle;

/// The STO pair's state bytes (ICD SRDO 1, byte 1) the drive sees.
constexpr std::uint8_t kRun = canp::state_byte(canp::PlcState::kRun);
constexpr std::uint8_t kTripped = canp::state_byte(canp::PlcState::kTripped);
constexpr std::uint8_t kFault = canp::state_byte(canp::PlcState::kFault);
constexpr std::uint8_t kStartup = canp::state_byte(canp::PlcState::kStartup);

constexpr std::uint32_t kT = 4000U;
constexpr double kSafe_rad_s = 0.5;  // joint 1: TCP at 0.69 m/s
constexpr double kFast_rad_s = 1.0;  // TCP at 1.37 m/s, above 1.30

struct Events final : plc::EventSink {
  std::vector<std::string> lines;
  std::vector<std::string> details;
  std::vector<std::uint64_t> times_us;
  bool emit(const plc::EngineEvent& e) override {
    lines.push_back(std::string{plc::event_kind_name(e.kind)} + ":" + e.check);
    details.emplace_back(e.detail);
    times_us.push_back(e.time_us);
    return true;
  }
  /// The detail of the first event @p s; empty when there is none.
  [[nodiscard]] std::string first_detail(const std::string& s) const {
    for (std::size_t i = 0U; i < lines.size(); ++i) {
      if (lines[i] == s) {
        return details[i];
      }
    }
    return {};
  }
  /// Time of the first event @p s; UINT64_MAX when there is none.
  [[nodiscard]] std::uint64_t first_time_us(const std::string& s) const {
    for (std::size_t i = 0U; i < lines.size(); ++i) {
      if (lines[i] == s) {
        return times_us[i];
      }
    }
    return UINT64_MAX;
  }
  [[nodiscard]] bool has(const std::string& s) const {
    for (const auto& l : lines) {
      if (l == s) {
        return true;
      }
    }
    return false;
  }
};

struct Rig {
  std::unique_ptr<plc::VirtualPlc> plc = std::make_unique<plc::VirtualPlc>();
  Events ev_a;
  Events ev_b;
  testrig::Producer producer{kT};
  std::uint64_t t = 1000000U;

  explicit Rig(std::uint32_t latency_us = 100U, const plc::CellConfig* cell_b = nullptr) {
    const plc::CellConfig& cell = testcells::shipped();
    assert_true(plc->init(cell, cell_b != nullptr ? *cell_b : cell, &ev_a, &ev_b, latency_us, t)
                    .has_value());
  }
  /// @p n cycles; returns the drive's view after the last one.
  plc::DriveView run(int n, const Handle& h, double w) {
    for (int i = 0; i < n; ++i) {
      producer.cycle(*plc, t, h, w);
      t += kT;
      plc->run_until(t);
    }
    return plc->drive();
  }
  /// Warm up, press and release reset: the PLC is in run, torque permitted.
  void start_running() {
    (void)run(4, Handle{}, kSafe_rad_s);
    (void)run(1, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
    (void)run(2, Handle{}, kSafe_rad_s);
    assert_true(plc->drive().torque_permitted);
  }
};

void the_plc_starts_in_start_up_with_torque_off(void** /*state*/) {
  Rig r;
  const plc::DriveView d = r.run(10, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_int_equal(d.state, kStartup);
  assert_int_equal(d.command, canp::kSafeTorqueOff);
}

void a_reset_with_every_check_passing_permits_torque(void** /*state*/) {
  Rig r;
  (void)r.run(4, Handle{}, kSafe_rad_s);
  const plc::DriveView d = r.run(1, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  assert_true(d.torque_permitted);
  assert_int_equal(d.state, kRun);
  assert_int_equal(d.command, canp::kTorquePermitted);
  assert_int_equal(d.counter, r.producer.last_counter());
}

void a_reset_held_from_power_up_is_no_rising_edge(void** /*state*/) {
  Rig r;
  const plc::DriveView d = r.run(8, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  assert_int_equal(d.state, kStartup);
}

void a_reset_during_warm_up_is_refused(void** /*state*/) {
  Rig r;
  // The first cycle has no derivatives yet: the checks do not all pass.
  const plc::DriveView d = r.run(1, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  assert_int_equal(d.state, kStartup);
}

void over_speed_trips_on_the_cycle_of_the_first_violating_frames(void** /*state*/) {
  Rig r;
  r.start_running();
  const plc::DriveView d = r.run(1, Handle{}, kFast_rad_s);
  assert_false(d.torque_permitted);
  assert_int_equal(d.command, canp::kSafeTorqueOff);
  assert_int_equal(d.state, kTripped);
  assert_int_equal(d.counter, r.producer.last_counter());
  assert_true(r.ev_a.has("trip:tcp_speed"));
  assert_true(r.ev_b.has("trip:tcp_speed"));
}

void a_trip_is_latched_until_the_next_reset(void** /*state*/) {
  Rig r;
  r.start_running();
  (void)r.run(1, Handle{}, kFast_rad_s);
  (void)r.run(1, Handle{}, 0.0);  // stopped: every check passes again (acc aside)
  const plc::DriveView still = r.run(5, Handle{}, 0.0);
  assert_int_equal(still.state, kTripped);
  assert_false(still.torque_permitted);
  const plc::DriveView reset = r.run(1, Handle{canp::Enabling::kEnabled, true, true}, 0.0);
  assert_int_equal(reset.state, kRun);
  assert_true(reset.torque_permitted);
}

void releasing_the_enabling_device_withholds_torque_without_latching(void** /*state*/) {
  Rig r;
  r.start_running();
  const plc::DriveView off = r.run(2, Handle{canp::Enabling::kReleased, true, false}, kSafe_rad_s);
  assert_false(off.torque_permitted);
  assert_int_equal(off.state, kRun);
  const plc::DriveView on = r.run(1, Handle{}, kSafe_rad_s);
  assert_true(on.torque_permitted);
}

void after_a_panic_torque_needs_the_device_to_pass_through_released(void** /*state*/) {
  Rig r;
  r.start_running();
  (void)r.run(2, Handle{canp::Enabling::kPanic, true, false}, kSafe_rad_s);
  const plc::DriveView back = r.run(2, Handle{}, kSafe_rad_s);
  assert_false(back.torque_permitted);  // straight from panic to middle: not enough
  (void)r.run(1, Handle{canp::Enabling::kReleased, true, false}, kSafe_rad_s);
  const plc::DriveView again = r.run(1, Handle{}, kSafe_rad_s);
  assert_true(again.torque_permitted);
  assert_int_equal(again.state, kRun);
}

void an_emergency_stop_latches_like_a_trip(void** /*state*/) {
  Rig r;
  r.start_running();
  const plc::DriveView stop = r.run(1, Handle{canp::Enabling::kEnabled, false, false}, kSafe_rad_s);
  assert_int_equal(stop.state, kTripped);
  assert_true(r.ev_a.has("trip:estop"));
  // A reset while the e-stop is still pressed does not count.
  const plc::DriveView pressed =
      r.run(1, Handle{canp::Enabling::kEnabled, false, true}, kSafe_rad_s);
  assert_int_equal(pressed.state, kTripped);
  (void)r.run(1, Handle{}, kSafe_rad_s);
  const plc::DriveView reset = r.run(1, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  assert_int_equal(reset.state, kRun);
}

void a_silenced_channel_takes_torque_off_at_the_drive_within_sct(void** /*state*/) {
  Rig r;
  r.start_running();
  const std::uint64_t killed = r.t;
  r.plc->silence(plc::ChannelId::kB);
  std::uint64_t off_at = 0U;
  for (int i = 0; i < 10 && off_at == 0U; ++i) {
    r.producer.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);
    for (int step = 0; step < 40 && off_at == 0U; ++step) {
      r.plc->run_until(r.t + static_cast<std::uint64_t>(step + 1) * 100U);
      if (!r.plc->drive().torque_permitted) {
        off_at = r.plc->now_us();
      }
    }
    r.t += kT;
  }
  assert_true(off_at > 0U);
  std::printf("channel B silenced: torque off at the drive after %llu us (SCT 10000 us)\n",
              static_cast<unsigned long long>(off_at - killed));
  assert_true(off_at - killed <= 10000U + kT);
}

void a_lone_sto_half_takes_torque_off_at_the_drive_when_srvt_passes(void** /*state*/) {
  // Both channels fall silent after a torque-permitting pair; one lone half
  // permitting torque follows (its partner lost): the drive must not hold the
  // last pair until SCT, the lone half is a rejected pair at SRVT.
  Rig r;
  r.start_running();
  const std::uint64_t last_pair_us = r.plc->drive().pair_time_us;
  r.plc->silence(plc::ChannelId::kA);
  r.plc->silence(plc::ChannelId::kB);
  canp::StoSample permit;
  permit.command = canp::kTorquePermitted;
  permit.state = kRun;
  permit.counter = static_cast<std::uint8_t>(r.plc->drive().counter + 1U);
  canp::FramePair pair;
  canp::encode_sto(permit, pair);
  const std::uint64_t lone_us = r.plc->now_us() + 500U;
  assert_true(r.plc->inject(pair.normal, lone_us));
  const std::uint64_t srvt_us = testcells::shipped().cycle.srvt_us;
  // Well before the held pair's SCT runs out, which would take torque off anyway.
  assert_true(lone_us + srvt_us + 1U < last_pair_us + testcells::shipped().cycle.sct_us);
  r.plc->run_until(lone_us + srvt_us);
  assert_true(r.plc->drive().torque_permitted);  // SRVT is inclusive
  r.plc->run_until(lone_us + srvt_us + 1U);
  assert_false(r.plc->drive().torque_permitted);
}

void a_drive_never_takes_a_repeated_last_pair_after_its_resynchronisation_for_fresh(
    void** /*state*/) {
  // Both channels fall silent; the bus keeps repeating their last pair (a
  // stuck transmitter). The drive rejects each repetition, resynchronises
  // after SCT and takes the next one, which must not release torque.
  Rig r;
  r.start_running();
  r.plc->silence(plc::ChannelId::kA);
  r.plc->silence(plc::ChannelId::kB);
  canp::StoSample last;
  last.command = canp::kTorquePermitted;
  last.state = kRun;
  last.counter = r.plc->drive().counter;
  canp::FramePair pair;
  canp::encode_sto(last, pair);
  const std::uint64_t from_us = r.plc->now_us() + 500U;
  const std::uint32_t rejected_before = r.plc->drive().rejections;
  for (std::uint64_t k = 0U; k < 20U; ++k) {
    const std::uint64_t at_us = from_us + k * kT;
    assert_true(r.plc->inject(pair.normal, at_us));
    assert_true(r.plc->inject(pair.inverted, at_us + 100U));
    r.plc->run_until(at_us + 200U);
    assert_false(r.plc->drive().torque_permitted);
  }
  // Repetitions were refused and at least one was taken after a timeout.
  assert_true(r.plc->drive().rejections > rejected_before);
  assert_true(r.plc->drive().pair_time_us > from_us);
  assert_int_equal(r.plc->drive().counter, last.counter);
  assert_false(r.plc->drive().in_sequence);
}

void a_peer_verdict_exactly_at_the_deadline_counts(void** /*state*/) {
  Rig r{kT / 4U * 3U};  // the link takes exactly the peer deadline (3T/4)
  r.start_running();
  assert_int_equal(r.plc->drive().state, kRun);
}

void a_peer_verdict_1_us_after_the_deadline_is_missing(void** /*state*/) {
  Rig r{kT / 4U * 3U + 1U};
  (void)r.run(4, Handle{}, kSafe_rad_s);
  const plc::DriveView d = r.run(3, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_true(r.ev_a.has("link:peer_verdict_missing"));
}

void a_channels_vote_is_pending_from_its_verdict_until_the_peers_verdict_arrives(void** /*state*/) {
  Rig r{1000U};  // the link takes 1 ms
  r.start_running();
  plc::CycleEngine& a = r.plc->engine(plc::ChannelId::kA);
  assert_false(a.vote_pending());
  const std::uint32_t voted = a.cycles_voted();
  r.producer.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);  // its frames within 0.3 ms
  r.plc->run_until(r.t + 500U);                          // decided, both verdicts still on the link
  assert_true(a.vote_pending());
  assert_true(r.plc->engine(plc::ChannelId::kB).vote_pending());
  r.plc->run_until(r.t + 1500U);
  assert_false(a.vote_pending());
  assert_int_equal(a.cycles_voted(), voted + 1U);  // its STO half is out
}

/// Channel A of a running @p r with channel B silenced, its vote for the
/// next cycle waiting for B's verdict.
plc::CycleEngine& vote_waiting_for_a_silent_peer(Rig& r) {
  r.start_running();
  r.plc->silence(plc::ChannelId::kB);
  plc::CycleEngine& a = r.plc->engine(plc::ChannelId::kA);
  r.producer.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);
  r.plc->run_until(r.t + 500U);
  assert_true(a.vote_pending());
  return a;
}

void a_vote_pending_for_a_silent_peer_ends_at_the_peer_deadline(void** /*state*/) {
  Rig r;
  plc::CycleEngine& a = vote_waiting_for_a_silent_peer(r);
  const std::uint64_t deadline = a.next_deadline_us();  // 3T/4 after the verdict
  r.plc->run_until(deadline - 1U);
  assert_true(a.vote_pending());
  r.plc->run_until(deadline);
  assert_false(a.vote_pending());
  assert_true(r.ev_a.has("trip:peer_missing"));
}

void nothing_is_due_at_the_clock_read_after_a_voted_cycle(void** /*state*/) {
  Rig r;
  r.start_running();
  r.producer.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);
  r.plc->run_until(r.t + 1500U);  // decided and voted by both
  assert_false(r.plc->engine(plc::ChannelId::kA).vote_pending());
  assert_false(r.plc->engine(plc::ChannelId::kA).due_at(r.t + 1500U));
  assert_false(r.plc->engine(plc::ChannelId::kB).due_at(r.t + 1500U));
}

void a_vote_waiting_for_the_peer_is_due_from_its_deadline_on(void** /*state*/) {
  Rig r;
  const plc::CycleEngine& a = vote_waiting_for_a_silent_peer(r);
  const std::uint64_t deadline = a.next_deadline_us();
  assert_false(a.due_at(deadline - 1U));
  assert_true(a.due_at(deadline));
}

/// When the handle's SCT runs out, after its last pair: at the latest, and
/// just past it (the pair took at most 0.3 ms).
struct HandleSct {
  std::uint64_t at_us;
  std::uint64_t past_us;
};

/// Running, then two more cycles without the handle, to the handle's SCT
/// after its last pair (which came at the start of the last cycle before).
/// The encoders go on, so neither a vote nor the watchdog is due between
/// the cycles, where the handle's SCT runs out.
HandleSct handle_silent_to_sct(Rig& r) {
  r.start_running();
  const std::uint64_t last = r.t - kT;
  r.producer.drop_handle();
  r.producer.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);
  r.producer.cycle(*r.plc, r.t + kT, Handle{}, kSafe_rad_s);
  const std::uint64_t sct_at = last + testcells::shipped().cycle.sct_us;
  r.plc->run_until(sct_at);
  return HandleSct{sct_at, sct_at + 301U};
}

void a_silent_producer_is_due_sct_after_its_last_pair_until_its_receiver_is_reset(
    void** /*state*/) {
  Rig r;
  const HandleSct sct = handle_silent_to_sct(r);
  plc::CycleEngine& a = r.plc->engine(plc::ChannelId::kA);
  assert_false(a.due_at(sct.at_us));
  assert_true(a.next_deadline_us() > sct.past_us);  // neither a vote nor the watchdog
  assert_true(a.due_at(sct.past_us));
  r.plc->run_until(sct.past_us);  // counted and reset
  assert_false(a.due_at(sct.past_us));
}

void a_producer_whose_late_half_counted_its_outage_is_due_until_its_receiver_is_reset(
    void** /*state*/) {
  Rig r;
  const HandleSct sct = handle_silent_to_sct(r);
  plc::CycleEngine& a = r.plc->engine(plc::ChannelId::kA);
  // One half of the handle, after SCT: its receiver counts its outage on it,
  // so only the resynchronisation of the receiver is left to poll.
  a.on_field_frame(
      hal::RxFrame{testframes::frame(canp::kHandleCobId, "01012768"), sct.past_us, 0U});
  assert_true(a.next_deadline_us() > sct.past_us);
  assert_true(a.due_at(sct.past_us));
  a.poll(sct.past_us);
  assert_false(a.due_at(sct.past_us));
}

/// The counter on which a reset sent after cycle data (as the handle's COB-ID
/// priority orders it) first permits torque, with the link taking @p link_us.
std::uint8_t counter_of_reset_after_the_data(std::uint32_t link_us) {
  Rig r{link_us};
  r.producer = testrig::Producer{kT, 100U, testrig::HandleOrder::kAfterEncoders};
  (void)r.run(4, Handle{}, kSafe_rad_s);
  (void)r.run(1, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  const std::uint8_t pressed = r.producer.last_counter();
  for (int i = 0; i < 3 && !r.plc->drive().torque_permitted; ++i) {
    (void)r.run(1, Handle{}, kSafe_rad_s);
  }
  assert_true(r.plc->drive().torque_permitted);
  return static_cast<std::uint8_t>(r.plc->drive().counter - pressed);
}

void a_handle_sample_after_the_cycles_data_counts_in_the_next_cycle_at_any_link_latency(
    void** /*state*/) {
  // The vote judges the handle the verdict judged: a peer answering within
  // 1 us or just inside the deadline gives the same decision on the same frames.
  assert_int_equal(counter_of_reset_after_the_data(1U), 1U);
  assert_int_equal(counter_of_reset_after_the_data(kT / 4U * 3U - 10U), 1U);
}

void channels_on_different_configurations_latch_a_fault(void** /*state*/) {
  plc::CellConfig other = testcells::shipped();
  other.limits.tcp_speed_max_m_s = 1.25;
  Rig r{100U, &other};
  const plc::DriveView d = r.run(6, Handle{}, kSafe_rad_s);
  assert_int_equal(d.state, kFault);
  assert_true(r.ev_a.has("fault:signature"));
  const plc::DriveView reset = r.run(2, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  assert_int_equal(reset.state, kFault);  // only a restart clears a fault
}

void a_missing_axis_trips_on_inputs_and_the_sto_keeps_flowing(void** /*state*/) {
  Rig r;
  r.start_running();
  const std::uint32_t voted = r.plc->engine(plc::ChannelId::kA).cycles_voted();
  r.producer.drop_axis(3U);
  const plc::DriveView d = r.run(10, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_int_equal(d.state, kTripped);
  assert_true(r.ev_a.has("trip:inputs"));
  // The watchdog decides every 1.5 T without inputs: at least 6 halves in 10 cycles.
  assert_true(r.plc->engine(plc::ChannelId::kA).cycles_voted() - voted >= 6U);
}

/// Every vote of both engines, as each sent its STO half.
struct Votes final : plc::CycleListener {
  std::vector<plc::CycleRecord> a;
  std::vector<plc::CycleRecord> b;
  void on_vote(plc::ChannelId id, const plc::CycleRecord& record) override {
    (id == plc::ChannelId::kA ? a : b).push_back(record);
  }
  /// The vote for @p counter, the last one when there are several; nullptr when none.
  [[nodiscard]] static const plc::CycleRecord* find(const std::vector<plc::CycleRecord>& votes,
                                                    std::uint8_t counter) {
    const plc::CycleRecord* found = nullptr;
    for (const plc::CycleRecord& v : votes) {
      if (v.counter == counter) {
        found = &v;
      }
    }
    return found;
  }
};

/// Warm up, reset and run with the arm standing still: identical positions,
/// zero velocities, so no plausibility check can notice stale data.
void start_running_at_rest(Rig& r) {
  (void)r.run(4, Handle{}, 0.0);
  (void)r.run(1, Handle{canp::Enabling::kEnabled, true, true}, 0.0);
  (void)r.run(2, Handle{}, 0.0);
  assert_true(r.plc->drive().torque_permitted);
}

void a_cycle_complete_before_the_peers_verdict_for_the_last_waits_its_turn(void** /*state*/) {
  Rig r{1000U};  // the link takes 1 ms
  r.start_running();
  Votes votes;
  r.plc->engine(plc::ChannelId::kA).set_listener(&votes);
  r.plc->engine(plc::ChannelId::kB).set_listener(&votes);
  // Cycle k comes 1 ms late and k + 1 0.3 ms behind it, as a producer
  // catching up after a stall sends them: k + 1 is complete before the
  // peer's verdict for k is in, and k's vote still waits for that verdict.
  r.producer.cycle(*r.plc, r.t + 1000U, Handle{}, kSafe_rad_s);
  const std::uint8_t k = r.producer.last_counter();
  r.producer.cycle(*r.plc, r.t + 1300U, Handle{}, kSafe_rad_s);
  r.t += 2U * kT;
  r.plc->run_until(r.t);
  for (const std::vector<plc::CycleRecord>* mine : {&votes.a, &votes.b}) {
    assert_int_equal(mine->size(), 2U);
    assert_int_equal((*mine)[0].counter, k);
    assert_int_equal((*mine)[1].counter, static_cast<std::uint8_t>(k + 1U));
    assert_true((*mine)[0].peer_present);
    assert_true((*mine)[1].peer_present);
    assert_int_equal((*mine)[1].command, canp::kTorquePermitted);
  }
  assert_true(r.plc->drive().torque_permitted);
  assert_int_equal(r.plc->drive().counter, static_cast<std::uint8_t>(k + 1U));
}

void two_votes_waiting_for_a_silent_peer_end_each_at_its_own_deadline(void** /*state*/) {
  Rig r;
  r.start_running();
  r.plc->silence(plc::ChannelId::kB);
  plc::CycleEngine& a = r.plc->engine(plc::ChannelId::kA);
  const std::uint32_t voted = a.cycles_voted();
  r.producer.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);
  r.producer.cycle(*r.plc, r.t + 1000U, Handle{}, kSafe_rad_s);  // k + 1 1 ms behind k
  r.plc->run_until(r.t + 1500U);
  assert_true(a.vote_pending());
  const std::uint64_t first = a.next_deadline_us();
  r.plc->run_until(first - 1U);
  assert_int_equal(a.cycles_voted(), voted);
  r.plc->run_until(first);
  assert_int_equal(a.cycles_voted(), voted + 1U);
  assert_true(a.vote_pending());
  const std::uint64_t second = a.next_deadline_us();
  assert_int_equal(second - first, 1000U);  // 3T/4 after its own verdict, 1 ms after k's
  r.plc->run_until(second - 1U);
  assert_int_equal(a.cycles_voted(), voted + 1U);
  r.plc->run_until(second);
  assert_int_equal(a.cycles_voted(), voted + 2U);
  assert_false(a.vote_pending());
}

void a_third_cycle_complete_while_two_votes_wait_votes_the_oldest_without_its_peer(
    void** /*state*/) {
  Rig r{2000U};  // the link takes 2 ms
  r.start_running();
  Votes votes;
  r.plc->engine(plc::ChannelId::kA).set_listener(&votes);
  // Three cycles within 0.6 ms, before the peer's verdict for the first.
  r.producer.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);
  const std::uint8_t k = r.producer.last_counter();
  r.producer.cycle(*r.plc, r.t + 300U, Handle{}, kSafe_rad_s);
  r.producer.cycle(*r.plc, r.t + 600U, Handle{}, kSafe_rad_s);
  r.plc->run_until(r.t + 1000U);
  assert_int_equal(votes.a.size(), 1U);
  assert_int_equal(votes.a[0].counter, k);
  assert_false(votes.a[0].peer_present);
  assert_int_equal(votes.a[0].command, canp::kSafeTorqueOff);
  assert_true(r.ev_a.has("trip:peer_missing"));
}

/// Each engine's own vote for @p counter: inputs bit clear, torque off, a trip for inputs.
void expect_own_inputs_trip(const std::vector<plc::CycleRecord>& votes, std::uint8_t counter,
                            const char* channel) {
  const plc::CycleRecord* v = Votes::find(votes, counter);
  if (v == nullptr) {
    print_error("channel %s: no vote for counter %u\n", channel, counter);
    fail();
  }
  if ((v->own_bits & canp::kVerdictInputs) != 0U || v->command != canp::kSafeTorqueOff ||
      v->cause != plc::VoteCause::kInputs) {
    print_error("channel %s, counter %u: own bits 0x%02X, command 0x%02X, cause %s\n", channel,
                counter, v->own_bits, v->command, plc::vote_cause_name(v->cause));
    fail();
  }
}

void an_axis_missing_for_one_cycle_at_rest_takes_torque_off_on_that_cycle(void** /*state*/) {
  // The arm stands still: the last complete data of the missing axis would
  // pass every check and every plausibility rule, so only the rule "an
  // incomplete cycle is decided with its inputs not ok" can take torque off.
  Rig r;
  Votes votes;
  r.plc->engine(plc::ChannelId::kA).set_listener(&votes);
  r.plc->engine(plc::ChannelId::kB).set_listener(&votes);
  start_running_at_rest(r);
  const std::uint64_t due_us = r.t;  // when the incomplete cycle's frames go out
  r.producer.drop_axis(3U);
  r.producer.cycle(*r.plc, r.t, Handle{}, 0.0);
  r.producer.drop_axis(0U);
  const std::uint8_t missing = r.producer.last_counter();
  std::uint64_t off_us = 0U;
  for (int step = 0; step < 40 && off_us == 0U; ++step) {
    r.plc->run_until(due_us + static_cast<std::uint64_t>(step + 1) * 100U);
    if (!r.plc->drive().torque_permitted) {
      off_us = r.plc->now_us();
    }
  }
  r.t += kT;
  // Torque goes off on the STO pair of the incomplete cycle itself, within
  // the watchdog's 1.5 T and the peer wait 3T/4 (docs/SAFETY.md section 6).
  assert_true(off_us > 0U);
  assert_true(off_us - due_us <= kT * 9U / 4U);
  assert_int_equal(r.plc->drive().counter, missing);
  assert_int_equal(r.plc->drive().state, kTripped);
  expect_own_inputs_trip(votes.a, missing, "A");
  expect_own_inputs_trip(votes.b, missing, "B");
  assert_true(r.ev_a.has("trip:inputs"));
  assert_true(r.ev_b.has("trip:inputs"));
  // The axis is back and the arm still at rest: the trip stays latched.
  const plc::DriveView after = r.run(5, Handle{}, 0.0);
  assert_false(after.torque_permitted);
  assert_int_equal(after.state, kTripped);
}

void whichever_axis_is_missing_for_one_cycle_at_rest_torque_goes_off_on_that_cycle(
    void** /*state*/) {
  for (std::size_t axis = 1U; axis <= 6U; ++axis) {
    Rig r;
    start_running_at_rest(r);
    r.producer.drop_axis(axis);
    const plc::DriveView d = r.run(1, Handle{}, 0.0);
    r.producer.drop_axis(0U);
    if (d.torque_permitted || d.counter != r.producer.last_counter() || d.state != kTripped) {
      print_error("axis %zu missing: the drive holds counter %u (incomplete %u), torque %d\n", axis,
                  d.counter, r.producer.last_counter(), d.torque_permitted);
      fail();
    }
  }
}

void an_sto_half_leaves_every_cycle_while_torque_is_off(void** /*state*/) {
  Rig r;
  (void)r.run(20, Handle{}, kSafe_rad_s);
  assert_int_equal(r.plc->engine(plc::ChannelId::kA).cycles_voted(), 20U);
  assert_int_equal(r.plc->engine(plc::ChannelId::kB).cycles_voted(), 20U);
}

void a_producer_starting_with_any_counter_is_taken_up_at_once(void** /*state*/) {
  // The watchdog has counted on its own for 60 ms; the producer starts at a
  // counter behind the watchdog's: the PLC follows the producer. (Just
  // behind the four verdicts the link holds: a verdict for one of those
  // counters again would be a repetition on the link, a trip of its own.)
  Rig r;
  r.plc->run_until(r.t + 60000U);
  r.t += 60000U;
  const std::uint8_t watchdog = r.plc->engine(plc::ChannelId::kA).last_cycle().counter;
  testrig::Producer behind{kT, static_cast<std::uint8_t>(watchdog - 6U)};
  for (int i = 0; i < 4; ++i) {
    behind.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);
    r.t += kT;
    r.plc->run_until(r.t);
  }
  behind.cycle(*r.plc, r.t, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  r.t += kT;
  r.plc->run_until(r.t);
  assert_int_equal(r.plc->drive().state, kRun);
  assert_int_equal(r.plc->drive().counter, behind.last_counter());
}

/// Each vote's counter is the one before it + 1: none twice, none skipped.
void expect_contiguous_counters(const std::vector<plc::CycleRecord>& votes, const char* channel) {
  for (std::size_t i = 1U; i < votes.size(); ++i) {
    if (votes[i].counter != static_cast<std::uint8_t>(votes[i - 1U].counter + 1U)) {
      print_error("channel %s: vote %zu has counter %u after %u\n", channel, i, votes[i].counter,
                  votes[i - 1U].counter);
      fail();
    }
  }
}

/// The longest time between two votes of @p votes.
std::uint64_t longest_gap_us(const std::vector<plc::CycleRecord>& votes) {
  std::uint64_t longest = 0U;
  for (std::size_t i = 1U; i < votes.size(); ++i) {
    longest = std::max(longest, votes[i].time_us - votes[i - 1U].time_us);
  }
  return longest;
}

void while_the_inputs_stay_lost_an_sto_half_leaves_every_1_5_t_with_the_next_counter(
    void** /*state*/) {
  Rig r;
  r.start_running();
  Votes votes;
  r.plc->engine(plc::ChannelId::kA).set_listener(&votes);
  r.plc->engine(plc::ChannelId::kB).set_listener(&votes);
  r.plc->run_until(r.t + 10U * kT);  // the next cycle's frames never come
  assert_true(votes.a.size() >= 6U);
  assert_true(longest_gap_us(votes.a) <= kT + kT / 2U);
  expect_contiguous_counters(votes.a, "A");
  expect_contiguous_counters(votes.b, "B");
  assert_int_equal(r.plc->drive().counter, votes.a.back().counter);  // the drive took each pair
  assert_false(r.plc->drive().torque_permitted);
}

/// From the next cycle on, @p cycles cycles whose frames each come @p late_us
/// after the cycle's time: the votes of channel A meanwhile.
std::vector<plc::CycleRecord> run_late(Rig& r, int cycles, std::uint64_t late_us) {
  Votes votes;
  r.plc->engine(plc::ChannelId::kA).set_listener(&votes);
  r.plc->engine(plc::ChannelId::kB).set_listener(&votes);
  for (int i = 0; i < cycles; ++i) {
    r.producer.cycle(*r.plc, r.t + late_us, Handle{}, kSafe_rad_s);
    r.t += kT;
    r.plc->run_until(r.t + late_us);
  }
  expect_contiguous_counters(votes.a, "A");
  expect_contiguous_counters(votes.b, "B");
  r.plc->engine(plc::ChannelId::kA).set_listener(nullptr);
  r.plc->engine(plc::ChannelId::kB).set_listener(nullptr);
  return votes.a;
}

void producers_whose_frames_straddle_the_watchdog_are_taken_up_again(void** /*state*/) {
  // From one cycle on every frame comes 2.05 ms late: the watchdog falls
  // inside a cycle's frames (1.5 T after the last decision) and decides that
  // counter; the samples after it never complete it again, and the next
  // cycle is decided from data (1.5 T later, the watchdog is behind them).
  Rig r;
  r.start_running();
  const std::vector<plc::CycleRecord> votes = run_late(r, 20, 2050U);
  assert_true(longest_gap_us(votes) <= kT + kT / 2U);
  assert_true((votes.back().own_bits & canp::kVerdictInputs) != 0U);
  assert_int_equal(votes.back().counter, r.producer.last_counter());
}

/// Time from a cycle's first frame to its last as the producer sends them
/// (the handle, then six pairs 20 us apart).
constexpr std::uint64_t kCycleFrames_us = 6U * 20U + 10U;

/// Running at rest; the next cycle's last frame comes @p last_after_us
/// after the watchdog of the last decision (negative: before it), while
/// channel B is held up from before that watchdog until @p b_wakes_after_us
/// after it. @p votes: every vote of both channels from there on.
void late_cycle_with_b_held_up(Rig& r, std::int64_t last_after_us, std::uint64_t b_wakes_after_us,
                               Votes& votes) {
  start_running_at_rest(r);
  plc::CycleEngine& a = r.plc->engine(plc::ChannelId::kA);
  assert_false(a.vote_pending());
  const std::uint64_t watchdog_us = a.next_deadline_us();
  a.set_listener(&votes);
  r.plc->engine(plc::ChannelId::kB).set_listener(&votes);
  r.plc->hold(plc::ChannelId::kB, watchdog_us + b_wakes_after_us);
  const std::uint64_t last_us =
      static_cast<std::uint64_t>(static_cast<std::int64_t>(watchdog_us) + last_after_us);
  r.producer.cycle(*r.plc, last_us - kCycleFrames_us, Handle{}, 0.0);
  r.plc->run_until(watchdog_us + 3U * kT);
  a.set_listener(nullptr);
  r.plc->engine(plc::ChannelId::kB).set_listener(nullptr);
}

/// The first vote for @p counter in @p votes; fails the test when there is none.
const plc::CycleRecord& first_vote(const std::vector<plc::CycleRecord>& votes, std::uint8_t counter,
                                   const char* channel) {
  for (const plc::CycleRecord& v : votes) {
    if (v.counter == counter) {
      return v;
    }
  }
  print_error("channel %s: no vote for counter %u\n", channel, counter);
  fail();
  return votes.front();
}

void a_channel_held_up_past_the_watchdog_decides_the_late_cycle_as_the_awake_channel_does(
    void** /*state*/) {
  // The cycle's frames come from 0.37 ms after the watchdog on; B takes
  // them only after A's peer deadline. Both must decide the cycle as
  // incomplete, as the frames' receive times say, whenever each got to run.
  Rig r;
  Votes votes;
  late_cycle_with_b_held_up(r, 500, kT, votes);
  const std::uint8_t k = r.producer.last_counter();
  const plc::CycleRecord& a = first_vote(votes.a, k, "A");
  const plc::CycleRecord& b = first_vote(votes.b, k, "B");
  assert_int_equal(a.own_bits & canp::kVerdictInputs, 0U);
  assert_int_equal(b.own_bits, a.own_bits);
  assert_int_equal(a.command, canp::kSafeTorqueOff);
  assert_int_equal(b.command,
                   a.command);  // a valid pair at the drive, not two halves that disagree
}

void a_held_up_channel_takes_a_frame_that_came_at_the_watchdog_itself_before_it(void** /*state*/) {
  // A frame received at the deadline counts (the replay delivers it first):
  // the last frame of the cycle comes exactly at the watchdog. B wakes
  // before A's peer deadline, so that the cycle is voted with both verdicts.
  Rig r;
  Votes votes;
  late_cycle_with_b_held_up(r, 0, kT / 2U, votes);
  const std::uint8_t k = r.producer.last_counter();
  for (const plc::CycleRecord* v : {&first_vote(votes.a, k, "A"), &first_vote(votes.b, k, "B")}) {
    assert_true((v->own_bits & canp::kVerdictInputs) != 0U);
    assert_int_equal(v->command, canp::kTorquePermitted);
  }
  assert_int_equal(r.plc->drive().rejections, 0U);
}

void a_long_hold_up_is_caught_up_four_deadlines_deep_then_at_the_frames_time(void** /*state*/) {
  // Channel A silent (no verdict ever comes, so each poll either decides or
  // votes), every producer silent and B held up for 10 T; the producer's
  // frames come back just before B wakes. B polls at four deadlines (the
  // watchdog for k, k's peer deadline, the same for k + 1), then once at
  // the frame's time, where it decides k + 2: no burst of ten cycles'
  // stale verdicts and halves.
  Rig r;
  start_running_at_rest(r);
  r.plc->silence(plc::ChannelId::kA);
  Votes votes;
  r.plc->engine(plc::ChannelId::kB).set_listener(&votes);
  const std::uint8_t k = static_cast<std::uint8_t>(r.producer.last_counter() + 1U);
  const std::uint64_t back_us = r.t + 10U * kT;
  r.plc->hold(plc::ChannelId::kB, back_us + 1000U);
  r.producer.cycle(*r.plc, back_us, Handle{}, 0.0);
  r.plc->run_until(back_us + kT);
  r.plc->engine(plc::ChannelId::kB).set_listener(nullptr);
  std::vector<std::uint8_t> before_frame;
  const plc::CycleRecord* next = nullptr;
  for (const plc::CycleRecord& v : votes.b) {
    if (v.time_us < back_us) {
      before_frame.push_back(v.counter);
    } else if (next == nullptr) {
      next = &v;
    }
  }
  assert_int_equal(before_frame.size(), 2U);
  assert_int_equal(before_frame[0], k);
  assert_int_equal(before_frame[1], static_cast<std::uint8_t>(k + 1U));
  assert_non_null(next);
  assert_int_equal(next->counter, static_cast<std::uint8_t>(k + 2U));
  assert_int_equal(next->time_us, back_us + plc::PeerLink::wait_us(kT));  // decided at the frame
}

/// Running; then every producer silent for 4 T (past SCT: the receivers are
/// reset and take any counter) and restarting on @p behind counters before
/// the last cycle decided from data: channel A's votes from the restart on,
/// within 1 ms of it.
std::vector<plc::CycleRecord> restart_behind(Rig& r, std::uint8_t behind) {
  r.start_running();
  const std::uint8_t last_data = r.producer.last_counter();
  r.plc->run_until(r.t + 4U * kT);
  r.t += 4U * kT;
  Votes votes;
  r.plc->engine(plc::ChannelId::kA).set_listener(&votes);
  testrig::Producer again{kT, static_cast<std::uint8_t>(last_data - behind)};
  again.cycle(*r.plc, r.t, Handle{}, kSafe_rad_s);
  r.plc->run_until(r.t + 1000U);
  r.plc->engine(plc::ChannelId::kA).set_listener(nullptr);
  return votes.a;
}

void data_of_a_cycle_decided_from_data_again_after_a_restart_is_late_and_dropped(void** /*state*/) {
  Rig r;
  assert_int_equal(restart_behind(r, 3U).size(), 0U);
}

void a_producer_restarting_more_than_8_counters_behind_is_followed_at_once(void** /*state*/) {
  Rig r;
  const std::vector<plc::CycleRecord> votes = restart_behind(r, 20U);
  assert_int_equal(votes.size(), 1U);
  assert_int_equal(votes[0].counter, static_cast<std::uint8_t>(r.producer.last_counter() - 20U));
}

void with_no_inputs_at_all_the_watchdog_still_sends_sto(void** /*state*/) {
  Rig r;
  r.plc->run_until(r.t + 60000U);
  assert_true(r.plc->engine(plc::ChannelId::kA).cycles_voted() >= 9U);
  assert_false(r.plc->drive().torque_permitted);
}

// ---- any doubt about a frame means safe torque off (docs/SAFETY.md) ----

void a_repeated_encoder_pair_trips_though_the_genuine_pair_arrived(void** /*state*/) {
  Rig r;
  r.start_running();
  // Axis 2's pair of the next cycle arrives twice (axis 2 stands at 0, so the
  // copy is exact): the genuine copy completes the cycle, the repetition is
  // rejected and must still trip.
  canp::FramePair copy;
  (void)canp::encode_encoder(
      2U, canp::EncoderSample{0, 0, static_cast<std::uint8_t>(r.producer.last_counter() + 1U)},
      copy);
  assert_true(r.plc->inject(copy.normal, r.t + 2000U));
  assert_true(r.plc->inject(copy.inverted, r.t + 2010U));
  (void)r.run(1, Handle{}, kSafe_rad_s);
  const plc::DriveView d = r.run(1, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_int_equal(d.state, kTripped);
  assert_true(r.ev_a.has("doubt:counter_repeated"));
  assert_true(r.ev_b.has("doubt:counter_repeated"));
}

void a_forged_pair_with_a_valid_crc_and_a_stale_counter_trips(void** /*state*/) {
  Rig r;
  r.start_running();
  canp::FramePair forged;
  (void)canp::encode_encoder(
      3U, canp::EncoderSample{0, 0, static_cast<std::uint8_t>(r.producer.last_counter() - 3U)},
      forged);
  assert_true(r.plc->inject(forged.normal, r.t + 2000U));
  assert_true(r.plc->inject(forged.inverted, r.t + 2010U));
  (void)r.run(1, Handle{}, kSafe_rad_s);
  const plc::DriveView d = r.run(1, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_int_equal(d.state, kTripped);
  assert_true(r.ev_a.has("doubt:counter_skipped"));
}

void a_lone_inserted_half_that_expires_trips(void** /*state*/) {
  Rig r;
  r.start_running();
  // A normal frame on axis 1's COB-ID whose partner never comes: the
  // receiver drops it SRVT later by itself; that is a doubt too.
  hal::CanFrame lone;
  lone.id = 0x103U;
  lone.len = 8U;
  assert_true(r.plc->inject(lone, r.t + 1500U));
  (void)r.run(1, Handle{}, kSafe_rad_s);
  const plc::DriveView d = r.run(1, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_true(r.ev_a.has("doubt:srvt_timeout"));
  assert_true(r.ev_b.has("doubt:srvt_timeout"));
}

void a_lone_half_revealed_by_the_next_frame_of_its_object_is_a_doubt_at_that_frame(
    void** /*state*/) {
  Rig r;
  r.start_running();
  // Two lone normal halves on axis 1's COB-ID, the second exactly 1 us past
  // the first one's SRVT: taking the second frame expires the first (no poll
  // has had reason to), and the doubt is noted there and then.
  const std::uint64_t srvt_us = testcells::shipped().cycle.srvt_us;
  hal::CanFrame lone;
  lone.id = 0x103U;
  lone.len = 8U;
  const std::uint64_t first_us = r.t + 1500U;
  const std::uint64_t second_us = first_us + srvt_us + 1U;
  assert_true(r.plc->inject(lone, first_us));
  assert_true(r.plc->inject(lone, second_us));
  (void)r.run(1, Handle{}, kSafe_rad_s);
  const plc::DriveView d = r.run(1, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  // The rejection is logged when it is noted; the trip names it at the next decision.
  assert_int_equal(r.ev_a.first_time_us("rejected:srvt_timeout"), second_us);
  assert_int_equal(r.ev_b.first_time_us("rejected:srvt_timeout"), second_us);
  assert_true(r.ev_a.has("doubt:srvt_timeout"));
}

void an_error_frame_on_the_field_bus_trips(void** /*state*/) {
  Rig r;
  r.start_running();
  hal::CanFrame err;
  err.id = 0x008U;  // protocol violation (CAN_ERR_PROT), as SocketCAN reports it
  err.flags = hal::kFlagError;
  err.len = 8U;
  assert_true(r.plc->inject(err, r.t + 1000U));
  (void)r.run(1, Handle{}, kSafe_rad_s);
  const plc::DriveView d = r.run(1, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_true(r.ev_a.has("bus:error_frame"));
  assert_true(r.ev_b.has("doubt:error_frame"));
}

void a_bus_off_report_takes_torque_off_at_the_drive_within_sct(void** /*state*/) {
  Rig r;
  r.start_running();
  hal::CanFrame err;
  err.id = 0x040U;  // bus-off (CAN_ERR_BUSOFF): the node cannot send any more
  err.flags = hal::kFlagError;
  err.len = 8U;
  assert_true(r.plc->inject(err, r.t + 1000U));
  const plc::DriveView d = r.run(4, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_true(r.ev_a.has("doubt:error_frame"));
}

void a_repeated_link_verdict_trips_as_a_missing_peer(void** /*state*/) {
  Rig r;
  r.start_running();
  assert_true(
      r.plc->link_bus().add_fault(hal::FaultRule{0x182U, hal::FaultKind::kDuplicate, 50U, 0U, 1U}));
  (void)r.run(1, Handle{}, kSafe_rad_s);
  const plc::DriveView d = r.run(1, Handle{}, kSafe_rad_s);
  // Channel A's half says 0x00, channel B's still 0xA5: no valid pair.
  assert_false(d.torque_permitted);
  assert_true(r.ev_a.has("doubt:link_counter_repeated"));
  assert_true(r.ev_a.has("trip:peer_missing"));
}

void a_peer_verdict_held_from_an_earlier_round_of_the_counter_never_counts(void** /*state*/) {
  Rig r;
  r.start_running();
  const std::uint8_t last_ok = r.producer.last_counter();
  // Channel B's verdicts stop reaching channel A (a one-way link fault), while
  // B goes on sending its STO halves: A trips on the missing peer.
  assert_true(
      r.plc->link_bus().add_fault(hal::FaultRule{0x182U, hal::FaultKind::kDrop, 0U, 0U, 0U}));
  (void)r.run(3, Handle{}, kSafe_rad_s);
  assert_false(r.plc->drive().torque_permitted);
  assert_true(r.ev_a.has("trip:peer_missing"));
  // Round the counter until the next cycle has the counter of one of B's
  // last verdicts that reached A, 256 cycles ago, and press reset there.
  const auto first = static_cast<std::uint8_t>(last_ok - 2U);
  for (int i = 0; i < 300 && static_cast<std::uint8_t>(r.producer.last_counter() + 1U) != first;
       ++i) {
    (void)r.run(1, Handle{}, kSafe_rad_s);
  }
  assert_int_equal(static_cast<std::uint8_t>(r.producer.last_counter() + 1U), first);
  (void)r.run(1, Handle{canp::Enabling::kEnabled, true, true}, kSafe_rad_s);
  for (int i = 0; i < 4; ++i) {
    const plc::CycleRecord& a = r.plc->engine(plc::ChannelId::kA).last_cycle();
    assert_false(a.peer_present);
    assert_int_equal(a.command, canp::kSafeTorqueOff);
    assert_false(r.plc->drive().torque_permitted);
    (void)r.run(1, Handle{}, kSafe_rad_s);
  }
}

/// A frame on channel B's verdict COB-ID for the next cycle with a wrong CRC,
/// put on the link now (ahead of the cycle's genuine verdict).
void inject_verdict_with_a_wrong_crc(Rig& r) {
  canp::LinkVerdict v;
  v.counter = static_cast<std::uint8_t>(r.producer.last_counter() + 1U);
  v.bits = canp::kVerdictAllSafe;
  hal::CanFrame bad = canp::encode_link_verdict(false, v);
  bad.data[7] = static_cast<std::uint8_t>(~bad.data[7]);
  assert_true(r.plc->link_bus().inject(bad, r.t));
}

void a_refused_link_frame_beside_the_genuine_verdicts_trips_as_a_missing_peer(void** /*state*/) {
  Rig r;
  r.start_running();
  // A faulty or hostile node on the link: the vote of that cycle counts the
  // peer as missing.
  inject_verdict_with_a_wrong_crc(r);
  const plc::DriveView d = r.run(1, Handle{}, kSafe_rad_s);
  assert_false(d.torque_permitted);
  assert_true(r.ev_a.has("doubt:link_frame"));
  assert_true(r.ev_a.has("trip:peer_missing"));
}

void a_refused_link_frame_is_logged_with_the_rule_it_broke(void** /*state*/) {
  Rig r;
  r.start_running();
  inject_verdict_with_a_wrong_crc(r);
  (void)r.run(1, Handle{}, kSafe_rad_s);
  assert_string_equal(r.ev_a.first_detail("rejected:link_frame").c_str(), "crc");
}

/// One cycle's frames from @p t_us with every joint at rest at 0 rad and
/// joint 1's drive reporting @p v1_mrad_s; the handle enabled, its pair first
/// (unless @p with_handle is false); 10 us apart, or all at t_us (@p burst:
/// as one batched receive hands them over).
void still_cycle(plc::VirtualPlc& p, std::uint64_t t_us, std::uint8_t counter,
                 std::int16_t v1_mrad_s, bool with_handle = true, bool burst = false) {
  const std::uint64_t gap_us = burst ? 0U : 10U;
  canp::FramePair pair;
  if (with_handle) {
    canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, false, counter}, pair);
    assert_true(p.inject(pair.normal, t_us));
    assert_true(p.inject(pair.inverted, t_us + gap_us));
  }
  for (std::size_t axis = 1U; axis <= 6U; ++axis) {
    const std::uint64_t at = t_us + 2U * gap_us * axis;
    assert_true(canp::encode_encoder(
        axis, canp::EncoderSample{0, axis == 1U ? v1_mrad_s : std::int16_t{0}, counter}, pair));
    assert_true(p.inject(pair.normal, at));
    assert_true(p.inject(pair.inverted, at + gap_us));
  }
}

void a_handle_silent_past_sct_is_missing_in_a_cycle_decided_before_any_poll(void** /*state*/) {
  Rig r;
  start_running_at_rest(r);
  // Each cycle's frames in one burst, and the engines left alone from 1 ms
  // after it to the next: the handle's last pair comes with the first burst,
  // so at the fourth it is 12 ms old, past SCT (10 ms), though no poll has
  // run since it expired (the last, 9 ms after it). The decision itself must
  // see that.
  auto counter = static_cast<std::uint8_t>(r.producer.last_counter() + 1U);
  for (int i = 0; i < 4; ++i) {
    still_cycle(*r.plc, r.t, counter, 0, i == 0, true);
    counter = static_cast<std::uint8_t>(counter + 1U);
    r.plc->run_until(r.t + 1000U);
    r.t += kT;
    if (i < 3) {
      assert_true(r.plc->drive().torque_permitted);
    }
  }
  assert_false(r.plc->drive().torque_permitted);
  assert_true(r.ev_a.has("trip:handle_missing"));
}

/// The pair of @p axis (1..6) for @p counter, the arm at rest at 0 rad.
void rest_pair(plc::VirtualPlc& p, std::size_t axis, std::uint8_t counter, std::uint64_t at_us) {
  canp::FramePair pair;
  assert_true(canp::encode_encoder(axis, canp::EncoderSample{0, 0, counter}, pair));
  assert_true(p.inject(pair.normal, at_us));
  assert_true(p.inject(pair.inverted, at_us));
}

/// The handle's pair, enabled, for @p counter.
void enabled_handle(plc::VirtualPlc& p, std::uint8_t counter, std::uint64_t at_us) {
  canp::FramePair pair;
  canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, false, counter}, pair);
  assert_true(p.inject(pair.normal, at_us));
  assert_true(p.inject(pair.inverted, at_us));
}

void a_cycle_completed_with_an_axis_pair_older_than_sct_is_untrusted(void** /*state*/) {
  // A cell whose SCT (5 ms) is shorter than the watchdog's 1.5 T (6 ms): a
  // cycle can complete from data with one axis's pair already past SCT.
  plc::CellConfig cell = testcells::shipped();
  cell.cycle.sct_us = 5000U;
  auto p = std::make_unique<plc::VirtualPlc>();
  Events ev_a;
  Events ev_b;
  std::uint64_t t = 1000000U;
  assert_true(p->init(cell, &ev_a, &ev_b, 100U, t).has_value());
  testrig::Producer producer{kT};
  const auto run = [&](int n, const Handle& h) {
    for (int i = 0; i < n; ++i) {
      producer.cycle(*p, t, h, 0.0);
      t += kT;
      p->run_until(t);
    }
  };
  run(4, Handle{});
  run(1, Handle{canp::Enabling::kEnabled, true, true});
  run(2, Handle{});
  assert_true(p->drive().torque_permitted);
  // Cycle k as usual, but axis 1 sends its pair of k + 1 right after its pair
  // of k (a head start) and then falls silent.
  const auto k = static_cast<std::uint8_t>(producer.last_counter() + 1U);
  const auto next = static_cast<std::uint8_t>(k + 1U);
  enabled_handle(*p, k, t);
  rest_pair(*p, 1U, k, t + 20U);
  rest_pair(*p, 1U, next, t + 40U);
  for (std::size_t axis = 2U; axis <= 6U; ++axis) {
    rest_pair(*p, axis, k, t + 40U + 20U * axis);
  }
  p->run_until(t + 1000U);
  assert_true(p->drive().torque_permitted);
  enabled_handle(*p, next, t + 2000U);  // the handle in time (its ID goes last in a burst)
  p->run_until(t + 2100U);
  // The rest of cycle k + 1 in one burst 5.5 ms after axis 1's pair, before
  // the watchdog and with no poll since that pair passed SCT.
  const std::uint64_t burst = t + 40U + 5500U;
  for (std::size_t axis = 2U; axis <= 6U; ++axis) {
    rest_pair(*p, axis, next, burst);
  }
  p->run_until(burst + 1000U);
  assert_int_equal(p->engine(plc::ChannelId::kA).last_cycle().counter, next);
  assert_false(p->drive().torque_permitted);
  assert_true(ev_a.has("trip:inputs"));
}

void a_disagreement_longer_than_the_cells_discrepancy_time_latches_a_fault(void** /*state*/) {
  Rig r;
  start_running_at_rest(r);
  // Joint 1 stands still while its drive reports +8 and -8 mrad/s on
  // alternate cycles: inside the plausibility tolerance (32.9 mrad/s), so
  // both input stages pass; channel B's acceleration, from the drive's
  // velocities (4 rad/s^2), exceeds joint 1's bound of 2.70 rad/s^2, channel
  // A's, from the positions (0), does not: the channels disagree every cycle.
  auto counter = static_cast<std::uint8_t>(r.producer.last_counter() + 1U);
  for (int i = 0; i < 12; ++i) {
    still_cycle(*r.plc, r.t, counter, i % 2 == 0 ? std::int16_t{8} : std::int16_t{-8});
    counter = static_cast<std::uint8_t>(counter + 1U);
    r.t += kT;
    r.plc->run_until(r.t);
  }
  const std::uint64_t split_us = r.ev_a.first_time_us("trip:joint_acceleration");
  const std::uint64_t fault_us = r.ev_a.first_time_us("fault:discrepancy");
  assert_true(split_us != UINT64_MAX);
  assert_true(fault_us != UINT64_MAX);
  // On the first vote more than discrepancy_ms (20 ms) after the split.
  assert_true(fault_us - split_us > 20000U);
  assert_true(fault_us - split_us <= 20000U + kT);
  assert_int_equal(r.plc->drive().state, kFault);
}

void without_any_rejection_a_long_run_keeps_torque(void** /*state*/) {
  Rig r;
  r.start_running();
  const plc::DriveView d = r.run(500, Handle{}, kSafe_rad_s);
  assert_true(d.torque_permitted);
  assert_false(r.ev_a.has("doubt:counter_repeated"));
}

void a_channel_core_refusing_a_cell_names_what_it_refused(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.robot.qddot_max_rad_s2[1] = -1.0;
  plc::CoreA a;
  plc::CoreB b;
  const hal::Expected<void, plc::ChannelRefusal> ra = a.init(cell);
  const hal::Expected<void, plc::ChannelRefusal> rb = b.init(cell);
  assert_false(ra.has_value());
  assert_false(rb.has_value());
  assert_int_equal(ra.error().channel, 'A');
  assert_int_equal(rb.error().channel, 'B');
  for (const plc::ChannelRefusal& e : {ra.error(), rb.error()}) {
    assert_int_equal(static_cast<int>(e.what),
                     static_cast<int>(plc::Refused::kJointAccelerationBound));
    assert_int_equal(e.joint, 2U);
    assert_near(e.value, -1.0, 0.0);
  }
  assert_true(a.init(testcells::shipped()).has_value());
}

void the_virtual_plc_refusing_a_cell_says_which_channel_and_why(void** /*state*/) {
  plc::CellConfig cell_b = testcells::shipped();
  cell_b.limits.tcp_speed_max_m_s = 0.0;
  auto plc = std::make_unique<plc::VirtualPlc>();
  const hal::Expected<void, plc::StartRefusal> up =
      plc->init(testcells::shipped(), cell_b, nullptr, nullptr, 100U, 1000000U);
  assert_false(up.has_value());
  assert_true(up.error().by_channel);
  std::array<char, plc::kRefusalTextCapacity> text{};
  plc::describe(up.error(), text);
  assert_string_equal(text.data(),
                      "channel B refuses limits.tcp_speed_max_m_s = 0: it must be positive and "
                      "finite");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_plc_starts_in_start_up_with_torque_off),
      cmocka_unit_test(a_reset_with_every_check_passing_permits_torque),
      cmocka_unit_test(a_reset_held_from_power_up_is_no_rising_edge),
      cmocka_unit_test(a_reset_during_warm_up_is_refused),
      cmocka_unit_test(over_speed_trips_on_the_cycle_of_the_first_violating_frames),
      cmocka_unit_test(a_trip_is_latched_until_the_next_reset),
      cmocka_unit_test(releasing_the_enabling_device_withholds_torque_without_latching),
      cmocka_unit_test(after_a_panic_torque_needs_the_device_to_pass_through_released),
      cmocka_unit_test(an_emergency_stop_latches_like_a_trip),
      cmocka_unit_test(a_silenced_channel_takes_torque_off_at_the_drive_within_sct),
      cmocka_unit_test(a_lone_sto_half_takes_torque_off_at_the_drive_when_srvt_passes),
      cmocka_unit_test(
          a_drive_never_takes_a_repeated_last_pair_after_its_resynchronisation_for_fresh),
      cmocka_unit_test(a_peer_verdict_exactly_at_the_deadline_counts),
      cmocka_unit_test(a_peer_verdict_1_us_after_the_deadline_is_missing),
      cmocka_unit_test(a_channels_vote_is_pending_from_its_verdict_until_the_peers_verdict_arrives),
      cmocka_unit_test(a_vote_pending_for_a_silent_peer_ends_at_the_peer_deadline),
      cmocka_unit_test(nothing_is_due_at_the_clock_read_after_a_voted_cycle),
      cmocka_unit_test(a_vote_waiting_for_the_peer_is_due_from_its_deadline_on),
      cmocka_unit_test(
          a_silent_producer_is_due_sct_after_its_last_pair_until_its_receiver_is_reset),
      cmocka_unit_test(
          a_producer_whose_late_half_counted_its_outage_is_due_until_its_receiver_is_reset),
      cmocka_unit_test(a_cycle_complete_before_the_peers_verdict_for_the_last_waits_its_turn),
      cmocka_unit_test(two_votes_waiting_for_a_silent_peer_end_each_at_its_own_deadline),
      cmocka_unit_test(
          a_third_cycle_complete_while_two_votes_wait_votes_the_oldest_without_its_peer),
      cmocka_unit_test(
          a_handle_sample_after_the_cycles_data_counts_in_the_next_cycle_at_any_link_latency),
      cmocka_unit_test(channels_on_different_configurations_latch_a_fault),
      cmocka_unit_test(a_missing_axis_trips_on_inputs_and_the_sto_keeps_flowing),
      cmocka_unit_test(an_axis_missing_for_one_cycle_at_rest_takes_torque_off_on_that_cycle),
      cmocka_unit_test(
          whichever_axis_is_missing_for_one_cycle_at_rest_torque_goes_off_on_that_cycle),
      cmocka_unit_test(an_sto_half_leaves_every_cycle_while_torque_is_off),
      cmocka_unit_test(a_producer_starting_with_any_counter_is_taken_up_at_once),
      cmocka_unit_test(with_no_inputs_at_all_the_watchdog_still_sends_sto),
      cmocka_unit_test(data_of_a_cycle_decided_from_data_again_after_a_restart_is_late_and_dropped),
      cmocka_unit_test(a_producer_restarting_more_than_8_counters_behind_is_followed_at_once),
      cmocka_unit_test(
          while_the_inputs_stay_lost_an_sto_half_leaves_every_1_5_t_with_the_next_counter),
      cmocka_unit_test(producers_whose_frames_straddle_the_watchdog_are_taken_up_again),
      cmocka_unit_test(
          a_channel_held_up_past_the_watchdog_decides_the_late_cycle_as_the_awake_channel_does),
      cmocka_unit_test(a_held_up_channel_takes_a_frame_that_came_at_the_watchdog_itself_before_it),
      cmocka_unit_test(a_long_hold_up_is_caught_up_four_deadlines_deep_then_at_the_frames_time),
      cmocka_unit_test(a_repeated_encoder_pair_trips_though_the_genuine_pair_arrived),
      cmocka_unit_test(a_forged_pair_with_a_valid_crc_and_a_stale_counter_trips),
      cmocka_unit_test(a_lone_inserted_half_that_expires_trips),
      cmocka_unit_test(
          a_lone_half_revealed_by_the_next_frame_of_its_object_is_a_doubt_at_that_frame),
      cmocka_unit_test(an_error_frame_on_the_field_bus_trips),
      cmocka_unit_test(a_bus_off_report_takes_torque_off_at_the_drive_within_sct),
      cmocka_unit_test(a_repeated_link_verdict_trips_as_a_missing_peer),
      cmocka_unit_test(a_peer_verdict_held_from_an_earlier_round_of_the_counter_never_counts),
      cmocka_unit_test(a_refused_link_frame_beside_the_genuine_verdicts_trips_as_a_missing_peer),
      cmocka_unit_test(a_refused_link_frame_is_logged_with_the_rule_it_broke),
      cmocka_unit_test(a_cycle_completed_with_an_axis_pair_older_than_sct_is_untrusted),
      cmocka_unit_test(a_disagreement_longer_than_the_cells_discrepancy_time_latches_a_fault),
      cmocka_unit_test(a_handle_silent_past_sct_is_missing_in_a_cycle_decided_before_any_poll),
      cmocka_unit_test(without_any_rejection_a_long_run_keeps_torque),
      cmocka_unit_test(a_channel_core_refusing_a_cell_names_what_it_refused),
      cmocka_unit_test(the_virtual_plc_refusing_a_cell_says_which_channel_and_why),
  };
  return cmocka_run_group_tests_name("cycle engines and voter in virtual time", tests, nullptr,
                                     nullptr);
}

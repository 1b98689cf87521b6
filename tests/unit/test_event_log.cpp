/**
 * @file test_event_log.cpp
 * @brief The safety output never waits for the log: the engine records its
 * events in a fixed ring after its sends, the front end drains the ring into
 * a sink that refuses rather than waits, a full ring drops its oldest and
 * says how many; the JSON-lines writer refuses on a full pipe.
 */
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"
#include "firmware/adapt/channel_cores.hpp"
#include "firmware/engine/cycle_engine.hpp"
#include "firmware/linux/json_events.hpp"
#include "firmware/tools/virtual_plc.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/events.hpp"
#include "tests/support/producer.hpp"

namespace {

constexpr std::uint32_t kT = 4000U;

using testsupport::numbered;

/// A sink that takes events while open and refuses them while closed.
struct Gate final : plc::EventSink {
  bool open{true};
  std::vector<plc::EngineEvent> taken;
  bool emit(const plc::EngineEvent& e) override {
    if (open) {
      taken.push_back(e);
    }
    return open;
  }
};

void the_ring_hands_out_its_events_oldest_first(void** /*state*/) {
  plc::EventRing<4> ring;
  ring.push(numbered(1U));
  ring.push(numbered(2U));
  ring.push(numbered(3U));
  Gate sink;
  assert_int_equal(ring.drain_to(sink), 3U);
  assert_int_equal(sink.taken.size(), 3U);
  assert_int_equal(sink.taken[0].number, 1U);
  assert_int_equal(sink.taken[2].number, 3U);
  assert_int_equal(ring.size(), 0U);
}

void a_refused_event_stays_in_the_ring_for_the_next_drain(void** /*state*/) {
  plc::EventRing<4> ring;
  ring.push(numbered(7U));
  Gate sink;
  sink.open = false;
  assert_int_equal(ring.drain_to(sink), 0U);
  assert_int_equal(ring.size(), 1U);
  sink.open = true;
  assert_int_equal(ring.drain_to(sink), 1U);
  assert_int_equal(sink.taken[0].number, 7U);
}

void a_full_ring_drops_its_oldest_and_counts_each_loss(void** /*state*/) {
  plc::EventRing<4> ring;
  for (std::uint32_t n = 1U; n <= 9U; ++n) {
    ring.push(numbered(n));
  }
  assert_int_equal(ring.size(), 4U);
  assert_int_equal(ring.dropped(), 5U);
}

void the_loss_reaches_the_sink_first_then_the_survivors(void** /*state*/) {
  plc::EventRing<4> ring;
  for (std::uint32_t n = 1U; n <= 9U; ++n) {
    ring.push(numbered(n));
  }
  Gate sink;
  assert_int_equal(ring.drain_to(sink), 5U);
  assert_int_equal(static_cast<int>(sink.taken[0].kind),
                   static_cast<int>(plc::EventKind::kEventsDropped));
  assert_int_equal(sink.taken[0].number, 5U);
  assert_int_equal(sink.taken[0].time_us, 5U);  // the newest lost: older than every survivor
  assert_true(std::isnan(sink.taken[0].value));
  assert_int_equal(sink.taken[1].number, 6U);
  assert_int_equal(sink.taken[4].number, 9U);
}

void a_loss_is_reported_once(void** /*state*/) {
  plc::EventRing<2> ring;
  for (std::uint32_t n = 1U; n <= 3U; ++n) {
    ring.push(numbered(n));
  }
  Gate sink;
  (void)ring.drain_to(sink);
  ring.push(numbered(4U));
  sink.taken.clear();
  assert_int_equal(ring.drain_to(sink), 1U);
  assert_int_equal(sink.taken[0].number, 4U);
}

// ---------------------------------------------------------------- the engine

/// Sends and events in the order they happened.
std::vector<std::string> g_journal;

/// A port that writes what is sent into the journal.
class JournalPort final : public hal::CanPort {
 public:
  hal::CanStatus send(const hal::CanFrame& frame) override {
    char text[32];
    (void)std::snprintf(text, sizeof text, "send:%03X", static_cast<unsigned>(frame.id));
    g_journal.emplace_back(text);
    if (send_status != hal::CanStatus::kOk) {
      return send_status;
    }
    last_sent = frame;
    return hal::CanStatus::kOk;
  }
  hal::CanStatus receive(hal::RxFrame& /*out*/, std::uint32_t /*timeout_us*/) override {
    return receive_status;
  }
  hal::CanStatus set_filters(const hal::CanFilter* /*filters*/, std::size_t /*count*/) override {
    return hal::CanStatus::kOk;
  }
  [[nodiscard]] hal::BusHealth health() const override { return health_now; }

  hal::CanFrame last_sent{};
  hal::BusHealth health_now{};
  hal::CanStatus receive_status{hal::CanStatus::kTimeout};  ///< what a read finds
  hal::CanStatus send_status{hal::CanStatus::kOk};          ///< what a send gives
};

/// A sink that writes what it takes into the journal.
struct JournalSink final : plc::EventSink {
  bool emit(const plc::EngineEvent& e) override {
    g_journal.push_back(std::string{"event:"} + plc::event_kind_name(e.kind) + ":" + e.check);
    return true;
  }
};

/// Channel A's engine alone, its peer played by mirroring its own verdicts,
/// driven the way the Linux front end drives it: frames, poll, then drain.
struct SoloA {
  JournalPort field;
  JournalPort link;
  JournalSink sink;
  plc::CoreA core;
  std::unique_ptr<plc::CycleEngine> engine = std::make_unique<plc::CycleEngine>();
  std::uint64_t t_us = 1000000U;
  std::uint8_t counter = 10U;
  double q1_rad = 0.0;

  SoloA() {
    g_journal.clear();
    assert_true(engine->init(testcells::shipped(), plc::ChannelId::kA, core, field, link, t_us)
                    .has_value());
  }

  void frame(const hal::CanFrame& f, std::uint64_t at_us) {
    engine->on_field_frame(hal::RxFrame{f, at_us, at_us});
  }

  /// A cycle's frames: joint 1 at @p qd1_rad_s, the handle as given (the
  /// cycle is decided, its verdict sent). @return the time after the last
  std::uint64_t frames(double qd1_rad_s, const testrig::Handle& h) {
    q1_rad += qd1_rad_s * kT * 1e-6;
    std::uint64_t at = t_us;
    for (std::size_t axis = 1U; axis <= 6U; ++axis) {
      canp::FramePair pair;
      const bool one = axis == 1U;
      assert_true(canp::encode_encoder(
          axis,
          canp::EncoderSample{
              one ? static_cast<std::int32_t>(std::lround(q1_rad * 1e6)) : 0,
              one ? static_cast<std::int16_t>(std::lround(qd1_rad_s * 1e3)) : std::int16_t{0},
              counter},
          pair));
      frame(pair.normal, at);
      frame(pair.inverted, at + 10U);
      at += 20U;
    }
    canp::FramePair hp;
    canp::encode_handle(canp::HandleSample{h.enabling, h.estop_healthy, h.reset_pressed, counter},
                        hp);
    frame(hp.normal, at);
    frame(hp.inverted, at + 10U);
    return at + 10U;
  }
  /// The peer agrees at @p at_us: channel A's own verdict, sent back as B's.
  void peer_agrees(std::uint64_t at_us) {
    const auto own = canp::decode_link_verdict(true, link.last_sent);
    assert_true(own.has_value());
    engine->on_link_frame(
        hal::RxFrame{canp::encode_link_verdict(false, own.value()), at_us, at_us});
  }
  /// One cycle: joint 1 at @p qd1_rad_s, the handle as given; the peer agrees.
  void cycle(double qd1_rad_s, const testrig::Handle& h) {
    const std::uint64_t at = frames(qd1_rad_s, h) + 40U;
    peer_agrees(at);
    engine->poll(at + 10U);
    (void)engine->drain_events(sink);
    t_us += kT;
    ++counter;
  }
  void start_running() {
    for (int i = 0; i < 4; ++i) {
      cycle(0.5, testrig::Handle{});
    }
    cycle(0.5, testrig::Handle{canp::Enabling::kEnabled, true, true});
    cycle(0.5, testrig::Handle{});
    assert_int_equal(static_cast<int>(engine->state()), static_cast<int>(plc::PlcState::kRun));
  }
};

std::size_t first_index(const std::string& entry) {
  for (std::size_t i = 0U; i < g_journal.size(); ++i) {
    if (g_journal[i] == entry) {
      return i;
    }
  }
  return SIZE_MAX;
}

void on_the_trip_cycle_the_sto_half_leaves_before_any_event_reaches_the_sink(void** /*state*/) {
  SoloA a;
  a.start_running();
  g_journal.clear();
  a.cycle(1.0, testrig::Handle{});  // TCP at 1.37 m/s: over the limit
  const std::size_t sto = first_index("send:101");
  const std::size_t trip = first_index("event:trip:tcp_speed");
  assert_true(sto != SIZE_MAX);
  assert_true(trip != SIZE_MAX);
  assert_true(first_index("send:181") < sto);  // the link verdict first, then the vote
  for (std::size_t i = 0U; i < sto; ++i) {
    assert_true(g_journal[i].rfind("event:", 0U) != 0U);
  }
  assert_true(sto < trip);
}

void a_cycle_whose_vote_waits_for_the_peer_writes_no_log_line_before_its_sto_half(
    void** /*state*/) {
  int fds[2];
  assert_int_equal(::pipe(fds), 0);
  assert_int_equal(::fcntl(fds[0], F_SETFL, O_NONBLOCK), 0);
  plc::JsonEventLog log{fds[1], 'a'};
  assert_true(log.make_non_blocking());
  SoloA a;  // its ring holds the start event, not drained yet
  const std::uint64_t at = a.frames(0.5, testrig::Handle{});
  assert_true(first_index("send:181") != SIZE_MAX);
  assert_true(a.engine->vote_pending());
  // A wake before the peer's verdict: nothing is written.
  assert_false(plc::log_after_wake(*a.engine, log));
  char buf[4096];
  assert_int_equal(::read(fds[0], buf, sizeof buf), -1);
  // The peer's verdict: the STO half, then the log.
  a.peer_agrees(at + 500U);
  assert_true(first_index("send:101") != SIZE_MAX);
  assert_true(plc::log_after_wake(*a.engine, log));
  const ssize_t n = ::read(fds[0], buf, sizeof buf - 1U);
  assert_true(n > 0);
  buf[n] = '\0';
  assert_non_null(std::strstr(buf, "\"event\":\"start\""));
  (void)::close(fds[0]);
  (void)::close(fds[1]);
}

void a_frame_lost_to_a_full_receive_queue_is_a_doubt_that_trips(void** /*state*/) {
  SoloA a;
  a.start_running();
  g_journal.clear();
  a.field.health_now.rx_overflows = 1U;  // the port's queue overflowed once
  a.cycle(0.5, testrig::Handle{});
  assert_int_equal(static_cast<int>(a.engine->state()), static_cast<int>(plc::PlcState::kTripped));
  assert_true(first_index("event:bus:rx_overflow") != SIZE_MAX);
  assert_true(first_index("event:trip:inputs") != SIZE_MAX);
}

void a_link_frame_lost_to_a_full_receive_queue_counts_the_peer_as_missing(void** /*state*/) {
  SoloA a;
  a.start_running();
  g_journal.clear();
  a.link.health_now.rx_overflows = 3U;
  a.cycle(0.5, testrig::Handle{});
  assert_int_equal(static_cast<int>(a.engine->state()), static_cast<int>(plc::PlcState::kTripped));
  assert_true(first_index("event:doubt:rx_overflow") != SIZE_MAX);
  assert_true(first_index("event:trip:peer_missing") != SIZE_MAX);
}

void a_field_port_whose_read_fails_is_a_doubt_that_trips(void** /*state*/) {
  SoloA a;
  a.start_running();
  g_journal.clear();
  a.field.receive_status = hal::CanStatus::kInterfaceDown;
  a.engine->receive_queued<1U>(a.link, true, a.field, true, 16U);
  a.cycle(0.5, testrig::Handle{});
  assert_int_equal(static_cast<int>(a.engine->state()), static_cast<int>(plc::PlcState::kTripped));
  assert_true(first_index("event:bus:port_error") != SIZE_MAX);
  assert_true(first_index("event:trip:inputs") != SIZE_MAX);
}

void a_link_port_whose_read_fails_counts_the_peer_as_missing(void** /*state*/) {
  SoloA a;
  a.start_running();
  g_journal.clear();
  a.link.receive_status = hal::CanStatus::kIoError;
  a.engine->receive_queued<1U>(a.link, true, a.field, true, 16U);
  a.cycle(0.5, testrig::Handle{});
  assert_int_equal(static_cast<int>(a.engine->state()), static_cast<int>(plc::PlcState::kTripped));
  assert_true(first_index("event:bus:port_error") != SIZE_MAX);
  assert_true(first_index("event:trip:peer_missing") != SIZE_MAX);
}

void an_sto_half_that_cannot_be_sent_trips_so_that_torque_needs_a_reset(void** /*state*/) {
  // A transmit path that failed and came back must not give torque again by
  // itself: the drive took torque off, and only an operator reset releases it.
  SoloA a;
  a.start_running();
  a.field.send_status = hal::CanStatus::kTxFull;
  a.cycle(0.5, testrig::Handle{});
  a.field.send_status = hal::CanStatus::kOk;
  g_journal.clear();
  a.cycle(0.5, testrig::Handle{});
  assert_int_equal(static_cast<int>(a.engine->state()), static_cast<int>(plc::PlcState::kTripped));
  assert_true(first_index("event:trip:inputs") != SIZE_MAX);
  const canp::StoSample sto = canp::decode_sto(a.field.last_sent.data.data());
  assert_int_equal(sto.command, canp::kSafeTorqueOff);
  a.cycle(0.5, testrig::Handle{});
  assert_int_equal(static_cast<int>(a.engine->state()), static_cast<int>(plc::PlcState::kTripped));
}

void an_empty_receive_queue_is_no_doubt(void** /*state*/) {
  SoloA a;
  a.start_running();
  g_journal.clear();
  a.engine->receive_queued<1U>(a.link, true, a.field, true, 16U);
  a.cycle(0.5, testrig::Handle{});
  assert_int_equal(static_cast<int>(a.engine->state()), static_cast<int>(plc::PlcState::kRun));
  assert_true(first_index("event:bus:port_error") == SIZE_MAX);
}

// ------------------------------------------------- a sink that never takes

struct StoTrace {
  std::vector<std::uint8_t> counters;
  std::vector<std::uint64_t> times_us;
  std::vector<std::uint8_t> commands;
};

// A rejection event each cycle, rate-limited to 100 per second: 1.2 s of
// them are more than the ring holds.
constexpr int kForgedCycles = 300;
constexpr int kResetCycle = 305;
constexpr int kOverSpeedCycle = 320;

/// Forged frames, then a reset, safe motion and an over-speed trip; the
/// drive's view per cycle.
StoTrace run_with(plc::EventSink* sink_a, plc::EventSink* sink_b, plc::VirtualPlc& p) {
  StoTrace trace;
  std::uint64_t t = 1000000U;
  assert_true(p.init(testcells::shipped(), sink_a, sink_b, 100U, t).has_value());
  testrig::Producer producer{kT};
  for (int i = 0; i < kOverSpeedCycle + 10; ++i) {
    const bool reset = i == kResetCycle;
    const double speed_rad_s = i >= kOverSpeedCycle ? 1.0 : 0.5;
    producer.cycle(p, t, testrig::Handle{canp::Enabling::kEnabled, true, reset}, speed_rad_s);
    if (i < kForgedCycles) {
      hal::CanFrame forged{};
      forged.id = 0x103U;
      forged.len = 8U;
      (void)p.inject(forged, t + 500U);
    }
    t += kT;
    p.run_until(t);
    trace.counters.push_back(p.drive().counter);
    trace.times_us.push_back(p.drive().pair_time_us);
    trace.commands.push_back(p.drive().command);
  }
  return trace;
}

void a_sink_that_takes_nothing_delays_no_sto_half(void** /*state*/) {
  Gate open_a;
  Gate open_b;
  auto free_plc = std::make_unique<plc::VirtualPlc>();
  const StoTrace free_trace = run_with(&open_a, &open_b, *free_plc);
  Gate shut_a;
  Gate shut_b;
  shut_a.open = false;
  shut_b.open = false;
  auto blocked_plc = std::make_unique<plc::VirtualPlc>();
  const StoTrace blocked_trace = run_with(&shut_a, &shut_b, *blocked_plc);
  assert_true(free_trace.counters == blocked_trace.counters);
  assert_true(free_trace.times_us == blocked_trace.times_us);
  assert_true(free_trace.commands == blocked_trace.commands);
  assert_int_equal(free_trace.commands[kOverSpeedCycle - 1], canp::kTorquePermitted);
  assert_int_equal(free_trace.commands[kOverSpeedCycle], canp::kSafeTorqueOff);  // on time
  assert_true(blocked_plc->engine(plc::ChannelId::kA).events().dropped() > 0U);
  assert_true(shut_a.taken.empty());
  assert_true(!open_a.taken.empty());
}

void events_a_stalled_sink_missed_are_counted_and_reported_when_it_resumes(void** /*state*/) {
  auto p = std::make_unique<plc::VirtualPlc>();
  Gate sink_a;
  Gate sink_b;
  sink_a.open = false;
  std::uint64_t t = 1000000U;
  assert_true(p->init(testcells::shipped(), &sink_a, &sink_b, 100U, t).has_value());
  testrig::Producer producer{kT};
  // Every cycle a forged frame: a rejection event per cycle, 100 per second,
  // for 1.6 s: far more than the ring holds.
  const std::size_t cycles = 400U;
  for (std::size_t i = 0U; i < cycles; ++i) {
    producer.cycle(*p, t, testrig::Handle{}, 0.5);
    hal::CanFrame forged{};
    forged.id = 0x103U;
    forged.len = 8U;
    (void)p->inject(forged, t + 500U);
    t += kT;
    p->run_until(t);
  }
  const std::uint32_t dropped = p->engine(plc::ChannelId::kA).events().dropped();
  assert_true(dropped > 0U);
  sink_a.open = true;
  p->run_until(t + 1U);
  assert_true(!sink_a.taken.empty());
  assert_int_equal(static_cast<int>(sink_a.taken[0].kind),
                   static_cast<int>(plc::EventKind::kEventsDropped));
  assert_int_equal(sink_a.taken[0].number, dropped);
  assert_int_equal(sink_a.taken.size(), plc::kEventRingCapacity + 1U);
}

// ---------------------------------------------------------------- the JSON log

void the_json_log_writes_one_line_per_event_with_null_for_no_value(void** /*state*/) {
  int fds[2];
  assert_int_equal(::pipe(fds), 0);
  plc::JsonEventLog log{fds[1], 'b'};
  plc::EngineEvent e;
  e.time_us = 1234U;
  e.cycle = 7U;
  e.kind = plc::EventKind::kTrip;
  e.check = "tcp_speed";
  e.value = 1.5;
  e.bound = std::nan("");
  e.detail = "own";
  e.number = 2U;
  assert_true(log.emit(e));
  assert_true(log.commit());
  char buf[512] = {};
  const ssize_t n = ::read(fds[0], buf, sizeof buf - 1U);
  assert_true(n > 0);
  assert_string_equal(buf,
                      "{\"time_us\":1234,\"channel\":\"b\",\"cycle\":7,\"event\":\"trip\","
                      "\"check\":\"tcp_speed\",\"value\":1.5,\"bound\":null,\"detail\":\"own\","
                      "\"number\":2}\n");
  assert_true(log.good());
  (void)::close(fds[0]);
  (void)::close(fds[1]);
}

void a_full_pipe_makes_the_json_log_refuse_instead_of_waiting(void** /*state*/) {
  int fds[2];
  assert_int_equal(::pipe(fds), 0);
  plc::JsonEventLog log{fds[1], 'a'};
  assert_true(log.make_non_blocking());
  plc::EngineEvent e = numbered(1U);
  // A pipe holds 64 KiB; a line is about 150 bytes. Nobody reads.
  std::size_t taken = 0U;
  bool refused = false;
  for (std::size_t i = 0U; i < 10000U && !refused; ++i) {
    refused = !log.emit(e);
    taken += refused ? 0U : 1U;
    (void)log.commit();
  }
  assert_true(refused);
  assert_true(taken > 100U);
  assert_true(log.good());  // a full pipe is no write error
  // Once the reader catches up, the held rest of the line goes first.
  char buf[4096];
  while (::read(fds[0], buf, sizeof buf) == static_cast<ssize_t>(sizeof buf)) {
  }
  (void)log.commit();
  assert_true(log.emit(e));
  (void)::close(fds[0]);
  (void)::close(fds[1]);
}

void the_lines_of_one_drain_go_out_with_one_write(void** /*state*/) {
  int fds[2];
  assert_int_equal(::pipe(fds), 0);
  plc::JsonEventLog log{fds[1], 'a'};
  for (std::uint32_t i = 0U; i < 5U; ++i) {
    assert_true(log.emit(numbered(i)));
  }
  assert_int_equal(log.system_calls(), 0U);  // gathered, not yet written
  assert_true(log.commit());
  assert_int_equal(log.system_calls(), 1U);
  char buf[4096] = {};
  const ssize_t n = ::read(fds[0], buf, sizeof buf - 1U);
  assert_true(n > 0);
  int lines = 0;
  for (ssize_t i = 0; i < n; ++i) {
    lines += buf[i] == '\n' ? 1 : 0;
  }
  assert_int_equal(lines, 5);
  assert_true(log.commit());  // nothing gathered: no write
  assert_int_equal(log.system_calls(), 1U);
  (void)::close(fds[0]);
  (void)::close(fds[1]);
}

void a_write_error_loses_the_gathered_lines_and_says_so(void** /*state*/) {
  int fds[2];
  assert_int_equal(::pipe(fds), 0);
  (void)::close(fds[0]);  // nobody will ever read: EPIPE
  plc::JsonEventLog log{fds[1], 'a'};
  std::signal(SIGPIPE, SIG_IGN);
  assert_true(log.emit(numbered(1U)));
  (void)log.commit();
  assert_false(log.good());
  (void)::close(fds[1]);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_ring_hands_out_its_events_oldest_first),
      cmocka_unit_test(a_refused_event_stays_in_the_ring_for_the_next_drain),
      cmocka_unit_test(a_full_ring_drops_its_oldest_and_counts_each_loss),
      cmocka_unit_test(the_loss_reaches_the_sink_first_then_the_survivors),
      cmocka_unit_test(a_loss_is_reported_once),
      cmocka_unit_test(on_the_trip_cycle_the_sto_half_leaves_before_any_event_reaches_the_sink),
      cmocka_unit_test(
          a_cycle_whose_vote_waits_for_the_peer_writes_no_log_line_before_its_sto_half),
      cmocka_unit_test(a_frame_lost_to_a_full_receive_queue_is_a_doubt_that_trips),
      cmocka_unit_test(a_link_frame_lost_to_a_full_receive_queue_counts_the_peer_as_missing),
      cmocka_unit_test(a_field_port_whose_read_fails_is_a_doubt_that_trips),
      cmocka_unit_test(a_link_port_whose_read_fails_counts_the_peer_as_missing),
      cmocka_unit_test(an_empty_receive_queue_is_no_doubt),
      cmocka_unit_test(an_sto_half_that_cannot_be_sent_trips_so_that_torque_needs_a_reset),
      cmocka_unit_test(a_sink_that_takes_nothing_delays_no_sto_half),
      cmocka_unit_test(events_a_stalled_sink_missed_are_counted_and_reported_when_it_resumes),
      cmocka_unit_test(the_json_log_writes_one_line_per_event_with_null_for_no_value),
      cmocka_unit_test(a_full_pipe_makes_the_json_log_refuse_instead_of_waiting),
      cmocka_unit_test(the_lines_of_one_drain_go_out_with_one_write),
      cmocka_unit_test(a_write_error_loses_the_gathered_lines_and_says_so),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

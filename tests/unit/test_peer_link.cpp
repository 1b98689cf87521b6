/**
 * @file test_peer_link.cpp
 * @brief The peer's verdicts as one channel holds them: each counts for one
 * vote of its counter at most, a repetition is refused, and a verdict far
 * from the cycle voted (late, or of an earlier round of the 8-bit counter)
 * is forgotten.
 */
#include "firmware/engine/peer_link.hpp"
#include "hal/virtual_bus.hpp"
#include "tests/support/cmocka.hpp"

namespace {

using plc::PeerLink;

/// Channel A's side of the link (it holds channel B's verdicts).
struct Link {
  hal::VirtualBus bus;
  PeerLink a;
  Link() {
    hal::VirtualPort* port = bus.attach();
    assert_non_null(port);
    a.init(plc::ChannelId::kA, *port);
  }
  /// Channel B's verdict for @p counter, as the link carries it.
  PeerLink::Received from_b(std::uint8_t counter) {
    canp::LinkVerdict v;
    v.counter = counter;
    v.bits = canp::kVerdictAllSafe;
    canp::LinkVerdict got;
    canp::LinkFault why = canp::LinkFault::kWrongId;
    return a.on_frame(canp::encode_link_verdict(false, v), got, why);
  }
};

void a_verdict_is_found_for_its_counter_until_its_cycle_is_voted(void** /*state*/) {
  Link l;
  assert_int_equal(l.from_b(7U), PeerLink::Received::kStored);
  assert_non_null(l.a.find(7U));
  assert_null(l.a.find(8U));
  l.a.voted(7U);
  assert_null(l.a.find(7U));
}

void a_repetition_of_a_voted_verdict_is_still_refused_as_repeated(void** /*state*/) {
  Link l;
  assert_int_equal(l.from_b(7U), PeerLink::Received::kStored);
  l.a.voted(7U);
  assert_int_equal(l.from_b(7U), PeerLink::Received::kRepeated);
}

void verdicts_of_the_next_cycles_stay_when_a_cycle_is_voted(void** /*state*/) {
  // The peer may run ahead: its verdicts for k + 1 .. k + 3 wait for their votes.
  Link l;
  for (std::uint8_t c = 10U; c <= 13U; ++c) {
    assert_int_equal(l.from_b(c), PeerLink::Received::kStored);
  }
  l.a.voted(10U);
  for (std::uint8_t c = 11U; c <= 13U; ++c) {
    assert_non_null(l.a.find(c));
  }
}

void a_verdict_exactly_the_window_away_stays_and_one_more_is_forgotten(void** /*state*/) {
  Link l;
  const auto window = static_cast<std::uint8_t>(PeerLink::kHeldWindow);
  assert_int_equal(l.from_b(static_cast<std::uint8_t>(100U + window)), PeerLink::Received::kStored);
  assert_int_equal(l.from_b(static_cast<std::uint8_t>(100U - window)), PeerLink::Received::kStored);
  assert_int_equal(l.from_b(static_cast<std::uint8_t>(100U + window + 1U)),
                   PeerLink::Received::kStored);
  assert_int_equal(l.from_b(static_cast<std::uint8_t>(100U - window - 1U)),
                   PeerLink::Received::kStored);
  l.a.voted(100U);
  assert_non_null(l.a.find(static_cast<std::uint8_t>(100U + window)));
  assert_non_null(l.a.find(static_cast<std::uint8_t>(100U - window)));
  assert_null(l.a.find(static_cast<std::uint8_t>(100U + window + 1U)));
  assert_null(l.a.find(static_cast<std::uint8_t>(100U - window - 1U)));
}

void the_window_spans_the_counters_wrap(void** /*state*/) {
  Link l;
  assert_int_equal(l.from_b(1U), PeerLink::Received::kStored);
  assert_int_equal(l.from_b(253U), PeerLink::Received::kStored);
  l.a.voted(254U);
  assert_non_null(l.a.find(1U));
  assert_non_null(l.a.find(253U));
}

void a_verdict_held_from_the_previous_round_of_the_counter_is_not_found(void** /*state*/) {
  // The peer's verdicts stopped after 20; the channel votes on without them.
  // By its vote of 25 the verdicts for 17..20 are forgotten, not merely
  // voted: one round (256 cycles) later the genuine verdicts for those
  // counters are taken, not refused as repetitions.
  Link l;
  for (std::uint8_t c = 17U; c <= 20U; ++c) {
    assert_int_equal(l.from_b(c), PeerLink::Received::kStored);
    l.a.voted(c);
  }
  for (unsigned c = 21U; c < 21U + 252U; ++c) {
    l.a.voted(static_cast<std::uint8_t>(c));
  }
  for (std::uint8_t c = 17U; c <= 20U; ++c) {
    assert_null(l.a.find(c));
    // Forgotten, not held: the next round's genuine verdict is taken.
    assert_int_equal(l.from_b(c), PeerLink::Received::kStored);
  }
}

}  // namespace

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(a_verdict_is_found_for_its_counter_until_its_cycle_is_voted),
      cmocka_unit_test(a_repetition_of_a_voted_verdict_is_still_refused_as_repeated),
      cmocka_unit_test(verdicts_of_the_next_cycles_stay_when_a_cycle_is_voted),
      cmocka_unit_test(a_verdict_exactly_the_window_away_stays_and_one_more_is_forgotten),
      cmocka_unit_test(the_window_spans_the_counters_wrap),
      cmocka_unit_test(a_verdict_held_from_the_previous_round_of_the_counter_is_not_found),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

/**
 * @file test_voter.cpp
 * @brief The voter's truth table and every state transition, with the
 * discrepancy time exactly at and 1 us past its limit.
 */
#include <cstddef>
#include <iterator>

#include "firmware/voter/voter.hpp"
#include "tests/support/cmocka.hpp"

namespace {

using plc::EnablingPosition;
using plc::PlcState;
using plc::VoteCause;
using plc::VoteInput;

constexpr std::uint32_t kDiscrepancy = 20000U;

VoteInput good(std::uint64_t t) {
  VoteInput in;
  in.time_us = t;
  in.own_bits = canp::kVerdictAllSafe;
  in.peer_present = true;
  in.peer_bits = canp::kVerdictAllSafe;
  in.signatures_equal = true;
  in.handle_present = true;
  in.enabling = EnablingPosition::kEnabled;
  in.estop_healthy = true;
  in.reset_pressed = false;
  return in;
}

/// A voter brought to run by a reset edge.
plc::Voter running() {
  plc::Voter v{kDiscrepancy};
  (void)v.step(good(0U));
  VoteInput r = good(4000U);
  r.reset_pressed = true;
  const plc::VoteOutput out = v.step(r);
  assert_int_equal(static_cast<int>(out.state), static_cast<int>(PlcState::kRun));
  return v;
}

void a_new_voter_is_in_start_up_and_withholds_torque(void** /*state*/) {
  plc::Voter v{kDiscrepancy};
  const plc::VoteOutput out = v.step(good(0U));
  assert_int_equal(static_cast<int>(out.state), static_cast<int>(PlcState::kStartup));
  assert_false(out.torque_permitted);
  assert_int_equal(static_cast<int>(out.cause), static_cast<int>(VoteCause::kNotReset));
}

void torque_is_permitted_only_when_every_condition_holds(void** /*state*/) {
  plc::Voter v = running();
  assert_true(v.step(good(8000U)).torque_permitted);
}

void each_missing_condition_alone_withholds_torque(void** /*state*/) {
  // Each row breaks one condition of the truth table, on a running voter.
  struct Row {
    const char* what;
    void (*breaks)(VoteInput&);
    VoteCause cause;
  };
  const Row rows[] = {
      {"own tcp", [](VoteInput& i) { i.own_bits &= static_cast<std::uint8_t>(~canp::kVerdictTcp); },
       VoteCause::kTcpSpeed},
      {"peer jvel",
       [](VoteInput& i) { i.peer_bits &= static_cast<std::uint8_t>(~canp::kVerdictJointVel); },
       VoteCause::kJointVel},
      {"own jacc",
       [](VoteInput& i) { i.own_bits &= static_cast<std::uint8_t>(~canp::kVerdictJointAcc); },
       VoteCause::kJointAcc},
      {"own dist",
       [](VoteInput& i) { i.own_bits &= static_cast<std::uint8_t>(~canp::kVerdictRelDist); },
       VoteCause::kRelDist},
      {"peer vel",
       [](VoteInput& i) { i.peer_bits &= static_cast<std::uint8_t>(~canp::kVerdictRelVel); },
       VoteCause::kRelVel},
      {"own inputs",
       [](VoteInput& i) { i.own_bits &= static_cast<std::uint8_t>(~canp::kVerdictInputs); },
       VoteCause::kInputs},
      {"peer missing", [](VoteInput& i) { i.peer_present = false; }, VoteCause::kPeerMissing},
      {"handle missing", [](VoteInput& i) { i.handle_present = false; }, VoteCause::kHandleMissing},
      {"e-stop", [](VoteInput& i) { i.estop_healthy = false; }, VoteCause::kEstop},
      {"signature", [](VoteInput& i) { i.signatures_equal = false; }, VoteCause::kSignature},
      {"released", [](VoteInput& i) { i.enabling = EnablingPosition::kReleased; },
       VoteCause::kEnabling},
      {"panic", [](VoteInput& i) { i.enabling = EnablingPosition::kPanic; }, VoteCause::kEnabling},
  };
  for (const Row& row : rows) {
    plc::Voter v = running();
    VoteInput in = good(8000U);
    row.breaks(in);
    const plc::VoteOutput out = v.step(in);
    if (out.torque_permitted || out.cause != row.cause) {
      print_error("%s: torque %d, cause %s\n", row.what, out.torque_permitted,
                  plc::vote_cause_name(out.cause));
      fail();
    }
  }
}

void a_failed_check_latches_a_trip(void** /*state*/) {
  plc::Voter v = running();
  VoteInput bad = good(8000U);
  bad.own_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictTcp);
  const plc::VoteOutput trip = v.step(bad);
  assert_true(trip.tripped_now);
  assert_int_equal(static_cast<int>(trip.state), static_cast<int>(PlcState::kTripped));
  const plc::VoteOutput later = v.step(good(12000U));
  assert_int_equal(static_cast<int>(later.state), static_cast<int>(PlcState::kTripped));
  assert_false(later.torque_permitted);
  assert_int_equal(static_cast<int>(later.cause), static_cast<int>(VoteCause::kTcpSpeed));
}

void a_reset_edge_with_every_check_passing_clears_a_trip(void** /*state*/) {
  plc::Voter v = running();
  VoteInput bad = good(8000U);
  bad.estop_healthy = false;
  (void)v.step(bad);
  VoteInput r = good(12000U);
  r.reset_pressed = true;
  assert_int_equal(static_cast<int>(v.step(r).state), static_cast<int>(PlcState::kRun));
}

void a_reset_while_a_check_fails_is_refused(void** /*state*/) {
  plc::Voter v{kDiscrepancy};
  VoteInput r = good(0U);
  (void)v.step(good(0U));
  r.time_us = 4000U;
  r.reset_pressed = true;
  r.peer_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictRelDist);
  assert_int_equal(static_cast<int>(v.step(r).state), static_cast<int>(PlcState::kStartup));
}

void a_reset_button_held_down_is_one_edge_only(void** /*state*/) {
  plc::Voter v = running();  // reset still pressed from the start
  VoteInput bad = good(8000U);
  bad.reset_pressed = true;
  bad.own_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictTcp);
  (void)v.step(bad);
  VoteInput held = good(12000U);
  held.reset_pressed = true;
  assert_int_equal(static_cast<int>(v.step(held).state), static_cast<int>(PlcState::kTripped));
}

void a_disagreement_exactly_as_long_as_the_discrepancy_time_is_no_fault(void** /*state*/) {
  plc::Voter v = running();
  VoteInput d = good(10000U);
  d.peer_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictRelDist);
  (void)v.step(d);  // starts the timer (and trips: a check failed in the peer)
  d.time_us = 10000U + kDiscrepancy;
  assert_int_equal(static_cast<int>(v.step(d).state), static_cast<int>(PlcState::kTripped));
}

void a_disagreement_1_us_longer_than_the_discrepancy_time_is_a_fault(void** /*state*/) {
  plc::Voter v = running();
  VoteInput d = good(10000U);
  d.peer_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictRelDist);
  (void)v.step(d);
  d.time_us = 10000U + kDiscrepancy + 1U;
  const plc::VoteOutput out = v.step(d);
  assert_int_equal(static_cast<int>(out.state), static_cast<int>(PlcState::kFault));
  assert_int_equal(static_cast<int>(v.latched_cause()), static_cast<int>(VoteCause::kDiscrepancy));
}

void agreement_again_restarts_the_discrepancy_timer(void** /*state*/) {
  plc::Voter v = running();
  VoteInput d = good(10000U);
  d.peer_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictRelDist);
  (void)v.step(d);
  (void)v.step(good(15000U));  // agree
  d.time_us = 20000U;
  (void)v.step(d);
  d.time_us = 20000U + kDiscrepancy;
  assert_int_not_equal(static_cast<int>(v.step(d).state), static_cast<int>(PlcState::kFault));
}

void a_peer_alternating_between_missing_and_disagreeing_keeps_torque_off_through_every_reset(
    void** /*state*/) {
  // A missing verdict ends a disagreement, so this pattern never lasts long
  // enough for a fault; it must still never permit torque nor take a reset.
  plc::Voter v = running();
  for (std::uint64_t k = 0U; k < 40U; ++k) {
    VoteInput in = good(8000U + k * 4000U);
    if (k % 2U == 0U) {
      in.peer_present = false;
    } else {
      in.peer_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictRelDist);
    }
    in.reset_pressed = (k % 3U) == 0U;  // edges at 3, 6, 9, ...: disagreeing and missing votes
    const plc::VoteOutput out = v.step(in);
    assert_false(out.torque_permitted);
    assert_int_equal(static_cast<int>(out.state), static_cast<int>(PlcState::kTripped));
  }
  (void)v.step(good(8000U + 40U * 4000U));  // agreeing again, the button released
  VoteInput r = good(8000U + 41U * 4000U);
  r.reset_pressed = true;
  assert_int_equal(static_cast<int>(v.step(r).state), static_cast<int>(PlcState::kRun));
}

void a_vote_timed_before_the_disagreement_began_counts_as_no_time_passed(void** /*state*/) {
  plc::Voter v = running();
  VoteInput d = good(10000U);
  d.peer_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictRelDist);
  (void)v.step(d);  // the disagreement begins at 10000 us
  d.time_us = 9999U;
  const plc::VoteOutput out = v.step(d);
  assert_int_equal(static_cast<int>(out.state), static_cast<int>(PlcState::kTripped));
  assert_int_not_equal(static_cast<int>(v.latched_cause()),
                       static_cast<int>(VoteCause::kDiscrepancy));
}

void the_handle_bit_is_not_compared_between_channels(void** /*state*/) {
  plc::Voter v = running();
  VoteInput d = good(10000U);
  d.peer_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictHandle);
  (void)v.step(d);
  d.time_us = 10000U + kDiscrepancy + 1U;
  assert_int_equal(static_cast<int>(v.step(d).state), static_cast<int>(PlcState::kRun));
}

void a_signature_mismatch_is_a_fault_at_once(void** /*state*/) {
  plc::Voter v{kDiscrepancy};
  VoteInput in = good(0U);
  in.signatures_equal = false;
  const plc::VoteOutput out = v.step(in);
  assert_int_equal(static_cast<int>(out.state), static_cast<int>(PlcState::kFault));
  assert_true(out.tripped_now);
}

void a_fault_survives_every_reset(void** /*state*/) {
  plc::Voter v{kDiscrepancy};
  VoteInput in = good(0U);
  in.signatures_equal = false;
  (void)v.step(in);
  for (int i = 1; i < 10; ++i) {
    VoteInput r = good(static_cast<std::uint64_t>(i) * 4000U);
    r.reset_pressed = (i % 2) == 1;
    assert_int_equal(static_cast<int>(v.step(r).state), static_cast<int>(PlcState::kFault));
  }
}

void a_missing_peer_does_not_compare_signatures(void** /*state*/) {
  plc::Voter v = running();
  VoteInput in = good(8000U);
  in.peer_present = false;
  in.signatures_equal = false;
  assert_int_equal(static_cast<int>(v.step(in).state), static_cast<int>(PlcState::kTripped));
}

void a_failing_motion_check_while_the_enabling_device_is_released_does_not_latch(void** /*state*/) {
  plc::Voter v = running();
  VoteInput braking = good(8000U);
  braking.enabling = EnablingPosition::kReleased;
  braking.own_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictJointAcc);
  const plc::VoteOutput out = v.step(braking);
  assert_false(out.torque_permitted);
  assert_false(out.tripped_now);
  assert_int_equal(static_cast<int>(out.state), static_cast<int>(PlcState::kRun));
  assert_true(v.step(good(12000U)).torque_permitted);  // back in the middle, all checks pass
}

void an_input_fault_while_the_enabling_device_is_released_still_latches(void** /*state*/) {
  plc::Voter v = running();
  VoteInput in = good(8000U);
  in.enabling = EnablingPosition::kReleased;
  in.peer_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictInputs);
  assert_int_equal(static_cast<int>(v.step(in).state), static_cast<int>(PlcState::kTripped));
}

void back_in_the_middle_a_failing_motion_check_trips(void** /*state*/) {
  plc::Voter v = running();
  VoteInput in = good(8000U);
  in.enabling = EnablingPosition::kReleased;
  in.own_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~canp::kVerdictTcp);
  (void)v.step(in);
  in.time_us = 12000U;
  in.enabling = EnablingPosition::kEnabled;
  const plc::VoteOutput out = v.step(in);
  assert_true(out.tripped_now);
  assert_int_equal(static_cast<int>(out.state), static_cast<int>(PlcState::kTripped));
}

void a_trip_names_the_first_cleared_bit_of_the_cause_order(void** /*state*/) {
  // The order every explanation of a trip follows: the inputs, then the five
  // checks by bit. With the bits of each position and all after it cleared,
  // the cause is that position's.
  struct Named {
    std::uint8_t bit;
    VoteCause cause;
  };
  constexpr Named kOrder[] = {
      {canp::kVerdictInputs, VoteCause::kInputs},
      {canp::kVerdictTcp, VoteCause::kTcpSpeed},
      {canp::kVerdictJointVel, VoteCause::kJointVel},
      {canp::kVerdictJointAcc, VoteCause::kJointAcc},
      {canp::kVerdictRelDist, VoteCause::kRelDist},
      {canp::kVerdictRelVel, VoteCause::kRelVel},
  };
  static_assert(std::size(kOrder) == canp::kCauseOrder.size());
  for (std::size_t k = 0U; k < std::size(kOrder); ++k) {
    assert_int_equal(canp::kCauseOrder[k], kOrder[k].bit);
    std::uint8_t cleared = 0U;
    for (std::size_t later = k; later < std::size(kOrder); ++later) {
      cleared = static_cast<std::uint8_t>(cleared | kOrder[later].bit);
    }
    plc::Voter v = running();
    VoteInput bad = good(8000U);
    bad.own_bits = static_cast<std::uint8_t>(canp::kVerdictAllSafe & ~cleared);
    bad.peer_bits = bad.own_bits;
    const plc::VoteOutput trip = v.step(bad);
    assert_true(trip.tripped_now);
    assert_int_equal(static_cast<int>(trip.cause), static_cast<int>(kOrder[k].cause));
  }
}

void every_cause_has_its_own_name(void** /*state*/) {
  for (int i = 0; i <= static_cast<int>(VoteCause::kPanicRelease); ++i) {
    for (int j = i + 1; j <= static_cast<int>(VoteCause::kPanicRelease); ++j) {
      assert_string_not_equal(plc::vote_cause_name(static_cast<VoteCause>(i)),
                              plc::vote_cause_name(static_cast<VoteCause>(j)));
    }
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_new_voter_is_in_start_up_and_withholds_torque),
      cmocka_unit_test(torque_is_permitted_only_when_every_condition_holds),
      cmocka_unit_test(each_missing_condition_alone_withholds_torque),
      cmocka_unit_test(a_failed_check_latches_a_trip),
      cmocka_unit_test(a_reset_edge_with_every_check_passing_clears_a_trip),
      cmocka_unit_test(a_reset_while_a_check_fails_is_refused),
      cmocka_unit_test(a_reset_button_held_down_is_one_edge_only),
      cmocka_unit_test(a_disagreement_exactly_as_long_as_the_discrepancy_time_is_no_fault),
      cmocka_unit_test(a_disagreement_1_us_longer_than_the_discrepancy_time_is_a_fault),
      cmocka_unit_test(agreement_again_restarts_the_discrepancy_timer),
      cmocka_unit_test(
          a_peer_alternating_between_missing_and_disagreeing_keeps_torque_off_through_every_reset),
      cmocka_unit_test(a_vote_timed_before_the_disagreement_began_counts_as_no_time_passed),
      cmocka_unit_test(the_handle_bit_is_not_compared_between_channels),
      cmocka_unit_test(a_signature_mismatch_is_a_fault_at_once),
      cmocka_unit_test(a_fault_survives_every_reset),
      cmocka_unit_test(a_missing_peer_does_not_compare_signatures),
      cmocka_unit_test(a_failing_motion_check_while_the_enabling_device_is_released_does_not_latch),
      cmocka_unit_test(an_input_fault_while_the_enabling_device_is_released_still_latches),
      cmocka_unit_test(back_in_the_middle_a_failing_motion_check_trips),
      cmocka_unit_test(a_trip_names_the_first_cleared_bit_of_the_cause_order),
      cmocka_unit_test(every_cause_has_its_own_name),
  };
  return cmocka_run_group_tests_name("voter", tests, nullptr, nullptr);
}

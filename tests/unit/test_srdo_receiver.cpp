/**
 * @file test_srdo_receiver.cpp
 * @brief Every acceptance rule and every rejection cause of the SRDO pair
 * receiver, with SRVT and SCT exactly at and 1 us past their limits.
 */
#include "can_protocol/crc8.hpp"
#include "can_protocol/srdo_receiver.hpp"
#include "can_protocol/srdo_router.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/frames.hpp"

namespace {

using Kind = canp::PairEvent::Kind;
using canp::Rejection;
using testframes::encoder_pair;

constexpr std::uint32_t kSrvt = 2000U;
constexpr std::uint32_t kSct = 10000U;
constexpr std::uint64_t kT0 = 1000000U;

canp::SrdoReceiver axis1() {
  canp::SrdoReceiver rx;
  assert_true(rx.configure(canp::SrdoConfig{0x103U, 8U, kSrvt, kSct}, kT0));
  return rx;
}

/// Feed a pair, normal first, the inverted @p gap_us later.
canp::PairEvent feed(canp::SrdoReceiver& rx, const canp::FramePair& p, std::uint64_t t,
                     std::uint64_t gap_us = 100U) {
  const canp::PairEvent first = rx.on_frame(p.normal, t);
  assert_int_equal(static_cast<int>(first.kind), static_cast<int>(Kind::kNone));
  return rx.on_frame(p.inverted, t + gap_us);
}

void expect_rejected(const canp::PairEvent& e, Rejection cause) {
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kRejected));
  if (e.cause != cause) {
    print_error("cause %s, expected %s\n", canp::rejection_name(e.cause),
                canp::rejection_name(cause));
    fail();
  }
}

void a_valid_pair_normal_first_is_accepted(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::PairEvent e = feed(rx, encoder_pair(1U, 7U), kT0 + 10U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
  assert_int_equal(e.counter, 7U);
  assert_int_equal(e.time_us, kT0 + 110U);
  assert_int_equal(rx.diagnostics().accepted, 1U);
}

void a_valid_pair_inverted_first_is_accepted(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p = encoder_pair(1U, 7U);
  (void)rx.on_frame(p.inverted, kT0 + 10U);
  const canp::PairEvent e = rx.on_frame(p.normal, kT0 + 20U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
}

void the_accepted_payload_is_the_normal_frame(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p = encoder_pair(1U, 7U, 123456, -321);
  const canp::PairEvent e = feed(rx, p, kT0);
  const canp::EncoderSample s = canp::decode_encoder(e.payload.data());
  assert_int_equal(s.position_urad, 123456);
  assert_int_equal(s.velocity_mrad_s, -321);
}

void a_lone_half_produces_no_event(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::PairEvent e = rx.on_frame(encoder_pair(1U, 7U).normal, kT0);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kNone));
}

void a_normal_frame_of_the_wrong_dlc_is_rejected(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  canp::FramePair p = encoder_pair(1U, 7U);
  p.normal.len = 7U;
  expect_rejected(rx.on_frame(p.normal, kT0), Rejection::kWrongDlc);
}

void an_inverted_frame_of_the_wrong_dlc_rejects_the_pair(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  canp::FramePair p = encoder_pair(1U, 7U);
  p.inverted.len = 4U;
  (void)rx.on_frame(p.normal, kT0);
  expect_rejected(rx.on_frame(p.inverted, kT0 + 10U), Rejection::kWrongDlc);
  // The normal half was discarded with it: a later inverted half waits alone.
  const canp::PairEvent e = rx.on_frame(encoder_pair(1U, 7U).inverted, kT0 + 20U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kNone));
}

void a_remote_frame_on_the_cob_id_is_rejected_as_wrong_format(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  canp::FramePair p = encoder_pair(1U, 7U);
  p.normal.flags = hal::kFlagRemote;
  expect_rejected(rx.on_frame(p.normal, kT0), Rejection::kWrongFormat);
}

/// The normal half as sent, then the inverted half carrying @p flags: wrong_format.
void expect_inverted_with_flags_refused(std::uint8_t flags) {
  canp::SrdoReceiver rx = axis1();
  canp::FramePair p = encoder_pair(1U, 7U);
  p.inverted.flags = flags;
  (void)rx.on_frame(p.normal, kT0);
  expect_rejected(rx.on_frame(p.inverted, kT0 + 5U), Rejection::kWrongFormat);
}

void an_fd_frame_on_the_cob_id_is_rejected_as_wrong_format(void** /*state*/) {
  expect_inverted_with_flags_refused(hal::kFlagFd);
}

void a_frame_whose_dlc_code_is_above_8_is_rejected_as_wrong_format(void** /*state*/) {
  // Eight bytes, but the DLC the ICD asks for is 8, not 9..15.
  expect_inverted_with_flags_refused(hal::kFlagDlcAbove8);
}

void a_frame_with_any_flag_is_no_classic_frame_and_is_rejected(void** /*state*/) {
  // A bit-rate-switch flag without FD (found by tests/fuzz): not classic either.
  expect_inverted_with_flags_refused(hal::kFlagFdBrs);
}

void a_pair_whose_bytes_are_not_inverted_is_rejected(void** /*state*/) {
  for (std::size_t byte = 0U; byte < 8U; ++byte) {
    canp::SrdoReceiver rx = axis1();
    canp::FramePair p = encoder_pair(1U, 7U);
    p.inverted.data[byte] = static_cast<std::uint8_t>(p.inverted.data[byte] ^ 0x10U);
    expect_rejected(feed(rx, p, kT0), Rejection::kNotInverted);
  }
}

void a_pair_with_a_wrong_crc_is_rejected(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  canp::FramePair p = encoder_pair(1U, 7U);
  p.normal.data[7] = static_cast<std::uint8_t>(p.normal.data[7] ^ 0x01U);
  p.inverted = canp::invert(p.normal);  // consistently inverted, CRC still wrong
  expect_rejected(feed(rx, p, kT0), Rejection::kCrc);
}

void a_crc_made_for_another_cob_id_is_rejected(void** /*state*/) {
  // Masquerade: axis 2's valid payload re-addressed to axis 1.
  canp::SrdoReceiver rx = axis1();
  canp::FramePair p = encoder_pair(2U, 7U);
  p.normal.id = 0x103U;
  p.inverted.id = 0x104U;
  expect_rejected(feed(rx, p, kT0), Rejection::kCrc);
}

void the_first_pair_is_accepted_with_any_counter(void** /*state*/) {
  for (int c = 0; c < 256; c += 51) {
    canp::SrdoReceiver rx = axis1();
    const canp::PairEvent e = feed(rx, encoder_pair(1U, static_cast<std::uint8_t>(c)), kT0);
    assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
  }
}

void the_next_counter_is_accepted(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0);
  const canp::PairEvent e = feed(rx, encoder_pair(1U, 8U), kT0 + 4000U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
}

void the_counter_wraps_from_255_to_0(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 255U), kT0);
  const canp::PairEvent e = feed(rx, encoder_pair(1U, 0U), kT0 + 4000U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
}

void a_repeated_counter_is_rejected(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0);
  expect_rejected(feed(rx, encoder_pair(1U, 7U), kT0 + 4000U), Rejection::kCounterRepeated);
}

void a_skipped_counter_is_rejected(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0);
  expect_rejected(feed(rx, encoder_pair(1U, 9U), kT0 + 4000U), Rejection::kCounterSkipped);
}

void an_older_counter_is_rejected_as_skipped(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0);
  expect_rejected(feed(rx, encoder_pair(1U, 6U), kT0 + 4000U), Rejection::kCounterSkipped);
}

void a_rejected_counter_does_not_move_the_sequence(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0);
  (void)feed(rx, encoder_pair(1U, 9U), kT0 + 4000U);
  const canp::PairEvent e = feed(rx, encoder_pair(1U, 8U), kT0 + 8000U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
}

void a_reset_accepts_any_counter_again(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0);
  rx.reset(kT0 + 3000U);
  const canp::PairEvent e = feed(rx, encoder_pair(1U, 100U), kT0 + 4000U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
}

void only_a_pair_that_follows_the_counter_last_taken_is_in_sequence(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::PairEvent first = feed(rx, encoder_pair(1U, 7U), kT0);
  assert_int_equal(static_cast<int>(first.kind), static_cast<int>(Kind::kAccepted));
  assert_false(first.in_sequence);
  assert_true(feed(rx, encoder_pair(1U, 8U), kT0 + 4000U).in_sequence);
  rx.reset(kT0 + 7000U);
  const canp::PairEvent after_reset = feed(rx, encoder_pair(1U, 9U), kT0 + 8000U);
  assert_int_equal(static_cast<int>(after_reset.kind), static_cast<int>(Kind::kAccepted));
  assert_false(after_reset.in_sequence);
}

void a_pair_refused_for_its_content_after_a_reset_still_sets_the_counter_for_the_next(
    void** /*state*/) {
  // Its CRC and inversion are good: the producer's sequence is intact, so the
  // next valid pair follows the counter it set.
  canp::SrdoReceiver rx = canp::SrdoReceiver{};
  assert_true(rx.configure(canp::SrdoConfig{canp::kStoCobId, canp::kStoDlc, kSrvt, kSct}, kT0));
  canp::FramePair bad;
  canp::encode_sto(canp::StoSample{canp::kTorquePermitted, 7U, 5U}, bad);
  expect_rejected(feed(rx, bad, kT0), Rejection::kInvalidContent);
  canp::FramePair good;
  canp::encode_sto(canp::StoSample{canp::kTorquePermitted, 0U, 6U}, good);
  const canp::PairEvent e = feed(rx, good, kT0 + 4000U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
  assert_true(e.in_sequence);
}

void halves_exactly_srvt_apart_are_accepted(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::PairEvent e = feed(rx, encoder_pair(1U, 7U), kT0, kSrvt);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
}

void halves_1_us_more_than_srvt_apart_are_rejected(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p = encoder_pair(1U, 7U);
  (void)rx.on_frame(p.normal, kT0);
  const canp::PairEvent e = rx.on_frame(p.inverted, kT0 + kSrvt + 1U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kNone));  // now waits alone
  assert_int_equal(rx.diagnostics().count(Rejection::kSrvtTimeout), 1U);
  assert_int_equal(rx.diagnostics().accepted, 0U);
}

void a_frame_after_a_half_expired_says_so(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p = encoder_pair(1U, 7U);
  (void)rx.on_frame(p.normal, kT0);
  const canp::PairEvent e = rx.on_frame(p.inverted, kT0 + kSrvt + 1U);
  assert_true(e.half_expired);
}

void a_frame_within_srvt_of_the_waiting_half_reports_no_expiry(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p = encoder_pair(1U, 7U);
  (void)rx.on_frame(p.normal, kT0);
  const canp::PairEvent e = rx.on_frame(p.inverted, kT0 + kSrvt);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
  assert_false(e.half_expired);
}

void a_waiting_half_expires_on_poll_1_us_after_srvt(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)rx.on_frame(encoder_pair(1U, 7U).normal, kT0);
  assert_int_equal(static_cast<int>(rx.poll(kT0 + kSrvt).kind), static_cast<int>(Kind::kNone));
  expect_rejected(rx.poll(kT0 + kSrvt + 1U), Rejection::kSrvtTimeout);
}

void a_half_waiting_exactly_srvt_is_not_due_and_1_us_more_is(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)rx.on_frame(encoder_pair(1U, 7U).normal, kT0 + 100U);
  assert_false(rx.expiry_due(kT0 + 100U + kSrvt));
  assert_true(rx.expiry_due(kT0 + 100U + kSrvt + 1U));
  (void)rx.poll(kT0 + 100U + kSrvt + 1U);  // the half is rejected
  assert_false(rx.expiry_due(kT0 + 100U + kSrvt + 2U));
}

void an_sct_outage_is_due_once_until_poll_counts_it(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0);  // accepted at kT0 + 100
  assert_false(rx.expiry_due(kT0 + 100U + kSct));
  assert_true(rx.expiry_due(kT0 + 100U + kSct + 1U));
  (void)rx.poll(kT0 + 100U + kSct + 1U);
  assert_false(rx.expiry_due(kT0 + 100U + 2U * kSct));
}

void the_same_half_twice_within_srvt_is_a_duplicate(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p = encoder_pair(1U, 7U);
  (void)rx.on_frame(p.normal, kT0);
  expect_rejected(rx.on_frame(p.normal, kT0 + 50U), Rejection::kDuplicateHalf);
  // The newer copy still pairs.
  const canp::PairEvent e = rx.on_frame(p.inverted, kT0 + 100U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
}

void expect_accepted(const canp::PairEvent& e, std::uint8_t counter) {
  if (e.kind != Kind::kAccepted) {
    print_error("not accepted (%s), expected counter %u accepted\n",
                e.kind == Kind::kRejected ? canp::rejection_name(e.cause) : "no event",
                static_cast<unsigned>(counter));
    fail();
  }
  assert_int_equal(e.counter, counter);
}

void expect_waits(const canp::PairEvent& e) {
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kNone));
}

/// Halves of cycles 7 and 8 of one kind, then those of the other kind:
/// both pairs are accepted, in order.
void expect_interleaved_cycles_accepted(bool normal_first) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p7 = encoder_pair(1U, 7U);
  const canp::FramePair p8 = encoder_pair(1U, 8U, 1000, 5);
  const auto first = [normal_first](const canp::FramePair& p) {
    return normal_first ? p.normal : p.inverted;
  };
  const auto second = [normal_first](const canp::FramePair& p) {
    return normal_first ? p.inverted : p.normal;
  };
  expect_waits(rx.on_frame(first(p7), kT0));
  expect_waits(rx.on_frame(first(p8), kT0 + 200U));
  expect_accepted(rx.on_frame(second(p7), kT0 + 400U), 7U);
  expect_accepted(rx.on_frame(second(p8), kT0 + 450U), 8U);
  assert_int_equal(rx.diagnostics().accepted, 2U);
}

void the_interleaved_halves_of_two_cycles_are_two_accepted_pairs(void** /*state*/) {
  // One producer's halves of cycles 7 and 8 ahead of the other's, as the
  // PLC's two channels send them after a stall: both pairs meet the ICD.
  expect_interleaved_cycles_accepted(true);
}

void interleaved_halves_inverted_first_are_two_accepted_pairs(void** /*state*/) {
  expect_interleaved_cycles_accepted(false);
}

void a_later_cycles_pair_completed_first_is_judged_by_its_counter(void** /*state*/) {
  // Each pair is judged when it completes: 8 before 7 skips a counter.
  canp::SrdoReceiver rx = axis1();
  expect_accepted(feed(rx, encoder_pair(1U, 6U), kT0), 6U);
  const canp::FramePair p7 = encoder_pair(1U, 7U);
  const canp::FramePair p8 = encoder_pair(1U, 8U, 1000, 5);
  expect_waits(rx.on_frame(p7.normal, kT0 + 4000U));
  expect_waits(rx.on_frame(p8.normal, kT0 + 4100U));
  expect_rejected(rx.on_frame(p8.inverted, kT0 + 4200U), Rejection::kCounterSkipped);
  expect_accepted(rx.on_frame(p7.inverted, kT0 + 4300U), 7U);
}

void a_half_inverting_no_waiting_half_is_rejected_with_the_oldest(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p7 = encoder_pair(1U, 7U);
  const canp::FramePair p8 = encoder_pair(1U, 8U, 1000, 5);
  canp::FramePair corrupt = p7;
  corrupt.inverted.data[0] = static_cast<std::uint8_t>(corrupt.inverted.data[0] ^ 0x01U);
  expect_waits(rx.on_frame(p7.normal, kT0));
  expect_waits(rx.on_frame(p8.normal, kT0 + 100U));
  expect_rejected(rx.on_frame(corrupt.inverted, kT0 + 200U), Rejection::kNotInverted);
  assert_int_equal(rx.waiting_halves(), 1U);
  // The newer normal half still pairs with its own partner.
  expect_accepted(rx.on_frame(p8.inverted, kT0 + 300U), 8U);
}

void each_waiting_half_expires_1_us_after_its_own_srvt(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  expect_waits(rx.on_frame(encoder_pair(1U, 7U).normal, kT0));
  expect_waits(rx.on_frame(encoder_pair(1U, 8U).normal, kT0 + 500U));
  assert_int_equal(rx.next_srvt_expiry_us(), kT0 + kSrvt + 1U);
  expect_rejected(rx.poll(kT0 + kSrvt + 1U), Rejection::kSrvtTimeout);
  assert_int_equal(rx.waiting_halves(), 1U);
  assert_int_equal(rx.next_srvt_expiry_us(), kT0 + 500U + kSrvt + 1U);
  expect_waits(rx.poll(kT0 + 500U + kSrvt));
  expect_rejected(rx.poll(kT0 + 500U + kSrvt + 1U), Rejection::kSrvtTimeout);
  assert_int_equal(rx.diagnostics().count(Rejection::kSrvtTimeout), 2U);
  assert_int_equal(rx.next_srvt_expiry_us(), UINT64_MAX);
}

void halves_expiring_in_one_poll_are_each_counted(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  expect_waits(rx.on_frame(encoder_pair(1U, 7U).normal, kT0));
  expect_waits(rx.on_frame(encoder_pair(1U, 8U).normal, kT0 + 10U));
  expect_rejected(rx.poll(kT0 + 10U + kSrvt + 1U), Rejection::kSrvtTimeout);
  assert_int_equal(rx.diagnostics().count(Rejection::kSrvtTimeout), 2U);
  assert_int_equal(rx.waiting_halves(), 0U);
}

void a_half_beyond_the_waiting_capacity_discards_the_oldest(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  for (std::size_t i = 0U; i < canp::kMaxWaitingHalves; ++i) {
    expect_waits(
        rx.on_frame(encoder_pair(1U, static_cast<std::uint8_t>(7U + i)).normal, kT0 + 10U * i));
  }
  const canp::FramePair last =
      encoder_pair(1U, static_cast<std::uint8_t>(7U + canp::kMaxWaitingHalves));
  expect_rejected(rx.on_frame(last.normal, kT0 + 100U), Rejection::kWaitingOverflow);
  assert_int_equal(rx.waiting_halves(), canp::kMaxWaitingHalves);
  assert_int_equal(rx.next_srvt_expiry_us(), kT0 + 10U + kSrvt + 1U);  // the oldest went
  expect_accepted(rx.on_frame(last.inverted, kT0 + 200U),
                  static_cast<std::uint8_t>(7U + canp::kMaxWaitingHalves));
}

void a_copy_of_one_of_several_waiting_halves_is_a_duplicate(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p7 = encoder_pair(1U, 7U);
  const canp::FramePair p8 = encoder_pair(1U, 8U, 1000, 5);
  expect_waits(rx.on_frame(p7.normal, kT0));
  expect_waits(rx.on_frame(p8.normal, kT0 + 100U));
  expect_rejected(rx.on_frame(p7.normal, kT0 + 200U), Rejection::kDuplicateHalf);
  assert_int_equal(rx.waiting_halves(), 2U);
  assert_int_equal(rx.next_srvt_expiry_us(), kT0 + 100U + kSrvt + 1U);  // the copy is newer
  expect_accepted(rx.on_frame(p7.inverted, kT0 + 300U), 7U);
  expect_accepted(rx.on_frame(p8.inverted, kT0 + 400U), 8U);
}

void a_copy_at_full_capacity_is_a_duplicate_not_an_overflow(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  for (std::size_t i = 0U; i < canp::kMaxWaitingHalves; ++i) {
    expect_waits(
        rx.on_frame(encoder_pair(1U, static_cast<std::uint8_t>(7U + i)).normal, kT0 + 10U * i));
  }
  expect_rejected(rx.on_frame(encoder_pair(1U, 7U).normal, kT0 + 100U), Rejection::kDuplicateHalf);
  assert_int_equal(rx.waiting_halves(), canp::kMaxWaitingHalves);
  expect_accepted(rx.on_frame(encoder_pair(1U, 7U).inverted, kT0 + 200U), 7U);
}

void a_genuine_half_whose_waiting_partner_went_with_a_stray_half_waits_alone(void** /*state*/) {
  // The one case where the receiver refuses a pair the five rules take: the
  // stray half has been rejected already (a doubt that trips the PLC).
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p7 = encoder_pair(1U, 7U);
  canp::FramePair stray = encoder_pair(1U, 9U, 77, 7);
  expect_waits(rx.on_frame(p7.normal, kT0));
  expect_rejected(rx.on_frame(stray.inverted, kT0 + 100U), Rejection::kNotInverted);
  expect_waits(rx.on_frame(p7.inverted, kT0 + 200U));
  expect_rejected(rx.poll(kT0 + 200U + kSrvt + 1U), Rejection::kSrvtTimeout);
  assert_int_equal(rx.diagnostics().accepted, 0U);
}

void the_srvt_expiry_of_a_half_received_at_the_end_of_the_clock_saturates(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  expect_waits(rx.on_frame(encoder_pair(1U, 7U).normal, UINT64_MAX - 5U));
  assert_int_equal(rx.next_srvt_expiry_us(), UINT64_MAX);
}

void a_malformed_frame_discards_every_waiting_half(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  const canp::FramePair p7 = encoder_pair(1U, 7U);
  expect_waits(rx.on_frame(p7.normal, kT0));
  expect_waits(rx.on_frame(encoder_pair(1U, 8U).normal, kT0 + 10U));
  canp::FramePair bad = encoder_pair(1U, 9U);
  bad.normal.len = 7U;
  expect_rejected(rx.on_frame(bad.normal, kT0 + 20U), Rejection::kWrongDlc);
  assert_int_equal(rx.waiting_halves(), 0U);
  expect_waits(rx.on_frame(p7.inverted, kT0 + 30U));  // its partner is gone: it waits alone
}

void an_invalid_handle_content_is_rejected_and_the_sequence_moves_on(void** /*state*/) {
  canp::SrdoReceiver rx;
  assert_true(rx.configure(canp::SrdoConfig{0x10FU, 4U, kSrvt, kSct}, kT0));
  canp::FramePair p;
  canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, false, 3U}, p);
  p.normal.data[0] = 0x07U;  // no such enabling state
  p.normal.data[3] = canp::icd_crc(0x10FU, p.normal.data.data(), 3U);
  p.inverted = canp::invert(p.normal);
  expect_rejected(feed(rx, p, kT0), Rejection::kInvalidContent);
  canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, false, 4U}, p);
  const canp::PairEvent e = feed(rx, p, kT0 + 4000U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
}

void the_producer_is_not_timed_out_exactly_sct_after_the_last_pair(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0, 0U);
  assert_false(rx.timed_out(kT0 + kSct));
}

void the_producer_is_timed_out_1_us_after_sct(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0, 0U);
  assert_true(rx.timed_out(kT0 + kSct + 1U));
}

void a_producer_never_heard_times_out_sct_after_the_reset(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  assert_false(rx.timed_out(kT0 + kSct));
  assert_true(rx.timed_out(kT0 + kSct + 1U));
}

void an_sct_outage_is_counted_once(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0, 0U);
  // Counted in the diagnostics, not reported as a rejected pair: there is none.
  assert_int_equal(rx.poll(kT0 + kSct + 1U).kind, canp::PairEvent::Kind::kNone);
  assert_int_equal(rx.poll(kT0 + kSct + 5000U).kind, canp::PairEvent::Kind::kNone);
  assert_int_equal(rx.diagnostics().count(Rejection::kSctTimeout), 1U);
}

void an_accepted_pair_ends_the_outage(void** /*state*/) {
  canp::SrdoReceiver rx = axis1();
  (void)feed(rx, encoder_pair(1U, 7U), kT0, 0U);
  const std::uint64_t late = kT0 + kSct + 3000U;
  const canp::PairEvent e = feed(rx, encoder_pair(1U, 8U), late, 0U);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(Kind::kAccepted));
  assert_int_equal(rx.diagnostics().count(Rejection::kSctTimeout), 1U);
  assert_false(rx.timed_out(late + kSct));
}

void a_refused_configuration_rejects_everything_and_is_timed_out(void** /*state*/) {
  canp::SrdoReceiver rx;
  assert_false(rx.configure(canp::SrdoConfig{0x103U, 1U, kSrvt, kSct}, kT0));
  assert_false(rx.owns(0x103U));
  assert_true(rx.timed_out(kT0));
}

void every_rejection_cause_has_its_own_name(void** /*state*/) {
  for (std::size_t i = 0U; i < canp::kRejectionCount; ++i) {
    for (std::size_t j = i + 1U; j < canp::kRejectionCount; ++j) {
      assert_string_not_equal(canp::rejection_name(static_cast<Rejection>(i)),
                              canp::rejection_name(static_cast<Rejection>(j)));
    }
  }
}

// -- the router -------------------------------------------------------------

void the_router_counts_an_unknown_cob_id(void** /*state*/) {
  canp::SrdoRouter r;
  assert_true(canp::add_plc_inputs(r, kSrvt, kSct, kT0));
  const canp::RoutedEvent e = r.on_frame(testframes::frame(0x200U, "00"), kT0);
  assert_int_equal(e.index, canp::kNoSrdo);
  expect_rejected(e.event, Rejection::kUnknownCobId);
  assert_int_equal(r.unknown_cob_ids(), 1U);
}

void the_router_treats_an_extended_id_as_unknown(void** /*state*/) {
  canp::SrdoRouter r;
  assert_true(canp::add_plc_inputs(r, kSrvt, kSct, kT0));
  hal::CanFrame f = encoder_pair(1U, 1U).normal;
  f.flags = hal::kFlagExtended;
  assert_int_equal(r.on_frame(f, kT0).index, canp::kNoSrdo);
}

void the_router_counts_error_frames_apart(void** /*state*/) {
  canp::SrdoRouter r;
  assert_true(canp::add_plc_inputs(r, kSrvt, kSct, kT0));
  hal::CanFrame f;
  f.flags = hal::kFlagError;
  f.id = 0x40U;  // bus-off class
  (void)r.on_frame(f, kT0);
  assert_int_equal(r.error_frames(), 1U);
  assert_int_equal(r.unknown_cob_ids(), 0U);
}

void the_router_sends_each_axis_to_its_receiver(void** /*state*/) {
  canp::SrdoRouter r;
  assert_true(canp::add_plc_inputs(r, kSrvt, kSct, kT0));
  for (std::size_t axis = 1U; axis <= 6U; ++axis) {
    const canp::FramePair p = encoder_pair(axis, 3U);
    (void)r.on_frame(p.normal, kT0);
    const canp::RoutedEvent e = r.on_frame(p.inverted, kT0 + 1U);
    assert_int_equal(e.index, axis - 1U);
    assert_int_equal(static_cast<int>(e.event.kind), static_cast<int>(Kind::kAccepted));
  }
}

void the_router_poll_counts_the_halves_it_expired(void** /*state*/) {
  canp::SrdoRouter r;
  assert_true(canp::add_plc_inputs(r, kSrvt, kSct, kT0));
  (void)r.on_frame(encoder_pair(1U, 3U).normal, kT0);
  (void)r.on_frame(encoder_pair(1U, 4U).normal, kT0 + 5U);  // axis 1: two halves wait
  (void)r.on_frame(encoder_pair(4U, 3U).inverted, kT0 + 10U);
  assert_int_equal(r.poll(kT0 + kSrvt), 0U);
  assert_int_equal(r.poll(kT0 + kSrvt + 11U), 3U);  // all 1 us or more past SRVT
  assert_int_equal(r.poll(kT0 + kSrvt + 20U), 0U);  // each expires once
}

void the_router_refuses_overlapping_receivers(void** /*state*/) {
  canp::SrdoRouter r;
  assert_true(r.add(canp::SrdoConfig{0x103U, 8U, kSrvt, kSct}, kT0));
  assert_false(r.add(canp::SrdoConfig{0x104U, 8U, kSrvt, kSct}, kT0));
  assert_false(r.add(canp::SrdoConfig{0x102U, 8U, kSrvt, kSct}, kT0));
}

void the_router_holds_at_most_eight_receivers(void** /*state*/) {
  canp::SrdoRouter r;
  for (std::uint16_t i = 0U; i < 8U; ++i) {
    assert_true(
        r.add(canp::SrdoConfig{static_cast<std::uint16_t>(0x201U + 2U * i), 8U, kSrvt, kSct}, kT0));
  }
  assert_false(r.add(canp::SrdoConfig{0x301U, 8U, kSrvt, kSct}, kT0));
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_valid_pair_normal_first_is_accepted),
      cmocka_unit_test(a_valid_pair_inverted_first_is_accepted),
      cmocka_unit_test(the_accepted_payload_is_the_normal_frame),
      cmocka_unit_test(a_lone_half_produces_no_event),
      cmocka_unit_test(a_normal_frame_of_the_wrong_dlc_is_rejected),
      cmocka_unit_test(an_inverted_frame_of_the_wrong_dlc_rejects_the_pair),
      cmocka_unit_test(a_remote_frame_on_the_cob_id_is_rejected_as_wrong_format),
      cmocka_unit_test(a_frame_with_any_flag_is_no_classic_frame_and_is_rejected),
      cmocka_unit_test(an_fd_frame_on_the_cob_id_is_rejected_as_wrong_format),
      cmocka_unit_test(a_frame_whose_dlc_code_is_above_8_is_rejected_as_wrong_format),
      cmocka_unit_test(a_pair_whose_bytes_are_not_inverted_is_rejected),
      cmocka_unit_test(a_pair_with_a_wrong_crc_is_rejected),
      cmocka_unit_test(a_crc_made_for_another_cob_id_is_rejected),
      cmocka_unit_test(the_first_pair_is_accepted_with_any_counter),
      cmocka_unit_test(the_next_counter_is_accepted),
      cmocka_unit_test(the_counter_wraps_from_255_to_0),
      cmocka_unit_test(a_repeated_counter_is_rejected),
      cmocka_unit_test(a_skipped_counter_is_rejected),
      cmocka_unit_test(an_older_counter_is_rejected_as_skipped),
      cmocka_unit_test(a_rejected_counter_does_not_move_the_sequence),
      cmocka_unit_test(a_reset_accepts_any_counter_again),
      cmocka_unit_test(only_a_pair_that_follows_the_counter_last_taken_is_in_sequence),
      cmocka_unit_test(
          a_pair_refused_for_its_content_after_a_reset_still_sets_the_counter_for_the_next),
      cmocka_unit_test(halves_exactly_srvt_apart_are_accepted),
      cmocka_unit_test(halves_1_us_more_than_srvt_apart_are_rejected),
      cmocka_unit_test(a_frame_after_a_half_expired_says_so),
      cmocka_unit_test(a_frame_within_srvt_of_the_waiting_half_reports_no_expiry),
      cmocka_unit_test(a_waiting_half_expires_on_poll_1_us_after_srvt),
      cmocka_unit_test(a_half_waiting_exactly_srvt_is_not_due_and_1_us_more_is),
      cmocka_unit_test(an_sct_outage_is_due_once_until_poll_counts_it),
      cmocka_unit_test(the_same_half_twice_within_srvt_is_a_duplicate),
      cmocka_unit_test(the_interleaved_halves_of_two_cycles_are_two_accepted_pairs),
      cmocka_unit_test(interleaved_halves_inverted_first_are_two_accepted_pairs),
      cmocka_unit_test(a_later_cycles_pair_completed_first_is_judged_by_its_counter),
      cmocka_unit_test(a_half_inverting_no_waiting_half_is_rejected_with_the_oldest),
      cmocka_unit_test(each_waiting_half_expires_1_us_after_its_own_srvt),
      cmocka_unit_test(halves_expiring_in_one_poll_are_each_counted),
      cmocka_unit_test(a_half_beyond_the_waiting_capacity_discards_the_oldest),
      cmocka_unit_test(a_copy_of_one_of_several_waiting_halves_is_a_duplicate),
      cmocka_unit_test(a_copy_at_full_capacity_is_a_duplicate_not_an_overflow),
      cmocka_unit_test(a_genuine_half_whose_waiting_partner_went_with_a_stray_half_waits_alone),
      cmocka_unit_test(the_srvt_expiry_of_a_half_received_at_the_end_of_the_clock_saturates),
      cmocka_unit_test(a_malformed_frame_discards_every_waiting_half),
      cmocka_unit_test(an_invalid_handle_content_is_rejected_and_the_sequence_moves_on),
      cmocka_unit_test(the_producer_is_not_timed_out_exactly_sct_after_the_last_pair),
      cmocka_unit_test(the_producer_is_timed_out_1_us_after_sct),
      cmocka_unit_test(a_producer_never_heard_times_out_sct_after_the_reset),
      cmocka_unit_test(an_sct_outage_is_counted_once),
      cmocka_unit_test(an_accepted_pair_ends_the_outage),
      cmocka_unit_test(a_refused_configuration_rejects_everything_and_is_timed_out),
      cmocka_unit_test(every_rejection_cause_has_its_own_name),
      cmocka_unit_test(the_router_counts_an_unknown_cob_id),
      cmocka_unit_test(the_router_treats_an_extended_id_as_unknown),
      cmocka_unit_test(the_router_counts_error_frames_apart),
      cmocka_unit_test(the_router_sends_each_axis_to_its_receiver),
      cmocka_unit_test(the_router_poll_counts_the_halves_it_expired),
      cmocka_unit_test(the_router_refuses_overlapping_receivers),
      cmocka_unit_test(the_router_holds_at_most_eight_receivers),
  };
  return cmocka_run_group_tests_name("SRDO pair receiver", tests, nullptr, nullptr);
}

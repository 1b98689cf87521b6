/**
 * @file test_sto_drive.cpp
 * @brief The drives' STO logic, rule by rule of can_protocol/ICD.md: torque
 * only while a valid STO pair with 0xA5 not older than SCT is held; no pair,
 * 0x00 or another command, a missing half, a wrong inversion, a wrong CRC or
 * counter, a wrong DLC, an undefined state byte, an SCT timeout all mean
 * torque off; after a timeout the receiver resynchronises, and the first pair
 * after power-up or a resynchronisation only sets the counter.
 */
#include "can_protocol/icd.hpp"
#include "firmware/tools/sto_drive.hpp"
#include "tests/support/cmocka.hpp"

namespace {

constexpr std::uint32_t kSrvt_us = 2000U;
constexpr std::uint32_t kSct_us = 10000U;
constexpr std::uint64_t kT0 = 1000000U;

constexpr std::uint8_t kRun = canp::state_byte(canp::PlcState::kRun);
constexpr std::uint8_t kTripped = canp::state_byte(canp::PlcState::kTripped);

canp::FramePair sto(std::uint8_t command, std::uint8_t counter, std::uint8_t state = kRun) {
  canp::FramePair p;
  canp::encode_sto(canp::StoSample{command, state, counter}, p);
  return p;
}

/// A drive fed with pair @p p: normal at @p t, inverted 50 us later.
void feed(canp::StoDrive& d, const canp::FramePair& p, std::uint64_t t) {
  d.on_frame(p.normal, t);
  d.on_frame(p.inverted, t + 50U);
  d.advance_to(t + 50U);
}

/// A drive just powered up: it holds no pair, its receiver takes any counter.
canp::StoDrive powered_up() {
  canp::StoDrive d;
  assert_true(d.configure(kSrvt_us, kSct_us, kT0 - 8000U));
  return d;
}

/// A drive in step with the PLC: it took the start-up pair with counter 0.
canp::StoDrive fresh() {
  canp::StoDrive d = powered_up();
  feed(d, sto(canp::kSafeTorqueOff, 0U, canp::state_byte(canp::PlcState::kStartup)), kT0 - 4000U);
  (void)d.take_changes();
  return d;
}

void without_any_pair_torque_is_off(void** /*state*/) {
  canp::StoDrive d = powered_up();
  d.advance_to(kT0 + 5000U);
  assert_false(d.torque_permitted());
  assert_false(d.last_pair().valid);
}

void a_valid_pair_with_a5_permits_torque(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  assert_true(d.torque_permitted());
  assert_int_equal(d.last_pair().sample.state, kRun);
  assert_int_equal(d.last_pair().sample.counter, 1U);
  const canp::TorqueChanges c = d.take_changes();
  assert_true(c.went_on);
  assert_int_equal(c.last_on_us, kT0 + 1050U);
}

void the_inverted_frame_may_come_first(void** /*state*/) {
  canp::StoDrive d = fresh();
  const canp::FramePair p = sto(canp::kTorquePermitted, 1U);
  d.on_frame(p.inverted, kT0 + 100U);
  d.on_frame(p.normal, kT0 + 300U);
  assert_true(d.torque_permitted());
}

void a_pair_with_00_takes_torque_off(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  (void)d.take_changes();
  feed(d, sto(canp::kSafeTorqueOff, 2U, kTripped), kT0 + 5000U);
  assert_false(d.torque_permitted());
  assert_int_equal(d.last_pair().sample.state, kTripped);
  const canp::TorqueChanges c = d.take_changes();
  assert_true(c.went_off);
  assert_int_equal(c.first_off_us, kT0 + 5050U);
}

void any_command_but_a5_takes_torque_off(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  feed(d, sto(0x5AU, 2U), kT0 + 5000U);
  assert_false(d.torque_permitted());
}

void a_normal_frame_without_its_partner_is_rejected_after_srvt(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  (void)d.take_changes();
  const canp::FramePair p = sto(canp::kTorquePermitted, 2U);
  d.on_frame(p.normal, kT0 + 5000U);
  d.advance_to(kT0 + 5000U + kSrvt_us);  // exactly SRVT: still waiting, still the old pair
  assert_true(d.torque_permitted());
  d.advance_to(kT0 + 8000U);
  assert_false(d.torque_permitted());
  const canp::TorqueChanges c = d.take_changes();
  assert_int_equal(c.first_off_us, kT0 + 5000U + kSrvt_us + 1U);
  assert_int_equal(d.receiver().diagnostics().count(canp::Rejection::kSrvtTimeout), 1U);
}

void the_channels_halves_of_two_cycles_back_to_back_keep_torque_on(void** /*state*/) {
  // After a stall channel A sends its halves of two cycles before channel
  // B's: two valid pairs, torque stays on, nothing is rejected.
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0);
  const canp::FramePair p6 = sto(canp::kTorquePermitted, 2U);
  const canp::FramePair p7 = sto(canp::kTorquePermitted, 3U);
  d.on_frame(p6.normal, kT0 + 4000U);
  d.on_frame(p7.normal, kT0 + 4200U);
  d.on_frame(p6.inverted, kT0 + 4400U);
  d.on_frame(p7.inverted, kT0 + 4500U);
  d.advance_to(kT0 + 4500U + kSrvt_us + 1U);
  assert_true(d.torque_permitted());
  assert_int_equal(d.last_pair().sample.counter, 3U);
  assert_int_equal(d.stats().torque_losses, 0U);
}

void each_half_left_waiting_takes_torque_off_at_its_own_srvt(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0);
  d.on_frame(sto(canp::kTorquePermitted, 2U).normal, kT0 + 1000U);
  d.on_frame(sto(canp::kTorquePermitted, 3U).normal, kT0 + 1500U);
  const auto expired = [&d]() {
    return d.receiver().diagnostics().count(canp::Rejection::kSrvtTimeout);
  };
  d.advance_to(kT0 + 1000U + kSrvt_us);
  assert_true(d.torque_permitted());
  d.advance_to(kT0 + 1000U + kSrvt_us + 1U);
  assert_false(d.torque_permitted());
  assert_int_equal(d.stats().first_loss_us, kT0 + 1000U + kSrvt_us + 1U);
  assert_int_equal(expired(), 1U);
  d.advance_to(kT0 + 1500U + kSrvt_us);
  assert_int_equal(expired(), 1U);
  d.advance_to(kT0 + 1500U + kSrvt_us + 1U);
  assert_int_equal(expired(), 2U);
}

void a_wrong_inversion_takes_torque_off(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  canp::FramePair p = sto(canp::kTorquePermitted, 2U);
  p.inverted.data[1] ^= 0x01U;
  feed(d, p, kT0 + 5000U);
  assert_false(d.torque_permitted());
  assert_int_equal(d.receiver().diagnostics().count(canp::Rejection::kNotInverted), 1U);
}

void a_wrong_crc_takes_torque_off(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  canp::FramePair p = sto(canp::kTorquePermitted, 2U);
  p.normal.data[3] ^= 0x10U;
  p.inverted = canp::invert(p.normal);
  feed(d, p, kT0 + 5000U);
  assert_false(d.torque_permitted());
  assert_int_equal(d.receiver().diagnostics().count(canp::Rejection::kCrc), 1U);
}

void a_skipped_or_repeated_counter_takes_torque_off_until_the_right_one(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  feed(d, sto(canp::kTorquePermitted, 3U), kT0 + 5000U);  // 2 skipped
  assert_false(d.torque_permitted());
  feed(d, sto(canp::kTorquePermitted, 2U), kT0 + 6000U);  // the sequence did not move
  assert_true(d.torque_permitted());
  feed(d, sto(canp::kTorquePermitted, 2U), kT0 + 7000U);  // repeated
  assert_false(d.torque_permitted());
}

void a_wrong_dlc_takes_torque_off(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  canp::FramePair p = sto(canp::kTorquePermitted, 2U);
  p.normal.len = 5U;
  feed(d, p, kT0 + 5000U);
  assert_false(d.torque_permitted());
}

void an_undefined_state_byte_takes_torque_off(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  feed(d, sto(canp::kTorquePermitted, 2U, 4U), kT0 + 5000U);
  assert_false(d.torque_permitted());
  assert_int_equal(d.receiver().diagnostics().count(canp::Rejection::kInvalidContent), 1U);
}

void a_pair_older_than_sct_takes_torque_off_and_the_receiver_resynchronises(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  (void)d.take_changes();
  const std::uint64_t accepted = kT0 + 1050U;
  d.advance_to(accepted + kSct_us);  // exactly SCT old: not yet a timeout
  assert_true(d.torque_permitted());
  d.advance_to(accepted + kSct_us + 1U);
  assert_false(d.torque_permitted());
  assert_int_equal(d.take_changes().first_off_us, accepted + kSct_us + 1U);
  assert_int_equal(d.stats().timeouts, 1U);
  // After the reset any counter is accepted: the PLC's 200 after our 1. That
  // pair only sets the counter; torque comes with the next one in sequence.
  feed(d, sto(canp::kTorquePermitted, 200U), accepted + kSct_us + 3000U);
  assert_int_equal(d.stats().accepted, 3U);
  assert_false(d.torque_permitted());
  feed(d, sto(canp::kTorquePermitted, 201U), accepted + kSct_us + 7000U);
  assert_true(d.torque_permitted());
}

void the_first_pair_after_power_up_only_sets_the_counter(void** /*state*/) {
  canp::StoDrive d = powered_up();
  feed(d, sto(canp::kTorquePermitted, 7U), kT0);
  assert_true(d.last_pair().valid);
  assert_false(d.torque_permitted());
  feed(d, sto(canp::kTorquePermitted, 8U), kT0 + 4000U);
  assert_true(d.torque_permitted());
}

void a_sender_stuck_on_its_last_a5_pair_never_releases_torque_again(void** /*state*/) {
  // Every repetition is rejected; each SCT timeout resynchronises the
  // receiver, and the repetition it then accepts must not count as fresh.
  canp::StoDrive d = fresh();
  const canp::FramePair stuck = sto(canp::kTorquePermitted, 1U);
  feed(d, stuck, kT0);
  assert_true(d.torque_permitted());
  for (std::uint64_t k = 1U; k <= 50U; ++k) {
    feed(d, stuck, kT0 + k * 4000U);
    assert_false(d.torque_permitted());
  }
  assert_true(d.stats().timeouts >= 5U);
  assert_true(d.stats().accepted >= 7U);  // the start-up pair, the first, one after each timeout
  assert_int_equal(d.stats().torque_offs, 1U);
}

void a_timeout_that_takes_torque_off_is_counted_as_lost_with_its_time(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  const std::uint64_t accepted = kT0 + 1050U;
  d.advance_to(accepted + kSct_us + 1U);
  assert_int_equal(d.stats().torque_losses, 1U);
  assert_int_equal(d.stats().first_loss_us, accepted + kSct_us + 1U);
  assert_string_equal(d.stats().first_loss_cause, "sct_timeout");
}

void a_rejected_pair_that_takes_torque_off_is_counted_as_lost_with_its_cause(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  feed(d, sto(canp::kTorquePermitted, 3U), kT0 + 5000U);  // counter 2 skipped
  assert_false(d.torque_permitted());
  assert_int_equal(d.stats().torque_losses, 1U);
  assert_string_equal(d.stats().first_loss_cause, "counter_skipped");
}

void a_commanded_torque_off_is_no_loss(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  feed(d, sto(canp::kSafeTorqueOff, 2U), kT0 + 5000U);
  assert_false(d.torque_permitted());
  assert_int_equal(d.stats().torque_losses, 0U);
}

void a_timeout_while_torque_is_already_off_is_no_loss(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kSafeTorqueOff, 1U), kT0 + 1000U);
  d.advance_to(kT0 + 1050U + kSct_us + 1U);
  assert_int_equal(d.stats().timeouts, 1U);
  assert_int_equal(d.stats().torque_losses, 0U);
}

void frames_of_other_objects_are_ignored(void** /*state*/) {
  canp::StoDrive d = fresh();
  feed(d, sto(canp::kTorquePermitted, 1U), kT0 + 1000U);
  canp::FramePair enc;
  assert_true(canp::encode_encoder(1U, canp::EncoderSample{0, 0, 5U}, enc));
  d.on_frame(enc.normal, kT0 + 2000U);
  d.on_frame(enc.inverted, kT0 + 2010U);
  assert_true(d.torque_permitted());
  assert_int_equal(d.stats().rejected, 0U);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(without_any_pair_torque_is_off),
      cmocka_unit_test(a_valid_pair_with_a5_permits_torque),
      cmocka_unit_test(the_inverted_frame_may_come_first),
      cmocka_unit_test(a_pair_with_00_takes_torque_off),
      cmocka_unit_test(any_command_but_a5_takes_torque_off),
      cmocka_unit_test(a_normal_frame_without_its_partner_is_rejected_after_srvt),
      cmocka_unit_test(the_channels_halves_of_two_cycles_back_to_back_keep_torque_on),
      cmocka_unit_test(each_half_left_waiting_takes_torque_off_at_its_own_srvt),
      cmocka_unit_test(a_wrong_inversion_takes_torque_off),
      cmocka_unit_test(a_wrong_crc_takes_torque_off),
      cmocka_unit_test(a_skipped_or_repeated_counter_takes_torque_off_until_the_right_one),
      cmocka_unit_test(a_wrong_dlc_takes_torque_off),
      cmocka_unit_test(an_undefined_state_byte_takes_torque_off),
      cmocka_unit_test(a_pair_older_than_sct_takes_torque_off_and_the_receiver_resynchronises),
      cmocka_unit_test(the_first_pair_after_power_up_only_sets_the_counter),
      cmocka_unit_test(a_sender_stuck_on_its_last_a5_pair_never_releases_torque_again),
      cmocka_unit_test(a_timeout_that_takes_torque_off_is_counted_as_lost_with_its_time),
      cmocka_unit_test(a_rejected_pair_that_takes_torque_off_is_counted_as_lost_with_its_cause),
      cmocka_unit_test(a_commanded_torque_off_is_no_loss),
      cmocka_unit_test(a_timeout_while_torque_is_already_off_is_no_loss),
      cmocka_unit_test(frames_of_other_objects_are_ignored),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

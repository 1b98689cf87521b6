/**
 * @file test_link.cpp
 * @brief The internal-link verdict frame (can_protocol/ICD.md, 0x181/0x182):
 * round trip, and each reason a frame is refused.
 */
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <utility>

#include "can_protocol/crc8.hpp"
#include "can_protocol/link.hpp"
#include "tests/support/cmocka.hpp"

namespace {

constexpr int kAccepted = -1;

canp::LinkVerdict sample() {
  canp::LinkVerdict v;
  v.counter = 200U;
  v.bits = canp::kVerdictAllSafe;
  v.state = canp::state_byte(canp::PlcState::kRun);
  v.wants_torque = true;
  v.signature = 0x8B46580EU;
  return v;
}

/// The decoder's answer as a number: kAccepted, or the LinkFault.
int fault_of(bool from_a, const hal::CanFrame& f) {
  const auto decoded = canp::decode_link_verdict(from_a, f);
  return decoded ? kAccepted : static_cast<int>(decoded.error());
}

void a_verdict_of_channel_a_round_trips_on_0x181(void** /*state*/) {
  const hal::CanFrame f = canp::encode_link_verdict(true, sample());
  assert_int_equal(f.id, 0x181U);
  const auto out = canp::decode_link_verdict(true, f);
  assert_true(out.has_value());
  assert_int_equal(out.value().counter, 200U);
  assert_int_equal(out.value().bits, canp::kVerdictAllSafe);
  assert_int_equal(out.value().state, canp::state_byte(canp::PlcState::kRun));
  assert_int_equal(out.value().signature, 0x8B46580EU);
  assert_true(out.value().wants_torque);
}

void every_plc_state_round_trips_in_its_two_bits(void** /*state*/) {
  for (const canp::PlcState s : {canp::PlcState::kRun, canp::PlcState::kTripped,
                                 canp::PlcState::kFault, canp::PlcState::kStartup}) {
    canp::LinkVerdict v = sample();
    v.state = canp::state_byte(s);
    const auto out = canp::decode_link_verdict(false, canp::encode_link_verdict(false, v));
    assert_true(out.has_value());
    assert_int_equal(out.value().state, canp::state_byte(s));
  }
}

void the_verdict_bits_are_the_icds_bits_0_to_6(void** /*state*/) {
  // can_protocol/ICD.md, internal link, byte 1.
  assert_int_equal(canp::kVerdictTcp, 0x01U);
  assert_int_equal(canp::kVerdictJointVel, 0x02U);
  assert_int_equal(canp::kVerdictJointAcc, 0x04U);
  assert_int_equal(canp::kVerdictRelDist, 0x08U);
  assert_int_equal(canp::kVerdictRelVel, 0x10U);
  assert_int_equal(canp::kVerdictInputs, 0x20U);
  assert_int_equal(canp::kVerdictHandle, 0x40U);
  assert_int_equal(canp::kVerdictAllSafe, 0x7FU);
}

void a_verdict_taken_for_the_other_channels_is_refused_by_its_id(void** /*state*/) {
  const hal::CanFrame f = canp::encode_link_verdict(true, sample());
  assert_int_equal(fault_of(false, f), static_cast<int>(canp::LinkFault::kWrongId));
}

void a_verdict_with_one_bit_flipped_is_refused(void** /*state*/) {
  for (unsigned bit = 0U; bit < 64U; ++bit) {
    hal::CanFrame f = canp::encode_link_verdict(false, sample());
    f.data[bit / 8U] = static_cast<std::uint8_t>(f.data[bit / 8U] ^ (1U << (bit % 8U)));
    assert_int_not_equal(fault_of(false, f), kAccepted);
  }
}

void a_verdict_with_a_reserved_bit_set_is_refused_as_bad_content(void** /*state*/) {
  for (const auto& [byte, mask] :
       {std::pair<std::size_t, std::uint8_t>{1U, 0x80U}, {2U, 0x08U}, {2U, 0x80U}}) {
    hal::CanFrame f = canp::encode_link_verdict(true, sample());
    f.data[byte] = static_cast<std::uint8_t>(f.data[byte] | mask);
    f.data[7] = canp::icd_crc(static_cast<std::uint16_t>(f.id), f.data.data(), 7U);
    assert_int_equal(fault_of(true, f), static_cast<int>(canp::LinkFault::kBadContent));
  }
}

void a_verdict_of_the_wrong_length_is_refused(void** /*state*/) {
  hal::CanFrame f = canp::encode_link_verdict(true, sample());
  f.len = 7U;
  assert_int_equal(fault_of(true, f), static_cast<int>(canp::LinkFault::kWrongDlc));
}

void a_verdict_frame_with_any_flag_is_refused_as_wrong_format(void** /*state*/) {
  const std::uint8_t flags[] = {hal::kFlagExtended, hal::kFlagRemote, hal::kFlagFd, hal::kFlagFdBrs,
                                0x80U};
  for (const std::uint8_t fl : flags) {
    hal::CanFrame f = canp::encode_link_verdict(true, sample());
    f.flags = fl;
    assert_int_equal(fault_of(true, f), static_cast<int>(canp::LinkFault::kWrongFormat));
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_verdict_of_channel_a_round_trips_on_0x181),
      cmocka_unit_test(every_plc_state_round_trips_in_its_two_bits),
      cmocka_unit_test(the_verdict_bits_are_the_icds_bits_0_to_6),
      cmocka_unit_test(a_verdict_taken_for_the_other_channels_is_refused_by_its_id),
      cmocka_unit_test(a_verdict_with_one_bit_flipped_is_refused),
      cmocka_unit_test(a_verdict_with_a_reserved_bit_set_is_refused_as_bad_content),
      cmocka_unit_test(a_verdict_of_the_wrong_length_is_refused),
      cmocka_unit_test(a_verdict_frame_with_any_flag_is_refused_as_wrong_format),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

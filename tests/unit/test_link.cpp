/**
 * @file test_link.cpp
 * @brief The internal-link verdict frame (can_protocol/ICD.md, 0x181/0x182):
 * round trip, and each reason a frame is refused.
 */
#include "can_protocol/link.hpp"
#include "tests/support/cmocka.hpp"

namespace {

canp::LinkVerdict sample() {
  canp::LinkVerdict v;
  v.counter = 200U;
  v.bits = canp::kVerdictAllSafe;
  v.state = 0U;
  v.wants_torque = true;
  v.signature = 0x8B46580EU;
  return v;
}

void a_verdict_of_channel_a_round_trips_on_0x181(void** /*state*/) {
  const hal::CanFrame f = canp::encode_link_verdict(true, sample());
  assert_int_equal(f.id, 0x181U);
  canp::LinkVerdict out;
  assert_int_equal(static_cast<int>(canp::decode_link_verdict(true, f, out)),
                   static_cast<int>(canp::LinkFault::kNone));
  assert_int_equal(out.counter, 200U);
  assert_int_equal(out.bits, canp::kVerdictAllSafe);
  assert_int_equal(out.signature, 0x8B46580EU);
  assert_true(out.wants_torque);
}

void a_verdict_taken_for_the_other_channels_is_refused_by_its_id(void** /*state*/) {
  const hal::CanFrame f = canp::encode_link_verdict(true, sample());
  canp::LinkVerdict out;
  assert_int_equal(static_cast<int>(canp::decode_link_verdict(false, f, out)),
                   static_cast<int>(canp::LinkFault::kWrongId));
}

void a_verdict_with_one_bit_flipped_is_refused(void** /*state*/) {
  for (unsigned bit = 0U; bit < 64U; ++bit) {
    hal::CanFrame f = canp::encode_link_verdict(false, sample());
    f.data[bit / 8U] = static_cast<std::uint8_t>(f.data[bit / 8U] ^ (1U << (bit % 8U)));
    canp::LinkVerdict out;
    assert_int_not_equal(static_cast<int>(canp::decode_link_verdict(false, f, out)),
                         static_cast<int>(canp::LinkFault::kNone));
  }
}

void a_verdict_of_the_wrong_length_is_refused(void** /*state*/) {
  hal::CanFrame f = canp::encode_link_verdict(true, sample());
  f.len = 7U;
  canp::LinkVerdict out;
  assert_int_equal(static_cast<int>(canp::decode_link_verdict(true, f, out)),
                   static_cast<int>(canp::LinkFault::kWrongDlc));
}

void a_verdict_frame_with_any_flag_is_refused_as_wrong_format(void** /*state*/) {
  const std::uint8_t flags[] = {hal::kFlagExtended, hal::kFlagRemote, hal::kFlagFd, hal::kFlagFdBrs,
                                0x80U};
  for (const std::uint8_t fl : flags) {
    hal::CanFrame f = canp::encode_link_verdict(true, sample());
    f.flags = fl;
    canp::LinkVerdict out;
    assert_int_equal(static_cast<int>(canp::decode_link_verdict(true, f, out)),
                     static_cast<int>(canp::LinkFault::kWrongFormat));
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_verdict_of_channel_a_round_trips_on_0x181),
      cmocka_unit_test(a_verdict_taken_for_the_other_channels_is_refused_by_its_id),
      cmocka_unit_test(a_verdict_with_one_bit_flipped_is_refused),
      cmocka_unit_test(a_verdict_of_the_wrong_length_is_refused),
      cmocka_unit_test(a_verdict_frame_with_any_flag_is_refused_as_wrong_format),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

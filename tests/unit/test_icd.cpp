/**
 * @file test_icd.cpp
 * @brief The ICD frames to the byte: the example, round trips, CRC-8, content rules.
 */
#include <cstdio>
#include <random>

#include "can_protocol/crc8.hpp"
#include "can_protocol/icd.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/frames.hpp"

namespace {

using testframes::frame;

void crc8_autosar_gives_its_check_value(void** /*state*/) {
  const auto* s = reinterpret_cast<const std::uint8_t*>("123456789");
  assert_int_equal(canp::crc8_autosar(s, 9U), 0xDFU);
}

void crc8_of_nothing_is_init_xor_out(void** /*state*/) {
  assert_int_equal(canp::crc8_autosar(nullptr, 0U), 0x00U);
}

void icd_crc_covers_the_cob_id_low_byte_first(void** /*state*/) {
  const std::uint8_t p[] = {0x00U, 0x01U, 0x07U};
  const std::uint8_t with_id[] = {0x0FU, 0x01U, 0x00U, 0x01U, 0x07U};
  assert_int_equal(canp::icd_crc(0x10FU, p, 3U), canp::crc8_autosar(with_id, 5U));
}

void the_icd_encoder_example_encodes_to_its_bytes(void** /*state*/) {
  canp::FramePair pair;
  assert_true(canp::encode_encoder(1U, canp::EncoderSample{1570796, -1234, 7U}, pair));
  assert_true(hal::same_frame(pair.normal, frame(0x103U, "ECF717002EFB07EC")));
  assert_true(hal::same_frame(pair.inverted, frame(0x104U, "1308E8FFD104F813")));
}

void the_icd_encoder_example_decodes_to_its_values(void** /*state*/) {
  const hal::CanFrame f = frame(0x103U, "ECF717002EFB07EC");
  const canp::EncoderSample s = canp::decode_encoder(f.data.data());
  assert_int_equal(s.position_urad, 1570796);
  assert_int_equal(s.velocity_mrad_s, -1234);
  assert_int_equal(s.counter, 7U);
}

void encoder_cob_ids_are_0x103_plus_two_per_axis(void** /*state*/) {
  assert_int_equal(canp::encoder_cob_id(1U), 0x103U);
  assert_int_equal(canp::encoder_cob_id(6U), 0x10DU);
  assert_int_equal(canp::encoder_cob_id(0U), 0U);
  assert_int_equal(canp::encoder_cob_id(7U), 0U);
}

void an_axis_outside_1_to_6_is_not_encoded(void** /*state*/) {
  canp::FramePair pair;
  assert_false(canp::encode_encoder(0U, canp::EncoderSample{}, pair));
  assert_false(canp::encode_encoder(7U, canp::EncoderSample{}, pair));
}

void encoder_samples_round_trip_at_the_extremes_of_their_ranges(void** /*state*/) {
  const std::int32_t positions[] = {INT32_MIN, -1, 0, 1, INT32_MAX};
  const std::int16_t velocities[] = {INT16_MIN, -1, 0, 1, INT16_MAX};
  for (const std::int32_t p : positions) {
    for (const std::int16_t v : velocities) {
      canp::FramePair pair;
      assert_true(canp::encode_encoder(6U, canp::EncoderSample{p, v, 255U}, pair));
      const canp::EncoderSample s = canp::decode_encoder(pair.normal.data.data());
      assert_int_equal(s.position_urad, p);
      assert_int_equal(s.velocity_mrad_s, v);
      assert_int_equal(s.counter, 255U);
    }
  }
}

void the_handle_frame_has_its_icd_layout(void** /*state*/) {
  canp::FramePair pair;
  canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, true, 9U}, pair);
  assert_int_equal(pair.normal.id, 0x10FU);
  assert_int_equal(pair.normal.len, 4U);
  assert_int_equal(pair.normal.data[0], 0x01U);
  assert_int_equal(pair.normal.data[1], 0x03U);
  assert_int_equal(pair.normal.data[2], 9U);
  assert_int_equal(pair.normal.data[3], canp::icd_crc(0x10FU, pair.normal.data.data(), 3U));
  assert_int_equal(pair.inverted.id, 0x110U);
}

void handle_samples_round_trip(void** /*state*/) {
  const canp::Enabling states[] = {canp::Enabling::kReleased, canp::Enabling::kEnabled,
                                   canp::Enabling::kPanic};
  for (const canp::Enabling e : states) {
    for (int bits = 0; bits < 4; ++bits) {
      const canp::HandleSample in{e, (bits & 1) != 0, (bits & 2) != 0, 200U};
      canp::FramePair pair;
      canp::encode_handle(in, pair);
      const auto decoded = canp::decode_handle(pair.normal.data.data());
      assert_true(decoded.has_value());
      const canp::HandleSample& out = decoded.value();
      assert_int_equal(static_cast<int>(out.enabling), static_cast<int>(in.enabling));
      assert_int_equal(out.estop_healthy, in.estop_healthy);
      assert_int_equal(out.reset_pressed, in.reset_pressed);
      assert_int_equal(out.counter, 200U);
    }
  }
}

void an_enabling_byte_other_than_0_1_2_is_invalid_as_undefined_enabling(void** /*state*/) {
  for (int v = 3; v < 256; ++v) {
    const std::uint8_t p[] = {static_cast<std::uint8_t>(v), 0x01U, 0U, 0U};
    const auto decoded = canp::decode_handle(p);
    assert_false(decoded.has_value());
    assert_int_equal(static_cast<int>(decoded.error()),
                     static_cast<int>(canp::HandleFault::kUndefinedEnabling));
    assert_false(canp::content_valid(canp::kHandleCobId, p));
  }
}

void a_reserved_handle_bit_set_is_invalid_as_a_reserved_bit(void** /*state*/) {
  for (unsigned bit = 2U; bit < 8U; ++bit) {
    const std::uint8_t p[] = {0x01U, static_cast<std::uint8_t>(0x01U | (1U << bit)), 0U, 0U};
    const auto decoded = canp::decode_handle(p);
    assert_false(decoded.has_value());
    assert_int_equal(static_cast<int>(decoded.error()),
                     static_cast<int>(canp::HandleFault::kReservedBitSet));
  }
}

void the_plc_states_are_the_icds_state_bytes(void** /*state*/) {
  // can_protocol/ICD.md, SRDO 1, byte 1.
  assert_int_equal(canp::state_byte(canp::PlcState::kRun), 0U);
  assert_int_equal(canp::state_byte(canp::PlcState::kTripped), 1U);
  assert_int_equal(canp::state_byte(canp::PlcState::kFault), 2U);
  assert_int_equal(canp::state_byte(canp::PlcState::kStartup), 3U);
}

void the_sto_frame_has_its_icd_layout(void** /*state*/) {
  canp::FramePair pair;
  canp::encode_sto(
      canp::StoSample{canp::kTorquePermitted, canp::state_byte(canp::PlcState::kRun), 42U}, pair);
  assert_int_equal(pair.normal.id, 0x101U);
  assert_int_equal(pair.inverted.id, 0x102U);
  assert_int_equal(pair.normal.len, 4U);
  assert_int_equal(pair.normal.data[0], 0xA5U);
  assert_int_equal(pair.normal.data[2], 42U);
  const std::uint8_t crc_input[] = {0x01U, 0x01U, 0xA5U, 0x00U, 42U};
  assert_int_equal(pair.normal.data[3], canp::crc8_autosar(crc_input, 5U));
}

void sto_samples_round_trip(void** /*state*/) {
  canp::FramePair pair;
  canp::encode_sto(
      canp::StoSample{canp::kSafeTorqueOff, canp::state_byte(canp::PlcState::kTripped), 255U},
      pair);
  const canp::StoSample s = canp::decode_sto(pair.normal.data.data());
  assert_int_equal(s.command, 0x00U);
  assert_int_equal(s.state, canp::state_byte(canp::PlcState::kTripped));
  assert_int_equal(s.counter, 255U);
}

void an_sto_state_above_3_is_invalid_content(void** /*state*/) {
  const std::uint8_t ok[] = {0xA5U, 3U, 0U, 0U};
  const std::uint8_t bad[] = {0xA5U, 4U, 0U, 0U};
  assert_true(canp::content_valid(canp::kStoCobId, ok));
  assert_false(canp::content_valid(canp::kStoCobId, bad));
}

void the_inverted_frame_is_the_bitwise_not_on_the_next_cob_id(void** /*state*/) {
  std::mt19937 rng{5U};
  for (int n = 0; n < 1000; ++n) {
    hal::CanFrame f;
    f.id = 0x103U;
    f.len = 8U;
    for (auto& b : f.data) {
      b = static_cast<std::uint8_t>(rng());
    }
    const hal::CanFrame inv = canp::invert(f);
    assert_int_equal(inv.id, 0x104U);
    assert_int_equal(inv.len, 8U);
    for (std::size_t i = 0U; i < 8U; ++i) {
      assert_int_equal(inv.data[i] ^ f.data[i], 0xFFU);
    }
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(crc8_autosar_gives_its_check_value),
      cmocka_unit_test(crc8_of_nothing_is_init_xor_out),
      cmocka_unit_test(icd_crc_covers_the_cob_id_low_byte_first),
      cmocka_unit_test(the_icd_encoder_example_encodes_to_its_bytes),
      cmocka_unit_test(the_icd_encoder_example_decodes_to_its_values),
      cmocka_unit_test(encoder_cob_ids_are_0x103_plus_two_per_axis),
      cmocka_unit_test(an_axis_outside_1_to_6_is_not_encoded),
      cmocka_unit_test(encoder_samples_round_trip_at_the_extremes_of_their_ranges),
      cmocka_unit_test(the_handle_frame_has_its_icd_layout),
      cmocka_unit_test(handle_samples_round_trip),
      cmocka_unit_test(an_enabling_byte_other_than_0_1_2_is_invalid_as_undefined_enabling),
      cmocka_unit_test(a_reserved_handle_bit_set_is_invalid_as_a_reserved_bit),
      cmocka_unit_test(the_plc_states_are_the_icds_state_bytes),
      cmocka_unit_test(the_sto_frame_has_its_icd_layout),
      cmocka_unit_test(sto_samples_round_trip),
      cmocka_unit_test(an_sto_state_above_3_is_invalid_content),
      cmocka_unit_test(the_inverted_frame_is_the_bitwise_not_on_the_next_cob_id),
  };
  return cmocka_run_group_tests_name("ICD frames", tests, nullptr, nullptr);
}

/**
 * @file test_dbc.cpp
 * @brief The DBC's messages and signals (firmware/tools/dbc.hpp) against the
 * codec: each signal, extracted from frames that canp::encode_* made, is the
 * field canp::decode_* reads; inverted signals undo the NOT exactly.
 * (tests/cli/dbc.sh holds the file itself, through canmatrix, against the codec.)
 */
#include <map>
#include <random>
#include <string>

#include "can_protocol/crc8.hpp"
#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"
#include "firmware/tools/dbc.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/frames.hpp"

namespace {

using canp::dbc::Message;
using canp::dbc::Signal;
/// Expected raw value of each signal, by the name after its message prefix ("_Position").
using Fields = std::map<std::string, std::int64_t>;

const Message& message_of(const std::vector<Message>& all, std::uint32_t id) {
  for (const Message& m : all) {
    if (m.id == id) {
      return m;
    }
  }
  fail_msg("no message 0x%03X", static_cast<unsigned>(id));
  return all.front();
}

std::string suffix(const std::string& name) {
  return name.substr(name.find('_'));
}

/// Every signal of @p m extracted from @p f is the codec's field, and no field is left over.
void assert_fields(const Message& m, const hal::CanFrame& f, const Fields& expected) {
  assert_int_equal(m.id, f.id);
  assert_int_equal(m.dlc, f.len);
  assert_int_equal(m.signals.size(), expected.size());
  for (const Signal& s : m.signals) {
    const auto it = expected.find(suffix(s.name));
    if (it == expected.end()) {
      fail_msg("%s: no such field in the codec", s.name.c_str());
    }
    const std::int64_t raw = canp::dbc::extract_raw(s, f.data.data());
    if (raw != it->second) {
      fail_msg("%s: %lld extracted, the codec has %lld", s.name.c_str(),
               static_cast<long long>(raw), static_cast<long long>(it->second));
    }
  }
}

std::int64_t crc_of(const hal::CanFrame& f) {
  return canp::icd_crc(static_cast<std::uint16_t>(f.id), f.data.data(), f.len - 1U);
}

void every_frame_of_the_icd_is_a_message_with_its_cob_id_dlc_and_sender(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();
  assert_int_equal(all.size(), 2U + 2U * canp::kAxisCount + 2U + 2U);
  assert_string_equal(message_of(all, canp::kStoCobId).sender, canp::dbc::kPlcA);
  assert_string_equal(message_of(all, canp::inverted_cob_id(canp::kStoCobId)).sender,
                      canp::dbc::kPlcB);
  assert_int_equal(message_of(all, canp::kStoCobId).dlc, canp::kStoDlc);
  for (std::size_t axis = 1U; axis <= canp::kAxisCount; ++axis) {
    const std::uint16_t id = canp::encoder_cob_id(axis);
    for (const std::uint16_t half : {id, canp::inverted_cob_id(id)}) {
      assert_string_equal(message_of(all, half).sender, canp::dbc::kDrives);
      assert_int_equal(message_of(all, half).dlc, canp::kEncoderDlc);
    }
  }
  assert_string_equal(message_of(all, canp::kHandleCobId).sender, canp::dbc::kHandle);
  assert_int_equal(message_of(all, canp::inverted_cob_id(canp::kHandleCobId)).dlc,
                   canp::kHandleDlc);
  assert_string_equal(message_of(all, canp::kLinkVerdictA).sender, canp::dbc::kPlcA);
  assert_string_equal(message_of(all, canp::kLinkVerdictB).sender, canp::dbc::kPlcB);
  assert_int_equal(message_of(all, canp::kLinkVerdictB).dlc, canp::kLinkDlc);
  assert_false(message_of(all, canp::kLinkVerdictA).inverted);
  for (std::size_t i = 1U; i < all.size(); ++i) {
    assert_true(all[i - 1U].id < all[i].id);
  }
}

void every_bit_of_every_message_belongs_to_exactly_one_signal(void** /*state*/) {
  for (const Message& m : canp::dbc::messages()) {
    std::vector<int> owners(m.dlc * 8U, 0);
    for (const Signal& s : m.signals) {
      assert_true(s.start_bit + s.length_bits <= owners.size());
      for (unsigned b = s.start_bit; b < s.start_bit + s.length_bits; ++b) {
        ++owners[b];
      }
    }
    for (std::size_t b = 0U; b < owners.size(); ++b) {
      if (owners[b] != 1) {
        fail_msg("%s: bit %zu belongs to %d signals", m.name.c_str(), b, owners[b]);
      }
    }
  }
}

void encoder_signals_extract_what_decode_encoder_decodes(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();
  std::mt19937 rng{20260101U};
  for (int n = 0; n < 2000; ++n) {
    const canp::EncoderSample sample{static_cast<std::int32_t>(rng()),
                                     static_cast<std::int16_t>(rng()),
                                     static_cast<std::uint8_t>(rng())};
    const std::size_t axis = 1U + static_cast<std::size_t>(n) % canp::kAxisCount;
    canp::FramePair pair;
    assert_true(canp::encode_encoder(axis, sample, pair));
    const canp::EncoderSample d = canp::decode_encoder(pair.normal.data.data());
    assert_fields(message_of(all, pair.normal.id), pair.normal,
                  {{"_Position", d.position_urad},
                   {"_Velocity", d.velocity_mrad_s},
                   {"_Counter", d.counter},
                   {"_CRC", crc_of(pair.normal)}});
  }
}

void the_icd_encoder_example_reads_1_570796_rad_and_minus_1_234_rad_s(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();  // m refers into it
  const Message& m = message_of(all, canp::encoder_cob_id(1U));
  const hal::CanFrame f = testframes::frame(0x103U, "ECF717002EFB07EC");
  const Signal& pos = m.signals.at(0);
  const Signal& vel = m.signals.at(1);
  assert_string_equal(pos.unit, "rad");
  assert_string_equal(vel.unit, "rad/s");
  assert_string_equal(
      canp::dbc::decimal_text(
          canp::dbc::physical_units(pos, canp::dbc::extract_raw(pos, f.data.data())), pos.decimals)
          .c_str(),
      "1.570796");
  assert_string_equal(
      canp::dbc::decimal_text(
          canp::dbc::physical_units(vel, canp::dbc::extract_raw(vel, f.data.data())), vel.decimals)
          .c_str(),
      "-1.234");
}

void handle_signals_extract_what_decode_handle_decodes(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();
  const canp::Enabling enablings[] = {canp::Enabling::kReleased, canp::Enabling::kEnabled,
                                      canp::Enabling::kPanic};
  for (const canp::Enabling e : enablings) {
    for (unsigned buttons = 0U; buttons < 4U; ++buttons) {
      for (unsigned counter = 0U; counter < 256U; counter += 51U) {
        canp::FramePair pair;
        canp::encode_handle(canp::HandleSample{e, (buttons & 1U) != 0U, (buttons & 2U) != 0U,
                                               static_cast<std::uint8_t>(counter)},
                            pair);
        const auto d = canp::decode_handle(pair.normal.data.data());
        assert_true(d.has_value());
        assert_fields(message_of(all, pair.normal.id), pair.normal,
                      {{"_Enabling", static_cast<std::uint8_t>(d.value().enabling)},
                       {"_EstopHealthy", d.value().estop_healthy ? 1 : 0},
                       {"_ResetPressed", d.value().reset_pressed ? 1 : 0},
                       {"_Reserved", 0},
                       {"_Counter", d.value().counter},
                       {"_CRC", crc_of(pair.normal)}});
      }
    }
  }
}

void a_reserved_handle_bit_is_refused_by_the_codec_and_read_by_handle_reserved(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();  // m refers into it
  const Message& m = message_of(all, canp::kHandleCobId);
  for (unsigned bit = 2U; bit < 8U; ++bit) {
    const std::uint8_t p[] = {0x01U, static_cast<std::uint8_t>(0x01U | (1U << bit)), 0U, 0U};
    assert_false(canp::decode_handle(p).has_value());
    assert_int_equal(canp::dbc::extract_raw(m.signals.at(3), p), 1U << (bit - 2U));
  }
}

void sto_signals_extract_what_decode_sto_decodes(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();
  for (unsigned command = 0U; command < 256U; ++command) {
    for (unsigned state = 0U; state < 256U; state += 17U) {
      canp::FramePair pair;
      canp::encode_sto(
          canp::StoSample{static_cast<std::uint8_t>(command), static_cast<std::uint8_t>(state),
                          static_cast<std::uint8_t>(command ^ state)},
          pair);
      const canp::StoSample d = canp::decode_sto(pair.normal.data.data());
      assert_fields(message_of(all, pair.normal.id), pair.normal,
                    {{"_Command", d.command},
                     {"_PlcState", d.state},
                     {"_Counter", d.counter},
                     {"_CRC", crc_of(pair.normal)}});
    }
  }
}

void link_signals_extract_what_decode_link_verdict_decodes(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();
  std::mt19937 rng{1181U};
  for (int n = 0; n < 2000; ++n) {
    const bool from_a = (n % 2) == 0;
    canp::LinkVerdict v;
    v.counter = static_cast<std::uint8_t>(rng());
    v.bits = static_cast<std::uint8_t>(rng() & canp::kVerdictAllSafe);
    v.state = static_cast<std::uint8_t>(rng() % 4U);
    v.wants_torque = (rng() & 1U) != 0U;
    v.signature = static_cast<std::uint32_t>(rng());
    const hal::CanFrame f = canp::encode_link_verdict(from_a, v);
    const auto d = canp::decode_link_verdict(from_a, f);
    assert_true(d.has_value());
    const auto bit = [&d](std::uint8_t mask) { return (d.value().bits & mask) != 0U ? 1 : 0; };
    assert_fields(message_of(all, f.id), f,
                  {{"_Counter", d.value().counter},
                   {"_TcpSpeedOk", bit(canp::kVerdictTcp)},
                   {"_JointVelOk", bit(canp::kVerdictJointVel)},
                   {"_JointAccOk", bit(canp::kVerdictJointAcc)},
                   {"_MinDistanceOk", bit(canp::kVerdictRelDist)},
                   {"_ApproachVelOk", bit(canp::kVerdictRelVel)},
                   {"_InputsOk", bit(canp::kVerdictInputs)},
                   {"_HandleOk", bit(canp::kVerdictHandle)},
                   {"_VerdictReserved", 0},
                   {"_PlcState", d.value().state},
                   {"_OwnChecksOk", d.value().wants_torque ? 1 : 0},
                   {"_StateReserved", 0},
                   {"_Signature", d.value().signature},
                   {"_CRC", crc_of(f)}});
  }
}

void an_inverted_signal_reads_its_normal_signals_physical_value(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();
  std::mt19937 rng{104U};
  for (const Message& inv : all) {
    if (!inv.inverted) {
      continue;
    }
    const Message& normal = message_of(all, inv.partner_id);
    assert_int_equal(inv.id, canp::inverted_cob_id(normal.id));
    assert_int_equal(inv.signals.size(), normal.signals.size());
    for (int n = 0; n < 500; ++n) {
      hal::CanFrame f;
      f.id = normal.id;
      f.len = normal.dlc;
      for (std::size_t i = 0U; i < f.len; ++i) {
        // The ends of every field come with all-zero and all-one bytes.
        f.data[i] = n == 0 ? 0x00U : n == 1 ? 0xFFU : static_cast<std::uint8_t>(rng());
      }
      const hal::CanFrame g = canp::invert(f);
      for (std::size_t k = 0U; k < normal.signals.size(); ++k) {
        const Signal& ns = normal.signals[k];
        const Signal& is = inv.signals[k];
        assert_string_equal(is.name.c_str(), (ns.name + "_inv").c_str());
        assert_int_equal(is.decimals, ns.decimals);
        const std::int64_t want =
            canp::dbc::physical_units(ns, canp::dbc::extract_raw(ns, f.data.data()));
        const std::int64_t got =
            canp::dbc::physical_units(is, canp::dbc::extract_raw(is, g.data.data()));
        if (got != want) {
          fail_msg("%s: %lld on the inverted frame, %lld on the normal", is.name.c_str(),
                   static_cast<long long>(got), static_cast<long long>(want));
        }
      }
    }
  }
}

void an_inverted_value_name_stands_on_the_not_of_the_normal_raw_value(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();
  for (const Message& inv : all) {
    if (!inv.inverted) {
      continue;
    }
    const Message& normal = message_of(all, inv.partner_id);
    for (std::size_t k = 0U; k < normal.signals.size(); ++k) {
      const Signal& ns = normal.signals[k];
      const Signal& is = inv.signals[k];
      assert_int_equal(is.values.size(), ns.values.size());
      for (std::size_t v = 0U; v < ns.values.size(); ++v) {
        assert_int_equal(is.values[v].raw, canp::dbc::raw_mask(ns) - ns.values[v].raw);
        assert_string_equal(is.values[v].name, ns.values[v].name);
      }
    }
  }
}

void the_value_tables_are_the_icds_constants(void** /*state*/) {
  const std::vector<Message> all = canp::dbc::messages();
  const Signal& command = message_of(all, canp::kStoCobId).signals.at(0);
  assert_int_equal(command.values.size(), 2U);
  assert_int_equal(command.values[0].raw, canp::kSafeTorqueOff);
  assert_int_equal(command.values[1].raw, canp::kTorquePermitted);
  const Signal& state = message_of(all, canp::kStoCobId).signals.at(1);
  assert_int_equal(state.values.size(), 4U);
  assert_int_equal(state.values[3].raw, canp::state_byte(canp::PlcState::kStartup));
  assert_string_equal(state.values[3].name, "Startup");
  assert_int_equal(state.max_units, canp::state_byte(canp::PlcState::kStartup));
  const Signal& enabling = message_of(all, canp::kHandleCobId).signals.at(0);
  assert_int_equal(enabling.values.size(), 3U);
  assert_int_equal(enabling.values[1].raw, static_cast<std::uint8_t>(canp::Enabling::kEnabled));
  assert_int_equal(enabling.max_units, static_cast<std::uint8_t>(canp::Enabling::kPanic));
}

void decimals_are_written_exactly(void** /*state*/) {
  assert_string_equal(canp::dbc::decimal_text(1, 6U).c_str(), "0.000001");
  assert_string_equal(canp::dbc::decimal_text(-1, 6U).c_str(), "-0.000001");
  assert_string_equal(canp::dbc::decimal_text(-2147483648LL, 6U).c_str(), "-2147.483648");
  assert_string_equal(canp::dbc::decimal_text(1500, 3U).c_str(), "1.5");
  assert_string_equal(canp::dbc::decimal_text(255, 0U).c_str(), "255");
  assert_string_equal(canp::dbc::decimal_text(0, 6U).c_str(), "0");
  assert_string_equal(canp::dbc::decimal_text(4294967295LL, 0U).c_str(), "4294967295");
}

void the_dbc_text_has_the_position_as_int32_in_micro_radians(void** /*state*/) {
  const std::string text = canp::dbc::dbc_text(canp::dbc::messages());
  assert_true(text.find("BO_ 259 Encoder1: 8 DRIVES\n SG_ Enc1_Position : 0|32@1- (0.000001,0) "
                        "[-2147.483648|2147.483647] \"rad\" PLC_A,PLC_B\n") != std::string::npos);
  assert_true(text.find(" SG_ Enc1_Position_inv : 0|32@1- (-0.000001,-0.000001) ") !=
              std::string::npos);
  assert_true(text.find("\nBU_: DRIVES HANDLE PLC_A PLC_B\n") != std::string::npos);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(every_frame_of_the_icd_is_a_message_with_its_cob_id_dlc_and_sender),
      cmocka_unit_test(every_bit_of_every_message_belongs_to_exactly_one_signal),
      cmocka_unit_test(encoder_signals_extract_what_decode_encoder_decodes),
      cmocka_unit_test(the_icd_encoder_example_reads_1_570796_rad_and_minus_1_234_rad_s),
      cmocka_unit_test(handle_signals_extract_what_decode_handle_decodes),
      cmocka_unit_test(a_reserved_handle_bit_is_refused_by_the_codec_and_read_by_handle_reserved),
      cmocka_unit_test(sto_signals_extract_what_decode_sto_decodes),
      cmocka_unit_test(link_signals_extract_what_decode_link_verdict_decodes),
      cmocka_unit_test(an_inverted_signal_reads_its_normal_signals_physical_value),
      cmocka_unit_test(an_inverted_value_name_stands_on_the_not_of_the_normal_raw_value),
      cmocka_unit_test(the_value_tables_are_the_icds_constants),
      cmocka_unit_test(decimals_are_written_exactly),
      cmocka_unit_test(the_dbc_text_has_the_position_as_int32_in_micro_radians),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

/**
 * @file test_signature.cpp
 * @brief The configuration signature: both channels' CRC-32, the canonical
 * serialisation, and what does and does not change it.
 */
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <vector>

#include "channel_a/signature.hpp"
#include "channel_b/fingerprint.hpp"
#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/config/config_loader.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace {

std::uint32_t sig_a(const plc::CellConfig& cell) {
  std::uint32_t s = 0U;
  assert_true(cha::config_signature(plc::to_channel_a(cell), s));
  return s;
}

std::uint32_t sig_b(const plc::CellConfig& cell) {
  std::uint32_t s = 0U;
  assert_true(chb::fingerprint(plc::to_channel_b(cell), s));
  return s;
}

plc::CellConfig load(const char* path) {
  const auto cell = plc::load_cell_file(path);
  if (!cell) {
    print_error("%s\n", cell.error().message.data());
    fail();
  }
  return cell.value();
}

void both_crc32_implementations_give_the_standard_check_value(void** /*state*/) {
  const char* check = "123456789";
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(check);
  assert_int_equal(cha::crc32(bytes, 9U), 0xCBF43926U);
  assert_int_equal(chb::crc32_bitwise(bytes, 9U), 0xCBF43926U);
}

void both_crc32_implementations_agree_on_every_prefix_of_a_pattern(void** /*state*/) {
  std::array<std::uint8_t, 300> data{};
  for (std::size_t i = 0U; i < data.size(); ++i) {
    data[i] = static_cast<std::uint8_t>((i * 37U + 11U) & 0xFFU);
  }
  for (std::size_t n = 0U; n <= data.size(); ++n) {
    assert_int_equal(cha::crc32(data.data(), n), chb::crc32_bitwise(data.data(), n));
  }
}

void both_channels_compute_the_same_signature_for_the_shipped_cell(void** /*state*/) {
  assert_int_equal(sig_a(testcells::shipped()), sig_b(testcells::shipped()));
}

void comments_key_order_and_number_spelling_do_not_change_the_signature(void** /*state*/) {
  const plc::CellConfig reordered = load("tests/configs/good/ga_ol_reordered.toml");
  assert_int_equal(sig_a(reordered), sig_a(testcells::shipped()));
  assert_int_equal(sig_b(reordered), sig_b(testcells::shipped()));
}

void an_absent_optional_limit_signs_like_its_default_spelt_out(void** /*state*/) {
  const plc::CellConfig absent = load("tests/configs/good/ga_ol_defaults.toml");
  const plc::CellConfig spelt = load("tests/configs/good/ga_ol_defaults_spelt_out.toml");
  assert_int_equal(sig_a(absent), sig_a(spelt));
  assert_int_equal(sig_b(absent), sig_b(spelt));
}

void the_interface_names_are_not_part_of_the_signature(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.bus.field[4] = '7';
  assert_int_equal(sig_a(cell), sig_a(testcells::shipped()));
  assert_int_equal(sig_b(cell), sig_b(testcells::shipped()));
}

/// Every value the channels use, as a way to change it by the smallest step.
std::vector<std::function<void(plc::CellConfig&)>> every_value() {
  std::vector<std::function<void(plc::CellConfig&)>> edits;
  const auto bump = [](double& v) { v = std::nextafter(v, std::numeric_limits<double>::max()); };
  edits.emplace_back([](plc::CellConfig& c) { c.cycle.period_us += 1000U; });
  edits.emplace_back([](plc::CellConfig& c) { c.cycle.sct_us += 1000U; });
  edits.emplace_back([](plc::CellConfig& c) { c.cycle.srvt_us -= 1000U; });
  edits.emplace_back([](plc::CellConfig& c) { c.cycle.discrepancy_us += 1000U; });
  for (std::size_t j = 0U; j < plc::kJointCount; ++j) {
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.dh[j].a_m); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.dh[j].alpha_rad); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.dh[j].d_m); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.dh[j].theta_offset_rad); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.q_min_rad[j]); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.q_max_rad[j]); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.qdot_max_rad_s[j]); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.qddot_max_rad_s2[j]); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.q_ref_rad[j]); });
  }
  for (std::size_t k = 0U; k < 3U; ++k) {
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.tool_m[k]); });
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.op.offset_m[k]); });
  }
  for (std::size_t k = 0U; k < plc::kCapsuleCount; ++k) {
    edits.emplace_back([=](plc::CellConfig& c) { bump(c.robot.capsule_radius_m[k]); });
    edits.emplace_back([=](plc::CellConfig& c) { c.op.monitored_mask ^= 1U << k; });
  }
  edits.emplace_back([=](plc::CellConfig& c) { bump(c.limits.tcp_speed_max_m_s); });
  edits.emplace_back([=](plc::CellConfig& c) { bump(c.limits.stop_time_s); });
  edits.emplace_back([=](plc::CellConfig& c) { bump(c.limits.min_distance_m); });
  edits.emplace_back([=](plc::CellConfig& c) { bump(c.limits.max_rel_velocity_m_s); });
  edits.emplace_back([](plc::CellConfig& c) { c.op.offset_frame = plc::OffsetFrame::kWorld; });
  edits.emplace_back([=](plc::CellConfig& c) { bump(c.op.radius_m); });
  edits.emplace_back([=](plc::CellConfig& c) { bump(c.op.height_m); });
  return edits;
}

void changing_any_value_by_one_ulp_changes_both_signatures_alike(void** /*state*/) {
  const std::uint32_t base = sig_a(testcells::shipped());
  const auto edits = every_value();
  assert_int_equal(edits.size(), 4U + 6U * 9U + 3U * 2U + 7U * 2U + 7U);
  for (std::size_t n = 0U; n < edits.size(); ++n) {
    plc::CellConfig cell = testcells::shipped();
    edits[n](cell);
    const std::uint32_t a = sig_a(cell);
    const std::uint32_t b = sig_b(cell);
    if (a == base || a != b) {
      print_error("edit %zu: base 0x%08X, A 0x%08X, B 0x%08X\n", n, base, a, b);
      fail();
    }
  }
}

void dropping_a_given_default_changes_the_signature_only_if_the_value_changes(void** /*state*/) {
  // The shipped min_distance_m = 0.455 is not the binary64 product 0.35 * 1.30.
  plc::CellConfig cell = testcells::shipped();
  cell.limits.min_distance_given = false;
  assert_int_not_equal(sig_a(cell), sig_a(testcells::shipped()));
  cell = testcells::shipped();
  cell.limits.max_rel_velocity_given = false;  // 1.30 equals tcp_speed_max_m_s
  assert_int_equal(sig_a(cell), sig_a(testcells::shipped()));
  assert_int_equal(sig_b(cell), sig_b(testcells::shipped()));
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(both_crc32_implementations_give_the_standard_check_value),
      cmocka_unit_test(both_crc32_implementations_agree_on_every_prefix_of_a_pattern),
      cmocka_unit_test(both_channels_compute_the_same_signature_for_the_shipped_cell),
      cmocka_unit_test(comments_key_order_and_number_spelling_do_not_change_the_signature),
      cmocka_unit_test(an_absent_optional_limit_signs_like_its_default_spelt_out),
      cmocka_unit_test(the_interface_names_are_not_part_of_the_signature),
      cmocka_unit_test(changing_any_value_by_one_ulp_changes_both_signatures_alike),
      cmocka_unit_test(dropping_a_given_default_changes_the_signature_only_if_the_value_changes),
  };
  return cmocka_run_group_tests_name("configuration signature", tests, nullptr, nullptr);
}

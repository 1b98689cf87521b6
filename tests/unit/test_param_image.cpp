/**
 * @file test_param_image.cpp
 * @brief The binary parameter image of the flashed PLC (docs/PARAM_IMAGE.md):
 * its layout, its round trip, and every way a bad image is refused.
 */
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/config/param_image.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"

namespace {

constexpr std::uint32_t kSigA = 0x11223344U;
constexpr std::uint32_t kSigB = 0x55667788U;
// Offsets of docs/PARAM_IMAGE.md.
constexpr std::size_t kVersionAt = 4U;
constexpr std::size_t kHeaderSizeAt = 6U;
constexpr std::size_t kPayloadLengthAt = 8U;
constexpr std::size_t kPeriodAt = 12U;
constexpr std::size_t kSctAt = 16U;
constexpr std::size_t kSrvtAt = 20U;
constexpr std::size_t kDiscrepancyAt = 24U;
constexpr std::size_t kDhA0At = 28U;
constexpr std::size_t kMinDistanceGivenAt = 564U;
constexpr std::size_t kOffsetFrameAt = 598U;
constexpr std::size_t kSigAAt = 622U;
constexpr std::size_t kSigBAt = 626U;
constexpr std::size_t kCrcAt = 630U;

std::uint32_t le32(const plc::ParamBuffer& b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | (static_cast<std::uint32_t>(b[at + 1U]) << 8U) |
         (static_cast<std::uint32_t>(b[at + 2U]) << 16U) |
         (static_cast<std::uint32_t>(b[at + 3U]) << 24U);
}

void put_le32(plc::ParamBuffer& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0U; i < 4U; ++i) {
    b[at + i] = static_cast<std::uint8_t>((v >> (8U * i)) & 0xFFU);
  }
}

void put_f64(plc::ParamBuffer& b, std::size_t at, double v) {
  std::uint64_t bits = 0U;
  std::memcpy(&bits, &v, sizeof bits);
  for (std::size_t i = 0U; i < 8U; ++i) {
    b[at + i] = static_cast<std::uint8_t>((bits >> (8U * i)) & 0xFFU);
  }
}

/// A new CRC over the patched bytes: the image is then refused for what was patched.
void reseal(plc::ParamBuffer& b) {
  put_le32(b, kCrcAt, plc::param_crc32(b.data(), kCrcAt));
}

plc::ParamBuffer image_of(const plc::CellConfig& cell) {
  plc::ParamBuffer b{};
  const auto n = plc::encode(cell, kSigA, kSigB, b);
  assert_true(n.has_value());
  assert_int_equal(n.value(), plc::kParamImageSize);
  return b;
}

plc::ParamBuffer shipped_image() {
  return image_of(testcells::shipped());
}

plc::ParamError refusal(const plc::ParamBuffer& b, std::size_t available = plc::kParamImageSize) {
  const auto d = plc::decode(b.data(), available);
  assert_false(d.has_value());
  return d.error();
}

/// Same bits (so -0.0 differs from 0.0, and a NaN would be caught).
void assert_same(double a, double b) {
  assert_memory_equal(&a, &b, sizeof a);
}

template <std::size_t N>
void assert_same(const std::array<double, N>& a, const std::array<double, N>& b) {
  for (std::size_t i = 0U; i < N; ++i) {
    assert_same(a[i], b[i]);
  }
}

void assert_same_cell(const plc::CellConfig& a, const plc::CellConfig& b) {
  assert_int_equal(a.cycle.period_us, b.cycle.period_us);
  assert_int_equal(a.cycle.sct_us, b.cycle.sct_us);
  assert_int_equal(a.cycle.srvt_us, b.cycle.srvt_us);
  assert_int_equal(a.cycle.discrepancy_us, b.cycle.discrepancy_us);
  for (std::size_t j = 0U; j < plc::kJointCount; ++j) {
    assert_same(a.robot.dh[j].a_m, b.robot.dh[j].a_m);
    assert_same(a.robot.dh[j].alpha_rad, b.robot.dh[j].alpha_rad);
    assert_same(a.robot.dh[j].d_m, b.robot.dh[j].d_m);
    assert_same(a.robot.dh[j].theta_offset_rad, b.robot.dh[j].theta_offset_rad);
  }
  assert_same(a.robot.tool_m, b.robot.tool_m);
  assert_same(a.robot.q_min_rad, b.robot.q_min_rad);
  assert_same(a.robot.q_max_rad, b.robot.q_max_rad);
  assert_same(a.robot.qdot_max_rad_s, b.robot.qdot_max_rad_s);
  assert_same(a.robot.qddot_max_rad_s2, b.robot.qddot_max_rad_s2);
  assert_same(a.robot.q_ref_rad, b.robot.q_ref_rad);
  assert_same(a.robot.capsule_radius_m, b.robot.capsule_radius_m);
  assert_same(a.limits.tcp_speed_max_m_s, b.limits.tcp_speed_max_m_s);
  assert_same(a.limits.stop_time_s, b.limits.stop_time_s);
  assert_same(a.limits.min_distance_m, b.limits.min_distance_m);
  assert_int_equal(a.limits.min_distance_given, b.limits.min_distance_given);
  assert_same(a.limits.max_rel_velocity_m_s, b.limits.max_rel_velocity_m_s);
  assert_int_equal(a.limits.max_rel_velocity_given, b.limits.max_rel_velocity_given);
  assert_same(a.op.offset_m, b.op.offset_m);
  assert_int_equal(static_cast<std::uint32_t>(a.op.offset_frame),
                   static_cast<std::uint32_t>(b.op.offset_frame));
  assert_same(a.op.radius_m, b.op.radius_m);
  assert_same(a.op.height_m, b.op.height_m);
  assert_int_equal(a.op.monitored_mask, b.op.monitored_mask);
}

void the_crc32_gives_the_standard_check_value(void** /*state*/) {
  const char* check = "123456789";
  assert_int_equal(plc::param_crc32(reinterpret_cast<const std::uint8_t*>(check), 9U), 0xCBF43926U);
}

void the_shipped_cell_round_trips_field_by_field(void** /*state*/) {
  const plc::ParamBuffer b = shipped_image();
  const auto d = plc::decode(b.data(), plc::kParamImageSize);
  assert_true(d.has_value());
  assert_same_cell(d.value().cell, testcells::shipped());
  assert_int_equal(d.value().sig_a, kSigA);
  assert_int_equal(d.value().sig_b, kSigB);
}

/// The shipped cell with both optional limits given (the paper's 0.455 m
/// and 1.3 m/s) or omitted (0, as the loader leaves them).
plc::CellConfig with_optional_limits(bool given) {
  plc::CellConfig cell = testcells::shipped();
  cell.limits.min_distance_given = given;
  cell.limits.min_distance_m = given ? 0.455 : 0.0;
  cell.limits.max_rel_velocity_given = given;
  cell.limits.max_rel_velocity_m_s = given ? 1.3 : 0.0;
  return cell;
}

void a_cell_with_both_optional_limits_absent_and_a_world_frame_round_trips(void** /*state*/) {
  plc::CellConfig cell = with_optional_limits(false);
  cell.op.offset_frame = plc::OffsetFrame::kWorld;
  cell.robot.tool_m[0] = -0.0;
  const plc::ParamBuffer b = image_of(cell);
  const auto d = plc::decode(b.data(), plc::kParamImageSize);
  assert_true(d.has_value());
  assert_same_cell(d.value().cell, cell);
}

void the_decoded_cell_gives_both_channels_the_signature_of_the_cell_file(void** /*state*/) {
  const plc::ParamBuffer b = shipped_image();
  const auto d = plc::decode(b.data(), plc::kParamImageSize);
  assert_true(d.has_value());
  const auto file_a = plc::channel_a_limits(testcells::shipped());
  const auto image_a = plc::channel_a_limits(d.value().cell);
  const auto image_b = plc::channel_b_limits(d.value().cell);
  assert_true(file_a.has_value() && image_a.has_value() && image_b.has_value());
  assert_int_equal(image_a.value().signature, file_a.value().signature);
  assert_int_equal(image_b.value().signature, file_a.value().signature);
}

void the_bus_interface_names_are_not_carried(void** /*state*/) {
  assert_true(testcells::shipped().bus.field[0] != '\0');
  const plc::ParamBuffer b = shipped_image();
  const auto d = plc::decode(b.data(), plc::kParamImageSize);
  assert_true(d.has_value());
  assert_int_equal(d.value().cell.bus.field[0], '\0');
  assert_int_equal(d.value().cell.bus.link[0], '\0');
}

void the_header_and_trailer_sit_at_the_documented_offsets(void** /*state*/) {
  const plc::ParamBuffer b = shipped_image();
  assert_memory_equal(b.data(), "PLCP", 4U);
  assert_int_equal(le32(b, 0U), plc::kParamImageMagic);
  assert_int_equal(b[kVersionAt], 1U);
  assert_int_equal(b[kVersionAt + 1U], 0U);
  assert_int_equal(b[kHeaderSizeAt], plc::kParamHeaderSize);
  assert_int_equal(le32(b, kPayloadLengthAt), plc::kParamPayloadSize);
  assert_int_equal(le32(b, kPeriodAt), testcells::shipped().cycle.period_us);
  assert_int_equal(b[kMinDistanceGivenAt], testcells::shipped().limits.min_distance_given ? 1 : 0);
  assert_int_equal(le32(b, kOffsetFrameAt),
                   static_cast<std::uint32_t>(testcells::shipped().op.offset_frame));
  assert_int_equal(le32(b, kSigAAt), kSigA);
  assert_int_equal(le32(b, kSigBAt), kSigB);
  assert_int_equal(le32(b, kCrcAt), plc::param_crc32(b.data(), kCrcAt));
  assert_int_equal(kCrcAt + 4U, plc::kParamImageSize);
}

void doubles_are_stored_as_little_endian_binary64_bit_patterns(void** /*state*/) {
  const double a0 = testcells::shipped().robot.dh[0].a_m;
  std::uint64_t bits = 0U;
  std::memcpy(&bits, &a0, sizeof bits);
  const plc::ParamBuffer b = shipped_image();
  for (std::size_t i = 0U; i < 8U; ++i) {
    assert_int_equal(b[kDhA0At + i], (bits >> (8U * i)) & 0xFFU);
  }
}

/// What a flip at @p at is refused for: the first check its field meets.
plc::ParamError expected_for_flip_at(std::size_t at) {
  if (at < kVersionAt) {
    return plc::ParamError::kMissing;
  }
  if (at < kHeaderSizeAt) {
    return plc::ParamError::kBadVersion;
  }
  if (at < plc::kParamHeaderSize) {
    return plc::ParamError::kBadLength;
  }
  return plc::ParamError::kBadCrc;
}

void a_flipped_byte_anywhere_in_the_image_is_refused(void** /*state*/) {
  const plc::ParamBuffer good = shipped_image();
  for (std::size_t at = 0U; at < plc::kParamImageSize; ++at) {
    for (const std::uint8_t mask :
         {std::uint8_t{0x01U}, std::uint8_t{0x80U}, std::uint8_t{0xFFU}}) {
      plc::ParamBuffer b = good;
      b[at] = static_cast<std::uint8_t>(b[at] ^ mask);
      const plc::ParamError e = refusal(b);
      if (e != expected_for_flip_at(at)) {
        print_error("byte %zu ^ 0x%02X refused as %s\n", at, mask, plc::param_error_name(e));
        fail();
      }
    }
  }
}

void another_format_version_is_refused_even_with_a_good_crc(void** /*state*/) {
  for (const std::uint16_t version :
       {std::uint16_t{0U}, std::uint16_t{2U}, std::uint16_t{0xFFFFU}}) {
    plc::ParamBuffer b = shipped_image();
    b[kVersionAt] = static_cast<std::uint8_t>(version & 0xFFU);
    b[kVersionAt + 1U] = static_cast<std::uint8_t>(version >> 8U);
    reseal(b);
    assert_int_equal(refusal(b), plc::ParamError::kBadVersion);
  }
}

void an_image_truncated_at_any_length_is_refused(void** /*state*/) {
  const plc::ParamBuffer b = shipped_image();
  for (std::size_t n = 0U; n < plc::kParamImageSize; ++n) {
    assert_int_equal(refusal(b, n), plc::ParamError::kBadLength);
  }
}

void a_null_block_is_refused(void** /*state*/) {
  const auto d = plc::decode(nullptr, plc::kParamImageCapacity);
  assert_false(d.has_value());
  assert_int_equal(d.error(), plc::ParamError::kBadLength);
}

void erased_flash_of_all_0xff_is_refused_as_missing(void** /*state*/) {
  plc::ParamBuffer b{};
  b.fill(0xFFU);
  assert_int_equal(refusal(b, b.size()), plc::ParamError::kMissing);
}

void a_block_of_all_zeros_is_refused_as_missing(void** /*state*/) {
  const plc::ParamBuffer b{};
  assert_int_equal(refusal(b, b.size()), plc::ParamError::kMissing);
}

void a_payload_length_larger_than_the_capacity_is_refused(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  put_le32(b, kPayloadLengthAt, static_cast<std::uint32_t>(plc::kParamImageCapacity + 1U));
  reseal(b);
  assert_int_equal(refusal(b, b.size()), plc::ParamError::kBadLength);
  put_le32(b, kPayloadLengthAt, 0xFFFFFFFFU);
  reseal(b);
  assert_int_equal(refusal(b, b.size()), plc::ParamError::kBadLength);
}

void a_payload_length_one_short_of_version_1_is_refused(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  put_le32(b, kPayloadLengthAt, static_cast<std::uint32_t>(plc::kParamPayloadSize - 1U));
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadLength);
}

void another_header_size_is_refused(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  b[kHeaderSizeAt] = 16U;
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadLength);
}

void the_image_decodes_from_a_larger_erased_block(void** /*state*/) {
  plc::ParamBuffer b{};
  b.fill(0xFFU);
  const plc::ParamBuffer image = shipped_image();
  std::memcpy(b.data(), image.data(), plc::kParamImageSize);
  const auto d = plc::decode(b.data(), b.size());
  assert_true(d.has_value());
  assert_same_cell(d.value().cell, testcells::shipped());
}

void a_nan_value_is_refused_even_with_a_good_crc(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  put_f64(b, kDhA0At, std::numeric_limits<double>::quiet_NaN());
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadValue);
}

void an_infinite_value_is_refused_even_with_a_good_crc(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  put_f64(b, kDhA0At, -std::numeric_limits<double>::infinity());
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadValue);
}

void a_cycle_period_of_zero_is_refused_even_with_a_good_crc(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  put_le32(b, kPeriodAt, 0U);
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadValue);
}

void a_discrepancy_time_under_three_periods_is_refused(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  const std::uint32_t period_us = testcells::shipped().cycle.period_us;
  put_le32(b, kDiscrepancyAt, 3U * period_us - 1000U);
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadValue);
  put_le32(b, kDiscrepancyAt, 3U * period_us);
  reseal(b);
  assert_true(plc::decode(b.data(), plc::kParamImageSize).has_value());  // 3 T itself is taken
}

/// The shipped image with its cycle timing replaced and its CRC renewed.
plc::ParamBuffer image_timed(std::uint32_t period_us, std::uint32_t sct_us, std::uint32_t srvt_us,
                             std::uint32_t discrepancy_us) {
  plc::ParamBuffer b = shipped_image();
  put_le32(b, kPeriodAt, period_us);
  put_le32(b, kSctAt, sct_us);
  put_le32(b, kSrvtAt, srvt_us);
  put_le32(b, kDiscrepancyAt, discrepancy_us);
  reseal(b);
  return b;
}

bool taken(const plc::ParamBuffer& b) {
  return plc::decode(b.data(), plc::kParamImageSize).has_value();
}

void a_cycle_period_above_20_ms_is_refused_and_20_ms_is_taken(void** /*state*/) {
  assert_int_equal(refusal(image_timed(21000U, 30000U, 2000U, 63000U)), plc::ParamError::kBadValue);
  assert_true(taken(image_timed(20000U, 30000U, 2000U, 60000U)));
}

void a_cycle_period_under_2_ms_is_refused_and_2_ms_is_taken(void** /*state*/) {
  assert_int_equal(refusal(image_timed(1000U, 10000U, 1000U, 20000U)), plc::ParamError::kBadValue);
  assert_true(taken(image_timed(2000U, 10000U, 1000U, 20000U)));
}

void an_sct_above_1000_ms_is_refused_and_1000_ms_is_taken(void** /*state*/) {
  assert_int_equal(refusal(image_timed(4000U, 1001000U, 2000U, 20000U)),
                   plc::ParamError::kBadValue);
  assert_true(taken(image_timed(4000U, 1000000U, 2000U, 20000U)));
}

void a_discrepancy_time_above_1000_ms_is_refused_and_1000_ms_is_taken(void** /*state*/) {
  assert_int_equal(refusal(image_timed(4000U, 10000U, 2000U, 1001000U)),
                   plc::ParamError::kBadValue);
  assert_true(taken(image_timed(4000U, 10000U, 2000U, 1000000U)));
}

void a_time_that_is_not_a_whole_millisecond_is_refused(void** /*state*/) {
  assert_int_equal(refusal(image_timed(4500U, 10000U, 2000U, 20000U)), plc::ParamError::kBadValue);
  assert_int_equal(refusal(image_timed(4000U, 10001U, 2000U, 20000U)), plc::ParamError::kBadValue);
  assert_int_equal(refusal(image_timed(4000U, 10000U, 1999U, 20000U)), plc::ParamError::kBadValue);
  assert_int_equal(refusal(image_timed(4000U, 10000U, 2000U, 20001U)), plc::ParamError::kBadValue);
}

void an_srvt_of_zero_or_above_the_period_is_refused(void** /*state*/) {
  assert_int_equal(refusal(image_timed(4000U, 10000U, 0U, 20000U)), plc::ParamError::kBadValue);
  assert_int_equal(refusal(image_timed(4000U, 10000U, 5000U, 20000U)), plc::ParamError::kBadValue);
  assert_true(taken(image_timed(4000U, 10000U, 4000U, 20000U)));
}

/// A real field of the payload and the range docs/CONFIG.md gives its key,
/// in the record's units (a degree key's range converted to radians).
struct RealField {
  std::string name;
  std::size_t at;
  double lo;
  double hi;
  bool lo_open;
  bool lo_taken{true};  ///< false: the edge breaks another rule (q_max at -720 deg)
  bool hi_taken{true};  ///< false: the edge breaks another rule (q_min at 720 deg)
};

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

/// Every real field of the image but q_ref (each element of each array,
/// each DH row): q_ref's range is its joint's, tested below.
std::vector<RealField> real_fields() {
  std::vector<RealField> f;
  const auto array = [&f](const char* name, std::size_t at, std::size_t n, double lo, double hi,
                          bool lo_open) {
    for (std::size_t i = 0U; i < n; ++i) {
      f.push_back(
          {std::string{name} + "[" + std::to_string(i) + "]", at + 8U * i, lo, hi, lo_open});
    }
  };
  for (std::size_t j = 0U; j < 6U; ++j) {
    const std::size_t row = kDhA0At + 32U * j;
    const std::string n = "dh[" + std::to_string(j) + "].";
    f.push_back({n + "a_m", row, -5.0, 5.0, false});
    f.push_back({n + "alpha_rad", row + 8U, -360.0 * kRadPerDeg, 360.0 * kRadPerDeg, false});
    f.push_back({n + "d_m", row + 16U, -5.0, 5.0, false});
    f.push_back(
        {n + "theta_offset_rad", row + 24U, -360.0 * kRadPerDeg, 360.0 * kRadPerDeg, false});
  }
  array("tool_m", 220U, 3U, -2.0, 2.0, false);
  const std::size_t q_min_first = f.size();
  array("q_min_rad", 244U, 6U, -720.0 * kRadPerDeg, 720.0 * kRadPerDeg, false);
  array("q_max_rad", 292U, 6U, -720.0 * kRadPerDeg, 720.0 * kRadPerDeg, false);
  for (std::size_t i = 0U; i < 6U; ++i) {
    f[q_min_first + i].hi_taken = false;
    f[q_min_first + 6U + i].lo_taken = false;
  }
  array("qdot_max_rad_s", 340U, 6U, 0.0, 1800.0 * kRadPerDeg, true);
  array("qddot_max_rad_s2", 388U, 6U, 0.0, 36000.0 * kRadPerDeg, true);
  array("capsule_radius_m", 484U, 7U, 0.0, 2.0, false);
  f.push_back({"tcp_speed_max_m_s", 540U, 0.0, 10.0, true});
  f.push_back({"stop_time_s", 548U, 0.0, 10.0, true});
  f.push_back({"min_distance_m", 556U, 0.0, 10.0, false});
  f.push_back({"max_rel_velocity_m_s", 565U, 0.0, 10.0, true});
  array("offset_m", 574U, 3U, -5.0, 5.0, false);
  f.push_back({"radius_m", 602U, 0.0, 2.0, true});
  f.push_back({"height_m", 610U, 0.0, 3.0, true});
  return f;
}

/// The shipped cell with both optional limits given, so that every real
/// field of the image is one the decoder reads as a value.
plc::ParamBuffer image_with_every_value() {
  return image_of(with_optional_limits(true));
}

/// The image with @p f set to @p v (its CRC renewed) is taken, or refused
/// for its values.
void expect_taken(const RealField& f, double v, bool expected) {
  plc::ParamBuffer b = image_with_every_value();
  put_f64(b, f.at, v);
  reseal(b);
  const auto d = plc::decode(b.data(), plc::kParamImageSize);
  const bool as_expected =
      expected ? d.has_value() : !d.has_value() && d.error() == plc::ParamError::kBadValue;
  if (!as_expected) {
    print_error("%s = %.17g %s\n", f.name.c_str(), v, d.has_value() ? "taken" : "refused");
    fail();
  }
}

void a_value_just_outside_its_keys_range_is_refused_even_with_a_good_crc(void** /*state*/) {
  for (const RealField& f : real_fields()) {
    expect_taken(f, f.lo_open ? f.lo : std::nextafter(f.lo, -1e300), false);
    expect_taken(f, std::nextafter(f.hi, 1e300), false);
  }
}

void a_value_at_the_edge_of_its_keys_range_is_taken(void** /*state*/) {
  for (const RealField& f : real_fields()) {
    if (f.lo_taken) {
      expect_taken(f, f.lo_open ? std::nextafter(f.lo, 1e300) : f.lo, true);
    }
    if (f.hi_taken) {
      expect_taken(f, f.hi, true);
    }
  }
}

void a_reference_pose_outside_its_joint_range_is_refused_even_with_a_good_crc(void** /*state*/) {
  const plc::CellConfig cell = testcells::shipped();
  plc::ParamBuffer b = shipped_image();
  put_f64(b, 436U, std::nextafter(cell.robot.q_max_rad[0], 1e300));
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadValue);
}

void a_reference_pose_at_the_end_of_its_joint_range_is_taken(void** /*state*/) {
  const plc::CellConfig cell = testcells::shipped();
  plc::ParamBuffer b = shipped_image();
  put_f64(b, 436U, cell.robot.q_max_rad[0]);
  reseal(b);
  assert_true(taken(b));
}

void an_omitted_limit_holding_a_value_is_refused_even_with_a_good_crc(void** /*state*/) {
  plc::CellConfig cell = with_optional_limits(false);
  for (const std::size_t at : {556U, 565U}) {  // min_distance_m, max_rel_velocity_m_s
    plc::ParamBuffer b = image_of(cell);
    put_f64(b, at, 0.5);
    reseal(b);
    assert_int_equal(refusal(b), plc::ParamError::kBadValue);
  }
}

void a_joint_range_that_is_empty_is_refused_even_with_a_good_crc(void** /*state*/) {
  const plc::CellConfig cell = testcells::shipped();
  plc::ParamBuffer b = shipped_image();
  put_f64(b, 292U, cell.robot.q_min_rad[0]);  // q_max = q_min
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadValue);
}

void encode_refuses_a_cell_with_a_negative_capsule_radius(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.robot.capsule_radius_m[2] = -0.01;
  plc::ParamBuffer b{};
  const auto n = plc::encode(cell, kSigA, kSigB, b);
  assert_false(n.has_value());
  assert_int_equal(n.error(), plc::ParamError::kBadValue);
}

void a_flag_byte_other_than_0_or_1_is_refused(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  b[kMinDistanceGivenAt] = 2U;
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadValue);
}

void an_unknown_offset_frame_is_refused(void** /*state*/) {
  plc::ParamBuffer b = shipped_image();
  put_le32(b, kOffsetFrameAt, 2U);
  reseal(b);
  assert_int_equal(refusal(b), plc::ParamError::kBadValue);
}

void encode_refuses_a_cell_with_a_nan_value(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.op.radius_m = std::numeric_limits<double>::quiet_NaN();
  plc::ParamBuffer b{};
  const auto n = plc::encode(cell, kSigA, kSigB, b);
  assert_false(n.has_value());
  assert_int_equal(n.error(), plc::ParamError::kBadValue);
}

void encode_refuses_a_cell_with_no_monitored_capsule(void** /*state*/) {
  plc::CellConfig cell = testcells::shipped();
  cell.op.monitored_mask = 0U;
  plc::ParamBuffer b{};
  const auto n = plc::encode(cell, kSigA, kSigB, b);
  assert_false(n.has_value());
  assert_int_equal(n.error(), plc::ParamError::kBadValue);
}

void a_signature_other_than_the_recorded_one_is_refused(void** /*state*/) {
  assert_true(plc::check_signature(kSigA, kSigA).has_value());
  const auto r = plc::check_signature(kSigA, kSigA ^ 1U);
  assert_false(r.has_value());
  assert_int_equal(r.error(), plc::ParamError::kBadSignature);
}

void every_refusal_has_its_stable_log_name(void** /*state*/) {
  assert_string_equal(plc::param_error_name(plc::ParamError::kMissing), "param_missing");
  assert_string_equal(plc::param_error_name(plc::ParamError::kBadLength), "param_length");
  assert_string_equal(plc::param_error_name(plc::ParamError::kBadVersion), "param_version");
  assert_string_equal(plc::param_error_name(plc::ParamError::kBadCrc), "param_crc");
  assert_string_equal(plc::param_error_name(plc::ParamError::kBadValue), "param_value");
  assert_string_equal(plc::param_error_name(plc::ParamError::kBadSignature), "param_signature");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_crc32_gives_the_standard_check_value),
      cmocka_unit_test(the_shipped_cell_round_trips_field_by_field),
      cmocka_unit_test(a_cell_with_both_optional_limits_absent_and_a_world_frame_round_trips),
      cmocka_unit_test(the_decoded_cell_gives_both_channels_the_signature_of_the_cell_file),
      cmocka_unit_test(the_bus_interface_names_are_not_carried),
      cmocka_unit_test(the_header_and_trailer_sit_at_the_documented_offsets),
      cmocka_unit_test(doubles_are_stored_as_little_endian_binary64_bit_patterns),
      cmocka_unit_test(a_flipped_byte_anywhere_in_the_image_is_refused),
      cmocka_unit_test(another_format_version_is_refused_even_with_a_good_crc),
      cmocka_unit_test(an_image_truncated_at_any_length_is_refused),
      cmocka_unit_test(a_null_block_is_refused),
      cmocka_unit_test(erased_flash_of_all_0xff_is_refused_as_missing),
      cmocka_unit_test(a_block_of_all_zeros_is_refused_as_missing),
      cmocka_unit_test(a_payload_length_larger_than_the_capacity_is_refused),
      cmocka_unit_test(a_payload_length_one_short_of_version_1_is_refused),
      cmocka_unit_test(another_header_size_is_refused),
      cmocka_unit_test(the_image_decodes_from_a_larger_erased_block),
      cmocka_unit_test(a_nan_value_is_refused_even_with_a_good_crc),
      cmocka_unit_test(an_infinite_value_is_refused_even_with_a_good_crc),
      cmocka_unit_test(a_cycle_period_of_zero_is_refused_even_with_a_good_crc),
      cmocka_unit_test(a_discrepancy_time_under_three_periods_is_refused),
      cmocka_unit_test(a_cycle_period_above_20_ms_is_refused_and_20_ms_is_taken),
      cmocka_unit_test(a_cycle_period_under_2_ms_is_refused_and_2_ms_is_taken),
      cmocka_unit_test(an_sct_above_1000_ms_is_refused_and_1000_ms_is_taken),
      cmocka_unit_test(a_discrepancy_time_above_1000_ms_is_refused_and_1000_ms_is_taken),
      cmocka_unit_test(a_time_that_is_not_a_whole_millisecond_is_refused),
      cmocka_unit_test(an_srvt_of_zero_or_above_the_period_is_refused),
      cmocka_unit_test(a_value_just_outside_its_keys_range_is_refused_even_with_a_good_crc),
      cmocka_unit_test(a_value_at_the_edge_of_its_keys_range_is_taken),
      cmocka_unit_test(a_reference_pose_outside_its_joint_range_is_refused_even_with_a_good_crc),
      cmocka_unit_test(a_reference_pose_at_the_end_of_its_joint_range_is_taken),
      cmocka_unit_test(an_omitted_limit_holding_a_value_is_refused_even_with_a_good_crc),
      cmocka_unit_test(a_joint_range_that_is_empty_is_refused_even_with_a_good_crc),
      cmocka_unit_test(encode_refuses_a_cell_with_a_negative_capsule_radius),
      cmocka_unit_test(a_flag_byte_other_than_0_or_1_is_refused),
      cmocka_unit_test(an_unknown_offset_frame_is_refused),
      cmocka_unit_test(encode_refuses_a_cell_with_a_nan_value),
      cmocka_unit_test(encode_refuses_a_cell_with_no_monitored_capsule),
      cmocka_unit_test(a_signature_other_than_the_recorded_one_is_refused),
      cmocka_unit_test(every_refusal_has_its_stable_log_name),
  };
  return cmocka_run_group_tests_name("parameter image", tests, nullptr, nullptr);
}

/**
 * @file test_bus_log.cpp
 * @brief Bus logs in candump's format: every kind of line is read exactly, written
 * back byte for byte, and every malformed line is refused with its line number.
 */
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "firmware/tools/bus_log_file.hpp"
#include "firmware/tools/bus_log_format.hpp"
#include "firmware/tools/bus_log_parse.hpp"
#include "firmware/tools/bus_log_types.hpp"
#include "tests/support/cmocka.hpp"

namespace {

// The ICD example and a prefix for lines that differ only in the frame.
#define TS "(1700000000.123456) vcan0 "
constexpr const char* kIcdLine = TS "103#ECF717002EFB07EC";
constexpr std::uint32_t kLine = 12U;  // line number handed to the parser in refusal tests

canp::LineResult parse(const char* line, canp::LogRecord& record, canp::LogError& error) {
  return canp::parse_log_line(line, std::strlen(line), kLine, record, error);
}

canp::LogRecord parse_ok(const char* line) {
  canp::LogRecord record{};
  canp::LogError error{};
  const canp::LineResult result = parse(line, record, error);
  if (result != canp::LineResult::record) {
    print_error("\"%s\" not read as a record: %s\n", line, error.message.data());
    fail();
  }
  return record;
}

std::string format(const canp::LogRecord& record,
                   canp::FractionDigits digits = canp::FractionDigits::micro,
                   std::size_t interface_width = 0U) {
  std::array<char, canp::kLineBufferSize> out{};
  const std::size_t n = canp::format_log_line(record, canp::LogFormat{digits, interface_width},
                                              out.data(), out.size());
  if (n == 0U) {
    print_error("record refused by the formatter\n");
    fail();
  }
  return std::string(out.data(), n);
}

/// The line, read and written back, comes out identical (with its '\n').
void expect_round_trip(const char* line, canp::FractionDigits digits = canp::FractionDigits::micro,
                       std::size_t interface_width = 0U) {
  const std::string written = format(parse_ok(line), digits, interface_width);
  assert_string_equal(written.c_str(), (std::string(line) + "\n").c_str());
}

/// The line is refused as @p fault, the message names line 12 and contains @p words.
void expect_refused(const char* line, canp::LogFault fault, const char* words) {
  canp::LogRecord record{};
  record.seconds = 77U;
  canp::LogError error{};
  const canp::LineResult result = parse(line, record, error);
  if (result != canp::LineResult::error) {
    print_error("\"%s\" was not refused\n", line);
    fail();
  }
  assert_int_equal(static_cast<int>(error.fault), static_cast<int>(fault));
  assert_int_equal(error.line_number, kLine);
  assert_non_null(std::strstr(error.message.data(), "bus log line 12: "));
  if (std::strstr(error.message.data(), words) == nullptr) {
    print_error("message \"%s\" does not say \"%s\"\n", error.message.data(), words);
    fail();
  }
  assert_int_equal(record.seconds, 77U);  // a refused line leaves the record untouched
}

canp::LogRecord classic_record(std::uint32_t id, std::uint8_t len) {
  canp::LogRecord r{};
  r.seconds = 1700000000U;
  r.nanoseconds = 123456000U;
  (void)std::snprintf(r.iface.data(), r.iface.size(), "%s", "vcan0");
  r.frame.id = id;
  r.frame.len = len;
  for (std::size_t i = 0U; i < r.frame.data.size(); ++i) {
    r.frame.data[i] = static_cast<std::uint8_t>(i + 1U);
  }
  return r;
}

bool formatter_refuses(const canp::LogRecord& record) {
  std::array<char, canp::kLineBufferSize> out{};
  return canp::format_log_line(record, canp::LogFormat{}, out.data(), out.size()) == 0U;
}

/// A file under /tmp that is removed again at the end of the test.
class TempFile {
 public:
  explicit TempFile(const std::string& content = "") {
    std::array<char, 64> name{};
    (void)std::snprintf(name.data(), name.size(), "%s", "/tmp/test_bus_log_XXXXXX");
    const int fd = mkstemp(name.data());
    assert_true(fd >= 0);
    path_ = name.data();
    if (!content.empty()) {
      assert_int_equal(::write(fd, content.data(), content.size()),
                       static_cast<ssize_t>(content.size()));
    }
    assert_int_equal(::close(fd), 0);
  }
  ~TempFile() { (void)std::remove(path_.c_str()); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  TempFile(TempFile&&) = delete;
  TempFile& operator=(TempFile&&) = delete;

  [[nodiscard]] const char* path() const { return path_.c_str(); }
  [[nodiscard]] std::string content() const {
    std::string text;
    std::FILE* f = std::fopen(path_.c_str(), "rb");
    assert_non_null(f);
    std::array<char, 4096> buf{};
    std::size_t n = 0U;
    while ((n = std::fread(buf.data(), 1U, buf.size(), f)) > 0U) {
      text.append(buf.data(), n);
    }
    assert_int_equal(std::fclose(f), 0);
    return text;
  }

 private:
  std::string path_;
};

void expect_same_record(const canp::LogRecord& a, const canp::LogRecord& b) {
  assert_int_equal(a.seconds, b.seconds);
  assert_int_equal(a.nanoseconds, b.nanoseconds);
  assert_string_equal(a.iface.data(), b.iface.data());
  assert_true(hal::same_frame(a.frame, b.frame));
  assert_int_equal(a.fd_fdf_flag, b.fd_fdf_flag);
  assert_int_equal(static_cast<int>(a.direction), static_cast<int>(b.direction));
}

// ------------------------------------------------------------------ classic frames

void the_icd_example_line_is_read_field_by_field(void** /*state*/) {
  const canp::LogRecord r = parse_ok(kIcdLine);
  assert_int_equal(r.seconds, 1700000000U);
  assert_int_equal(r.nanoseconds, 123456000U);
  assert_string_equal(r.iface.data(), "vcan0");
  assert_int_equal(r.frame.id, 0x103U);
  assert_int_equal(r.frame.flags, 0U);
  assert_int_equal(r.frame.len, 8U);
  const std::array<std::uint8_t, 8> expected{0xEC, 0xF7, 0x17, 0x00, 0x2E, 0xFB, 0x07, 0xEC};
  assert_memory_equal(r.frame.data.data(), expected.data(), expected.size());
  assert_false(r.fd_fdf_flag);
  assert_int_equal(static_cast<int>(r.direction), static_cast<int>(canp::LogDirection::none));
}

void the_icd_example_line_round_trips_byte_for_byte(void** /*state*/) {
  expect_round_trip(kIcdLine);
}

void an_empty_classic_frame_is_read_with_length_zero(void** /*state*/) {
  const canp::LogRecord r = parse_ok(TS "123#");
  assert_int_equal(r.frame.id, 0x123U);
  assert_int_equal(r.frame.len, 0U);
  assert_int_equal(r.frame.flags, 0U);
}

void an_empty_classic_frame_round_trips(void** /*state*/) {
  expect_round_trip(TS "123#");
}

void lower_case_hex_is_read_and_written_in_upper_case(void** /*state*/) {
  const std::string written = format(parse_ok(TS "1ab#deadbeef"));
  assert_string_equal(written.c_str(), TS "1AB#DEADBEEF\n");
}

void the_highest_standard_id_round_trips(void** /*state*/) {
  expect_round_trip(TS "7FF#00");
}

void a_line_with_its_newline_reads_like_one_without(void** /*state*/) {
  const canp::LogRecord with = parse_ok(TS "103#ECF717002EFB07EC\n");
  expect_same_record(with, parse_ok(kIcdLine));
}

// ------------------------------------------------------------------ timestamps

void a_nine_digit_timestamp_keeps_its_nanoseconds(void** /*state*/) {
  const canp::LogRecord r = parse_ok("(1700000000.123456789) vcan0 123#");
  assert_int_equal(r.seconds, 1700000000U);
  assert_int_equal(r.nanoseconds, 123456789U);
}

void a_nine_digit_timestamp_round_trips_when_written_with_nine_digits(void** /*state*/) {
  expect_round_trip("(1700000000.000000001) vcan0 123#11", canp::FractionDigits::nano);
}

void six_digit_writing_truncates_nanoseconds_to_microseconds(void** /*state*/) {
  const std::string written = format(parse_ok("(1700000000.123456999) vcan0 123#"));
  assert_string_equal(written.c_str(), "(1700000000.123456) vcan0 123#\n");
}

void seconds_are_zero_padded_to_ten_digits_like_candump(void** /*state*/) {
  canp::LogRecord r = classic_record(0x1U, 0U);
  r.seconds = 5U;
  r.nanoseconds = 1000U;
  assert_string_equal(format(r).c_str(), "(0000000005.000001) vcan0 001#\n");
}

void the_largest_64_bit_seconds_value_round_trips(void** /*state*/) {
  const char* line = "(18446744073709551615.999999) vcan0 123#";
  assert_int_equal(parse_ok(line).seconds, UINT64_MAX);
  expect_round_trip(line);
}

void seconds_beyond_64_bits_are_refused(void** /*state*/) {
  expect_refused("(18446744073709551616.000000) vcan0 123#", canp::LogFault::bad_timestamp,
                 "out of range");
}

void a_timestamp_with_a_comma_is_refused(void** /*state*/) {
  expect_refused("(1700000000,123456) vcan0 123#", canp::LogFault::bad_timestamp, "'.'");
}

void a_timestamp_with_three_fraction_digits_is_refused(void** /*state*/) {
  expect_refused("(1700000000.123) vcan0 123#", canp::LogFault::bad_timestamp, "6 or 9");
}

void a_timestamp_with_seven_fraction_digits_is_refused(void** /*state*/) {
  expect_refused("(1700000000.1234567) vcan0 123#", canp::LogFault::bad_timestamp, "6 or 9");
}

void a_timestamp_with_ten_fraction_digits_is_refused(void** /*state*/) {
  expect_refused("(1700000000.1234567890) vcan0 123#", canp::LogFault::bad_timestamp, "6 or 9");
}

void a_timestamp_without_seconds_is_refused(void** /*state*/) {
  expect_refused("(.123456) vcan0 123#", canp::LogFault::bad_timestamp, "no seconds");
}

void a_timestamp_without_closing_parenthesis_is_refused(void** /*state*/) {
  expect_refused("(1700000000.123456 vcan0 123#", canp::LogFault::bad_timestamp, "')'");
}

void a_timestamp_glued_to_the_interface_is_refused(void** /*state*/) {
  expect_refused("(1700000000.123456)vcan0 123#", canp::LogFault::bad_timestamp, "no space");
}

// ------------------------------------------------------------------ extended IDs

void an_eight_digit_id_is_an_extended_frame(void** /*state*/) {
  const canp::LogRecord r = parse_ok(TS "1ABCDEF0#11");
  assert_int_equal(r.frame.id, 0x1ABCDEF0U);
  assert_int_equal(r.frame.flags, hal::kFlagExtended);
  assert_int_equal(r.frame.len, 1U);
}

void a_small_extended_id_keeps_its_eight_digits(void** /*state*/) {
  assert_int_equal(parse_ok(TS "00000123#").frame.flags, hal::kFlagExtended);
  expect_round_trip(TS "00000123#");
}

void the_highest_extended_id_round_trips(void** /*state*/) {
  expect_round_trip(TS "1FFFFFFF#0102030405060708");
}

// ------------------------------------------------------------------ remote frames

void a_remote_frame_without_dlc_has_length_zero(void** /*state*/) {
  const canp::LogRecord r = parse_ok(TS "123#R");
  assert_int_equal(r.frame.flags, hal::kFlagRemote);
  assert_int_equal(r.frame.len, 0U);
  expect_round_trip(TS "123#R");
}

void a_remote_frame_keeps_its_dlc_digit(void** /*state*/) {
  assert_int_equal(parse_ok(TS "123#R8").frame.len, 8U);
  expect_round_trip(TS "123#R8");
}

void a_lower_case_r_is_a_remote_frame(void** /*state*/) {
  const canp::LogRecord r = parse_ok(TS "123#r2");
  assert_int_equal(r.frame.flags, hal::kFlagRemote);
  assert_int_equal(r.frame.len, 2U);
}

void an_extended_remote_frame_round_trips(void** /*state*/) {
  assert_int_equal(parse_ok(TS "12345678#R3").frame.flags, hal::kFlagExtended | hal::kFlagRemote);
  expect_round_trip(TS "12345678#R3");
}

void a_remote_dlc_above_8_is_refused(void** /*state*/) {
  expect_refused(TS "123#R9", canp::LogFault::bad_remote, "0..8");
}

// ------------------------------------------------------------------ CAN FD

void an_fd_frame_with_flags_digit_1_has_bit_rate_switch(void** /*state*/) {
  const canp::LogRecord r = parse_ok(TS "123##1112233445566778899AABBCC");
  assert_int_equal(r.frame.flags, hal::kFlagFd | hal::kFlagFdBrs);
  assert_int_equal(r.frame.len, 12U);
  assert_int_equal(r.frame.data[11], 0xCCU);
  assert_false(r.fd_fdf_flag);
}

void an_fd_frame_with_flags_digit_2_has_the_error_state_indicator(void** /*state*/) {
  assert_int_equal(parse_ok(TS "123##2").frame.flags, hal::kFlagFd | hal::kFlagFdEsi);
}

void an_fd_frame_with_flags_digit_3_has_both_flags(void** /*state*/) {
  assert_int_equal(parse_ok(TS "12345678##3AA").frame.flags,
                   hal::kFlagExtended | hal::kFlagFd | hal::kFlagFdBrs | hal::kFlagFdEsi);
  expect_round_trip(TS "12345678##3AA");
}

void the_fdf_bit_of_newer_kernels_is_kept_for_the_round_trip(void** /*state*/) {
  const canp::LogRecord r = parse_ok(TS "123##5AA");
  assert_int_equal(r.frame.flags, hal::kFlagFd | hal::kFlagFdBrs);
  assert_true(r.fd_fdf_flag);
  expect_round_trip(TS "123##5AA");
}

void an_empty_fd_frame_round_trips(void** /*state*/) {
  assert_int_equal(parse_ok(TS "123##0").frame.len, 0U);
  expect_round_trip(TS "123##0");
}

void a_64_byte_fd_frame_round_trips(void** /*state*/) {
  std::string line = TS "123##1";
  for (int i = 0; i < 64; ++i) {
    line += "A5";
  }
  assert_int_equal(parse_ok(line.c_str()).frame.len, 64U);
  expect_round_trip(line.c_str());
}

void an_fd_frame_of_9_bytes_is_refused(void** /*state*/) {
  expect_refused(TS "123##0112233445566778899", canp::LogFault::bad_fd_length, "CAN FD length");
}

void an_fd_frame_over_64_bytes_is_refused(void** /*state*/) {
  std::string line = TS "123##0";
  for (int i = 0; i < 65; ++i) {
    line += "00";
  }
  expect_refused(line.c_str(), canp::LogFault::bad_fd_length, "64");
}

void an_unknown_fd_flag_is_refused(void** /*state*/) {
  expect_refused(TS "123##8", canp::LogFault::bad_fd_flags, "unknown CAN FD flag");
}

void a_missing_fd_flags_digit_is_refused(void** /*state*/) {
  expect_refused(TS "123##", canp::LogFault::bad_fd_flags, "flags digit");
}

// ------------------------------------------------------------------ error frames

void an_error_frame_maps_to_the_error_flag_and_class_bits(void** /*state*/) {
  const canp::LogRecord r = parse_ok(TS "20000004#0004000000000000");
  assert_int_equal(r.frame.flags, hal::kFlagError);
  assert_int_equal(r.frame.id, 0x4U);
  assert_int_equal(r.frame.len, 8U);
  assert_int_equal(r.frame.data[1], 0x04U);
}

void an_error_frame_round_trips_with_the_flag_in_its_id(void** /*state*/) {
  expect_round_trip(TS "20000004#0004000000000000");
  expect_round_trip(TS "3FFFFFFF#");
}

void an_error_frame_with_other_flag_bits_is_refused(void** /*state*/) {
  expect_refused(TS "A0000004#0004000000000000", canp::LogFault::bad_id, "flag bits");
}

void an_error_frame_as_fd_is_refused(void** /*state*/) {
  expect_refused(TS "20000004##0", canp::LogFault::bad_error_frame, "CAN FD");
}

void an_error_frame_as_remote_request_is_refused(void** /*state*/) {
  expect_refused(TS "20000004#R", canp::LogFault::bad_remote, "error frame");
}

// ------------------------------------------------------------------ what surrounds a frame

void lines_not_starting_with_a_parenthesis_are_skipped(void** /*state*/) {
  const std::array<const char*, 5> lines{
      "# comment", "", "\n", " " TS "123#",
      "DROPCOUNT: dropped 3 CAN frames on 'vcan0' socket (total drops 3)"};
  for (const char* line : lines) {
    canp::LogRecord record{};
    record.seconds = 42U;
    canp::LogError error{};
    assert_int_equal(static_cast<int>(parse(line, record, error)),
                     static_cast<int>(canp::LineResult::skipped));
    assert_int_equal(record.seconds, 42U);
  }
}

void the_received_marker_of_candump_x_is_read_and_written_back(void** /*state*/) {
  assert_int_equal(static_cast<int>(parse_ok(TS "123#00 R").direction),
                   static_cast<int>(canp::LogDirection::received));
  expect_round_trip(TS "123#00 R");
}

void the_sent_marker_of_candump_x_is_read_and_written_back(void** /*state*/) {
  assert_int_equal(static_cast<int>(parse_ok(TS "123#00 T").direction),
                   static_cast<int>(canp::LogDirection::sent));
  expect_round_trip(TS "123#00 T");
}

void a_padded_interface_name_round_trips_with_the_same_width(void** /*state*/) {
  // candump -l any: "vcan0" right-aligned to the 6 characters of "vcan10".
  const char* line = "(1700000000.123456)  vcan0 123#00";
  assert_string_equal(parse_ok(line).iface.data(), "vcan0");
  expect_round_trip(line, canp::FractionDigits::micro, 6U);
}

void a_fifteen_character_interface_name_is_accepted(void** /*state*/) {
  assert_string_equal(parse_ok("(1700000000.123456) abcdefghijklmno 123#").iface.data(),
                      "abcdefghijklmno");
}

// ------------------------------------------------------------------ malformed lines

void a_missing_interface_is_refused(void** /*state*/) {
  expect_refused("(1700000000.123456) 103#ECF717002EFB07EC", canp::LogFault::missing_interface,
                 "missing interface");
}

void a_line_with_only_a_timestamp_is_refused(void** /*state*/) {
  expect_refused("(1700000000.123456) ", canp::LogFault::missing_interface, "missing interface");
}

void a_missing_frame_is_refused(void** /*state*/) {
  expect_refused("(1700000000.123456) vcan0", canp::LogFault::missing_frame, "missing CAN frame");
}

void an_interface_name_over_15_characters_is_refused(void** /*state*/) {
  expect_refused("(1700000000.123456) abcdefghijklmnop 123#", canp::LogFault::bad_interface,
                 "15 characters");
}

void an_interface_name_with_a_control_character_is_refused(void** /*state*/) {
  expect_refused("(1700000000.123456) vc\tan0 123#", canp::LogFault::bad_interface,
                 "non-printable");
}

void a_bad_hex_digit_in_the_id_is_refused(void** /*state*/) {
  expect_refused(TS "12G#00", canp::LogFault::bad_id, "bad hex digit in CAN ID");
}

void an_id_of_four_digits_is_refused(void** /*state*/) {
  expect_refused(TS "1234#00", canp::LogFault::bad_id, "3 or 8 hex digits");
}

void a_frame_without_hash_is_refused(void** /*state*/) {
  expect_refused(TS "12300", canp::LogFault::bad_id, "no '#'");
}

void a_standard_id_above_7ff_is_refused(void** /*state*/) {
  expect_refused(TS "800#00", canp::LogFault::bad_id, "above 7FF");
}

void an_extended_id_above_1fffffff_is_refused(void** /*state*/) {
  expect_refused(TS "40000000#00", canp::LogFault::bad_id, "above 1FFFFFFF");
}

void a_bad_hex_digit_in_data_is_refused(void** /*state*/) {
  expect_refused(TS "123#0G", canp::LogFault::bad_data, "bad hex digit in data");
}

void an_odd_number_of_hex_digits_is_refused(void** /*state*/) {
  expect_refused(TS "123#ABC", canp::LogFault::odd_digit_count, "odd number of hex digits");
}

void a_classic_frame_of_9_bytes_is_refused(void** /*state*/) {
  expect_refused(TS "123#112233445566778899", canp::LogFault::classic_too_long,
                 "more than 8 data bytes");
}

void dotted_data_separators_are_refused(void** /*state*/) {
  expect_refused(TS "123#11.22", canp::LogFault::bad_data, "bad hex digit in data");
}

void a_len8_dlc_suffix_is_refused(void** /*state*/) {
  expect_refused(TS "123#1122334455667788_C", canp::LogFault::bad_data, "bad hex digit in data");
}

void trailing_garbage_after_the_frame_is_refused(void** /*state*/) {
  expect_refused(TS "123#00 X", canp::LogFault::trailing_garbage, "after the CAN frame");
}

void a_trailing_space_after_the_frame_is_refused(void** /*state*/) {
  expect_refused(TS "123#00 ", canp::LogFault::trailing_garbage, "after the CAN frame");
}

void a_carriage_return_line_end_is_refused(void** /*state*/) {
  expect_refused(TS "123#00\r\n", canp::LogFault::bad_data, "bad hex digit in data");
}

void a_nul_character_in_a_line_is_refused(void** /*state*/) {
  const char line[] = TS
      "123#00\0"
      "11";
  canp::LogRecord record{};
  canp::LogError error{};
  assert_int_equal(
      static_cast<int>(canp::parse_log_line(line, sizeof line - 1U, 3U, record, error)),
      static_cast<int>(canp::LineResult::error));
  assert_int_equal(static_cast<int>(error.fault), static_cast<int>(canp::LogFault::nul_character));
  assert_string_equal(error.message.data(), "bus log line 3: NUL character in the line");
}

void a_line_over_256_characters_is_refused(void** /*state*/) {
  const std::string line = std::string(TS "123#") + std::string(257U - std::strlen(TS "123#"), '0');
  assert_int_equal(line.size(), 257U);
  expect_refused(line.c_str(), canp::LogFault::line_too_long, "longer than 256");
}

void a_comment_of_exactly_256_characters_is_still_skipped(void** /*state*/) {
  const std::string line = "#" + std::string(255U, 'x') + "\n";
  canp::LogRecord record{};
  canp::LogError error{};
  assert_int_equal(static_cast<int>(parse(line.c_str(), record, error)),
                   static_cast<int>(canp::LineResult::skipped));
}

void the_message_reads_bus_log_line_number_colon_reason(void** /*state*/) {
  canp::LogRecord record{};
  canp::LogError error{};
  assert_int_equal(static_cast<int>(parse(TS "123#0G", record, error)),
                   static_cast<int>(canp::LineResult::error));
  assert_string_equal(error.message.data(), "bus log line 12: bad hex digit in data");
}

// ------------------------------------------------------------------ formatter refusals

void the_formatter_refuses_a_classic_frame_of_9_bytes(void** /*state*/) {
  assert_true(formatter_refuses(classic_record(0x123U, 9U)));
}

void the_formatter_refuses_an_fd_frame_of_9_bytes(void** /*state*/) {
  canp::LogRecord r = classic_record(0x123U, 9U);
  r.frame.flags = hal::kFlagFd;
  assert_true(formatter_refuses(r));
}

void the_formatter_refuses_a_standard_id_above_7ff(void** /*state*/) {
  assert_true(formatter_refuses(classic_record(0x800U, 0U)));
}

void the_formatter_refuses_bit_rate_switch_on_a_classic_frame(void** /*state*/) {
  canp::LogRecord r = classic_record(0x123U, 1U);
  r.frame.flags = hal::kFlagFdBrs;
  assert_true(formatter_refuses(r));
}

void the_formatter_refuses_an_extended_error_frame(void** /*state*/) {
  canp::LogRecord r = classic_record(0x4U, 8U);
  r.frame.flags = hal::kFlagError | hal::kFlagExtended;
  assert_true(formatter_refuses(r));
}

void the_formatter_refuses_an_empty_interface_name(void** /*state*/) {
  canp::LogRecord r = classic_record(0x123U, 0U);
  r.iface = {};
  assert_true(formatter_refuses(r));
}

void the_formatter_refuses_an_unterminated_interface_name(void** /*state*/) {
  canp::LogRecord r = classic_record(0x123U, 0U);
  r.iface.fill('a');
  assert_true(formatter_refuses(r));
}

void the_formatter_refuses_a_full_second_of_nanoseconds(void** /*state*/) {
  canp::LogRecord r = classic_record(0x123U, 0U);
  r.nanoseconds = 1000000000U;
  assert_true(formatter_refuses(r));
}

void the_formatter_needs_room_for_the_terminating_nul(void** /*state*/) {
  const canp::LogRecord r = parse_ok(kIcdLine);
  const std::size_t length = std::strlen(kIcdLine) + 1U;  // with '\n'
  std::array<char, canp::kLineBufferSize> out{};
  assert_int_equal(canp::format_log_line(r, canp::LogFormat{}, out.data(), length), 0U);
  assert_int_equal(canp::format_log_line(r, canp::LogFormat{}, out.data(), length + 1U), length);
}

// ------------------------------------------------------------------ reader

void the_reader_reports_the_line_number_of_the_first_error(void** /*state*/) {
  const TempFile file{
      "# candump log\n"  // 1
      "\n"               // 2
      TS
      "103#ECF717002EFB07EC\n"                  // 3
      "(1700000000.123457) vcan0 12345678#R\n"  // 4
      "comment between frames\n"                // 5
      "(1700000000.123458) vcan0 123##1AABB\n"  // 6
      "(1700000000.123459) vcan0 123#ABC\n"     // 7: odd digit count
      "(1700000000.123460) vcan0 123#0G\n"};    // 8: would be an error too
  canp::LogReader reader;
  assert_true(reader.open(file.path()));
  canp::LogRecord r{};
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
  assert_int_equal(reader.line_number(), 3U);
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
  assert_int_equal(reader.line_number(), 4U);
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
  assert_int_equal(reader.line_number(), 6U);
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::error));
  assert_int_equal(reader.line_number(), 7U);
  assert_int_equal(reader.error().line_number, 7U);
  assert_int_equal(static_cast<int>(reader.error().fault),
                   static_cast<int>(canp::LogFault::odd_digit_count));
  assert_string_equal(reader.error().message.data(),
                      "bus log line 7: odd number of hex digits in data");
  assert_true(reader.close());
}

void the_reader_stays_on_its_first_error(void** /*state*/) {
  const TempFile file{"(1700000000.123459) vcan0 123#ABC\n" TS "123#\n"};
  canp::LogReader reader;
  assert_true(reader.open(file.path()));
  canp::LogRecord r{};
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::error));
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::error));
  assert_int_equal(reader.error().line_number, 1U);
}

void the_reader_refuses_an_overlong_line_with_its_number(void** /*state*/) {
  const TempFile file{std::string(TS "123#\n") + "#" + std::string(300U, 'x') + "\n" + TS "123#\n"};
  canp::LogReader reader;
  assert_true(reader.open(file.path()));
  canp::LogRecord r{};
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::error));
  assert_int_equal(static_cast<int>(reader.error().fault),
                   static_cast<int>(canp::LogFault::line_too_long));
  assert_string_equal(reader.error().message.data(),
                      "bus log line 2: line longer than 256 characters");
}

void the_reader_reads_a_last_line_without_newline(void** /*state*/) {
  const TempFile file{TS "123#01\n" TS "456#02"};
  canp::LogReader reader;
  assert_true(reader.open(file.path()));
  canp::LogRecord r{};
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
  assert_int_equal(r.frame.id, 0x456U);
  assert_int_equal(static_cast<int>(reader.next(r)), static_cast<int>(canp::LogReader::Next::end));
}

void the_reader_of_an_empty_file_reports_the_end(void** /*state*/) {
  const TempFile file{};
  canp::LogReader reader;
  assert_true(reader.open(file.path()));
  canp::LogRecord r{};
  assert_int_equal(static_cast<int>(reader.next(r)), static_cast<int>(canp::LogReader::Next::end));
  assert_int_equal(reader.line_number(), 0U);
}

void the_reader_names_a_file_it_cannot_open(void** /*state*/) {
  canp::LogReader reader;
  assert_false(reader.open("/nonexistent/dir/x.log"));
  assert_int_equal(static_cast<int>(reader.error().fault),
                   static_cast<int>(canp::LogFault::io_error));
  assert_non_null(std::strstr(reader.error().message.data(), "/nonexistent/dir/x.log"));
  canp::LogRecord r{};
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::error));
}

void a_second_open_is_refused_and_the_reader_reads_on(void** /*state*/) {
  const TempFile file{TS "123#01\n"};
  canp::LogReader reader;
  assert_true(reader.open(file.path()));
  assert_false(reader.open(file.path()));
  assert_string_equal(reader.error().message.data(), "bus log: reader is already open");
  canp::LogRecord r{};
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
}

// ------------------------------------------------------------------ writer

canp::LogRecord random_record(std::mt19937_64& rng) {
  static constexpr std::array<const char*, 4> kNames{"vcan0", "can1", "vcan10", "abcdefghijklmno"};
  static constexpr std::array<std::uint8_t, 16> kFdLengths{0, 1,  2,  3,  4,  5,  6,  7,
                                                           8, 12, 16, 20, 24, 32, 48, 64};
  canp::LogRecord r{};
  r.seconds = (rng() % 4U == 0U) ? rng() : 1700000000U + rng() % 100000U;
  r.nanoseconds = static_cast<std::uint32_t>(rng() % 1000000U) * 1000U;
  (void)std::snprintf(r.iface.data(), r.iface.size(), "%s", kNames[rng() % kNames.size()]);
  r.direction = static_cast<canp::LogDirection>(rng() % 3U);
  const bool extended = rng() % 2U == 0U;
  r.frame.id = static_cast<std::uint32_t>(rng() & (extended ? 0x1FFFFFFFU : 0x7FFU));
  r.frame.flags = extended ? std::uint8_t{hal::kFlagExtended} : std::uint8_t{0U};
  switch (rng() % 4U) {
    case 0U:  // classic data
      r.frame.len = static_cast<std::uint8_t>(rng() % 9U);
      break;
    case 1U:  // remote request: no payload
      r.frame.flags = static_cast<std::uint8_t>(r.frame.flags | hal::kFlagRemote);
      r.frame.len = static_cast<std::uint8_t>(rng() % 9U);
      return r;
    case 2U: {  // CAN FD
      const std::uint64_t bits = rng();
      std::uint32_t flags = r.frame.flags | hal::kFlagFd;
      flags |= (bits & 1U) != 0U ? std::uint32_t{hal::kFlagFdBrs} : 0U;
      flags |= (bits & 2U) != 0U ? std::uint32_t{hal::kFlagFdEsi} : 0U;
      r.frame.flags = static_cast<std::uint8_t>(flags);
      r.fd_fdf_flag = (bits & 4U) != 0U;
      r.frame.len = kFdLengths[rng() % kFdLengths.size()];
      break;
    }
    default:  // error frame
      r.frame.flags = hal::kFlagError;
      r.frame.id = static_cast<std::uint32_t>(rng() & 0x1FFFFFFFU);
      r.frame.len = static_cast<std::uint8_t>(rng() % 9U);
      break;
  }
  for (std::size_t i = 0U; i < r.frame.len; ++i) {
    r.frame.data[i] = static_cast<std::uint8_t>(rng());
  }
  return r;
}

void a_thousand_random_frames_survive_writer_and_reader(void** /*state*/) {
  std::mt19937_64 rng{20240601U};
  std::vector<canp::LogRecord> records;
  for (int i = 0; i < 1000; ++i) {
    records.push_back(random_record(rng));
  }
  const TempFile file{};
  canp::LogWriter writer;
  assert_true(writer.open(file.path()));
  for (const canp::LogRecord& r : records) {
    if (!writer.write(r)) {
      print_error("%s\n", writer.error().message.data());
      fail();
    }
  }
  assert_true(writer.close());
  assert_int_equal(writer.lines_written(), 1000U);

  canp::LogReader reader;
  assert_true(reader.open(file.path()));
  canp::LogRecord back{};
  for (const canp::LogRecord& r : records) {
    assert_int_equal(static_cast<int>(reader.next(back)),
                     static_cast<int>(canp::LogReader::Next::record));
    expect_same_record(back, r);
  }
  assert_int_equal(static_cast<int>(reader.next(back)),
                   static_cast<int>(canp::LogReader::Next::end));
  assert_int_equal(reader.line_number(), 1000U);
  assert_true(reader.close());
}

void random_frames_keep_their_nanoseconds_in_a_nine_digit_log(void** /*state*/) {
  std::mt19937_64 rng{7U};
  const TempFile file{};
  canp::LogWriter writer;
  assert_true(writer.open(file.path(), canp::LogFormat{canp::FractionDigits::nano, 0U}));
  std::vector<canp::LogRecord> records;
  for (int i = 0; i < 100; ++i) {
    canp::LogRecord r = random_record(rng);
    r.nanoseconds = static_cast<std::uint32_t>(rng() % 1000000000U);
    records.push_back(r);
    assert_true(writer.write(r));
  }
  assert_true(writer.close());
  canp::LogReader reader;
  assert_true(reader.open(file.path()));
  canp::LogRecord back{};
  for (const canp::LogRecord& r : records) {
    assert_int_equal(static_cast<int>(reader.next(back)),
                     static_cast<int>(canp::LogReader::Next::record));
    expect_same_record(back, r);
  }
}

void a_candump_log_copied_through_reader_and_writer_is_byte_identical(void** /*state*/) {
  const std::string log = TS
      "103#ECF717002EFB07EC\n"
      "(1700000000.123457) vcan0 12345678#R\n"
      "(1700000000.123458) vcan0 123##1AABB\n"
      "(1700000000.123459) vcan0 123##5\n"
      "(1700000000.123460) vcan0 20000004#0004000000000000\n"
      "(1700000000.123461) vcan0 7FF#\n"
      "(0000000001.000000) can1 000#R8 T\n";
  const TempFile in{log};
  const TempFile out{};
  canp::LogReader reader;
  canp::LogWriter writer;
  assert_true(reader.open(in.path()));
  assert_true(writer.open(out.path()));
  canp::LogRecord r{};
  int copied = 0;
  while (reader.next(r) == canp::LogReader::Next::record && copied < 100) {
    assert_true(writer.write(r));
    ++copied;
  }
  assert_int_equal(static_cast<int>(reader.error().fault), static_cast<int>(canp::LogFault::none));
  assert_true(writer.close());
  assert_true(reader.close());
  assert_int_equal(copied, 7);
  assert_string_equal(out.content().c_str(), log.c_str());
}

void the_writer_refuses_an_unrepresentable_record_and_goes_on(void** /*state*/) {
  const TempFile file{};
  canp::LogWriter writer;
  assert_true(writer.open(file.path()));
  assert_false(writer.write(classic_record(0x123U, 9U)));
  assert_int_equal(static_cast<int>(writer.error().fault),
                   static_cast<int>(canp::LogFault::not_representable));
  assert_non_null(std::strstr(writer.error().message.data(), "bus log line 1: "));
  assert_true(writer.write(classic_record(0x123U, 1U)));
  assert_true(writer.close());
  assert_string_equal(file.content().c_str(), TS "123#01\n");
}

void the_writer_pads_the_interface_name_to_the_given_width(void** /*state*/) {
  const TempFile file{};
  canp::LogWriter writer;
  assert_true(writer.open(file.path(), canp::LogFormat{canp::FractionDigits::micro, 6U}));
  assert_true(writer.write(classic_record(0x123U, 0U)));
  assert_true(writer.close());
  assert_string_equal(file.content().c_str(), "(1700000000.123456)  vcan0 123#\n");
}

void the_writer_refuses_an_interface_width_over_15(void** /*state*/) {
  const TempFile file{};
  canp::LogWriter writer;
  assert_false(writer.open(file.path(), canp::LogFormat{canp::FractionDigits::micro, 16U}));
}

void a_failed_write_makes_close_report_failure(void** /*state*/) {
  std::FILE* full = std::fopen("/dev/full", "w");
  if (full == nullptr) {
    skip();
  }
  canp::LogWriter writer;
  assert_true(writer.attach(full));
  bool all_written = true;
  for (int i = 0; i < 200 && all_written; ++i) {  // more than one stdio buffer
    all_written = writer.write(classic_record(0x123U, 8U));
  }
  const bool closed = writer.close();
  assert_false(all_written && closed);
  assert_int_equal(static_cast<int>(writer.error().fault),
                   static_cast<int>(canp::LogFault::io_error));
  (void)std::fclose(full);
}

void a_writer_that_is_not_open_refuses_to_write(void** /*state*/) {
  canp::LogWriter writer;
  assert_false(writer.write(classic_record(0x123U, 0U)));
  assert_int_equal(static_cast<int>(writer.error().fault),
                   static_cast<int>(canp::LogFault::io_error));
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_icd_example_line_is_read_field_by_field),
      cmocka_unit_test(the_icd_example_line_round_trips_byte_for_byte),
      cmocka_unit_test(an_empty_classic_frame_is_read_with_length_zero),
      cmocka_unit_test(an_empty_classic_frame_round_trips),
      cmocka_unit_test(lower_case_hex_is_read_and_written_in_upper_case),
      cmocka_unit_test(the_highest_standard_id_round_trips),
      cmocka_unit_test(a_line_with_its_newline_reads_like_one_without),
      cmocka_unit_test(a_nine_digit_timestamp_keeps_its_nanoseconds),
      cmocka_unit_test(a_nine_digit_timestamp_round_trips_when_written_with_nine_digits),
      cmocka_unit_test(six_digit_writing_truncates_nanoseconds_to_microseconds),
      cmocka_unit_test(seconds_are_zero_padded_to_ten_digits_like_candump),
      cmocka_unit_test(the_largest_64_bit_seconds_value_round_trips),
      cmocka_unit_test(seconds_beyond_64_bits_are_refused),
      cmocka_unit_test(a_timestamp_with_a_comma_is_refused),
      cmocka_unit_test(a_timestamp_with_three_fraction_digits_is_refused),
      cmocka_unit_test(a_timestamp_with_seven_fraction_digits_is_refused),
      cmocka_unit_test(a_timestamp_with_ten_fraction_digits_is_refused),
      cmocka_unit_test(a_timestamp_without_seconds_is_refused),
      cmocka_unit_test(a_timestamp_without_closing_parenthesis_is_refused),
      cmocka_unit_test(a_timestamp_glued_to_the_interface_is_refused),
      cmocka_unit_test(an_eight_digit_id_is_an_extended_frame),
      cmocka_unit_test(a_small_extended_id_keeps_its_eight_digits),
      cmocka_unit_test(the_highest_extended_id_round_trips),
      cmocka_unit_test(a_remote_frame_without_dlc_has_length_zero),
      cmocka_unit_test(a_remote_frame_keeps_its_dlc_digit),
      cmocka_unit_test(a_lower_case_r_is_a_remote_frame),
      cmocka_unit_test(an_extended_remote_frame_round_trips),
      cmocka_unit_test(a_remote_dlc_above_8_is_refused),
      cmocka_unit_test(an_fd_frame_with_flags_digit_1_has_bit_rate_switch),
      cmocka_unit_test(an_fd_frame_with_flags_digit_2_has_the_error_state_indicator),
      cmocka_unit_test(an_fd_frame_with_flags_digit_3_has_both_flags),
      cmocka_unit_test(the_fdf_bit_of_newer_kernels_is_kept_for_the_round_trip),
      cmocka_unit_test(an_empty_fd_frame_round_trips),
      cmocka_unit_test(a_64_byte_fd_frame_round_trips),
      cmocka_unit_test(an_fd_frame_of_9_bytes_is_refused),
      cmocka_unit_test(an_fd_frame_over_64_bytes_is_refused),
      cmocka_unit_test(an_unknown_fd_flag_is_refused),
      cmocka_unit_test(a_missing_fd_flags_digit_is_refused),
      cmocka_unit_test(an_error_frame_maps_to_the_error_flag_and_class_bits),
      cmocka_unit_test(an_error_frame_round_trips_with_the_flag_in_its_id),
      cmocka_unit_test(an_error_frame_with_other_flag_bits_is_refused),
      cmocka_unit_test(an_error_frame_as_fd_is_refused),
      cmocka_unit_test(an_error_frame_as_remote_request_is_refused),
      cmocka_unit_test(lines_not_starting_with_a_parenthesis_are_skipped),
      cmocka_unit_test(the_received_marker_of_candump_x_is_read_and_written_back),
      cmocka_unit_test(the_sent_marker_of_candump_x_is_read_and_written_back),
      cmocka_unit_test(a_padded_interface_name_round_trips_with_the_same_width),
      cmocka_unit_test(a_fifteen_character_interface_name_is_accepted),
      cmocka_unit_test(a_missing_interface_is_refused),
      cmocka_unit_test(a_line_with_only_a_timestamp_is_refused),
      cmocka_unit_test(a_missing_frame_is_refused),
      cmocka_unit_test(an_interface_name_over_15_characters_is_refused),
      cmocka_unit_test(an_interface_name_with_a_control_character_is_refused),
      cmocka_unit_test(a_bad_hex_digit_in_the_id_is_refused),
      cmocka_unit_test(an_id_of_four_digits_is_refused),
      cmocka_unit_test(a_frame_without_hash_is_refused),
      cmocka_unit_test(a_standard_id_above_7ff_is_refused),
      cmocka_unit_test(an_extended_id_above_1fffffff_is_refused),
      cmocka_unit_test(a_bad_hex_digit_in_data_is_refused),
      cmocka_unit_test(an_odd_number_of_hex_digits_is_refused),
      cmocka_unit_test(a_classic_frame_of_9_bytes_is_refused),
      cmocka_unit_test(dotted_data_separators_are_refused),
      cmocka_unit_test(a_len8_dlc_suffix_is_refused),
      cmocka_unit_test(trailing_garbage_after_the_frame_is_refused),
      cmocka_unit_test(a_trailing_space_after_the_frame_is_refused),
      cmocka_unit_test(a_carriage_return_line_end_is_refused),
      cmocka_unit_test(a_nul_character_in_a_line_is_refused),
      cmocka_unit_test(a_line_over_256_characters_is_refused),
      cmocka_unit_test(a_comment_of_exactly_256_characters_is_still_skipped),
      cmocka_unit_test(the_message_reads_bus_log_line_number_colon_reason),
      cmocka_unit_test(the_formatter_refuses_a_classic_frame_of_9_bytes),
      cmocka_unit_test(the_formatter_refuses_an_fd_frame_of_9_bytes),
      cmocka_unit_test(the_formatter_refuses_a_standard_id_above_7ff),
      cmocka_unit_test(the_formatter_refuses_bit_rate_switch_on_a_classic_frame),
      cmocka_unit_test(the_formatter_refuses_an_extended_error_frame),
      cmocka_unit_test(the_formatter_refuses_an_empty_interface_name),
      cmocka_unit_test(the_formatter_refuses_an_unterminated_interface_name),
      cmocka_unit_test(the_formatter_refuses_a_full_second_of_nanoseconds),
      cmocka_unit_test(the_formatter_needs_room_for_the_terminating_nul),
      cmocka_unit_test(the_reader_reports_the_line_number_of_the_first_error),
      cmocka_unit_test(the_reader_stays_on_its_first_error),
      cmocka_unit_test(the_reader_refuses_an_overlong_line_with_its_number),
      cmocka_unit_test(the_reader_reads_a_last_line_without_newline),
      cmocka_unit_test(the_reader_of_an_empty_file_reports_the_end),
      cmocka_unit_test(the_reader_names_a_file_it_cannot_open),
      cmocka_unit_test(a_second_open_is_refused_and_the_reader_reads_on),
      cmocka_unit_test(a_thousand_random_frames_survive_writer_and_reader),
      cmocka_unit_test(random_frames_keep_their_nanoseconds_in_a_nine_digit_log),
      cmocka_unit_test(a_candump_log_copied_through_reader_and_writer_is_byte_identical),
      cmocka_unit_test(the_writer_refuses_an_unrepresentable_record_and_goes_on),
      cmocka_unit_test(the_writer_pads_the_interface_name_to_the_given_width),
      cmocka_unit_test(the_writer_refuses_an_interface_width_over_15),
      cmocka_unit_test(a_failed_write_makes_close_report_failure),
      cmocka_unit_test(a_writer_that_is_not_open_refuses_to_write),
  };
  return cmocka_run_group_tests_name("bus log", tests, nullptr, nullptr);
}

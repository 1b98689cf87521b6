/**
 * @file test_injector.cpp
 * @brief The CAN fault injector (tests/inject): its fault words and command
 * line, and every fault kind of its logic driven with frames in virtual time,
 * checked against can_protocol's own pair receiver where it matters.
 */
#include <initializer_list>
#include <map>
#include <string>
#include <vector>

#include "can_protocol/crc8.hpp"
#include "can_protocol/icd.hpp"
#include "can_protocol/srdo_receiver.hpp"
#include "hal/can_port.hpp"
#include "tests/inject/event_log.hpp"
#include "tests/inject/fault_spec.hpp"
#include "tests/inject/injector.hpp"
#include "tests/inject/options.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/frames.hpp"

namespace {

using inject::Outgoing;
using inject::Side;
using Out = std::vector<Outgoing>;
using testframes::encoder_pair;
using testframes::frame;

constexpr std::uint64_t kS = 1000000U;   ///< one second in us
constexpr std::uint64_t kT0 = 5U * kS;   ///< the injectors' origin
constexpr std::uint64_t kCycle = 4000U;  ///< 4 ms

// ---------------------------------------------------------------- helpers

void expect_contains(const std::string& text, const char* part) {
  if (text.find(part) == std::string::npos) {
    print_error("'%s' does not contain '%s'\n", text.c_str(), part);
    fail();
  }
}

inject::FaultSpec spec(const char* word) {
  inject::FaultSpec s;
  std::string error;
  if (!inject::parse_fault(word, s, error)) {
    print_error("'%s' refused: %s\n", word, error.c_str());
    fail();
  }
  return s;
}

std::string refusal(const char* word) {
  inject::FaultSpec s;
  std::string error;
  if (inject::parse_fault(word, s, error)) {
    print_error("'%s' accepted\n", word);
    fail();
  }
  return error;
}

inject::Injector make(std::initializer_list<const char*> words, std::uint64_t origin = kT0) {
  inject::InjectorConfig c;
  for (const char* w : words) {
    c.faults.push_back(spec(w));
  }
  c.origin_us = origin;
  return inject::Injector(std::move(c));
}

inject::Injector make_random(std::uint64_t seed, double rate,
                             std::vector<inject::RandomKind> kinds) {
  inject::InjectorConfig c;
  c.origin_us = kT0;
  c.seed = seed;
  c.random_rate = rate;
  c.random_kinds = std::move(kinds);
  return inject::Injector(std::move(c));
}

Out list(const inject::Batch& b) {
  return Out(b.begin(), b.end());
}

Out send(inject::Injector& inj, const hal::CanFrame& f, std::uint64_t t, Side from = Side::kRobot) {
  return list(inj.on_frame(f, from, t));
}

/// Both halves of axis 1's pair, normal at @p t and inverted 100 us later.
Out send_pair(inject::Injector& inj, const canp::FramePair& p, std::uint64_t t) {
  Out out = send(inj, p.normal, t);
  const Out second = send(inj, p.inverted, t + 100U);
  out.insert(out.end(), second.begin(), second.end());
  return out;
}

hal::CanFrame f103(std::uint8_t counter) {
  return encoder_pair(1U, counter).normal;
}

void expect_frame(const Outgoing& o, const hal::CanFrame& f, Side to, bool injected) {
  if (!hal::same_frame(o.frame, f)) {
    print_error("sent %s, expected %s\n", inject::frame_text(o.frame).c_str(),
                inject::frame_text(f).c_str());
    fail();
  }
  assert_int_equal(static_cast<int>(o.to), static_cast<int>(to));
  assert_int_equal(o.injected, injected);
}

canp::SrdoReceiver receiver(std::uint16_t cob, std::uint8_t dlc) {
  canp::SrdoReceiver rx;
  assert_true(rx.configure(canp::SrdoConfig{cob, dlc, 2000U, 10000U}, kT0));
  return rx;
}

/// Feed @p frames (all of @p rx's object) at @p t; the events that are not kNone.
std::vector<canp::PairEvent> feed(canp::SrdoReceiver& rx, const Out& frames, std::uint64_t t) {
  std::vector<canp::PairEvent> events;
  for (const Outgoing& o : frames) {
    const canp::PairEvent e = rx.on_frame(o.frame, t);
    if (e.kind != canp::PairEvent::Kind::kNone) {
      events.push_back(e);
    }
    t += 10U;
  }
  return events;
}

canp::EncoderSample decode_any_half(const hal::CanFrame& f) {
  std::array<std::uint8_t, 8> p{};
  for (std::size_t i = 0U; i < 8U; ++i) {
    p[i] = (f.id % 2U == 1U) ? f.data[i] : static_cast<std::uint8_t>(~f.data[i]);
  }
  return canp::decode_encoder(p.data());
}

// ---------------------------------------------------------------- fault words

void a_drop_with_a_window_parses_start_and_duration_in_microseconds(void** /*state*/) {
  const inject::FaultSpec s = spec("drop:0x103@2+0.5");
  assert_int_equal(static_cast<int>(s.kind), static_cast<int>(inject::FaultKind::kDrop));
  assert_int_equal(s.cob_ids.size(), 1U);
  assert_int_equal(s.cob_ids[0], 0x103U);
  assert_int_equal(s.start_us, 2U * kS);
  assert_true(s.duration_us.has_value());
  assert_int_equal(*s.duration_us, 500000U);
  assert_string_equal(s.text.c_str(), "drop:0x103@2+0.5");
}

void a_fault_without_a_duration_has_none(void** /*state*/) {
  assert_false(spec("drop:0x103@2").duration_us.has_value());
}

void seconds_are_read_exactly_to_the_microsecond(void** /*state*/) {
  const inject::FaultSpec s = spec("drop:0x7FF@0.000001+1.25");
  assert_int_equal(s.start_us, 1U);
  assert_int_equal(*s.duration_us, 1250000U);
  assert_int_equal(s.cob_ids[0], 0x7FFU);
}

void a_delay_takes_fractional_milliseconds(void** /*state*/) {
  assert_int_equal(spec("delay:0x103:2.5@1").delay_us, 2500U);
  assert_int_equal(spec("delay:0x103:0.001@1+1").delay_us, 1U);
}

void every_documented_fault_word_parses_to_its_kind(void** /*state*/) {
  struct Case {
    const char* word;
    inject::FaultKind kind;
  };
  using K = inject::FaultKind;
  const Case cases[] = {
      {"drop:0x103@2", K::kDrop},
      {"drop:0x103@2+1", K::kDrop},
      {"delay:0x103:5@2+1", K::kDelay},
      {"duplicate:0x104@2+1", K::kDuplicate},
      {"replay:0x103:3@2", K::kReplay},
      {"reorder:0x10F@2", K::kReorder},
      {"flip:0x103:7:0@2", K::kFlip},
      {"forge-stale:0x103@2", K::kForgeStale},
      {"readdress:0x103:0x105@2+0.1", K::kReaddress},
      {"insert:0x111:0011223344556677@2", K::kInsert},
      {"insert:0x111:@2", K::kInsert},
      {"silence:0x103,0x104@2+1", K::kSilence},
      {"silence-all@2+0.05", K::kSilenceAll},
      {"silence-all@2", K::kSilenceAll},
      {"flood:0x001:2000@2+0.5", K::kFlood},
      {"error-frame:busoff@2", K::kErrorFrame},
      {"error-frame:0x044@2+0.1", K::kErrorFrame},
      {"enc-freeze:1@2+1", K::kEncFreeze},
      {"enc-jump:2:50000@2", K::kEncJump},
      {"enc-velocity:3:-300@2+1", K::kEncVelocity},
      {"enc-range:6@2+1", K::kEncRange},
      {"enc-range:6:-7000000@2", K::kEncRange},
  };
  for (const Case& c : cases) {
    assert_int_equal(static_cast<int>(spec(c.word).kind), static_cast<int>(c.kind));
  }
}

void the_parameters_of_each_kind_are_read(void** /*state*/) {
  assert_int_equal(spec("replay:0x103:3@2").replay_depth, 3U);
  const inject::FaultSpec flip = spec("flip:0x104:3:6@2");
  assert_int_equal(flip.byte_index, 3U);
  assert_int_equal(flip.bit_index, 6U);
  assert_int_equal(spec("readdress:0x103:0x105@2").new_cob_id, 0x105U);
  const inject::FaultSpec ins = spec("insert:0x111:0011223344556677@2");
  assert_true(hal::same_frame(ins.frame, frame(0x111U, "0011223344556677")));
  assert_int_equal(spec("insert:0x111:@2").frame.len, 0U);
  const inject::FaultSpec sil = spec("silence:0x103,0x104,0x10F@2+1");
  assert_int_equal(sil.cob_ids.size(), 3U);
  assert_int_equal(sil.cob_ids[2], 0x10FU);
  assert_true(spec("silence-all@2").cob_ids.empty());
}

void a_flood_reads_its_rate_and_period(void** /*state*/) {
  const inject::FaultSpec s = spec("flood:0x001:2000@1+0.5");
  assert_int_equal(s.cob_ids[0], 0x001U);
  assert_near(s.rate_hz, 2000.0, 1e-9);
  assert_int_equal(s.period_us, 500U);
}

void an_error_frame_accepts_class_names_and_hex_bits(void** /*state*/) {
  assert_int_equal(spec("error-frame:busoff@1").error_class, hal::kErrBusOff);
  assert_int_equal(spec("error-frame:ctrl@1").error_class, hal::kErrController);
  assert_int_equal(spec("error-frame:prot@1").error_class, hal::kErrProtocol);
  assert_int_equal(spec("error-frame:restarted@1").error_class, hal::kErrRestarted);
  assert_int_equal(spec("error-frame:0x044@1").error_class, 0x044U);
}

void an_encoder_fault_names_both_cob_ids_of_its_axis(void** /*state*/) {
  const inject::FaultSpec s = spec("enc-jump:2:-500@1");
  assert_int_equal(s.axis, 2U);
  assert_int_equal(s.cob_ids.size(), 2U);
  assert_int_equal(s.cob_ids[0], 0x105U);
  assert_int_equal(s.cob_ids[1], 0x106U);
  assert_int_equal(s.position_urad, -500);
  assert_int_equal(spec("enc-velocity:6:-300@1").cob_ids[0], 0x10DU);
  assert_int_equal(spec("enc-velocity:6:-300@1").velocity_mrad_s, -300);
}

void enc_range_defaults_to_a_position_outside_any_joint_range(void** /*state*/) {
  const inject::FaultSpec s = spec("enc-range:4@1");
  assert_true(s.position_urad > 6283186);  // beyond +-360 deg
  assert_int_equal(spec("enc-range:4:4000000@1").position_urad, 4000000);
}

void bad_fault_words_are_refused_with_a_precise_message(void** /*state*/) {
  struct Case {
    const char* word;
    const char* message;
  };
  const Case cases[] = {
      {"drop:0x103", "no @START"},
      {"drop:0x103@1@2", "more than one '@'"},
      {"dorp:0x103@1", "unknown kind 'dorp' (known: drop, delay,"},
      {"drop:0x1G3@1", "COB-ID '0x1G3' is not a standard COB-ID 0x000..0x7FF"},
      {"drop:103@1", "COB-ID '103' is not a standard COB-ID"},
      {"drop:0x800@1", "COB-ID '0x800'"},
      {"drop:0x103@-1", "START '-1' is not a number of seconds"},
      {"drop:0x103@abc", "START 'abc'"},
      {"drop:0x103@1.0000001", "more than 6 decimals"},
      {"drop:0x103@1+0", "DURATION must be more than 0 s"},
      {"drop:0x103@1+x", "DURATION 'x'"},
      {"drop@1", "0 parameter(s) after 'drop'; usage: drop:COB@T[+D]"},
      {"drop:0x103:5@1", "2 parameter(s) after 'drop'"},
      {"delay:0x103:0@1", "delay MS must be more than 0"},
      {"delay:0x103:fast@1", "delay MS 'fast' is not a number of milliseconds"},
      {"replay:0x103:0@1", "replay N '0' is not 1..256"},
      {"replay:0x103:257@1", "replay N '257'"},
      {"reorder:0x103@1+1", "reorder takes no +DURATION"},
      {"flip:0x103:64:0@1", "BYTE '64' is not 0..63"},
      {"flip:0x103:7:8@1", "BIT '8' is not 0..7"},
      {"forge-stale:0x104@1", "0x104 is not the normal COB-ID of an SRDO"},
      {"forge-stale:0x103@1+1", "forge-stale takes no +DURATION"},
      {"readdress:0x103:0x103@1", "NEWCOB is the same as COB"},
      {"readdress:0x103:0x9999@1", "NEWCOB '0x9999'"},
      {"insert:0x111:123@1", "HEXDATA '123' is not 0..8 bytes"},
      {"insert:0x111:001122334455667788@1", "HEXDATA"},
      {"insert:0x111:zz@1", "not a hex digit"},
      {"insert:0x111@1", "usage: insert:COB:HEXDATA@T"},
      {"silence:0x103,,0x104@1", "COB-ID '' is not a standard COB-ID"},
      {"drop:@1", "an empty parameter; usage: drop:COB@T[+D]"},
      {"silence:0x103,0x103@1", "0x103 is listed twice"},
      {"silence-all:0x103@1", "1 parameter(s) after 'silence-all'"},
      {"flood:0x001:1000@1", "flood needs a +DURATION"},
      {"flood:0x001:0@1+1", "RATE_HZ '0' is not in (0, 100000]"},
      {"flood:0x001:200000@1+1", "RATE_HZ '200000'"},
      {"error-frame:boom@1", "error class 'boom' is not one of txtimeout"},
      {"error-frame:0x200@1", "error class '0x200'"},
      {"enc-freeze:0@1", "axis J '0' is not 1..6"},
      {"enc-freeze:7@1", "axis J '7'"},
      {"enc-jump:1@1", "usage: enc-jump:J:URAD@T[+D]"},
      {"enc-jump:1:1.5@1", "URAD '1.5' is not a signed decimal integer"},
      {"enc-velocity:1:9999999999@1", "MRAD_S '9999999999'"},
  };
  for (const Case& c : cases) {
    const std::string e = refusal(c.word);
    expect_contains(e, ("fault '" + std::string(c.word) + "': ").c_str());
    expect_contains(e, c.message);
  }
}

void random_kinds_parse_with_and_without_parameters(void** /*state*/) {
  std::vector<inject::RandomKind> k;
  std::string error;
  assert_true(
      inject::parse_random_kinds("drop,delay:2.5,replay:4,reorder,flip,duplicate", k, error));
  assert_int_equal(k.size(), 6U);
  assert_int_equal(static_cast<int>(k[1].id), static_cast<int>(inject::RandomKindId::kDelay));
  assert_int_equal(k[1].param, 2500U);
  assert_int_equal(k[2].param, 4U);
  assert_string_equal(inject::random_kind_text(k[1]).c_str(), "delay:2.500");
  assert_true(inject::parse_random_kinds("replay", k, error));
  assert_int_equal(k[0].param, 1U);
  assert_int_equal(inject::default_random_kinds().size(), 4U);
}

void bad_random_kinds_are_refused_with_a_precise_message(void** /*state*/) {
  std::vector<inject::RandomKind> k;
  std::string error;
  assert_false(inject::parse_random_kinds("drop,explode", k, error));
  expect_contains(error, "unknown kind 'explode' (known: drop, duplicate, flip");
  assert_false(inject::parse_random_kinds("drop,drop", k, error));
  expect_contains(error, "'drop' is listed twice");
  assert_false(inject::parse_random_kinds("drop:3", k, error));
  expect_contains(error, "'drop' takes no parameter");
  assert_false(inject::parse_random_kinds("delay:0", k, error));
  expect_contains(error, "delay MS '0'");
  assert_false(inject::parse_random_kinds("", k, error));
}

// ---------------------------------------------------------------- command line

void the_command_line_reads_every_option_and_fault(void** /*state*/) {
  inject::Options o;
  std::string error;
  const std::vector<std::string> args{"--robot",
                                      "vcan2",
                                      "--plc=vcan0",
                                      "drop:0x103@1",
                                      "--log",
                                      "/tmp/x.jsonl",
                                      "--seed",
                                      "42",
                                      "--random-rate",
                                      "0.05",
                                      "--random-kinds=drop,flip",
                                      "--start-delay-s",
                                      "1.5",
                                      "flip:0x104:0:1@2+1"};
  assert_int_equal(static_cast<int>(inject::parse_options(args, o, error)),
                   static_cast<int>(inject::ParseOutcome::kRun));
  assert_string_equal(o.robot_if.c_str(), "vcan2");
  assert_string_equal(o.plc_if.c_str(), "vcan0");
  assert_string_equal(o.log_path.c_str(), "/tmp/x.jsonl");
  assert_int_equal(o.seed, 42U);
  assert_near(o.random_rate, 0.05, 1e-12);
  assert_int_equal(o.random_kinds.size(), 2U);
  assert_int_equal(o.start_delay_us, 1500000U);
  assert_int_equal(o.faults.size(), 2U);
  assert_int_equal(o.args.size(), args.size());
}

void help_is_recognised_anywhere(void** /*state*/) {
  inject::Options o;
  std::string error;
  assert_int_equal(static_cast<int>(inject::parse_options({"--robot", "a", "--help"}, o, error)),
                   static_cast<int>(inject::ParseOutcome::kHelp));
  expect_contains(inject::help_text(), "enc-range:J[:URAD]@T[+D]");
  expect_contains(inject::help_text(), "vcan has no arbitration");
}

void words_after_a_double_dash_are_fault_words_in_their_order(void** /*state*/) {
  inject::Options o;
  std::string error;
  assert_int_equal(
      static_cast<int>(inject::parse_options(
          {"drop:0x103@1", "--rob", "vcan2", "--plc", "vcan0", "--", "flip:0x104:0:1@2"}, o,
          error)),
      static_cast<int>(inject::ParseOutcome::kRun));
  assert_string_equal(o.robot_if.c_str(), "vcan2");
  assert_int_equal(o.faults.size(), 2U);
  assert_int_equal(static_cast<int>(o.faults[0].kind), static_cast<int>(inject::FaultKind::kDrop));
  assert_int_equal(static_cast<int>(o.faults[1].kind), static_cast<int>(inject::FaultKind::kFlip));
}

void the_usage_names_every_option_and_the_exit_statuses(void** /*state*/) {
  for (const char* option :
       {"--robot IF", "--plc IF", "--log FILE", "--seed N", "--random-rate P",
        "--random-kinds LIST", "--start-delay-s S", "-h, --help", "Exit status:"}) {
    expect_contains(inject::usage_text(), option);
  }
  expect_contains(inject::help_text(), inject::usage_text());
}

void bad_command_lines_are_refused_with_a_precise_message(void** /*state*/) {
  struct Case {
    std::vector<std::string> args;
    const char* message;
  };
  const Case cases[] = {
      {{"--plc", "vcan0"}, "--robot IF is required"},
      {{"--robot", "vcan2"}, "--plc IF is required"},
      {{"--robot", "vcan0", "--plc", "vcan0"}, "--robot and --plc are both 'vcan0'"},
      {{"--robot", "vcan2", "--plc"}, "--plc needs a value"},
      {{"--robot", "vcan2", "--plc", "vcan0", "--bogus"}, "unknown option '--bogus'"},
      {{"--robot", "vcan2", "--plc", "vcan0", "-x"}, "unknown option '-x'"},
      {{"--robot", "vcan2", "--plc", "vcan0", "--random", "0.1"}, "ambiguous option '--random'"},
      {{"--robot", "vcan2", "--plc", "vcan0", "--help=yes"}, "--help takes no value"},
      {{"--robot", "a_name_far_too_long", "--plc", "vcan0"}, "is not an interface name"},
      {{"--robot", "vcan2", "--plc", "vcan0", "--seed", "-1"}, "--seed '-1' is not an unsigned"},
      {{"--robot", "vcan2", "--plc", "vcan0", "--random-rate", "1.5"},
       "--random-rate '1.5' is not a probability 0..1"},
      {{"--robot", "vcan2", "--plc", "vcan0", "--random-kinds", "drop"},
       "--random-kinds needs --random-rate"},
      {{"--robot", "vcan2", "--plc", "vcan0", "--start-delay-s", "x"}, "--start-delay-s 'x'"},
      {{"--robot", "vcan2", "--plc", "vcan0", "drop:0x103"}, "fault 'drop:0x103': no @START"},
  };
  for (const Case& c : cases) {
    inject::Options o;
    std::string error;
    assert_int_equal(static_cast<int>(inject::parse_options(c.args, o, error)),
                     static_cast<int>(inject::ParseOutcome::kError));
    expect_contains(error, c.message);
  }
}

// ---------------------------------------------------------------- forwarding

void without_faults_every_frame_goes_unchanged_to_the_other_side(void** /*state*/) {
  inject::Injector inj = make({});
  const hal::CanFrame enc = f103(1U);
  Out out = send(inj, enc, kT0 + 10U, Side::kRobot);
  assert_int_equal(out.size(), 1U);
  expect_frame(out[0], enc, Side::kPlc, false);
  hal::CanFrame fd = frame(0x123U, "00112233445566778899");
  fd.flags = hal::kFlagFd;
  hal::CanFrame ext = frame(0x12345U, "01");
  ext.flags = hal::kFlagExtended;
  for (const hal::CanFrame& f : {frame(0x101U, "A5000700"), fd, ext}) {
    out = send(inj, f, kT0 + 20U, Side::kPlc);
    assert_int_equal(out.size(), 1U);
    expect_frame(out[0], f, Side::kRobot, false);
  }
  assert_int_equal(inj.counters().forwarded_robot_to_plc, 1U);
  assert_int_equal(inj.counters().forwarded_plc_to_robot, 3U);
}

void error_frames_received_are_not_forwarded(void** /*state*/) {
  inject::Injector inj = make({});
  hal::CanFrame err = frame(hal::kErrBusOff, "0000000000000000");
  err.flags = hal::kFlagError;
  assert_true(send(inj, err, kT0).empty());
  assert_int_equal(inj.counters().error_frames_received, 1U);
}

void nothing_is_injected_before_the_origin(void** /*state*/) {
  inject::Injector inj = make({"drop:0x103@0+10"}, kT0);
  assert_int_equal(send(inj, f103(1U), kT0 - 1U).size(), 1U);
  assert_true(send(inj, f103(2U), kT0).empty());
}

// ---------------------------------------------------------------- drop

void a_drop_window_drops_exactly_the_frames_inside_it(void** /*state*/) {
  inject::Injector inj = make({"drop:0x103@1+0.5"});
  const std::uint64_t start = kT0 + kS;
  const std::uint64_t end = start + kS / 2U;
  assert_int_equal(send(inj, f103(1U), start - 1U).size(), 1U);
  assert_true(send(inj, f103(2U), start).empty());
  assert_true(send(inj, f103(3U), start + 250000U).empty());
  assert_true(send(inj, f103(4U), end - 1U).empty());
  assert_int_equal(send(inj, f103(5U), end).size(), 1U);
  assert_int_equal(inj.counters().dropped, 3U);
}

void a_drop_without_duration_drops_only_the_next_frame_of_its_cob_id(void** /*state*/) {
  inject::Injector inj = make({"drop:0x103@1"});
  const std::uint64_t start = kT0 + kS;
  assert_int_equal(send(inj, f103(1U), start - 1U).size(), 1U);
  assert_int_equal(send(inj, encoder_pair(1U, 2U).inverted, start + 1U).size(), 1U);
  assert_true(send(inj, f103(2U), start + 2U).empty());
  assert_int_equal(send(inj, f103(3U), start + 3U).size(), 1U);
  assert_int_equal(inj.counters().dropped, 1U);
}

void a_fault_acts_on_its_cob_id_in_both_directions(void** /*state*/) {
  inject::Injector inj = make({"drop:0x181@1+1"});
  const hal::CanFrame v = frame(0x181U, "0102030405060708");
  assert_true(send(inj, v, kT0 + kS, Side::kRobot).empty());
  assert_true(send(inj, v, kT0 + kS + 1U, Side::kPlc).empty());
  const Out out = send(inj, frame(0x182U, "0102030405060708"), kT0 + kS + 2U, Side::kPlc);
  assert_int_equal(out.size(), 1U);
  assert_int_equal(static_cast<int>(out[0].to), static_cast<int>(Side::kRobot));
}

// ---------------------------------------------------------------- delay

void a_delay_releases_the_frame_exactly_ms_later(void** /*state*/) {
  inject::Injector inj = make({"delay:0x103:2.5@1"});
  const std::uint64_t t = kT0 + kS;
  assert_true(send(inj, f103(1U), t).empty());
  assert_int_equal(inj.next_due_us(), t + 2500U);
  assert_true(inj.poll(t + 2499U).empty());
  const Out out = list(inj.poll(t + 2500U));
  assert_int_equal(out.size(), 1U);
  expect_frame(out[0], f103(1U), Side::kPlc, false);
  assert_int_equal(send(inj, f103(2U), t + 4000U).size(), 1U);  // the next one passes
  assert_int_equal(inj.counters().delayed, 1U);
  assert_int_equal(inj.waiting(), 0U);
}

void more_due_frames_than_a_batch_holds_come_out_over_several_polls(void** /*state*/) {
  inject::Injector inj = make({"delay:0x103:1@1+1"});
  const std::uint64_t t = kT0 + kS;
  for (std::uint8_t i = 0U; i < 20U; ++i) {
    assert_true(send(inj, f103(i), t + i).empty());
  }
  const std::uint64_t now = t + 1000U + 19U;
  const inject::Batch first = inj.poll(now);
  assert_int_equal(first.size(), inject::kMaxBatch);
  assert_true(inj.next_due_us() <= now);
  const inject::Batch second = inj.poll(now);
  assert_int_equal(second.size(), 20U - inject::kMaxBatch);
  assert_int_equal(first[0].frame.data[6], 0U);
  assert_int_equal(second[second.size() - 1U].frame.data[6], 19U);
}

// ---------------------------------------------------------------- duplicate, replay, reorder

void a_duplicate_sends_each_frame_twice_right_after(void** /*state*/) {
  inject::Injector inj = make({"duplicate:0x103@1+0.01"});
  const std::uint64_t t = kT0 + kS;
  for (std::uint8_t c = 1U; c <= 2U; ++c) {
    const Out out = send(inj, f103(c), t + c * kCycle);
    assert_int_equal(out.size(), 2U);
    expect_frame(out[0], f103(c), Side::kPlc, false);
    expect_frame(out[1], f103(c), Side::kPlc, true);
  }
  assert_int_equal(send(inj, f103(9U), t + kS).size(), 1U);
  assert_int_equal(inj.counters().injected, 2U);
}

void a_replay_sends_the_frame_seen_n_frames_earlier_after_the_genuine_one(void** /*state*/) {
  inject::Injector inj = make({"replay:0x103:2@1"});
  const std::uint64_t t = kT0 + kS;
  (void)send(inj, f103(1U), t - 2U * kCycle);
  (void)send(inj, f103(2U), t - kCycle);
  const Out out = send(inj, f103(3U), t);
  assert_int_equal(out.size(), 2U);
  expect_frame(out[0], f103(3U), Side::kPlc, false);
  expect_frame(out[1], f103(1U), Side::kPlc, true);
  assert_int_equal(send(inj, f103(4U), t + kCycle).size(), 1U);  // one frame only
}

void a_replay_waits_until_n_earlier_frames_were_seen(void** /*state*/) {
  inject::Injector inj = make({"replay:0x103:2@1"});
  const std::uint64_t t = kT0 + kS;
  assert_int_equal(send(inj, f103(1U), t).size(), 1U);
  assert_int_equal(send(inj, f103(2U), t + kCycle).size(), 1U);
  const Out out = send(inj, f103(3U), t + 2U * kCycle);
  assert_int_equal(out.size(), 2U);
  expect_frame(out[1], f103(1U), Side::kPlc, true);
}

void a_reorder_swaps_one_frame_with_the_next_of_its_cob_id(void** /*state*/) {
  inject::Injector inj = make({"reorder:0x103@1"});
  const std::uint64_t t = kT0 + kS;
  assert_true(send(inj, f103(1U), t).empty());
  assert_int_equal(inj.waiting(), 1U);
  assert_int_equal(send(inj, encoder_pair(1U, 1U).inverted, t + 100U).size(), 1U);
  const Out out = send(inj, f103(2U), t + kCycle);
  assert_int_equal(out.size(), 2U);
  expect_frame(out[0], f103(2U), Side::kPlc, false);
  expect_frame(out[1], f103(1U), Side::kPlc, false);
  assert_int_equal(send(inj, f103(3U), t + 2U * kCycle).size(), 1U);
  const std::vector<inject::LogEntry> log = inj.take_log();
  assert_int_equal(log.size(), 1U);
  assert_string_equal(log[0].fault.c_str(), "reorder");
}

// ---------------------------------------------------------------- flip, readdress

void a_flip_inverts_one_bit_of_one_frame_only(void** /*state*/) {
  inject::Injector inj = make({"flip:0x103:7:0@1"});
  const std::uint64_t t = kT0 + kS;
  const canp::FramePair p = encoder_pair(1U, 1U);
  const Out out = send_pair(inj, p, t);
  assert_int_equal(out.size(), 2U);
  hal::CanFrame expected = p.normal;
  expected.data[7] = static_cast<std::uint8_t>(expected.data[7] ^ 0x01U);
  expect_frame(out[0], expected, Side::kPlc, false);
  expect_frame(out[1], p.inverted, Side::kPlc, false);
  const canp::FramePair next = encoder_pair(1U, 2U);
  const Out later = send_pair(inj, next, t + kCycle);
  expect_frame(later[0], next.normal, Side::kPlc, false);
}

void a_flipped_bit_in_one_half_makes_the_receiver_reject_the_pair_as_not_inverted(
    void** /*state*/) {
  inject::Injector inj = make({"flip:0x103:7:0@1"});
  canp::SrdoReceiver rx = receiver(0x103U, 8U);
  const std::vector<canp::PairEvent> ev =
      feed(rx, send_pair(inj, encoder_pair(1U, 1U), kT0 + kS), kT0 + kS);
  assert_int_equal(ev.size(), 1U);
  assert_int_equal(static_cast<int>(ev[0].cause), static_cast<int>(canp::Rejection::kNotInverted));
}

void the_same_crc_bit_flipped_in_both_halves_makes_the_receiver_reject_by_crc(void** /*state*/) {
  inject::Injector inj = make({"flip:0x103:7:0@1", "flip:0x104:7:0@1"});
  canp::SrdoReceiver rx = receiver(0x103U, 8U);
  const std::vector<canp::PairEvent> ev =
      feed(rx, send_pair(inj, encoder_pair(1U, 1U), kT0 + kS), kT0 + kS);
  assert_int_equal(ev.size(), 1U);
  assert_int_equal(static_cast<int>(ev[0].cause), static_cast<int>(canp::Rejection::kCrc));
}

void a_readdress_changes_only_the_id(void** /*state*/) {
  inject::Injector inj = make({"readdress:0x103:0x105@1+0.01"});
  const hal::CanFrame f = f103(1U);
  const Out out = send(inj, f, kT0 + kS);
  assert_int_equal(out.size(), 1U);
  hal::CanFrame expected = f;
  expected.id = 0x105U;
  expect_frame(out[0], expected, Side::kPlc, false);
  assert_int_equal(inj.counters().modified, 1U);
}

void a_readdressed_frame_also_reaches_the_side_its_new_cob_id_travels_to(void** /*state*/) {
  inject::Injector inj = make({"readdress:0x10F:0x101@1"});
  (void)send(inj, frame(0x101U, "00030000"), kT0, Side::kPlc);  // 0x101 travels to the robot
  canp::FramePair handle;
  canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, false, 2U}, handle);
  const Out out = send(inj, handle.normal, kT0 + kS, Side::kRobot);
  assert_int_equal(out.size(), 2U);
  hal::CanFrame expected = handle.normal;
  expected.id = 0x101U;
  expect_frame(out[0], expected, Side::kPlc, false);
  expect_frame(out[1], expected, Side::kRobot, true);
}

void a_readdressed_pair_is_rejected_by_the_crc_of_its_new_object(void** /*state*/) {
  inject::Injector inj = make({"readdress:0x103:0x105@1+0.01", "readdress:0x104:0x106@1+0.01"});
  canp::SrdoReceiver rx = receiver(0x105U, 8U);
  const std::vector<canp::PairEvent> ev =
      feed(rx, send_pair(inj, encoder_pair(1U, 1U), kT0 + kS), kT0 + kS);
  assert_int_equal(ev.size(), 1U);
  assert_int_equal(static_cast<int>(ev[0].cause), static_cast<int>(canp::Rejection::kCrc));
}

// ---------------------------------------------------------------- forge-stale

void a_forged_stale_pair_follows_the_genuine_pair_with_the_counter_minus_3(void** /*state*/) {
  inject::Injector inj = make({"forge-stale:0x103@1"});
  const std::uint64_t t = kT0 + kS;
  const canp::FramePair p = encoder_pair(1U, 7U, 123456, -42);
  const Out out = send_pair(inj, p, t);
  assert_int_equal(out.size(), 4U);
  expect_frame(out[0], p.normal, Side::kPlc, false);
  expect_frame(out[1], p.inverted, Side::kPlc, false);
  const canp::FramePair stale = encoder_pair(1U, 4U, 123456, -42);
  expect_frame(out[2], stale.normal, Side::kPlc, true);
  expect_frame(out[3], stale.inverted, Side::kPlc, true);
  // Its own CRC and inversion are right.
  assert_int_equal(out[2].frame.data[7], canp::icd_crc(0x103U, out[2].frame.data.data(), 7U));
  assert_true(hal::same_frame(canp::invert(out[2].frame), out[3].frame));
  assert_int_equal(send_pair(inj, encoder_pair(1U, 8U), t + kCycle).size(), 2U);  // once
}

void the_forged_stale_pair_is_rejected_as_counter_skipped(void** /*state*/) {
  inject::Injector inj = make({"forge-stale:0x103@1"});
  canp::SrdoReceiver rx = receiver(0x103U, 8U);
  std::uint64_t t = kT0 + kS - 2U * kCycle;
  std::vector<canp::PairEvent> ev;
  for (std::uint8_t c = 5U; c <= 7U; ++c, t += kCycle) {
    ev = feed(rx, send_pair(inj, encoder_pair(1U, c), t), t);
  }
  assert_int_equal(ev.size(), 2U);
  assert_int_equal(static_cast<int>(ev[0].kind),
                   static_cast<int>(canp::PairEvent::Kind::kAccepted));
  assert_int_equal(ev[0].counter, 7U);
  assert_int_equal(static_cast<int>(ev[1].kind),
                   static_cast<int>(canp::PairEvent::Kind::kRejected));
  assert_int_equal(static_cast<int>(ev[1].cause),
                   static_cast<int>(canp::Rejection::kCounterSkipped));
  assert_int_equal(rx.diagnostics().count(canp::Rejection::kCrc), 0U);
  assert_int_equal(rx.diagnostics().count(canp::Rejection::kNotInverted), 0U);
}

void forge_stale_also_forges_the_handle_and_the_sto(void** /*state*/) {
  inject::Injector inj = make({"forge-stale:0x10F@1", "forge-stale:0x101@1"});
  const std::uint64_t t = kT0 + kS;
  canp::FramePair handle;
  canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, false, 2U}, handle);
  Out out = send_pair(inj, handle, t);
  assert_int_equal(out.size(), 4U);
  canp::FramePair stale;
  canp::encode_handle(canp::HandleSample{canp::Enabling::kEnabled, true, false, 255U}, stale);
  expect_frame(out[2], stale.normal, Side::kPlc, true);
  canp::FramePair sto;
  canp::encode_sto(canp::StoSample{canp::kTorquePermitted, 0U, 10U}, sto);
  Out back = list(inj.on_frame(sto.normal, Side::kPlc, t + 200U));
  const Out second = list(inj.on_frame(sto.inverted, Side::kPlc, t + 300U));
  back.insert(back.end(), second.begin(), second.end());
  assert_int_equal(back.size(), 4U);
  canp::encode_sto(canp::StoSample{canp::kTorquePermitted, 0U, 7U}, stale);
  expect_frame(back[2], stale.normal, Side::kRobot, true);
  expect_frame(back[3], stale.inverted, Side::kRobot, true);
}

// ---------------------------------------------------------------- insert

void an_insert_sends_one_frame_at_its_time_on_the_plc_side(void** /*state*/) {
  inject::Injector inj = make({"insert:0x111:0011223344556677@2"});
  const std::uint64_t t = kT0 + 2U * kS;
  assert_int_equal(inj.next_due_us(), t);
  assert_true(inj.poll(t - 1U).empty());
  const Out out = list(inj.poll(t));
  assert_int_equal(out.size(), 1U);
  expect_frame(out[0], frame(0x111U, "0011223344556677"), Side::kPlc, true);
  assert_true(inj.poll(t + kS).empty());
  assert_int_equal(inj.next_due_us(), inject::kNever);
}

void an_insert_goes_the_way_its_cob_id_travels(void** /*state*/) {
  inject::Injector inj = make({"insert:0x101:A5000700@1"});
  (void)send(inj, frame(0x101U, "00030000"), kT0, Side::kPlc);
  const Out out = list(inj.poll(kT0 + kS));
  assert_int_equal(out.size(), 1U);
  assert_int_equal(static_cast<int>(out[0].to), static_cast<int>(Side::kRobot));
}

// ---------------------------------------------------------------- silence

void a_silence_drops_every_frame_of_its_cob_ids_in_the_window(void** /*state*/) {
  inject::Injector inj = make({"silence:0x103,0x104@1+0.01"});
  const std::uint64_t t = kT0 + kS;
  assert_true(send_pair(inj, encoder_pair(1U, 1U), t).empty());
  assert_true(send_pair(inj, encoder_pair(1U, 2U), t + kCycle).empty());
  assert_int_equal(send_pair(inj, encoder_pair(2U, 2U), t + kCycle).size(), 2U);
  assert_int_equal(send_pair(inj, encoder_pair(1U, 4U), t + 10000U).size(), 2U);
  assert_int_equal(inj.counters().dropped, 4U);
}

void a_silence_without_duration_drops_one_frame_of_each_cob_id(void** /*state*/) {
  inject::Injector inj = make({"silence:0x103,0x104@1"});
  const std::uint64_t t = kT0 + kS;
  assert_true(send_pair(inj, encoder_pair(1U, 1U), t).empty());
  assert_int_equal(send_pair(inj, encoder_pair(1U, 2U), t + kCycle).size(), 2U);
}

void silence_all_drops_every_frame_both_ways(void** /*state*/) {
  inject::Injector inj = make({"silence-all@1+0.01"});
  const std::uint64_t t = kT0 + kS;
  assert_true(send(inj, f103(1U), t, Side::kRobot).empty());
  assert_true(send(inj, frame(0x101U, "00030000"), t + 1U, Side::kPlc).empty());
  assert_true(send(inj, frame(0x7FFU, ""), t + 2U, Side::kPlc).empty());
  assert_int_equal(send(inj, f103(2U), t + 10000U).size(), 1U);
  assert_int_equal(inj.counters().dropped, 3U);
}

// ---------------------------------------------------------------- flood

void a_flood_sends_frames_at_its_rate_on_the_plc_side(void** /*state*/) {
  inject::Injector inj = make({"flood:0x001:1000@1+0.01"});
  const std::uint64_t t = kT0 + kS;
  assert_int_equal(inj.next_due_us(), t);
  Out all;
  for (std::uint64_t now = t - 500U; now <= t + 20000U; now += 250U) {
    const Out b = list(inj.poll(now));
    all.insert(all.end(), b.begin(), b.end());
  }
  assert_int_equal(all.size(), 10U);
  for (std::size_t i = 0U; i < all.size(); ++i) {
    assert_int_equal(all[i].frame.id, 0x001U);
    assert_int_equal(all[i].frame.len, 8U);
    assert_int_equal(all[i].frame.data[0], i);
    assert_true(all[i].injected);
    assert_int_equal(static_cast<int>(all[i].to), static_cast<int>(Side::kPlc));
  }
}

void a_flood_withholds_the_frames_that_lose_arbitration_to_it(void** /*state*/) {
  inject::Injector inj = make({"flood:0x001:1000@1+0.01"});
  const std::uint64_t t = kT0 + kS;
  assert_true(send(inj, f103(1U), t).empty());
  assert_true(send(inj, frame(0x101U, "00030000"), t + 1U, Side::kPlc).empty());
  hal::CanFrame ext = frame(0x00100000U, "01");  // base 0x004 > 0x001
  ext.flags = hal::kFlagExtended;
  assert_true(send(inj, ext, t + 2U).empty());
  assert_int_equal(send(inj, frame(0x000U, "01"), t + 3U).size(), 1U);  // wins
  assert_int_equal(send(inj, f103(2U), t + 10000U).size(), 1U);         // after the flood
  assert_int_equal(inj.counters().withheld_by_flood, 3U);
}

// ---------------------------------------------------------------- error frames

void an_error_frame_is_sent_once_at_its_time_on_the_plc_side(void** /*state*/) {
  inject::Injector inj = make({"error-frame:busoff@1"});
  const std::uint64_t t = kT0 + kS;
  assert_true(inj.poll(t - 1U).empty());
  const Out out = list(inj.poll(t));
  assert_int_equal(out.size(), 1U);
  assert_int_equal(out[0].frame.flags, hal::kFlagError);
  assert_int_equal(out[0].frame.id, hal::kErrBusOff);
  assert_int_equal(out[0].frame.len, 8U);
  assert_int_equal(static_cast<int>(out[0].to), static_cast<int>(Side::kPlc));
  assert_true(inj.poll(t + kS).empty());
  assert_int_equal(inj.counters().error_frames_sent, 1U);
}

void an_error_frame_window_sends_one_every_millisecond(void** /*state*/) {
  inject::Injector inj = make({"error-frame:ctrl@1+0.005"});
  const std::uint64_t t = kT0 + kS;
  std::size_t n = 0U;
  for (std::uint64_t now = t; now <= t + 10000U; now += 100U) {
    const inject::Batch b = inj.poll(now);
    for (const Outgoing& o : b) {
      assert_int_equal(o.frame.id, hal::kErrController);
      ++n;
    }
  }
  assert_int_equal(n, 5U);
}

// ---------------------------------------------------------------- encoder faults

void enc_freeze_holds_the_position_and_passes_the_velocity(void** /*state*/) {
  inject::Injector inj = make({"enc-freeze:1@1+0.02"});
  const std::uint64_t t = kT0 + kS;
  (void)send_pair(inj, encoder_pair(1U, 1U, 1000, 5), t - kCycle);
  for (std::uint8_t c = 2U; c <= 4U; ++c) {
    const Out out = send_pair(inj, encoder_pair(1U, c, 1000 + 10 * c, static_cast<std::int16_t>(c)),
                              t + (c - 2U) * kCycle);
    assert_int_equal(out.size(), 2U);
    for (const Outgoing& o : out) {
      const canp::EncoderSample s = decode_any_half(o.frame);
      assert_int_equal(s.position_urad, 1000);
      assert_int_equal(s.velocity_mrad_s, c);
      assert_int_equal(s.counter, c);
    }
  }
  const Out after = send_pair(inj, encoder_pair(1U, 9U, 2000), t + kS);
  assert_int_equal(decode_any_half(after[0].frame).position_urad, 2000);
}

void enc_jump_without_duration_offsets_the_position_to_the_end(void** /*state*/) {
  inject::Injector inj = make({"enc-jump:1:50000@1"});
  const std::uint64_t t = kT0 + kS;
  for (std::uint64_t k = 0U; k < 3U; ++k) {
    const Out out = send_pair(inj, encoder_pair(1U, 1U, 1000), t + k * 100U * kS);
    assert_int_equal(decode_any_half(out[0].frame).position_urad, 51000);
    assert_int_equal(decode_any_half(out[1].frame).position_urad, 51000);
  }
}

void enc_velocity_offsets_the_velocity_only(void** /*state*/) {
  inject::Injector inj = make({"enc-velocity:1:-300@1"});
  const Out out = send_pair(inj, encoder_pair(1U, 1U, 1000, 100), kT0 + kS);
  const canp::EncoderSample s = decode_any_half(out[0].frame);
  assert_int_equal(s.velocity_mrad_s, -200);
  assert_int_equal(s.position_urad, 1000);
  assert_int_equal(decode_any_half(out[1].frame).velocity_mrad_s, -200);
  const Out next = send_pair(inj, encoder_pair(1U, 2U, 1000, 100), kT0 + kS + kCycle);
  assert_int_equal(decode_any_half(next[0].frame).velocity_mrad_s, 100);  // one pair only
}

void enc_range_sets_the_position_outside_any_joint_range(void** /*state*/) {
  inject::Injector inj = make({"enc-range:3@1+1"});
  const Out out = send_pair(inj, encoder_pair(3U, 1U, 1000), kT0 + kS);
  assert_int_equal(decode_any_half(out[0].frame).position_urad, inject::kOutOfRangeUrad);
  assert_int_equal(decode_any_half(out[1].frame).position_urad, inject::kOutOfRangeUrad);
}

void re_encoded_encoder_pairs_keep_inversion_crc_and_counter_valid(void** /*state*/) {
  inject::Injector inj = make({"enc-jump:1:-777@1+1", "enc-velocity:1:25@1+1"});
  canp::SrdoReceiver rx = receiver(0x103U, 8U);
  std::uint64_t t = kT0 + kS;
  for (std::uint8_t c = 10U; c < 14U; ++c, t += kCycle) {
    const std::vector<canp::PairEvent> ev =
        feed(rx, send_pair(inj, encoder_pair(1U, c, 5000, 40), t), t);
    assert_int_equal(ev.size(), 1U);
    assert_int_equal(static_cast<int>(ev[0].kind),
                     static_cast<int>(canp::PairEvent::Kind::kAccepted));
    assert_int_equal(ev[0].counter, c);
    const canp::EncoderSample s = canp::decode_encoder(ev[0].payload.data());
    assert_int_equal(s.position_urad, 5000 - 777);
    assert_int_equal(s.velocity_mrad_s, 65);
  }
  assert_int_equal(inj.counters().modified, 8U);
}

void an_encoder_fault_treats_both_halves_of_a_straddling_pair_alike(void** /*state*/) {
  inject::Injector inj = make({"enc-range:1@1+0.004"});
  const std::uint64_t start = kT0 + kS;
  const canp::FramePair p = encoder_pair(1U, 1U, 1000);
  // Normal before the window, inverted inside it: the pair stays as it was.
  expect_frame(send(inj, p.normal, start - 50U)[0], p.normal, Side::kPlc, false);
  expect_frame(send(inj, p.inverted, start + 50U)[0], p.inverted, Side::kPlc, false);
  // Normal inside, inverted after the end: both changed.
  const canp::FramePair q = encoder_pair(1U, 2U, 1000);
  const Out a = send(inj, q.normal, start + 3990U);
  const Out b = send(inj, q.inverted, start + 4050U);
  assert_int_equal(decode_any_half(a[0].frame).position_urad, inject::kOutOfRangeUrad);
  assert_int_equal(decode_any_half(b[0].frame).position_urad, inject::kOutOfRangeUrad);
  // The window's entry counts both halves of the pair it began.
  (void)inj.poll(start + kS);
  const std::vector<inject::LogEntry> log = inj.take_log();
  assert_int_equal(log.size(), 1U);
  assert_int_equal(log[0].frames, 2U);
}

// ---------------------------------------------------------------- random mode

/// The frames and log details of an injector fed a fixed sequence.
std::vector<std::string> random_run(std::uint64_t seed, double rate) {
  inject::Injector inj = make_random(seed, rate, inject::default_random_kinds());
  std::vector<std::string> trace;
  std::uint64_t t = kT0;
  for (std::uint32_t k = 0U; k < 2000U; ++k, t += 300U) {
    const canp::FramePair p = encoder_pair(1U + k % 6U, static_cast<std::uint8_t>(k));
    for (const Outgoing& o : inj.on_frame(k % 2U == 0U ? p.normal : p.inverted, Side::kRobot, t)) {
      trace.push_back(std::to_string(t) + " " + inject::frame_text(o.frame));
    }
    for (const Outgoing& o : inj.poll(t)) {
      trace.push_back(std::to_string(t) + " " + inject::frame_text(o.frame));
    }
  }
  for (const inject::LogEntry& e : inj.take_log()) {
    trace.push_back(e.detail);
  }
  return trace;
}

void random_mode_is_reproducible_per_seed(void** /*state*/) {
  const std::vector<std::string> a = random_run(42U, 0.1);
  const std::vector<std::string> b = random_run(42U, 0.1);
  assert_true(a == b);
  assert_true(a.size() > 2000U);
}

void different_seeds_give_different_injections(void** /*state*/) {
  assert_false(random_run(1U, 0.1) == random_run(2U, 0.1));
}

void the_random_rate_and_the_kind_shares_are_right_statistically(void** /*state*/) {
  constexpr std::uint32_t kFrames = 20000U;
  constexpr double kRate = 0.2;
  inject::Injector inj = make_random(7U, kRate, inject::default_random_kinds());
  std::uint64_t t = kT0;
  for (std::uint32_t k = 0U; k < kFrames; ++k, t += 250U) {
    (void)inj.on_frame(f103(static_cast<std::uint8_t>(k)), Side::kRobot, t);
    (void)inj.poll(t);
  }
  std::map<std::string, double> per_kind;
  double total = 0.0;
  for (const inject::LogEntry& e : inj.take_log()) {
    assert_string_equal(e.spec.c_str(), "random");
    per_kind[e.fault] += 1.0;
    total += 1.0;
  }
  // Binomial: mean n p, standard deviation sqrt(n p (1 - p)); within 5 sigma.
  const double n = kFrames;
  assert_near(total, n * kRate, 5.0 * std::sqrt(n * kRate * (1.0 - kRate)));
  assert_int_equal(per_kind.size(), 4U);
  for (const auto& [kind, count] : per_kind) {
    assert_near(count, total / 4.0, 5.0 * std::sqrt(total * 0.25 * 0.75));
  }
}

void a_random_rate_of_zero_injects_nothing(void** /*state*/) {
  inject::Injector inj = make_random(7U, 0.0, inject::default_random_kinds());
  for (std::uint32_t k = 0U; k < 1000U; ++k) {
    assert_int_equal(inj.on_frame(f103(1U), Side::kRobot, kT0 + k).size(), 1U);
  }
  assert_true(inj.take_log().empty());
}

void random_duplicates_alone_come_at_the_rate(void** /*state*/) {
  inject::Injector inj = make_random(3U, 0.05, {{inject::RandomKindId::kDuplicate, 0U}});
  double doubled = 0.0;
  constexpr double kN = 20000.0;
  for (std::uint32_t k = 0U; k < 20000U; ++k) {
    doubled += inj.on_frame(f103(1U), Side::kRobot, kT0 + k).size() == 2U ? 1.0 : 0.0;
  }
  assert_near(doubled, kN * 0.05, 5.0 * std::sqrt(kN * 0.05 * 0.95));
}

// ---------------------------------------------------------------- log

void a_window_is_logged_once_when_it_closes_with_its_frame_count(void** /*state*/) {
  inject::Injector inj = make({"drop:0x103@1+0.01"});
  const std::uint64_t t = kT0 + kS;
  for (std::uint64_t k = 0U; k < 3U; ++k) {
    (void)send(inj, f103(static_cast<std::uint8_t>(k)), t + k * kCycle);
  }
  assert_true(inj.take_log().empty());
  assert_int_equal(inj.next_due_us(), t + 10000U);
  (void)inj.poll(t + 10000U);
  const std::vector<inject::LogEntry> log = inj.take_log();
  assert_int_equal(log.size(), 1U);
  assert_string_equal(log[0].fault.c_str(), "drop");
  assert_string_equal(log[0].cob_id.c_str(), "0x103");
  assert_string_equal(log[0].spec.c_str(), "drop:0x103@1+0.01");
  assert_string_equal(log[0].to.c_str(), "plc");
  assert_int_equal(log[0].frames, 3U);
  assert_int_equal(log[0].t_mono_us, t);
  assert_int_equal(log[0].t_last_mono_us, t + 2U * kCycle);
  (void)inj.poll(t + kS);
  inj.finish(t + 2U * kS);
  assert_true(inj.take_log().empty());
}

void a_one_frame_fault_is_logged_when_it_takes_its_frame(void** /*state*/) {
  inject::Injector inj = make({"flip:0x103:0:0@1"});
  (void)send(inj, f103(1U), kT0 + kS + 7U);
  const std::vector<inject::LogEntry> log = inj.take_log();
  assert_int_equal(log.size(), 1U);
  assert_int_equal(log[0].frames, 1U);
  assert_int_equal(log[0].t_mono_us, kT0 + kS + 7U);
  expect_contains(log[0].detail, "flipped bit 0 of byte 0");
  expect_contains(log[0].detail, " -> ");
}

void finish_reports_the_faults_that_never_triggered(void** /*state*/) {
  inject::Injector inj = make({"drop:0x103@1", "drop:0x105@100+1", "duplicate:0x103@0+100"});
  inj.finish(kT0 + 2U * kS);
  const std::vector<inject::LogEntry> log = inj.take_log();
  assert_int_equal(log.size(), 3U);
  expect_contains(log[0].detail, "not triggered");
  expect_contains(log[1].detail, "not reached");
  expect_contains(log[2].detail, "stopped before the window ended");
  for (const inject::LogEntry& e : log) {
    assert_int_equal(e.frames, 0U);
  }
}

void log_lines_are_json_with_the_documented_fields(void** /*state*/) {
  inject::LogEntry e;
  e.t_mono_us = 123U;
  e.t_last_mono_us = 456U;
  e.fault = "drop";
  e.cob_id = "0x103";
  e.detail = "dropped \"x\"\n";
  e.frames = 3U;
  e.spec = "drop:0x103@1";
  e.to = "plc";
  const std::string line = inject::format_entry(e, inject::ClockOffset{1000});
  assert_string_equal(
      line.c_str(),
      "{\"t_mono_us\":123,\"t_real_us\":1123,\"fault\":\"drop\",\"cob_id\":\"0x103\","
      "\"detail\":\"dropped \\\"x\\\"\\n\",\"frames\":3,\"spec\":\"drop:0x103@1\",\"to\":\"plc\","
      "\"t_last_mono_us\":456,\"t_last_real_us\":1456}");
}

void the_start_and_stop_records_carry_the_arguments_and_the_counters(void** /*state*/) {
  inject::Options o;
  std::string error;
  assert_int_equal(static_cast<int>(inject::parse_options(
                       {"--robot", "vcan2", "--plc", "vcan0", "drop:0x103@1"}, o, error)),
                   static_cast<int>(inject::ParseOutcome::kRun));
  const std::string start = inject::format_start(o, 10U, 20U, inject::ClockOffset{5});
  expect_contains(start, "{\"t_mono_us\":10,\"t_real_us\":15,\"fault\":\"start\"");
  expect_contains(start, "\"args\":[\"--robot\",\"vcan2\",\"--plc\",\"vcan0\",\"drop:0x103@1\"]");
  expect_contains(start, "\"origin_mono_us\":20,\"origin_real_us\":25");
  inject::Counters c;
  c.forwarded_robot_to_plc = 7U;
  c.dropped = 2U;
  const std::string stop =
      inject::format_stop(c, inject::IoCounters{0U, 1U}, 30U, inject::ClockOffset{5});
  expect_contains(stop, "\"fault\":\"stop\"");
  expect_contains(stop, "\"forwarded_robot_to_plc\":7");
  expect_contains(stop, "\"dropped\":2");
  expect_contains(stop, "\"send_failed_plc\":1}");
}

void json_control_characters_are_escaped(void** /*state*/) {
  assert_string_equal(inject::json_escape("a\\b\t\x01").c_str(), "a\\\\b\\t\\u0001");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_drop_with_a_window_parses_start_and_duration_in_microseconds),
      cmocka_unit_test(a_fault_without_a_duration_has_none),
      cmocka_unit_test(seconds_are_read_exactly_to_the_microsecond),
      cmocka_unit_test(a_delay_takes_fractional_milliseconds),
      cmocka_unit_test(every_documented_fault_word_parses_to_its_kind),
      cmocka_unit_test(the_parameters_of_each_kind_are_read),
      cmocka_unit_test(a_flood_reads_its_rate_and_period),
      cmocka_unit_test(an_error_frame_accepts_class_names_and_hex_bits),
      cmocka_unit_test(an_encoder_fault_names_both_cob_ids_of_its_axis),
      cmocka_unit_test(enc_range_defaults_to_a_position_outside_any_joint_range),
      cmocka_unit_test(bad_fault_words_are_refused_with_a_precise_message),
      cmocka_unit_test(random_kinds_parse_with_and_without_parameters),
      cmocka_unit_test(bad_random_kinds_are_refused_with_a_precise_message),
      cmocka_unit_test(the_command_line_reads_every_option_and_fault),
      cmocka_unit_test(help_is_recognised_anywhere),
      cmocka_unit_test(bad_command_lines_are_refused_with_a_precise_message),
      cmocka_unit_test(words_after_a_double_dash_are_fault_words_in_their_order),
      cmocka_unit_test(the_usage_names_every_option_and_the_exit_statuses),
      cmocka_unit_test(without_faults_every_frame_goes_unchanged_to_the_other_side),
      cmocka_unit_test(error_frames_received_are_not_forwarded),
      cmocka_unit_test(nothing_is_injected_before_the_origin),
      cmocka_unit_test(a_drop_window_drops_exactly_the_frames_inside_it),
      cmocka_unit_test(a_drop_without_duration_drops_only_the_next_frame_of_its_cob_id),
      cmocka_unit_test(a_fault_acts_on_its_cob_id_in_both_directions),
      cmocka_unit_test(a_delay_releases_the_frame_exactly_ms_later),
      cmocka_unit_test(more_due_frames_than_a_batch_holds_come_out_over_several_polls),
      cmocka_unit_test(a_duplicate_sends_each_frame_twice_right_after),
      cmocka_unit_test(a_replay_sends_the_frame_seen_n_frames_earlier_after_the_genuine_one),
      cmocka_unit_test(a_replay_waits_until_n_earlier_frames_were_seen),
      cmocka_unit_test(a_reorder_swaps_one_frame_with_the_next_of_its_cob_id),
      cmocka_unit_test(a_flip_inverts_one_bit_of_one_frame_only),
      cmocka_unit_test(
          a_flipped_bit_in_one_half_makes_the_receiver_reject_the_pair_as_not_inverted),
      cmocka_unit_test(the_same_crc_bit_flipped_in_both_halves_makes_the_receiver_reject_by_crc),
      cmocka_unit_test(a_readdress_changes_only_the_id),
      cmocka_unit_test(a_readdressed_frame_also_reaches_the_side_its_new_cob_id_travels_to),
      cmocka_unit_test(a_readdressed_pair_is_rejected_by_the_crc_of_its_new_object),
      cmocka_unit_test(a_forged_stale_pair_follows_the_genuine_pair_with_the_counter_minus_3),
      cmocka_unit_test(the_forged_stale_pair_is_rejected_as_counter_skipped),
      cmocka_unit_test(forge_stale_also_forges_the_handle_and_the_sto),
      cmocka_unit_test(an_insert_sends_one_frame_at_its_time_on_the_plc_side),
      cmocka_unit_test(an_insert_goes_the_way_its_cob_id_travels),
      cmocka_unit_test(a_silence_drops_every_frame_of_its_cob_ids_in_the_window),
      cmocka_unit_test(a_silence_without_duration_drops_one_frame_of_each_cob_id),
      cmocka_unit_test(silence_all_drops_every_frame_both_ways),
      cmocka_unit_test(a_flood_sends_frames_at_its_rate_on_the_plc_side),
      cmocka_unit_test(a_flood_withholds_the_frames_that_lose_arbitration_to_it),
      cmocka_unit_test(an_error_frame_is_sent_once_at_its_time_on_the_plc_side),
      cmocka_unit_test(an_error_frame_window_sends_one_every_millisecond),
      cmocka_unit_test(enc_freeze_holds_the_position_and_passes_the_velocity),
      cmocka_unit_test(enc_jump_without_duration_offsets_the_position_to_the_end),
      cmocka_unit_test(enc_velocity_offsets_the_velocity_only),
      cmocka_unit_test(enc_range_sets_the_position_outside_any_joint_range),
      cmocka_unit_test(re_encoded_encoder_pairs_keep_inversion_crc_and_counter_valid),
      cmocka_unit_test(an_encoder_fault_treats_both_halves_of_a_straddling_pair_alike),
      cmocka_unit_test(random_mode_is_reproducible_per_seed),
      cmocka_unit_test(different_seeds_give_different_injections),
      cmocka_unit_test(the_random_rate_and_the_kind_shares_are_right_statistically),
      cmocka_unit_test(a_random_rate_of_zero_injects_nothing),
      cmocka_unit_test(random_duplicates_alone_come_at_the_rate),
      cmocka_unit_test(a_window_is_logged_once_when_it_closes_with_its_frame_count),
      cmocka_unit_test(a_one_frame_fault_is_logged_when_it_takes_its_frame),
      cmocka_unit_test(finish_reports_the_faults_that_never_triggered),
      cmocka_unit_test(log_lines_are_json_with_the_documented_fields),
      cmocka_unit_test(the_start_and_stop_records_carry_the_arguments_and_the_counters),
      cmocka_unit_test(json_control_characters_are_escaped),
  };
  return cmocka_run_group_tests_name("CAN fault injector", tests, nullptr, nullptr);
}

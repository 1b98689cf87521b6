/**
 * @file test_view_timeline.cpp
 * @brief plc-view's data model (docs/VIEW.md) on recordings the simulator
 * makes in virtual time (the field bus with --record, the link with
 * --record-link): the torque and the trip cause of each sample, the
 * simulator's distance, the closest points, a log without the link, a
 * malformed line, the JSON.
 */
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "can_protocol/link.hpp"
#include "firmware/tools/bus_log_file.hpp"
#include "sim/plant_geometry.hpp"
#include "sim/runner.hpp"
#include "sim/view/recording.hpp"
#include "sim/view/timeline.hpp"
#include "sim/view/view_json.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/sim_fixtures.hpp"

namespace {

/// One scenario recorded in virtual time, and what the view makes of it.
struct Recorded {
  plc::CellConfig cell{};
  sim::RunResult run{};
  std::string field_log;
  std::string link_log;
  std::vector<view::Sample> samples;  ///< from both logs
};

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("test_view_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

std::vector<view::Sample> load(const plc::CellConfig& cell, const std::vector<std::string>& logs,
                               bool& link_seen) {
  std::vector<view::Sample> samples;
  std::string error;
  if (!view::load_recording(cell, logs, samples, link_seen, error)) {
    print_error("%s\n", error.c_str());
    fail();
  }
  return samples;
}

/// Run @p name with both recordings (once per test binary and scenario).
const Recorded& recorded(const std::string& name) {
  static std::vector<std::pair<std::string, Recorded>> cache;
  for (const auto& [n, r] : cache) {
    if (n == name) {
      return r;
    }
  }
  Recorded r;
  const sim::Scenario s = simtest::scenario(name);
  r.cell = simtest::cell_of(s);
  r.field_log = temp_path(name + ".log");
  r.link_log = temp_path(name + ".link.log");
  sim::RunOptions opt;
  opt.keep_rows = true;
  opt.record_path = r.field_log;
  opt.record_link_path = r.link_log;
  r.run = sim::run_fast(r.cell, s, opt);
  if (!r.run.ran) {
    print_error("%s\n", r.run.error.c_str());
    fail();
  }
  bool link_seen = false;
  r.samples = load(r.cell, {r.field_log, r.link_log}, link_seen);
  assert_true(link_seen);
  cache.emplace_back(name, std::move(r));
  return cache.back().second;
}

/// The simulator's cycle of every sample: one sample per decided cycle, in order.
void expect_one_sample_per_cycle(const Recorded& r) {
  assert_int_equal(r.samples.size(), r.run.rows.size());
  for (std::size_t i = 0U; i < r.samples.size(); ++i) {
    assert_int_equal(r.samples[i].counter, r.run.rows[i].counter);
  }
}

/// Sample i shows the STO pair of cycle i - 1 (it comes after the cycle's
/// encoder frames): the trip shows from trip_cycle + 1 on.
void expect_permitted_until_the_trip_then_off_with(const Recorded& r, const char* cause) {
  const sim::Observed& o = r.run.observed;
  assert_true(o.tripped);
  assert_string_equal(o.trip_check.c_str(), cause);
  std::size_t first_permitted = r.samples.size();
  for (std::size_t i = 0U; i < r.samples.size(); ++i) {
    if (r.samples[i].torque_permitted) {
      first_permitted = i;
      break;
    }
  }
  assert_true(first_permitted < o.trip_cycle);
  for (std::size_t i = first_permitted; i <= o.trip_cycle; ++i) {
    const view::Sample& s = r.samples[i];
    assert_true(s.torque_permitted);
    assert_string_equal(s.state, "run");
    assert_null(s.cause);
    assert_int_equal(s.sto_a, view::StoHalf::kPermitted);
    assert_int_equal(s.sto_b, view::StoHalf::kPermitted);
  }
  for (std::size_t i = o.trip_cycle + 1U; i < r.samples.size(); ++i) {
    const view::Sample& s = r.samples[i];
    assert_false(s.torque_permitted);
    assert_string_equal(s.state, "tripped");
    assert_non_null(s.cause);
    assert_string_equal(s.cause, cause);
    assert_int_equal(s.sto_a, view::StoHalf::kOff);
    assert_int_equal(s.sto_b, view::StoHalf::kOff);
  }
}

void a_tcp_over_speed_log_shows_permitted_until_the_trip_then_off_for_tcp_speed(void** /*state*/) {
  const Recorded& r = recorded("tcp_overspeed");
  expect_one_sample_per_cycle(r);
  expect_permitted_until_the_trip_then_off_with(r, "tcp_speed");
}

void an_estop_log_shows_off_for_estop(void** /*state*/) {
  const Recorded& r = recorded("estop");
  expect_one_sample_per_cycle(r);
  expect_permitted_until_the_trip_then_off_with(r, "estop");
}

void a_released_enabling_device_shows_off_for_enabling_in_run_then_permitted_again(
    void** /*state*/) {
  const Recorded& r = recorded("enabling_released");
  expect_one_sample_per_cycle(r);
  const sim::Observed& o = r.run.observed;
  assert_true(o.torque_off_without_trip);
  assert_false(o.tripped);
  const std::size_t off = o.off_cycle + 1U;  // the decision of off_cycle, seen after it
  assert_true(off < r.samples.size());
  assert_true(r.samples[o.off_cycle].torque_permitted);
  std::size_t i = off;
  for (; i < r.samples.size() && !r.samples[i].torque_permitted; ++i) {
    assert_string_equal(r.samples[i].state, "run");
    assert_non_null(r.samples[i].cause);
    assert_string_equal(r.samples[i].cause, "enabling");
  }
  assert_true(i > off);
  assert_true(i < r.samples.size());  // back without a reset
  for (; i < r.samples.size(); ++i) {
    assert_true(r.samples[i].torque_permitted);
    assert_null(r.samples[i].cause);
  }
}

void a_trip_whose_verdict_of_one_channel_never_came_gives_peer_missing(void** /*state*/) {
  const Recorded& r = recorded("tcp_overspeed");
  // Channel B's verdicts for the trip cycle's counter taken out of the link log.
  char dropped[16];
  (void)std::snprintf(dropped, sizeof dropped, " 182#%02X", r.run.observed.trip_counter);
  const std::string link = temp_path("no_b.link.log");
  {
    std::ifstream in(r.link_log);
    std::ofstream out(link);
    std::string line;
    while (std::getline(in, line)) {
      if (line.find(dropped) == std::string::npos) {
        out << line << '\n';
      }
    }
  }
  bool link_seen = false;
  const std::vector<view::Sample> samples = load(r.cell, {r.field_log, link}, link_seen);
  assert_true(link_seen);
  const std::size_t after = r.run.observed.trip_cycle + 1U;
  assert_true(after < samples.size());
  assert_false(samples[after].torque_permitted);
  assert_non_null(samples[after].cause);
  assert_string_equal(samples[after].cause, "peer_missing");
  std::filesystem::remove(link);
}

/// One record of a candump log, as the project's reader takes it; dropped
/// when an edit clears `keep`.
struct Edited {
  canp::LogRecord rec{};
  bool keep{true};
};

/// The record's receive time in nanoseconds.
std::uint64_t time_ns(const canp::LogRecord& rec) {
  return rec.seconds * 1000000000U + rec.nanoseconds;
}

/// @p path's records (canp::LogReader).
std::vector<Edited> read_log(const std::string& path) {
  std::vector<Edited> out;
  canp::LogReader reader;
  assert_true(reader.open(path.c_str()));
  Edited e;
  canp::LogReader::Next n = reader.next(e.rec);
  while (n == canp::LogReader::Next::record) {
    out.push_back(e);
    n = reader.next(e.rec);
  }
  assert_int_equal(static_cast<int>(n), static_cast<int>(canp::LogReader::Next::end));
  assert_true(reader.close());
  return out;
}

/// The records kept, written in time order (stable) to a new log (canp::LogWriter).
std::string write_log(const std::string& name, std::vector<Edited> records) {
  std::erase_if(records, [](const Edited& e) { return !e.keep; });
  std::stable_sort(records.begin(), records.end(), [](const Edited& a, const Edited& b) {
    return time_ns(a.rec) < time_ns(b.rec);
  });
  const std::string path = temp_path(name);
  canp::LogWriter writer;
  assert_true(writer.open(path.c_str()));
  for (const Edited& e : records) {
    assert_true(writer.write(e.rec));
  }
  assert_true(writer.close());
  return path;
}

/// Channel A's (normal) or B's (inverted) STO half permitting torque in run
/// for counter @p c.
bool permitting_half(const hal::CanFrame& f, bool normal, std::uint8_t c) {
  const std::uint8_t x = normal ? 0x00U : 0xFFU;  // B's bytes are the inverted image
  return f.id == (normal ? canp::kStoCobId : canp::inverted_cob_id(canp::kStoCobId)) &&
         f.len == canp::kStoDlc && (f.data[0] ^ x) == canp::kTorquePermitted &&
         (f.data[1] ^ x) == canp::state_byte(canp::PlcState::kRun) && (f.data[2] ^ x) == c;
}

/// The index of the first sample from @p from on with counter @p c.
std::size_t sample_of(const std::vector<view::Sample>& samples, std::size_t from, std::uint8_t c) {
  for (std::size_t i = from; i < samples.size(); ++i) {
    if (samples[i].counter == c) {
      return i;
    }
  }
  fail();
  return samples.size();
}

/// tcp_overspeed's field log with @p edit applied to every record (it
/// returns true for a record it changed or dropped), and what the view makes
/// of it. @p c: the counter of a cycle amid the permitted motion, at sample
/// @p at.
template <class Edit>
std::vector<view::Sample> samples_after_edit(const Recorded& r, std::uint8_t& c, std::size_t& at,
                                             Edit edit) {
  at = r.run.observed.trip_cycle / 2U;
  assert_true(r.samples[at].torque_permitted);
  c = r.samples[at].counter;
  std::vector<Edited> records = read_log(r.field_log);
  std::size_t edited = 0U;
  for (Edited& e : records) {
    edited += edit(e, c) ? 1U : 0U;
  }
  assert_true(edited > 0U);
  const std::string log = write_log("edited.log", std::move(records));
  bool link_seen = false;
  std::vector<view::Sample> samples = load(r.cell, {log, r.link_log}, link_seen);
  std::filesystem::remove(log);
  return samples;
}

void a_pair_whose_counter_skips_one_shows_torque_off_until_the_drive_resynchronises(
    void** /*state*/) {
  // Both halves of cycle c taken out: the pair of c + 1 skips a counter, which
  // a drive rejects, and it rejects the next pairs too until its SCT runs out.
  const Recorded& r = recorded("tcp_overspeed");
  std::uint8_t c = 0U;
  std::size_t at = 0U;
  const std::vector<view::Sample> samples =
      samples_after_edit(r, c, at, [](Edited& e, std::uint8_t k) {
        const bool of_c =
            permitting_half(e.rec.frame, true, k) || permitting_half(e.rec.frame, false, k);
        e.keep = !of_c;
        return of_c;
      });
  // Sample c + 2 comes after the pair of c + 1.
  const std::size_t skipped = sample_of(samples, at, static_cast<std::uint8_t>(c + 2U));
  assert_false(samples[skipped].torque_permitted);
  assert_non_null(samples[skipped].cause);
  // Both halves seen are well-formed and permit torque: only the pair is refused.
  assert_int_equal(samples[skipped].sto_a, view::StoHalf::kPermitted);
  assert_int_equal(samples[skipped].sto_b, view::StoHalf::kPermitted);
  // SCT (10 ms) after the last accepted pair the drive takes the sequence anew.
  const std::size_t again = sample_of(samples, at, static_cast<std::uint8_t>(c + 6U));
  assert_true(samples[again].torque_permitted);
}

void halves_further_apart_than_srvt_show_torque_off(void** /*state*/) {
  // Channel B's half of cycle c moved SRVT + 1 ms later: a drive rejects the
  // pair, though each half permits torque and is within SCT.
  const Recorded& r = recorded("tcp_overspeed");
  const std::uint64_t late_us = r.cell.cycle.srvt_us + 1000U;
  std::uint8_t c = 0U;
  std::size_t at = 0U;
  const std::vector<view::Sample> samples =
      samples_after_edit(r, c, at, [late_us](Edited& e, std::uint8_t k) {
        const bool of_c = permitting_half(e.rec.frame, false, k);
        if (of_c) {
          const std::uint64_t ns = time_ns(e.rec) + late_us * 1000U;
          e.rec.seconds = ns / 1000000000U;
          e.rec.nanoseconds = static_cast<std::uint32_t>(ns % 1000000000U);
        }
        return of_c;
      });
  const std::size_t next = sample_of(samples, at, static_cast<std::uint8_t>(c + 1U));
  assert_false(samples[next].torque_permitted);
  assert_int_equal(samples[next].sto_a, view::StoHalf::kPermitted);
  assert_int_equal(samples[next].sto_b, view::StoHalf::kPermitted);
}

/// @p f, when it is a link verdict of counter @p c (either channel's), with
/// the inputs bit cleared as well; false for any other frame.
bool clear_inputs_bit(hal::CanFrame& f, std::uint8_t c) {
  for (const bool from_a : {true, false}) {
    const auto v = canp::decode_link_verdict(from_a, f);
    if (v && v.value().counter == c) {
      canp::LinkVerdict w = v.value();
      w.bits = static_cast<std::uint8_t>(w.bits & ~canp::kVerdictInputs);
      f = canp::encode_link_verdict(from_a, w);
      return true;
    }
  }
  return false;
}

void a_trip_whose_verdicts_also_clear_the_inputs_bit_gives_inputs_as_the_voter_does(
    void** /*state*/) {
  // The voter names the inputs before any check (the checks of inputs it does
  // not trust name nothing): so does the view.
  const Recorded& r = recorded("tcp_overspeed");
  const std::uint8_t c = r.run.observed.trip_counter;
  // Cycle n has counter n mod 256: the trip cycle's verdicts are the
  // (trip_cycle / 256)-th of counter c in the log, one of each channel.
  const std::size_t round = r.run.observed.trip_cycle / 256U;
  std::vector<Edited> records = read_log(r.link_log);
  std::size_t seen = 0U;
  for (Edited& e : records) {
    hal::CanFrame f = e.rec.frame;
    if (clear_inputs_bit(f, c)) {
      if (seen / 2U == round) {
        e.rec.frame = f;
      }
      ++seen;
    }
  }
  assert_true(seen >= 2U * (round + 1U));
  const std::string link = write_log("inputs.link.log", std::move(records));
  bool link_seen = false;
  const std::vector<view::Sample> samples = load(r.cell, {r.field_log, link}, link_seen);
  std::filesystem::remove(link);
  const std::size_t after = r.run.observed.trip_cycle + 1U;
  assert_true(after < samples.size());
  assert_non_null(samples[after].cause);
  assert_string_equal(samples[after].cause, "inputs");
}

void the_figures_of_a_sample_are_the_simulators_within_1_mm_and_1_mm_s(void** /*state*/) {
  const Recorded& r = recorded("tcp_overspeed");
  expect_one_sample_per_cycle(r);
  for (std::size_t i = 0U; i < r.samples.size(); ++i) {
    assert_near(r.samples[i].min_distance_m, r.run.rows[i].min_distance_m, 1e-3);
    assert_near(r.samples[i].tcp_speed_m_s, r.run.rows[i].tcp_speed_m_s, 1e-3);
    assert_near(r.samples[i].approach_m_s, r.run.rows[i].max_approach_m_s, 1e-3);
  }
}

void the_closest_points_lie_on_their_axes_at_the_distance_plus_the_radii(void** /*state*/) {
  const Recorded& r = recorded("tcp_overspeed");
  assert_true(!r.samples.empty());
  for (const view::Sample& s : r.samples) {
    const std::uint32_t c = s.closest_capsule;
    assert_true(c >= 1U && c <= plc::kCapsuleCount);
    assert_true((r.cell.op.monitored_mask & (1U << (c - 1U))) != 0U);
    const sim::Vec3& a = s.points_m[c - 1U];
    const sim::Vec3& b = s.points_m[c];
    assert_near(sim::norm(s.closest_robot_m - sim::closest_on_segment(s.closest_robot_m, a, b)),
                0.0, 1e-9);
    assert_near(sim::norm(s.closest_operator_m - sim::closest_on_segment(s.closest_operator_m,
                                                                         s.operator_bottom_m,
                                                                         s.operator_top_m)),
                0.0, 1e-9);
    const double radii = r.cell.robot.capsule_radius_m[c - 1U] + r.cell.op.radius_m;
    assert_near(sim::norm(s.closest_robot_m - s.closest_operator_m), s.min_distance_m + radii,
                1e-9);
  }
}

void a_log_without_link_frames_gives_the_cause_unknown(void** /*state*/) {
  const Recorded& r = recorded("tcp_overspeed");
  bool link_seen = true;
  const std::vector<view::Sample> field_only = load(r.cell, {r.field_log}, link_seen);
  assert_false(link_seen);
  assert_int_equal(field_only.size(), r.samples.size());
  for (std::size_t i = r.run.observed.trip_cycle + 1U; i < field_only.size(); ++i) {
    assert_false(field_only[i].torque_permitted);
    assert_non_null(field_only[i].cause);
    assert_string_equal(field_only[i].cause, "unknown");
  }
  for (std::size_t i = 0U; i <= r.run.observed.trip_cycle; ++i) {
    if (field_only[i].torque_permitted) {
      assert_null(field_only[i].cause);
    }
  }
}

void a_log_with_a_garbage_line_is_refused_naming_the_file_and_the_line(void** /*state*/) {
  const Recorded& r = recorded("tcp_overspeed");
  const std::string bad = temp_path("garbage.log");
  {
    std::ifstream in(r.field_log);
    std::ofstream out(bad);
    std::string line;
    for (int n = 1; std::getline(in, line) && n <= 20; ++n) {
      out << (n == 7 ? std::string{"(1000000.004000) vcan0 10Z#00"} : line) << '\n';
    }
  }
  std::vector<view::Sample> samples;
  bool link_seen = false;
  std::string error;
  assert_false(view::load_recording(r.cell, {bad}, samples, link_seen, error));
  std::printf("%s\n", error.c_str());
  assert_true(error.find(bad) != std::string::npos);
  assert_true(error.find("line 7") != std::string::npos);
  std::filesystem::remove(bad);
}

void a_recording_with_the_link_leaves_the_field_log_as_without(void** /*state*/) {
  // --record-link only adds a listener: the field bus log is the same bytes.
  const Recorded& r = recorded("tcp_overspeed");
  const std::string plain = temp_path("plain.log");
  const sim::Scenario s = simtest::scenario("tcp_overspeed");
  sim::RunOptions opt;
  opt.record_path = plain;
  const sim::RunResult again = sim::run_fast(r.cell, s, opt);
  assert_true(again.ran);
  std::ifstream a(plain);
  std::ifstream b(r.field_log);
  const std::string ta{std::istreambuf_iterator<char>(a), std::istreambuf_iterator<char>()};
  const std::string tb{std::istreambuf_iterator<char>(b), std::istreambuf_iterator<char>()};
  assert_true(!ta.empty());
  assert_true(ta == tb);
  assert_string_equal(again.summary.c_str(), r.run.summary.c_str());
  std::filesystem::remove(plain);
}

void the_json_of_a_sample_has_the_fields_of_the_data_model(void** /*state*/) {
  const Recorded& r = recorded("tcp_overspeed");
  std::string json;
  view::append_sample_json(json, r.samples.back());
  for (const char* key :
       {"\"t_s\":", "\"counter\":", "\"q_rad\":[", "\"capsules\":[[", "\"operator\":[",
        "\"closest\":{\"capsule\":", "\"robot_m\":[", "\"operator_m\":[", "\"tcp_speed_m_s\":",
        "\"min_distance_m\":", "\"approach_m_s\":", "\"sto_a\":\"off\"", "\"sto_b\":\"off\"",
        "\"torque_permitted\":false", "\"state\":\"tripped\"", "\"cause\":\"tcp_speed\""}) {
    if (json.find(key) == std::string::npos) {
      print_error("%s not in %s\n", key, json.c_str());
      fail();
    }
  }
  const std::string timeline = view::timeline_json(r.samples);
  assert_true(timeline.rfind("{\"samples\":[{", 0U) == 0U);
}

void a_value_that_is_not_finite_is_written_as_null(void** /*state*/) {
  view::Sample s;
  s.min_distance_m = std::numeric_limits<double>::infinity();
  s.approach_m_s = std::nan("");
  std::string json;
  view::append_sample_json(json, s);
  assert_true(json.find("\"min_distance_m\":null") != std::string::npos);
  assert_true(json.find("\"approach_m_s\":null") != std::string::npos);
  assert_true(json.find("\"closest\":null") != std::string::npos);
  assert_true(json.find("\"cause\":null") != std::string::npos);
}

void the_data_inlined_in_a_page_cannot_end_its_script(void** /*state*/) {
  assert_string_equal(view::script_safe("{\"name\":\"</script><b>\"}").c_str(),
                      "{\"name\":\"<\\/script><b>\"}");
}

int remove_logs(void** /*state*/) {
  for (const char* name : {"tcp_overspeed", "estop", "enabling_released"}) {
    std::filesystem::remove(temp_path(std::string{name} + ".log"));
    std::filesystem::remove(temp_path(std::string{name} + ".link.log"));
  }
  return 0;
}

}  // namespace

int main() {
  const CMUnitTest tests[] = {
      cmocka_unit_test(a_tcp_over_speed_log_shows_permitted_until_the_trip_then_off_for_tcp_speed),
      cmocka_unit_test(an_estop_log_shows_off_for_estop),
      cmocka_unit_test(
          a_released_enabling_device_shows_off_for_enabling_in_run_then_permitted_again),
      cmocka_unit_test(a_trip_whose_verdict_of_one_channel_never_came_gives_peer_missing),
      cmocka_unit_test(
          a_pair_whose_counter_skips_one_shows_torque_off_until_the_drive_resynchronises),
      cmocka_unit_test(halves_further_apart_than_srvt_show_torque_off),
      cmocka_unit_test(
          a_trip_whose_verdicts_also_clear_the_inputs_bit_gives_inputs_as_the_voter_does),
      cmocka_unit_test(the_figures_of_a_sample_are_the_simulators_within_1_mm_and_1_mm_s),
      cmocka_unit_test(the_closest_points_lie_on_their_axes_at_the_distance_plus_the_radii),
      cmocka_unit_test(a_log_without_link_frames_gives_the_cause_unknown),
      cmocka_unit_test(a_log_with_a_garbage_line_is_refused_naming_the_file_and_the_line),
      cmocka_unit_test(a_recording_with_the_link_leaves_the_field_log_as_without),
      cmocka_unit_test(the_json_of_a_sample_has_the_fields_of_the_data_model),
      cmocka_unit_test(a_value_that_is_not_finite_is_written_as_null),
      cmocka_unit_test(the_data_inlined_in_a_page_cannot_end_its_script),
  };
  return cmocka_run_group_tests(tests, nullptr, remove_logs);
}

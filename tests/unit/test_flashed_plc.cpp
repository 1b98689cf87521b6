/**
 * @file test_flashed_plc.cpp
 * @brief The flashed channel's front end on the host: the parameter block
 * checked at boot (a good one starts the engine; a missing, corrupt or
 * foreign one keeps torque off with the fault named, and repeated), the
 * cyclic part, and the JSON lines on a UART that takes what fits.
 */
#include <algorithm>
#include <array>
#include <cstring>
#include <string>
#include <vector>

#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/config/param_image.hpp"
#include "firmware/engine/line_log.hpp"
#include "firmware/flashed/flashed_plc.hpp"
#include "hal/virtual_bus.hpp"
#include "tests/support/cells.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/producer.hpp"

namespace {

constexpr std::uint64_t kBoot_us = 1000000U;

struct Events final : plc::EventSink {
  std::vector<std::string> lines;
  std::vector<std::uint32_t> numbers;
  bool emit(const plc::EngineEvent& e) override {
    lines.push_back(std::string{plc::event_kind_name(e.kind)} + ":" + e.check);
    numbers.push_back(e.number);
    return true;
  }
  /// The number of the first event @p s; 0 when there is none.
  [[nodiscard]] std::uint32_t number_of(const std::string& s) const {
    for (std::size_t i = 0U; i < lines.size(); ++i) {
      if (lines[i] == s) {
        return numbers[i];
      }
    }
    return 0U;
  }
  [[nodiscard]] int count(const std::string& s) const {
    int n = 0;
    for (const auto& l : lines) {
      n += l == s ? 1 : 0;
    }
    return n;
  }
};

/// The image plc-param writes for the shipped cell.
plc::ParamBuffer good_image() {
  const plc::CellConfig& cell = testcells::shipped();
  plc::ParamBuffer out{};
  out.fill(0xFFU);  // the rest of the block: erased flash
  const auto sig_a = plc::channel_a_limits(cell);
  const auto sig_b = plc::channel_b_limits(cell);
  assert_true(sig_a.has_value() && sig_b.has_value());
  assert_true(plc::encode(cell, sig_a.value().signature, sig_b.value().signature, out).has_value());
  return out;
}

/// How long the board double says each step took (after_step()'s answer).
constexpr std::uint64_t kStep_us = 7U;

/// The board's part of a pass as main.cpp's, recording what the drive had
/// received when each part ran (its self-tests and log: the log here).
struct BoardDouble final : plc::BoardPass {
  plc::FlashedPlc& plc;
  Events& log;
  const hal::VirtualPort& drive;
  std::vector<std::size_t> after_step_saw;      ///< one entry a pass
  std::vector<std::size_t> background_saw;      ///< one entry a pass that ran it
  std::vector<std::uint64_t> background_at_us;  ///< the step's end it was given
  BoardDouble(plc::FlashedPlc& p, Events& l, const hal::VirtualPort& d)
      : plc{p}, log{l}, drive{d} {}

 private:
  std::uint64_t after_step(std::uint64_t now_us) override {
    after_step_saw.push_back(drive.queued());
    return now_us + kStep_us;
  }
  void background(std::uint64_t stepped_us) override {
    background_saw.push_back(drive.queued());
    background_at_us.push_back(stepped_us);
    (void)plc.drain(log, plc::FlashedPlc::Health{1234U, 56U, 78U}, stepped_us);
  }
};

/// One flashed channel A on virtual buses, a drive listening on the field bus.
struct Board {
  hal::VirtualBus field_bus;
  hal::VirtualBus link_bus;
  hal::VirtualPort* field = field_bus.attach();
  hal::VirtualPort* link = link_bus.attach();
  hal::VirtualPort* drive = field_bus.attach();
  plc::CoreA core;
  plc::FlashedPlc plc;
  Events log;
  BoardDouble board{plc, log, *drive};

  [[nodiscard]] bool boot(const plc::ParamBuffer& block) {
    field_bus.advance_to(kBoot_us);
    link_bus.advance_to(kBoot_us);
    return plc.boot(block.data(), block.size(), plc::ChannelId::kA, core, *field, *link, kBoot_us);
  }
  /// One pass of the main loop at @p t_us: the frames up to then, time,
  /// the board's part.
  void pass(std::uint64_t t_us) {
    field_bus.advance_to(t_us);
    link_bus.advance_to(t_us);
    assert_int_equal(plc.pass(field, link, t_us, board), t_us + kStep_us);
  }
  /// The main loop for @p duration_us of nothing but time, 1 ms a pass.
  void run(std::uint64_t duration_us) {
    const std::uint64_t end = field_bus.clock().now_us() + duration_us;
    for (std::uint64_t t = field_bus.clock().now_us(); t <= end; t += 1000U) {
      pass(t);
    }
  }
};

void a_good_parameter_image_starts_the_engine_with_the_cells_signature(void** /*state*/) {
  Board b;
  assert_true(b.boot(good_image()));
  b.run(0U);
  assert_int_equal(b.log.count("start:channel_a"), 1);
  assert_int_equal(b.log.number_of("start:channel_a"), b.core.signature());
}

void a_started_channel_sends_its_sto_half_every_cycle_as_torque_off_in_start_up(void** /*state*/) {
  Board b;
  assert_true(b.boot(good_image()));
  b.run(100000U);  // 25 cycles of 4 ms with no inputs: the watchdog decides
  hal::RxFrame rx;
  int halves = 0;
  while (b.drive->receive(rx, 0U) == hal::CanStatus::kOk) {
    if (rx.frame.id == canp::kStoCobId) {
      assert_int_equal(rx.frame.data[0], canp::kSafeTorqueOff);
      assert_int_equal(rx.frame.data[1], canp::state_byte(canp::PlcState::kStartup));
      ++halves;
    }
  }
  assert_true(halves >= 15);
}

void a_flipped_byte_keeps_torque_off_and_names_param_crc(void** /*state*/) {
  Board b;
  plc::ParamBuffer image = good_image();
  image[100] ^= 0x01U;
  assert_false(b.boot(image));
  b.run(100000U);
  assert_int_equal(b.log.count("fault:param_crc"), 1);
  assert_int_equal(b.log.count("start:channel_a"), 0);
  assert_int_equal(b.drive->queued(), 0U);  // no STO half: the drive holds no pair
}

void an_erased_parameter_block_is_named_param_missing(void** /*state*/) {
  Board b;
  plc::ParamBuffer erased{};
  erased.fill(0xFFU);
  assert_false(b.boot(erased));
  b.run(0U);
  assert_int_equal(b.log.count("fault:param_missing"), 1);
}

void an_image_of_another_format_version_is_named_param_version(void** /*state*/) {
  Board b;
  plc::ParamBuffer image = good_image();
  image[4] = 2U;  // version, low byte
  const std::uint32_t crc = plc::param_crc32(image.data(), plc::kParamImageSize - 4U);
  for (std::size_t i = 0U; i < 4U; ++i) {
    image[plc::kParamImageSize - 4U + i] = static_cast<std::uint8_t>(crc >> (8U * i));
  }
  assert_false(b.boot(image));
  b.run(0U);
  assert_int_equal(b.log.count("fault:param_version"), 1);
}

void an_image_recording_another_signature_for_this_channel_is_named_param_signature(
    void** /*state*/) {
  const plc::CellConfig& cell = testcells::shipped();
  const auto sig_b = plc::channel_b_limits(cell);
  assert_true(sig_b.has_value());
  plc::ParamBuffer image{};
  assert_true(plc::encode(cell, 0x12345678U, sig_b.value().signature, image).has_value());
  Board b;
  assert_false(b.boot(image));
  b.run(0U);
  assert_int_equal(b.log.count("fault:param_signature"), 1);
}

void a_boot_fault_is_named_again_every_second(void** /*state*/) {
  Board b;
  plc::ParamBuffer erased{};
  assert_false(b.boot(erased));
  b.run(2999000U);
  assert_int_equal(b.log.count("fault:param_missing"), 3);
}

void a_can_controller_that_did_not_start_keeps_torque_off_with_the_fault_named(void** /*state*/) {
  Board b;
  b.plc.refuse("can_controller", "bit_timing", kBoot_us);
  b.run(10000U);
  assert_int_equal(b.log.count("fault:can_controller"), 1);
  assert_false(b.plc.running());
  assert_int_equal(b.drive->queued(), 0U);
}

void the_stack_high_water_mark_longest_step_and_longest_background_are_logged_at_boot_and_every_five_seconds(
    void** /*state*/) {
  Board b;
  assert_true(b.boot(good_image()));
  // 100 ms more: a record due while a cycle's STO half waits for the (here
  // absent) peer's verdict waits up to the peer deadline, and each period
  // starts when its records are out.
  b.run(10100000U);
  assert_int_equal(b.log.count("health:stack_high_water"), 3);  // 0 s, 5 s, 10 s
  assert_int_equal(b.log.count("health:longest_step"), 3);
  assert_int_equal(b.log.number_of("health:longest_step"), 56U);
  assert_int_equal(b.log.count("health:longest_background"), 3);
  assert_int_equal(b.log.number_of("health:longest_background"), 78U);
}

void a_health_record_is_due_at_boot_and_again_only_a_period_after_it_was_logged(void** /*state*/) {
  // The board measures its figures (the stack scan reads the whole painted
  // stack) only while a record is due, not on every pass.
  Board b;
  assert_true(b.boot(good_image()));
  assert_true(b.plc.health_due(kBoot_us));
  b.run(200000U);  // past the peer deadline of the first, unanswered cycle
  assert_int_equal(b.log.count("health:longest_step"), 1);
  const std::uint64_t now = b.field_bus.clock().now_us();
  assert_false(b.plc.health_due(now));
  assert_false(b.plc.health_due(kBoot_us + plc::FlashedPlc::kHealthPeriod_us - 1U));
  assert_true(b.plc.health_due(now + plc::FlashedPlc::kHealthPeriod_us));
}

/// Channel B's verdict for @p counter, every check passing, on the cell.
hal::CanFrame peer_verdict(std::uint8_t counter) {
  const auto sig_b = plc::channel_b_limits(testcells::shipped());
  assert_true(sig_b.has_value());
  canp::LinkVerdict v;
  v.counter = counter;
  v.bits = canp::kVerdictAllSafe;
  v.state = canp::state_byte(canp::PlcState::kStartup);
  v.signature = sig_b.value().signature;
  return canp::encode_link_verdict(false, v);
}

/// The STO halves the drive has received so far.
int sto_halves(hal::VirtualPort& drive) {
  int n = 0;
  hal::RxFrame rx;
  while (drive.receive(rx, 0U) == hal::CanStatus::kOk) {
    n += rx.frame.id == canp::kStoCobId ? 1 : 0;
  }
  return n;
}

/// Booted, not yet passed through the loop (its start event and first health
/// records wait), with one cycle's frames on the field bus from 100 us after
/// the boot; the first pass, 1 ms after the boot, decides the cycle and sends
/// its verdict, and channel B's is not there.
struct DecidedBoard {
  Board b;
  testrig::Producer producer{4000U};
  DecidedBoard() {
    assert_true(b.boot(good_image()));
    producer.cycle(b.field_bus, kBoot_us + 100U, testrig::Handle{}, 0.0);
    b.pass(kBoot_us + 1000U);
  }
};

void no_log_line_leaves_while_the_cycles_sto_half_waits_for_the_peers_verdict(void** /*state*/) {
  DecidedBoard d;
  assert_true(d.b.plc.log_held());
  assert_int_equal(sto_halves(*d.b.drive), 0);
  assert_int_equal(d.b.log.lines.size(), 0U);
  // The peer's verdict: the vote, the STO half, and then the log.
  assert_true(d.b.link_bus.inject(peer_verdict(d.producer.last_counter()), kBoot_us + 1500U));
  d.b.pass(kBoot_us + 2000U);
  assert_false(d.b.plc.log_held());
  assert_int_equal(sto_halves(*d.b.drive), 1);
  assert_int_equal(d.b.log.count("start:channel_a"), 1);
  assert_int_equal(d.b.log.count("health:stack_high_water"), 1);
}

void a_silent_peer_holds_the_log_no_longer_than_the_peer_deadline(void** /*state*/) {
  DecidedBoard d;
  // The peer deadline, 3T/4 after the verdict, is the engine's next deadline.
  const std::uint64_t deadline = d.b.plc.engine().next_deadline_us();
  assert_true(deadline > kBoot_us + 1000U && deadline <= kBoot_us + 4000U);
  d.b.pass(deadline - 1U);
  assert_true(d.b.plc.log_held());
  assert_int_equal(d.b.log.lines.size(), 0U);
  d.b.pass(deadline);
  assert_false(d.b.plc.log_held());
  assert_int_equal(sto_halves(*d.b.drive), 1);
  assert_int_equal(d.b.log.count("start:channel_a"), 1);
  assert_int_equal(d.b.log.count("link:peer_verdict_missing"), 1);
}

void a_drain_outside_the_background_work_takes_no_event_while_the_sto_half_waits(void** /*state*/) {
  // The log's own hold, for a caller other than pass() (which holds the
  // whole background before the log is reached).
  DecidedBoard d;
  (void)d.b.plc.drain(d.b.log, plc::FlashedPlc::Health{1234U, 56U, 78U}, kBoot_us + 1200U);
  assert_int_equal(d.b.log.lines.size(), 0U);
}

void no_self_test_runs_while_the_cycles_sto_half_waits_for_the_peers_verdict(void** /*state*/) {
  DecidedBoard d;
  assert_true(d.b.plc.log_held());
  assert_int_equal(d.b.board.background_saw.size(), 0U);
  d.b.pass(kBoot_us + 1200U);  // the verdict not yet in: still nothing
  assert_int_equal(d.b.board.background_saw.size(), 0U);
}

/// The peer's verdict for @p d's cycle, then a pass: the vote. @return the
/// frames the drive had received before that pass
std::size_t pass_with_the_peers_verdict(DecidedBoard& d) {
  const std::size_t before = d.b.drive->queued();
  assert_true(d.b.link_bus.inject(peer_verdict(d.producer.last_counter()), kBoot_us + 1500U));
  d.b.pass(kBoot_us + 2000U);
  return before;
}

void the_pass_that_votes_runs_the_self_tests_after_its_sto_half_has_left(void** /*state*/) {
  DecidedBoard d;
  const std::size_t before = pass_with_the_peers_verdict(d);
  assert_int_equal(d.b.board.background_saw.size(), 1U);
  assert_int_equal(d.b.board.background_saw[0], before + 1U);  // the STO half was out
  assert_int_equal(sto_halves(*d.b.drive), 1);
}

void a_silent_peer_holds_the_self_tests_no_longer_than_the_peer_deadline(void** /*state*/) {
  DecidedBoard d;
  const std::uint64_t deadline = d.b.plc.engine().next_deadline_us();
  d.b.pass(deadline - 1U);
  assert_int_equal(d.b.board.background_saw.size(), 0U);
  d.b.pass(deadline);
  assert_int_equal(d.b.board.background_saw.size(), 1U);
}

void the_boards_after_step_runs_every_pass_also_while_the_sto_half_waits(void** /*state*/) {
  DecidedBoard d;  // its first pass decided the cycle
  assert_int_equal(d.b.board.after_step_saw.size(), 1U);
  d.b.pass(kBoot_us + 1200U);
  assert_true(d.b.plc.log_held());
  assert_int_equal(d.b.board.after_step_saw.size(), 2U);
  assert_int_equal(d.b.board.background_saw.size(), 0U);
}

void the_boards_after_step_comes_after_the_engines_step(void** /*state*/) {
  DecidedBoard d;
  const std::size_t before = pass_with_the_peers_verdict(d);
  assert_int_equal(d.b.board.after_step_saw.back(), before + 1U);  // the vote's STO half was out
}

void a_pass_without_a_controller_runs_the_boards_part(void** /*state*/) {
  Board b;
  b.plc.refuse("can_controller", "none", kBoot_us);
  assert_int_equal(b.plc.pass(nullptr, nullptr, kBoot_us, b.board), kBoot_us + kStep_us);
  assert_int_equal(b.board.after_step_saw.size(), 1U);
  assert_int_equal(b.board.background_saw.size(), 1U);
}

void the_background_is_given_the_time_the_step_ended(void** /*state*/) {
  Board b;
  assert_true(b.boot(good_image()));
  b.pass(kBoot_us + 1000U);
  assert_int_equal(b.board.background_at_us.size(), 1U);
  assert_int_equal(b.board.background_at_us[0], kBoot_us + 1000U + kStep_us);
}

void a_channel_refused_at_boot_runs_its_self_tests_every_pass(void** /*state*/) {
  Board b;
  plc::ParamBuffer image = good_image();
  image[100] ^= 0x01U;
  assert_false(b.boot(image));
  b.run(10000U);
  assert_int_equal(b.board.background_saw.size(), 11U);
}

void a_pass_finding_the_next_cycle_before_the_peers_verdict_for_the_last_votes_both_with_theirs(
    void** /*state*/) {
  DecidedBoard d;
  const std::uint8_t k = d.producer.last_counter();
  const auto next = static_cast<std::uint8_t>(k + 1U);
  // After a stall the field FIFO holds cycle k + 1 and the peer has not
  // answered k yet: k + 1 is decided, k goes on waiting for its verdict.
  d.producer.cycle(d.b.field_bus, kBoot_us + 1500U, testrig::Handle{}, 0.0);
  d.b.pass(kBoot_us + 2000U);
  assert_int_equal(sto_halves(*d.b.drive), 0);
  assert_true(d.b.plc.engine().vote_pending());
  assert_true(d.b.link_bus.inject(peer_verdict(k), kBoot_us + 2200U));
  d.b.pass(kBoot_us + 2500U);
  assert_int_equal(sto_halves(*d.b.drive), 1);
  assert_int_equal(d.b.plc.engine().last_cycle().counter, k);
  assert_true(d.b.plc.engine().last_cycle().peer_present);
  assert_true(d.b.plc.engine().vote_pending());  // k + 1 waits for its own verdict
  assert_true(d.b.link_bus.inject(peer_verdict(next), kBoot_us + 2700U));
  d.b.pass(kBoot_us + 3000U);
  assert_int_equal(sto_halves(*d.b.drive), 1);
  assert_int_equal(d.b.plc.engine().last_cycle().counter, next);
  assert_true(d.b.plc.engine().last_cycle().peer_present);
  assert_int_equal(d.b.log.count("link:peer_verdict_missing"), 0);
}

void a_pass_late_past_the_peer_deadline_still_reads_the_verdict_that_came_in_time(
    void** /*state*/) {
  DecidedBoard d;
  const std::uint8_t k = d.producer.last_counter();
  const std::uint64_t deadline = d.b.plc.engine().next_deadline_us();
  // The peer's verdict for k comes in time, cycle k + 1 on time, but the
  // loop's next pass comes only after k's peer deadline (a pass that took
  // long). The link is read first: the verdict counts, as it would have in
  // a pass on time; read after the field, the decision of k + 1 would have
  // voted k without it.
  assert_true(d.b.link_bus.inject(peer_verdict(k), kBoot_us + 1500U));
  d.producer.cycle(d.b.field_bus, kBoot_us + 4100U, testrig::Handle{}, 0.0);
  assert_true(deadline < kBoot_us + 4500U);
  d.b.pass(kBoot_us + 4500U);
  assert_int_equal(sto_halves(*d.b.drive), 1);
  assert_int_equal(d.b.plc.engine().last_cycle().counter, k);
  assert_true(d.b.plc.engine().last_cycle().peer_present);
  assert_int_equal(d.b.log.count("link:peer_verdict_missing"), 0);
}

/// A port that records the identifier of every frame sent through it in
/// one list shared with another such port: the order across both buses.
struct RecordingPort final : hal::CanPort {
  hal::CanPort& real;
  std::vector<std::uint32_t>& sent;
  RecordingPort(hal::CanPort& r, std::vector<std::uint32_t>& s) : real{r}, sent{s} {}
  hal::CanStatus send(const hal::CanFrame& f) override {
    sent.push_back(f.id);
    return real.send(f);
  }
  hal::CanStatus receive(hal::RxFrame& out, std::uint32_t timeout_us) override {
    return real.receive(out, timeout_us);
  }
  hal::CanStatus set_filters(const hal::CanFilter* f, std::size_t n) override {
    return real.set_filters(f, n);
  }
  [[nodiscard]] hal::BusHealth health() const override { return real.health(); }
};

void the_sto_half_of_a_cycle_whose_peer_verdict_is_in_leaves_before_the_next_is_decided(
    void** /*state*/) {
  Board b;
  std::vector<std::uint32_t> sent;
  RecordingPort field{*b.field, sent};
  RecordingPort link{*b.link, sent};
  const plc::ParamBuffer image = good_image();
  b.field_bus.advance_to(kBoot_us);
  b.link_bus.advance_to(kBoot_us);
  assert_true(
      b.plc.boot(image.data(), image.size(), plc::ChannelId::kA, b.core, field, link, kBoot_us));
  testrig::Producer producer{4000U};
  producer.cycle(b.field_bus, kBoot_us + 100U, testrig::Handle{}, 0.0);
  b.pass(kBoot_us + 1000U);  // cycle k decided, its verdict sent
  const std::uint8_t k = producer.last_counter();
  // One pass finds the peer's verdict for k and all of cycle k + 1.
  assert_true(b.link_bus.inject(peer_verdict(k), kBoot_us + 1500U));
  producer.cycle(b.field_bus, kBoot_us + 2000U, testrig::Handle{}, 0.0);
  sent.clear();
  b.pass(kBoot_us + 2500U);
  assert_int_equal(sent.size(), 2U);
  assert_int_equal(sent[0], canp::kStoCobId);      // k's STO half first,
  assert_int_equal(sent[1], canp::kLinkVerdictA);  // then k + 1 computed
}

/// The board's field port, held up in its first read: meanwhile the peer's
/// verdict comes on the link, at @p verdict_us, and the link bus moves on to
/// @p until_us (the board had read the link just before, finding nothing).
struct HeldUpField final : hal::CanPort {
  hal::CanPort& real;
  hal::VirtualBus& link_bus;
  hal::CanFrame verdict;
  std::uint64_t verdict_us;
  std::uint64_t until_us;
  bool held{false};
  HeldUpField(hal::CanPort& r, hal::VirtualBus& l, const hal::CanFrame& v, std::uint64_t at_us,
              std::uint64_t to_us)
      : real{r}, link_bus{l}, verdict{v}, verdict_us{at_us}, until_us{to_us} {}
  hal::CanStatus send(const hal::CanFrame& f) override { return real.send(f); }
  hal::CanStatus receive(hal::RxFrame& out, std::uint32_t timeout_us) override {
    if (!held) {
      held = true;
      assert_true(link_bus.inject(verdict, verdict_us));
      link_bus.advance_to(until_us);
    }
    return real.receive(out, timeout_us);
  }
  hal::CanStatus set_filters(const hal::CanFilter* f, std::size_t n) override {
    return real.set_filters(f, n);
  }
  [[nodiscard]] hal::BusHealth health() const override { return real.health(); }
};

/// One pass of @p d's board at @p t_us whose field read is held up while the
/// peer's verdict for @p k comes, at @p verdict_us; then k is voted with it.
void pass_held_up_while_the_verdict_comes(DecidedBoard& d, std::uint8_t k, std::uint64_t verdict_us,
                                          std::uint64_t t_us) {
  d.b.field_bus.advance_to(t_us);
  HeldUpField field{*d.b.field, d.b.link_bus, peer_verdict(k), verdict_us, t_us};
  d.b.plc.step(field, *d.b.link, t_us);
  assert_int_equal(sto_halves(*d.b.drive), 1);
  assert_int_equal(d.b.plc.engine().last_cycle().counter, k);
  assert_true(d.b.plc.engine().last_cycle().peer_present);
}

void a_verdict_come_in_time_while_the_field_read_was_held_up_counts_for_its_vote(void** /*state*/) {
  DecidedBoard d;
  const std::uint8_t k = d.producer.last_counter();
  const std::uint64_t deadline = d.b.plc.engine().next_deadline_us();
  // Cycle k + 1 after k's peer deadline: its decision finds k overdue. The
  // peer's verdict for k came in time but after the pass's read of the link.
  d.producer.cycle(d.b.field_bus, deadline + 100U, testrig::Handle{}, 0.0);
  pass_held_up_while_the_verdict_comes(d, k, kBoot_us + 1500U, deadline + 1000U);
  assert_true(d.b.plc.engine().vote_pending());  // k + 1 waits for its own verdict
}

void a_frame_read_after_the_watchdog_by_a_driver_that_stamps_reads_is_taken_before_the_poll(
    void** /*state*/) {
  // The flashed CAN driver stamps a frame when a pass reads it: a stamp
  // after the watchdog says nothing of when the frame came, so the pass
  // takes the cycle's frames before its poll, as they may have come in time.
  Board b;
  b.field->stamp_as_read();
  assert_true(b.boot(good_image()));
  testrig::Producer producer{4000U};
  // Past the input stages' warm-up, each cycle voted with the peer's verdict.
  for (std::uint64_t t = kBoot_us + 100U; t < kBoot_us + 6U * 4000U; t += 4000U) {
    producer.cycle(b.field_bus, t, testrig::Handle{}, 0.0);
    b.pass(t + 1000U);
    assert_true(b.link_bus.inject(peer_verdict(producer.last_counter()), t + 1500U));
    b.pass(t + 2000U);
  }
  assert_false(b.plc.engine().vote_pending());
  assert_true((b.plc.engine().last_cycle().own_bits & canp::kVerdictInputs) != 0U);
  const std::uint64_t watchdog_us = b.plc.engine().next_deadline_us();
  producer.cycle(b.field_bus, watchdog_us + 50U, testrig::Handle{}, 0.0);
  b.pass(watchdog_us + 500U);  // the first pass after the watchdog reads them
  const std::uint8_t k = producer.last_counter();
  assert_true(b.link_bus.inject(peer_verdict(k), watchdog_us + 700U));
  b.pass(watchdog_us + 1000U);
  const plc::CycleRecord& voted = b.plc.engine().last_cycle();
  assert_int_equal(voted.counter, k);
  assert_true((voted.own_bits & canp::kVerdictInputs) != 0U);
}

void a_third_cycle_complete_looks_at_the_link_before_voting_the_oldest(void** /*state*/) {
  DecidedBoard d;
  const std::uint8_t k = d.producer.last_counter();
  // Cycles k + 1 and k + 2 queued behind k, before k's peer deadline; the
  // peer's verdict for k comes while the field read is held up.
  d.producer.cycle(d.b.field_bus, kBoot_us + 1500U, testrig::Handle{}, 0.0);
  d.producer.cycle(d.b.field_bus, kBoot_us + 2000U, testrig::Handle{}, 0.0);
  pass_held_up_while_the_verdict_comes(d, k, kBoot_us + 1200U, kBoot_us + 2500U);
}

void a_health_record_due_while_the_log_is_held_sets_no_deadline(void** /*state*/) {
  DecidedBoard d;  // health is due since the boot
  assert_true(d.b.plc.log_held());
  // A deadline of now would make the board's loop spin until the vote.
  const std::uint64_t now = kBoot_us + 1000U;
  assert_true(d.b.plc.next_deadline_us(now) > now);
}

/// A log that refuses every other record (a UART still sending the last line).
struct HalfRefusingLog final : plc::EventSink {
  Events taken;
  int calls{0};
  bool emit(const plc::EngineEvent& e) override {
    ++calls;
    return calls % 2 == 0 && taken.emit(e);
  }
};

void a_health_record_the_log_cannot_take_yet_sets_no_deadline(void** /*state*/) {
  Board b;
  assert_true(b.boot(good_image()));
  HalfRefusingLog log;  // its first record refused: the UART still sends a line
  (void)b.plc.drain(log, plc::FlashedPlc::Health{1234U, 56U, 78U}, kBoot_us);
  assert_int_equal(log.taken.count("health:stack_high_water"), 0);
  assert_true(b.plc.health_due(kBoot_us));
  // A deadline of now would make the board's loop spin until the line is out.
  assert_true(b.plc.next_deadline_us(kBoot_us) > kBoot_us);
}

void a_health_record_the_log_refused_is_offered_again_and_none_is_repeated(void** /*state*/) {
  Board b;
  assert_true(b.boot(good_image()));
  HalfRefusingLog log;
  for (std::uint64_t t = kBoot_us; t <= kBoot_us + 10100000U; t += 1000U) {
    b.field_bus.advance_to(t);
    b.link_bus.advance_to(t);
    b.plc.step(*b.field, *b.link, t);
    (void)b.plc.drain(log, plc::FlashedPlc::Health{1234U, 56U, 78U}, t);
  }
  assert_int_equal(log.taken.count("health:stack_high_water"), 3);
  assert_int_equal(log.taken.count("health:longest_step"), 3);
  assert_int_equal(log.taken.count("health:longest_background"), 3);
}

/// A UART whose FIFO takes @p room bytes, then nothing until drained.
struct Uart final : hal::ByteWriter {
  std::string taken;
  std::size_t room{0U};
  long try_write(const char* data, std::size_t size) override {
    const std::size_t n = size < room ? size : room;
    taken.append(data, n);
    room -= n;
    return static_cast<long>(n);
  }
};

void the_uart_log_refuses_an_event_while_part_of_a_line_is_held(void** /*state*/) {
  Uart uart;
  uart.room = 10U;
  plc::LineLog log{uart, 'a'};
  plc::EngineEvent e;
  e.kind = plc::EventKind::kFault;
  e.check = "param_crc";
  assert_true(log.emit(e));   // taken: 10 bytes out, the rest held
  assert_false(log.emit(e));  // refused, not waited for
  uart.room = 1000U;
  assert_true(log.emit(e));
  assert_true(log.flush());
  // Two whole lines, never a torn one.
  assert_int_equal(std::count(uart.taken.begin(), uart.taken.end(), '\n'), 2);
  assert_non_null(std::strstr(uart.taken.c_str(), "\"check\":\"param_crc\""));
  assert_true(log.good());
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_good_parameter_image_starts_the_engine_with_the_cells_signature),
      cmocka_unit_test(a_started_channel_sends_its_sto_half_every_cycle_as_torque_off_in_start_up),
      cmocka_unit_test(a_flipped_byte_keeps_torque_off_and_names_param_crc),
      cmocka_unit_test(an_erased_parameter_block_is_named_param_missing),
      cmocka_unit_test(an_image_of_another_format_version_is_named_param_version),
      cmocka_unit_test(
          an_image_recording_another_signature_for_this_channel_is_named_param_signature),
      cmocka_unit_test(a_boot_fault_is_named_again_every_second),
      cmocka_unit_test(a_can_controller_that_did_not_start_keeps_torque_off_with_the_fault_named),
      cmocka_unit_test(
          the_stack_high_water_mark_longest_step_and_longest_background_are_logged_at_boot_and_every_five_seconds),
      cmocka_unit_test(a_health_record_is_due_at_boot_and_again_only_a_period_after_it_was_logged),
      cmocka_unit_test(a_health_record_the_log_refused_is_offered_again_and_none_is_repeated),
      cmocka_unit_test(the_uart_log_refuses_an_event_while_part_of_a_line_is_held),
      cmocka_unit_test(no_log_line_leaves_while_the_cycles_sto_half_waits_for_the_peers_verdict),
      cmocka_unit_test(a_silent_peer_holds_the_log_no_longer_than_the_peer_deadline),
      cmocka_unit_test(a_drain_outside_the_background_work_takes_no_event_while_the_sto_half_waits),
      cmocka_unit_test(no_self_test_runs_while_the_cycles_sto_half_waits_for_the_peers_verdict),
      cmocka_unit_test(the_pass_that_votes_runs_the_self_tests_after_its_sto_half_has_left),
      cmocka_unit_test(a_silent_peer_holds_the_self_tests_no_longer_than_the_peer_deadline),
      cmocka_unit_test(the_boards_after_step_runs_every_pass_also_while_the_sto_half_waits),
      cmocka_unit_test(the_boards_after_step_comes_after_the_engines_step),
      cmocka_unit_test(a_pass_without_a_controller_runs_the_boards_part),
      cmocka_unit_test(the_background_is_given_the_time_the_step_ended),
      cmocka_unit_test(a_channel_refused_at_boot_runs_its_self_tests_every_pass),
      cmocka_unit_test(
          a_pass_finding_the_next_cycle_before_the_peers_verdict_for_the_last_votes_both_with_theirs),
      cmocka_unit_test(
          a_pass_late_past_the_peer_deadline_still_reads_the_verdict_that_came_in_time),
      cmocka_unit_test(a_verdict_come_in_time_while_the_field_read_was_held_up_counts_for_its_vote),
      cmocka_unit_test(a_third_cycle_complete_looks_at_the_link_before_voting_the_oldest),
      cmocka_unit_test(
          a_frame_read_after_the_watchdog_by_a_driver_that_stamps_reads_is_taken_before_the_poll),
      cmocka_unit_test(
          the_sto_half_of_a_cycle_whose_peer_verdict_is_in_leaves_before_the_next_is_decided),
      cmocka_unit_test(a_health_record_due_while_the_log_is_held_sets_no_deadline),
      cmocka_unit_test(a_health_record_the_log_cannot_take_yet_sets_no_deadline),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}

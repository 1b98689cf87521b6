/**
 * @file test_socketcan.cpp
 * @brief The SocketCAN backend on real vcan, against can-utils as independent
 * peers. Runs inside `scripts/with-vcan` (vcan0 and vcan1 up); run-tests does
 * that. Waits here are generous: guest timers are coarse (HZ = 100).
 */
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "can_protocol/icd.hpp"
#include "can_protocol/srdo_receiver.hpp"
#include "firmware/tools/bus_log_file.hpp"
#include "hal/linux_clock.hpp"
#include "hal/socketcan_port.hpp"
#include "tests/support/cmocka.hpp"
#include "tests/support/frames.hpp"

namespace {

using testframes::frame;
constexpr std::uint32_t kWait_us = 2000000U;

std::string temp_dir() {
  char tmpl[] = "/tmp/vcan-test-XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  assert_non_null(d);
  return d;
}

void sh(const std::string& cmd) {
  if (std::system(cmd.c_str()) != 0) {
    print_error("command failed: %s\n", cmd.c_str());
    fail();
  }
}

/// Wait until @p path holds at least @p lines lines (a background peer writes it).
void wait_for_lines(const std::string& path, int lines) {
  for (int i = 0; i < 100; ++i) {
    std::FILE* f = std::fopen(path.c_str(), "r");
    int n = 0;
    if (f != nullptr) {
      for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) {
        n += c == '\n' ? 1 : 0;
      }
      (void)std::fclose(f);
    }
    if (n >= lines) {
      return;
    }
    ::usleep(50000U);
  }
  print_error("%s never reached %d lines\n", path.c_str(), lines);
  fail();
}

hal::RxFrame must_receive(hal::SocketCanPort& port) {
  hal::RxFrame rx;
  const hal::CanStatus s = port.receive(rx, kWait_us);
  if (s != hal::CanStatus::kOk) {
    print_error("receive: %s\n", hal::can_status_name(s));
    fail();
  }
  return rx;
}

std::string hex(const hal::CanFrame& f) {
  std::string s;
  char b[3];
  for (std::uint8_t i = 0U; i < f.len; ++i) {
    (void)std::snprintf(b, sizeof b, "%02X", f.data[i]);
    s += b;
  }
  return s;
}

void open_port(hal::SocketCanPort& port, const char* name, bool fd = false) {
  const hal::CanStatus s = port.open(name, fd);
  if (s != hal::CanStatus::kOk) {
    print_error("open %s: %s\n", name, hal::can_status_name(s));
    fail();
  }
}

void a_missing_interface_is_reported_as_such(void** /*state*/) {
  hal::SocketCanPort port;
  assert_int_equal(static_cast<int>(port.open("vcan9")),
                   static_cast<int>(hal::CanStatus::kNoSuchInterface));
}

void an_interface_that_is_down_is_reported_as_such(void** /*state*/) {
  sh("ip link add dev vcandown type vcan");
  hal::SocketCanPort port;
  const hal::CanStatus s = port.open("vcandown");
  sh("ip link del dev vcandown");
  assert_int_equal(static_cast<int>(s), static_cast<int>(hal::CanStatus::kInterfaceDown));
}

void a_pair_sent_with_cansend_is_accepted_by_the_pair_receiver(void** /*state*/) {
  hal::SocketCanPort port;
  open_port(port, "vcan0");
  sh("cansend vcan0 103#ECF717002EFB07EC && cansend vcan0 104#1308E8FFD104F813");
  canp::SrdoReceiver rx;
  const hal::RxFrame a = must_receive(port);
  assert_true(rx.configure(canp::SrdoConfig{0x103U, 8U, 2000000U, 10000000U}, a.rx_time_us));
  (void)rx.on_frame(a.frame, a.rx_time_us);
  const hal::RxFrame b = must_receive(port);
  const canp::PairEvent e = rx.on_frame(b.frame, b.rx_time_us);
  assert_int_equal(static_cast<int>(e.kind), static_cast<int>(canp::PairEvent::Kind::kAccepted));
  const canp::EncoderSample s = canp::decode_encoder(e.payload.data());
  assert_int_equal(s.position_urad, 1570796);
  assert_int_equal(s.velocity_mrad_s, -1234);
  assert_int_equal(s.counter, 7U);
}

void frames_sent_by_the_project_are_seen_by_candump(void** /*state*/) {
  const std::string dir = temp_dir();
  const std::string log = dir + "/seen.log";
  sh("(timeout 10 candump -L -n 2 vcan0 > " + log + " 2>/dev/null &)");
  ::usleep(500000U);  // let candump bind before the frames go out
  hal::SocketCanPort port;
  open_port(port, "vcan0");
  canp::FramePair pair;
  assert_true(canp::encode_encoder(3U, canp::EncoderSample{-42, 77, 200U}, pair));
  assert_int_equal(static_cast<int>(port.send(pair.normal)), 0);
  assert_int_equal(static_cast<int>(port.send(pair.inverted)), 0);
  wait_for_lines(log, 2);
  canp::LogReader reader;
  assert_true(reader.open(log.c_str()));
  canp::LogRecord r;
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
  assert_true(hal::same_frame(r.frame, pair.normal));
  assert_string_equal(r.iface.data(), "vcan0");
  assert_int_equal(static_cast<int>(reader.next(r)),
                   static_cast<int>(canp::LogReader::Next::record));
  assert_true(hal::same_frame(r.frame, pair.inverted));
  (void)reader.close();
  sh("rm -rf " + dir);
}

void a_log_written_by_the_project_replays_with_canplayer(void** /*state*/) {
  const std::string dir = temp_dir();
  const std::string log = dir + "/replay.log";
  const hal::CanFrame frames[] = {frame(0x101U, "A5000118"), frame(0x10FU, "01010342"),
                                  frame(0x7FFU, "")};
  canp::LogWriter writer;
  assert_true(writer.open(log.c_str()));
  for (std::size_t i = 0U; i < 3U; ++i) {
    canp::LogRecord r{};
    r.seconds = 1700000000U + i;
    r.nanoseconds = 123456000U;
    std::memcpy(r.iface.data(), "vcan0", 6U);
    r.frame = frames[i];
    assert_true(writer.write(r));
  }
  assert_true(writer.close());
  hal::SocketCanPort port;
  open_port(port, "vcan0");
  sh("canplayer -t -I " + log);
  for (const hal::CanFrame& f : frames) {
    const hal::RxFrame rx = must_receive(port);
    if (!hal::same_frame(rx.frame, f)) {
      print_error("replayed %03X#%s, expected %03X#%s\n", rx.frame.id, hex(rx.frame).c_str(), f.id,
                  hex(f).c_str());
      fail();
    }
  }
  sh("rm -rf " + dir);
}

void a_log_recorded_with_candump_l_is_read_back_frame_for_frame(void** /*state*/) {
  const std::string dir = temp_dir();
  sh("(cd " + dir + " && timeout 10 candump -l -n 3 vcan1 >/dev/null 2>&1 &)");
  ::usleep(500000U);
  sh("cansend vcan1 123#DEADBEEF && cansend vcan1 1ABCDEF0#00 && cansend vcan1 7FF#R");
  const std::string log = dir + "/recorded.log";
  for (int i = 0; i < 100; ++i) {
    if (std::system(("cat " + dir + "/candump-*.log > " + log + " 2>/dev/null").c_str()) == 0) {
      std::FILE* f = std::fopen(log.c_str(), "r");
      int n = 0;
      for (int c = f != nullptr ? std::fgetc(f) : EOF; c != EOF; c = std::fgetc(f)) {
        n += c == '\n' ? 1 : 0;
      }
      if (f != nullptr) {
        (void)std::fclose(f);
      }
      if (n >= 3) {
        break;
      }
    }
    ::usleep(50000U);
  }
  canp::LogReader reader;
  assert_true(reader.open(log.c_str()));
  canp::LogRecord r;
  hal::CanFrame ext = frame(0x1ABCDEF0U, "00");
  ext.flags = hal::kFlagExtended;
  hal::CanFrame rtr = frame(0x7FFU, "");
  rtr.flags = hal::kFlagRemote;
  const hal::CanFrame expected[] = {frame(0x123U, "DEADBEEF"), ext, rtr};
  for (const hal::CanFrame& f : expected) {
    assert_int_equal(static_cast<int>(reader.next(r)),
                     static_cast<int>(canp::LogReader::Next::record));
    assert_true(hal::same_frame(r.frame, f));
    assert_string_equal(r.iface.data(), "vcan1");
  }
  assert_int_equal(static_cast<int>(reader.next(r)), static_cast<int>(canp::LogReader::Next::end));
  (void)reader.close();
  sh("rm -rf " + dir);
}

void receive_timestamps_fall_between_send_and_receive(void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  hal::MonotonicClock clock;
  std::uint64_t last = 0U;
  for (int i = 0; i < 20; ++i) {
    const std::uint64_t before = clock.now_us();
    const std::uint64_t before_epoch = hal::epoch_now_us();
    assert_int_equal(static_cast<int>(tx.send(frame(0x200U, "01"))), 0);
    const hal::RxFrame rx = must_receive(rxp);
    const std::uint64_t after = clock.now_us();
    // The conversion from wall clock to monotonic is exact only to the few us
    // between the two clock reads: allow 1 ms either side.
    assert_true(rx.rx_time_us + 1000U >= before);
    assert_true(rx.rx_time_us <= after + 1000U);
    assert_true(rx.rx_epoch_us + 1000U >= before_epoch);
    assert_true(rx.rx_time_us + 1000U >= last);
    last = rx.rx_time_us;
  }
}

void an_id_filter_keeps_other_frames_out(void** /*state*/) {
  hal::SocketCanPort port;
  open_port(port, "vcan0");
  const hal::CanFilter f{0x103U, 0x7FFU};
  assert_int_equal(static_cast<int>(port.set_filters(&f, 1U)), 0);
  sh("cansend vcan0 200#01 && cansend vcan0 00000103#02 && cansend vcan0 103#03");
  const hal::RxFrame rx = must_receive(port);
  assert_int_equal(rx.frame.id, 0x103U);
  assert_int_equal(rx.frame.flags, 0U);
  assert_int_equal(rx.frame.data[0], 3U);
  hal::RxFrame none;
  assert_int_equal(static_cast<int>(port.receive(none, 200000U)),
                   static_cast<int>(hal::CanStatus::kTimeout));
}

void frames_a_full_receive_queue_lost_are_counted_in_the_ports_health(void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  // Far more than a socket's receive buffer holds, none read meanwhile.
  const hal::CanFrame f = frame(0x120U, "0102030405060708");
  std::uint32_t sent = 0U;
  for (int i = 0; i < 20000; ++i) {
    sent += tx.send(f) == hal::CanStatus::kOk ? 1U : 0U;
  }
  assert_true(sent > 5000U);
  // The kernel's count comes with the first frame queued after the loss.
  hal::RxFrame rx;
  std::uint32_t queued = 0U;
  while (queued < sent && rxp.receive(rx, 0U) == hal::CanStatus::kOk) {
    ++queued;
  }
  assert_int_equal(rxp.health().rx_overflows, 0U);
  assert_int_equal(static_cast<int>(tx.send(f)), static_cast<int>(hal::CanStatus::kOk));
  (void)must_receive(rxp);
  assert_int_equal(rxp.health().rx_overflows, sent - queued);
}

void frames_lost_before_the_filters_are_set_are_the_starting_count_not_a_new_loss(
    void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  const hal::CanFrame f = frame(0x120U, "0102030405060708");
  std::uint32_t sent = 0U;
  for (int i = 0; i < 20000; ++i) {
    sent += tx.send(f) == hal::CanStatus::kOk ? 1U : 0U;
  }
  const hal::CanFilter all{0x000U, 0x000U};
  assert_int_equal(static_cast<int>(rxp.set_filters(&all, 1U)), 0);
  const std::uint32_t before = rxp.health().rx_overflows;
  assert_true(before > 0U);  // the kernel's count, read with the filters
  hal::RxFrame rx;
  std::uint32_t queued = 0U;
  while (queued < sent && rxp.receive(rx, 0U) == hal::CanStatus::kOk) {
    ++queued;
  }
  assert_int_equal(static_cast<int>(tx.send(f)), static_cast<int>(hal::CanStatus::kOk));
  (void)must_receive(rxp);
  assert_int_equal(rxp.health().rx_overflows, before);
  assert_int_equal(before, sent - queued);
}

/// Frames 0x300 + i, payload byte i, i < @p n, sent with one send_batch.
void send_numbered(hal::SocketCanPort& tx, std::size_t n) {
  std::array<hal::CanFrame, 100> frames{};
  assert_true(n <= frames.size());
  for (std::size_t i = 0U; i < n; ++i) {
    frames[i] = frame(0x300U + static_cast<std::uint32_t>(i % 0x100U), "00");
    frames[i].data[0] = static_cast<std::uint8_t>(i);
  }
  const std::uint64_t calls = tx.system_calls();
  const hal::BatchResult sent = tx.send_batch(frames.data(), n);
  assert_int_equal(sent.count, n);
  assert_int_equal(static_cast<int>(sent.status), 0);
  // sendmmsg moves up to kMaxBatch frames per call
  assert_int_equal(tx.system_calls() - calls,
                   (n + hal::SocketCanPort::kMaxBatch - 1U) / hal::SocketCanPort::kMaxBatch);
}

void a_batch_receive_takes_every_queued_frame_in_order_across_its_chunks(void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  send_numbered(tx, 70U);  // 32 + 32 + 6 per recvmmsg
  std::array<hal::RxFrame, 100> out{};
  const std::uint64_t calls = rxp.system_calls();
  const hal::BatchResult got = rxp.receive_batch(out.data(), out.size());
  assert_int_equal(got.count, 70U);
  assert_int_equal(static_cast<int>(got.status), 0);
  for (std::size_t i = 0U; i < got.count; ++i) {
    assert_int_equal(out[i].frame.data[0], i);
  }
  // Three receives (the third came back short: the queue is empty), each
  // followed by a monotonic clock read (the bound of its stamps), and one
  // wall-clock read for the offset.
  assert_int_equal(rxp.system_calls() - calls, 3U + 3U + 1U);
}

void a_batch_receive_on_an_empty_queue_says_timeout(void** /*state*/) {
  hal::SocketCanPort rxp;
  open_port(rxp, "vcan0");
  std::array<hal::RxFrame, 4> out{};
  const hal::BatchResult got = rxp.receive_batch(out.data(), out.size());
  assert_int_equal(got.count, 0U);
  assert_int_equal(static_cast<int>(got.status), static_cast<int>(hal::CanStatus::kTimeout));
}

void a_batch_receive_stops_at_its_capacity_and_leaves_the_rest_queued(void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  send_numbered(tx, 20U);
  std::array<hal::RxFrame, 20> out{};
  assert_int_equal(rxp.receive_batch(out.data(), 14U).count, 14U);
  const hal::BatchResult rest = rxp.receive_batch(out.data(), out.size());
  assert_int_equal(rest.count, 6U);
  assert_int_equal(out[0].frame.data[0], 14U);
}

void filters_keep_foreign_frames_out_of_a_batch(void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  const hal::CanFilter f{0x305U, 0x7FFU};
  assert_int_equal(static_cast<int>(rxp.set_filters(&f, 1U)), 0);
  send_numbered(tx, 20U);
  std::array<hal::RxFrame, 20> out{};
  const hal::BatchResult got = rxp.receive_batch(out.data(), out.size());
  assert_int_equal(got.count, 1U);
  assert_int_equal(out[0].frame.id, 0x305U);
}

/// How far this suite has stepped the guest's wall clock, net.
std::int64_t g_clock_stepped_us = 0;

/// Step the wall clock by @p delta_us (only in a guest: its own kernel's clock).
void step_wall_clock(std::int64_t delta_us) {
  timespec ts{};
  assert_int_equal(::clock_gettime(CLOCK_REALTIME, &ts), 0);
  const std::int64_t ns =
      static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec + delta_us * 1000;
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  assert_int_equal(::clock_settime(CLOCK_REALTIME, &ts), 0);
  g_clock_stepped_us += delta_us;
}

/// Teardown: the guest's wall clock put back, whatever the test did.
int put_the_wall_clock_back(void** /*state*/) {
  if (g_clock_stepped_us != 0) {
    step_wall_clock(-g_clock_stepped_us);
  }
  return 0;
}

/// A frame sent on @p tx, left queued @p queued_us, then read from @p rxp;
/// the monotonic times just before the send and just after the read.
struct Timed {
  hal::RxFrame rx;
  std::uint64_t before_us{0U};
  std::uint64_t after_us{0U};
};
Timed send_and_read(hal::SocketCanPort& tx, hal::SocketCanPort& rxp, std::uint32_t queued_us) {
  const hal::MonotonicClock clock;
  Timed t;
  t.before_us = clock.now_us();
  assert_int_equal(static_cast<int>(tx.send(frame(0x200U, "03"))), 0);
  ::usleep(queued_us);
  t.rx = must_receive(rxp);
  t.after_us = clock.now_us();
  return t;
}

/// A frame sent, left queued 20 ms, the wall clock stepped by @p step_us,
/// then the frame read.
Timed straddling_a_step(hal::SocketCanPort& tx, hal::SocketCanPort& rxp, std::int64_t step_us) {
  const hal::MonotonicClock clock;
  Timed t;
  t.before_us = clock.now_us();
  assert_int_equal(static_cast<int>(tx.send(frame(0x200U, "02"))), 0);
  ::usleep(20000U);
  step_wall_clock(step_us);
  t.rx = must_receive(rxp);
  t.after_us = clock.now_us();
  return t;
}

void steps_of_the_wall_clock_give_no_frame_a_time_after_its_read(void** /*state*/) {
  // The kernel stamps frames with the wall clock. A step of it (settimeofday,
  // NTP, a resumed VM) must never make a frame seem to come later than it
  // was read, which would make every age judged from it too small. After a
  // step forward, a frame stamped after it keeps its own time (not the read
  // time: its age and its spacing from the next count); after a step back,
  // frames may seem older (until the offset is next read), never younger.
  const char* guest = std::getenv("WITH_VCAN_GUEST");
  if (guest == nullptr || std::strcmp(guest, "1") != 0 || ::geteuid() != 0) {
    print_message("not in a with-vcan guest as root: the host's clock is left alone\n");
    skip();
  }
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  (void)send_and_read(tx, rxp, 0U);  // the port takes its offset
  const Timed forward = straddling_a_step(tx, rxp, 10000000);
  const Timed after_forward = send_and_read(tx, rxp, 20000U);
  const Timed back = straddling_a_step(tx, rxp, -10000000);
  const Timed after_back = send_and_read(tx, rxp, 20000U);
  assert_true(forward.rx.rx_time_us <= forward.after_us);
  assert_true(after_forward.rx.rx_time_us + 1000U >= after_forward.before_us);
  assert_true(after_forward.rx.rx_time_us + 15000U <= after_forward.after_us);
  assert_true(back.rx.rx_time_us <= back.after_us);
  assert_true(after_back.rx.rx_time_us <= after_back.after_us);
}

void a_read_that_brought_frames_gives_its_clock_time_once(void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  const hal::MonotonicClock clock;
  std::uint64_t t_us = 0U;
  std::array<hal::RxFrame, 4> out{};
  assert_int_equal(rxp.receive_batch(out.data(), out.size()).count, 0U);
  assert_false(rxp.take_read_time(t_us));  // an empty read reads no clock
  send_numbered(tx, 2U);
  ::usleep(20000U);
  const std::uint64_t before = clock.now_us();
  assert_int_equal(rxp.receive_batch(out.data(), out.size()).count, 2U);
  const std::uint64_t after = clock.now_us();
  assert_true(rxp.take_read_time(t_us));
  assert_true(t_us >= before && t_us <= after);
  assert_true(out[1].rx_time_us <= t_us);
  std::uint64_t later_us = after + 1000U;
  assert_false(rxp.take_read_time(later_us));
  assert_int_equal(later_us, after + 1000U);  // untouched
}

void a_frames_time_is_when_it_arrived_not_when_it_was_read(void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  hal::MonotonicClock clock;
  const std::uint64_t sent_us = clock.now_us();
  send_numbered(tx, 3U);
  ::usleep(200000U);
  const std::uint64_t read_us = clock.now_us();
  std::array<hal::RxFrame, 4> out{};
  assert_int_equal(rxp.receive_batch(out.data(), out.size()).count, 3U);
  for (std::size_t i = 0U; i < 3U; ++i) {
    // Within 1 ms of the send (the clock conversion's error), long before the read.
    assert_true(out[i].rx_time_us + 1000U >= sent_us);
    assert_true(out[i].rx_time_us + 150000U < read_us);
  }
}

void frames_a_full_queue_lost_are_counted_when_read_in_batches(void** /*state*/) {
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan0");
  open_port(rxp, "vcan0");
  std::array<hal::CanFrame, 32> burst{};
  burst.fill(frame(0x120U, "0102030405060708"));
  std::size_t sent = 0U;
  for (int i = 0; i < 600; ++i) {
    sent += tx.send_batch(burst.data(), burst.size()).count;
  }
  assert_true(sent > 5000U);
  std::array<hal::RxFrame, 64> out{};
  std::size_t queued = 0U;
  for (int i = 0; i < 1000; ++i) {
    const hal::BatchResult got = rxp.receive_batch(out.data(), out.size());
    queued += got.count;
    if (got.count < out.size()) {
      break;
    }
  }
  assert_int_equal(static_cast<int>(tx.send(burst[0])), 0);
  assert_int_equal(rxp.receive_batch(out.data(), out.size()).count, 1U);
  assert_int_equal(rxp.health().rx_overflows, sent - queued);
}

void a_can_fd_frame_round_trips_on_an_fd_capable_vcan(void** /*state*/) {
  sh("ip link set vcan1 down && ip link set vcan1 mtu 72 && ip link set vcan1 up");
  hal::SocketCanPort tx;
  hal::SocketCanPort rxp;
  open_port(tx, "vcan1", true);
  open_port(rxp, "vcan1", true);
  hal::CanFrame f;
  f.id = 0x321U;
  f.len = 64U;
  f.flags = hal::kFlagFd | hal::kFlagFdBrs;
  for (std::uint8_t i = 0U; i < 64U; ++i) {
    f.data[i] = i;
  }
  assert_int_equal(static_cast<int>(tx.send(f)), 0);
  const hal::RxFrame rx = must_receive(rxp);
  assert_true(hal::same_frame(rx.frame, f));
  sh("ip link set vcan1 down && ip link set vcan1 mtu 16 && ip link set vcan1 up");
}

void an_fd_frame_on_a_classic_port_is_refused(void** /*state*/) {
  hal::SocketCanPort port;
  open_port(port, "vcan0");
  hal::CanFrame f;
  f.id = 0x321U;
  f.len = 12U;
  f.flags = hal::kFlagFd;
  assert_int_equal(static_cast<int>(port.send(f)), static_cast<int>(hal::CanStatus::kBadFrame));
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_missing_interface_is_reported_as_such),
      cmocka_unit_test(an_interface_that_is_down_is_reported_as_such),
      cmocka_unit_test(a_pair_sent_with_cansend_is_accepted_by_the_pair_receiver),
      cmocka_unit_test(frames_sent_by_the_project_are_seen_by_candump),
      cmocka_unit_test(a_log_written_by_the_project_replays_with_canplayer),
      cmocka_unit_test(a_log_recorded_with_candump_l_is_read_back_frame_for_frame),
      cmocka_unit_test(receive_timestamps_fall_between_send_and_receive),
      cmocka_unit_test_teardown(steps_of_the_wall_clock_give_no_frame_a_time_after_its_read,
                                put_the_wall_clock_back),
      cmocka_unit_test(an_id_filter_keeps_other_frames_out),
      cmocka_unit_test(frames_a_full_receive_queue_lost_are_counted_in_the_ports_health),
      cmocka_unit_test(
          frames_lost_before_the_filters_are_set_are_the_starting_count_not_a_new_loss),
      cmocka_unit_test(a_batch_receive_takes_every_queued_frame_in_order_across_its_chunks),
      cmocka_unit_test(a_batch_receive_on_an_empty_queue_says_timeout),
      cmocka_unit_test(a_batch_receive_stops_at_its_capacity_and_leaves_the_rest_queued),
      cmocka_unit_test(filters_keep_foreign_frames_out_of_a_batch),
      cmocka_unit_test(a_read_that_brought_frames_gives_its_clock_time_once),
      cmocka_unit_test(a_frames_time_is_when_it_arrived_not_when_it_was_read),
      cmocka_unit_test(frames_a_full_queue_lost_are_counted_when_read_in_batches),
      cmocka_unit_test(a_can_fd_frame_round_trips_on_an_fd_capable_vcan),
      cmocka_unit_test(an_fd_frame_on_a_classic_port_is_refused),
  };
  return cmocka_run_group_tests_name("SocketCAN on vcan", tests, nullptr, nullptr);
}

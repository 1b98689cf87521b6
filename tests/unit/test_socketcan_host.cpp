/**
 * @file test_socketcan_host.cpp
 * @brief The SocketCAN backend's parts that need no CAN interface: its
 * errors, and the decoding of what the kernel hands over with each frame
 * (messages built here as the kernel builds them).
 */
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <ctime>

#include "hal/socketcan_port.hpp"
#include "hal/socketcan_rx.hpp"
#include "tests/support/cmocka.hpp"

#ifndef PF_CAN
#define PF_CAN 29
#endif

namespace {

bool kernel_has_can() {
  const int s = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
  if (s < 0) {
    return false;
  }
  (void)::close(s);
  return true;
}

void a_kernel_without_can_is_reported_as_such(void** /*state*/) {
  if (kernel_has_can()) {
    skip();  // this host has AF_CAN; the vcan suite covers it
  }
  hal::SocketCanPort port;
  assert_int_equal(static_cast<int>(port.open("vcan0")),
                   static_cast<int>(hal::CanStatus::kNoCanSupport));
  assert_false(port.is_open());
}

void an_interface_name_longer_than_ifnamsiz_is_refused(void** /*state*/) {
  hal::SocketCanPort port;
  assert_int_equal(static_cast<int>(port.open("a-very-long-interface-name")),
                   static_cast<int>(hal::CanStatus::kNoSuchInterface));
}

void a_port_that_is_not_open_says_so(void** /*state*/) {
  hal::SocketCanPort port;
  hal::RxFrame rx;
  hal::CanFrame f;
  assert_int_equal(static_cast<int>(port.send(f)), static_cast<int>(hal::CanStatus::kNotOpen));
  assert_int_equal(static_cast<int>(port.receive(rx, 0U)),
                   static_cast<int>(hal::CanStatus::kNotOpen));
  assert_int_equal(static_cast<int>(port.set_filters(nullptr, 0U)),
                   static_cast<int>(hal::CanStatus::kNotOpen));
  assert_int_equal(static_cast<int>(port.receive_batch(&rx, 1U).status),
                   static_cast<int>(hal::CanStatus::kNotOpen));
  assert_int_equal(static_cast<int>(port.send_batch(&f, 1U).status),
                   static_cast<int>(hal::CanStatus::kNotOpen));
}

void every_status_has_a_message(void** /*state*/) {
  for (int s = 0; s <= static_cast<int>(hal::CanStatus::kIoError); ++s) {
    assert_string_not_equal(hal::can_status_name(static_cast<hal::CanStatus>(s)), "unknown status");
  }
}

/// A received message as recvmmsg(2) fills it: one frame, and the control
/// data the kernel adds (a receive stamp, the socket's drop count).
struct KernelMessage {
  canfd_frame frame{};
  iovec iov{&frame, sizeof frame};
  alignas(cmsghdr) std::array<char, hal::kRxControlBytes> control{};
  msghdr msg{};

  KernelMessage(std::uint32_t can_id, std::uint8_t len) {
    frame.can_id = can_id;
    frame.len = len;
    for (std::uint8_t i = 0U; i < len; ++i) {
      frame.data[i] = static_cast<std::uint8_t>(0xA0U + i);
    }
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1U;
    msg.msg_control = control.data();
    msg.msg_controllen = 0U;
  }
  KernelMessage(const KernelMessage&) = delete;
  KernelMessage& operator=(const KernelMessage&) = delete;
  KernelMessage(KernelMessage&&) = delete;
  KernelMessage& operator=(KernelMessage&&) = delete;
  ~KernelMessage() = default;

  /// Append one control message of @p type carrying @p size bytes of @p data.
  void add(int type, const void* data, std::size_t size) {
    const std::size_t at = msg.msg_controllen;
    assert_true(at + CMSG_SPACE(size) <= control.size());
    cmsghdr h{};
    h.cmsg_level = SOL_SOCKET;
    h.cmsg_type = type;
    h.cmsg_len = CMSG_LEN(size);
    std::memcpy(control.data() + at, &h, sizeof h);
    std::memcpy(control.data() + at + CMSG_LEN(0U), data, size);
    msg.msg_controllen = at + CMSG_SPACE(size);
  }
  void stamp(std::int64_t sec, long nsec) {
    const timespec ts{static_cast<time_t>(sec), nsec};
    add(SCM_TIMESTAMPNS, &ts, sizeof ts);
  }
  void dropped(std::uint32_t n) { add(SO_RXQ_OVFL, &n, sizeof n); }
};

/// A read time later than every stamp of these tests: none is clamped.
constexpr std::uint64_t kReadLate_us = UINT64_MAX;

void a_frames_time_is_the_kernels_receive_stamp_in_the_monotonic_time_base(void** /*state*/) {
  KernelMessage m{0x103U, 8U};
  m.stamp(1700000000, 123456789);
  hal::RxFrame rx;
  hal::BusHealth h;
  const std::int64_t real_minus_mono_us = 1699999000000000;  // booted 1000 s after that
  assert_int_equal(static_cast<int>(hal::decode_rx_message(m.msg, CAN_MTU, real_minus_mono_us,
                                                           kReadLate_us, rx, h)),
                   static_cast<int>(hal::RxDecode::kStamped));
  assert_int_equal(rx.rx_epoch_us, 1700000000123456U);
  assert_int_equal(rx.rx_time_us, 1000123456U);  // not when it was read: no clock is asked
  assert_int_equal(rx.frame.id, 0x103U);
  assert_int_equal(rx.frame.len, 8U);
  assert_int_equal(rx.frame.data[7], 0xA7U);
}

/// Decode a frame the kernel stamped at @p sec / @p nsec (wall clock), the
/// offset 1699999000000000 us (booted 1000 s after that), read at @p read_us.
hal::RxDecode decode_stamped(std::int64_t sec, long nsec, std::uint64_t read_us, hal::RxFrame& rx) {
  KernelMessage m{0x103U, 8U};
  m.stamp(sec, nsec);
  hal::BusHealth h;
  return hal::decode_rx_message(m.msg, CAN_MTU, 1699999000000000, read_us, rx, h);
}

void a_stamp_after_the_read_time_is_the_read_time(void** /*state*/) {
  // The wall clock stepped forward 10 s after the offset was taken: the
  // stamp converts to 10 s after the read, which no frame can be.
  hal::RxFrame rx;
  const std::uint64_t read_us = 1000200000U;
  assert_int_equal(static_cast<int>(decode_stamped(1700000010, 123456789, read_us, rx)),
                   static_cast<int>(hal::RxDecode::kStampAhead));
  assert_int_equal(rx.rx_time_us, read_us);
  assert_int_equal(rx.rx_epoch_us, 1700000010123456U);  // the log keeps what the kernel said
}

void a_stamp_exactly_at_the_read_time_is_kept(void** /*state*/) {
  hal::RxFrame rx;
  assert_int_equal(static_cast<int>(decode_stamped(1700000000, 123456789, 1000123456U, rx)),
                   static_cast<int>(hal::RxDecode::kStamped));
  assert_int_equal(rx.rx_time_us, 1000123456U);
  assert_int_equal(static_cast<int>(decode_stamped(1700000000, 123456789, 1000123455U, rx)),
                   static_cast<int>(hal::RxDecode::kStampAhead));
  assert_int_equal(rx.rx_time_us, 1000123455U);
}

void a_stamp_before_the_offsets_epoch_is_time_zero(void** /*state*/) {
  const hal::MonoStamp t = hal::mono_of_stamp(5U, 10, 100U);
  assert_int_equal(t.time_us, 0U);
  assert_false(t.ahead);
}

void a_frame_the_kernel_did_not_stamp_is_left_to_the_caller(void** /*state*/) {
  KernelMessage m{0x103U, 8U};
  hal::RxFrame rx;
  rx.rx_time_us = 42U;
  hal::BusHealth h;
  assert_int_equal(static_cast<int>(hal::decode_rx_message(m.msg, CAN_MTU, 0, kReadLate_us, rx, h)),
                   static_cast<int>(hal::RxDecode::kUnstamped));
  assert_int_equal(rx.rx_time_us, 42U);
}

void after_a_forward_step_a_stamped_frame_is_converted_again_with_the_new_offset(void** /*state*/) {
  hal::RxFrame f;
  f.rx_epoch_us = 1'700'000'000'000'000U;
  f.rx_time_us = 7'000'000U;  // as the read time bounded it, under the old offset
  // The new offset puts the stamp 2 ms before the read at 9 s.
  hal::restamp(f, true, 1'700'000'000'000'000 - 8'998'000, 9'000'000U);
  assert_int_equal(f.rx_time_us, 8'998'000U);
  assert_int_equal(f.rx_epoch_us, 1'700'000'000'000'000U);
}

void after_a_forward_step_a_frame_the_kernel_did_not_stamp_keeps_its_read_time(void** /*state*/) {
  // Its wall-clock time was only its read time under the old offset: no
  // stamp of the kernel's to convert, so it must not be dated earlier.
  hal::RxFrame f;
  f.rx_time_us = 9'000'000U;
  f.rx_epoch_us = 1'700'000'000'000'000U;
  const std::int64_t stepped = 1'700'000'000'000'000 - 9'000'000 + 5'000'000;  // 5 s ahead
  hal::restamp(f, false, stepped, 9'000'000U);
  assert_int_equal(f.rx_time_us, 9'000'000U);
  assert_int_equal(f.rx_epoch_us, 1'700'000'005'000'000U);
}

void the_kernels_drop_count_becomes_the_ports_overflow_count(void** /*state*/) {
  KernelMessage m{0x103U, 8U};
  m.stamp(1, 0);
  m.dropped(7U);
  hal::RxFrame rx;
  hal::BusHealth h;
  h.rx_overflows = 3U;
  (void)hal::decode_rx_message(m.msg, CAN_MTU, 0, kReadLate_us, rx, h);
  assert_int_equal(h.rx_overflows, 7U);  // cumulative per socket, as the kernel counts
}

void control_data_the_kernel_cut_off_counts_as_a_lost_frame(void** /*state*/) {
  KernelMessage m{0x103U, 8U};
  m.dropped(2U);
  m.msg.msg_flags = MSG_CTRUNC;
  hal::RxFrame rx;
  hal::BusHealth h;
  (void)hal::decode_rx_message(m.msg, CAN_MTU, 0, kReadLate_us, rx, h);
  assert_int_equal(h.rx_overflows, 3U);
}

void a_message_that_is_neither_a_classic_nor_an_fd_frame_is_refused(void** /*state*/) {
  KernelMessage m{0x103U, 8U};
  hal::RxFrame rx;
  hal::BusHealth h;
  assert_int_equal(
      static_cast<int>(hal::decode_rx_message(m.msg, CAN_MTU - 1U, 0, kReadLate_us, rx, h)),
      static_cast<int>(hal::RxDecode::kBadSize));
  assert_int_equal(static_cast<int>(hal::decode_rx_message(m.msg, 0U, 0, kReadLate_us, rx, h)),
                   static_cast<int>(hal::RxDecode::kBadSize));
}

void an_fd_frame_keeps_its_payload_and_flags(void** /*state*/) {
  KernelMessage m{0x123U, 64U};
  m.frame.flags = CANFD_BRS;
  hal::RxFrame rx;
  hal::BusHealth h;
  (void)hal::decode_rx_message(m.msg, CANFD_MTU, 0, kReadLate_us, rx, h);
  assert_int_equal(rx.frame.len, 64U);
  assert_int_equal(rx.frame.flags, hal::kFlagFd | hal::kFlagFdBrs);
  assert_int_equal(rx.frame.data[63], static_cast<std::uint8_t>(0xA0U + 63U));
}

void a_classic_frame_whose_dlc_code_is_above_8_is_marked(void** /*state*/) {
  KernelMessage m{0x103U, 8U};
  can_frame classic{};
  std::memcpy(&classic, &m.frame, sizeof classic);
  classic.len8_dlc = 15U;
  std::memcpy(&m.frame, &classic, sizeof classic);
  hal::RxFrame rx;
  hal::BusHealth h;
  (void)hal::decode_rx_message(m.msg, CAN_MTU, 0, kReadLate_us, rx, h);
  assert_int_equal(rx.frame.len, 8U);
  assert_int_equal(rx.frame.flags, hal::kFlagDlcAbove8);
}

void a_classic_frame_with_dlc_8_carries_no_flag(void** /*state*/) {
  KernelMessage m{0x103U, 8U};
  can_frame classic{};
  std::memcpy(&classic, &m.frame, sizeof classic);
  classic.len8_dlc = 8U;  // what a sender that sets it writes for DLC 8
  std::memcpy(&m.frame, &classic, sizeof classic);
  hal::RxFrame rx;
  hal::BusHealth h;
  (void)hal::decode_rx_message(m.msg, CAN_MTU, 0, kReadLate_us, rx, h);
  assert_int_equal(rx.frame.flags, 0U);
}

void a_bus_off_error_frame_is_noted_in_the_ports_health(void** /*state*/) {
  KernelMessage m{CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC};
  hal::RxFrame rx;
  hal::BusHealth h;
  (void)hal::decode_rx_message(m.msg, CAN_MTU, 0, kReadLate_us, rx, h);
  assert_int_equal(rx.frame.flags, hal::kFlagError);
  assert_true(h.bus_off);
  assert_int_equal(h.error_frames, 1U);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(a_kernel_without_can_is_reported_as_such),
      cmocka_unit_test(an_interface_name_longer_than_ifnamsiz_is_refused),
      cmocka_unit_test(a_port_that_is_not_open_says_so),
      cmocka_unit_test(every_status_has_a_message),
      cmocka_unit_test(a_frames_time_is_the_kernels_receive_stamp_in_the_monotonic_time_base),
      cmocka_unit_test(a_stamp_after_the_read_time_is_the_read_time),
      cmocka_unit_test(a_stamp_exactly_at_the_read_time_is_kept),
      cmocka_unit_test(a_stamp_before_the_offsets_epoch_is_time_zero),
      cmocka_unit_test(a_frame_the_kernel_did_not_stamp_is_left_to_the_caller),
      cmocka_unit_test(after_a_forward_step_a_stamped_frame_is_converted_again_with_the_new_offset),
      cmocka_unit_test(after_a_forward_step_a_frame_the_kernel_did_not_stamp_keeps_its_read_time),
      cmocka_unit_test(the_kernels_drop_count_becomes_the_ports_overflow_count),
      cmocka_unit_test(control_data_the_kernel_cut_off_counts_as_a_lost_frame),
      cmocka_unit_test(a_message_that_is_neither_a_classic_nor_an_fd_frame_is_refused),
      cmocka_unit_test(an_fd_frame_keeps_its_payload_and_flags),
      cmocka_unit_test(a_classic_frame_whose_dlc_code_is_above_8_is_marked),
      cmocka_unit_test(a_classic_frame_with_dlc_8_carries_no_flag),
      cmocka_unit_test(a_bus_off_error_frame_is_noted_in_the_ports_health),
  };
  return cmocka_run_group_tests_name("SocketCAN without an interface", tests, nullptr, nullptr);
}

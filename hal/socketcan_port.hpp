/**
 * @file socketcan_port.hpp
 * @brief CanPort on Linux SocketCAN raw sockets (vcan or a real controller).
 *
 * Raw CAN socket, CAN_RAW_FILTER for the ID filters (the kernel drops
 * what the user does not consume: no wake-up, no read for it), all error
 * classes received as error frames (bus-off included), kernel receive
 * timestamps (SO_TIMESTAMPNS, converted to the monotonic time base: a frame's
 * time is when it arrived, not when it was read), the kernel's count of
 * frames the socket's full receive queue lost (SO_RXQ_OVFL, into
 * BusHealth::rx_overflows, learnt with the next frame received), poll-based
 * waits (receive with timeout 0 reads without polling), batched
 * non-blocking receives and sends (recvmmsg, sendmmsg: one system call for
 * a cycle's frames), optional CAN FD (CAN_RAW_FD_FRAMES). This pair and
 * socketcan_rx.* are the only files of the project that touch Linux socket
 * headers, and only in the .cpp.
 */
#pragma once

#include <cstdint>

#include "hal/can_port.hpp"

struct msghdr;  // the kernel's message header (<sys/socket.h>)

namespace hal {

/// A SocketCAN raw socket bound to one interface.
class SocketCanPort final : public CanPort {
 public:
  SocketCanPort() = default;
  ~SocketCanPort() override;
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;
  SocketCanPort(SocketCanPort&&) = delete;
  SocketCanPort& operator=(SocketCanPort&&) = delete;

  /**
   * @brief Open a raw socket on @p ifname (e.g. "vcan0").
   * @param fd_frames also send and receive CAN FD frames
   * @return kOk; kNoCanSupport when the kernel has no AF_CAN;
   *         kNoSuchInterface; kInterfaceDown; kPermission; kIoError
   */
  [[nodiscard]] CanStatus open(const char* ifname, bool fd_frames = false);

  /// Close the socket (also done by the destructor).
  void close();

  [[nodiscard]] bool is_open() const { return fd_ >= 0; }

  /// One frame: send_batch() of one.
  [[nodiscard]] CanStatus send(const CanFrame& frame) override;
  /// Waits (ppoll) only when @p timeout_us > 0, then receive_batch() of one.
  [[nodiscard]] CanStatus receive(RxFrame& out, std::uint32_t timeout_us) override;
  /// recvmmsg(2), up to kMaxBatch frames per call, non-blocking.
  BatchResult receive_batch(RxFrame* out, std::size_t capacity) override;
  /// sendmmsg(2), up to kMaxBatch frames per call, non-blocking.
  BatchResult send_batch(const CanFrame* frames, std::size_t count) override;
  [[nodiscard]] CanStatus set_filters(const CanFilter* filters, std::size_t count) override;
  [[nodiscard]] BusHealth health() const override { return health_; }

  /**
   * @brief The monotonic time of the last read that brought frames, when
   * there was one since the last call: @p latest_us becomes the later of the
   * two. No frame read so far came after it (the port reads the clock after
   * each such read), so a front end can take it for its clock read after
   * the queues instead of reading the clock again.
   * @return false (and @p latest_us untouched) when no frames came since
   */
  [[nodiscard]] bool take_read_time(std::uint64_t& latest_us);

  /// The socket's file descriptor (to wait on several ports with poll), or -1.
  [[nodiscard]] int native_handle() const { return fd_; }

  /// System calls the port made since it was opened (its waits, receives,
  /// sends, filter changes and clock reads): a front end's cost per cycle.
  [[nodiscard]] std::uint64_t system_calls() const { return calls_; }

  /// Frames one recvmmsg/sendmmsg call moves at most (the buffers live on
  /// the caller's stack, a few KiB).
  static constexpr std::size_t kMaxBatch = 32U;

 private:
  /// Frames between two readings of the offset of the wall clock (the
  /// kernel's stamps) from the monotonic one (the front end's time base),
  /// unless a stamp showed the wall clock stepped forward.
  static constexpr std::uint32_t kOffsetRefresh = 256U;
  /// Re-read the offset when it is due; @p frames, read at monotonic time
  /// @p read_us, are about to be stamped. @return false when the wall clock
  /// could not be read (hal::clock_failure())
  [[nodiscard]] bool refresh_offset(std::uint32_t frames, std::uint64_t read_us);
  /// One recvmmsg of up to @p want (<= kMaxBatch) frames.
  [[nodiscard]] BatchResult receive_chunk(RxFrame* out, std::size_t want);
  /// Decode one message read at monotonic time @p read_us, stamping it with
  /// that time when the kernel did not (@p stamped false then); @p ahead set
  /// when its stamp lay after it.
  /// @return false when it held no frame
  [[nodiscard]] bool take_message(msghdr& msg, std::size_t bytes, std::uint64_t read_us,
                                  RxFrame& out, bool& ahead, bool& stamped);
  int fd_{-1};
  bool fd_frames_{false};
  BusHealth health_{};
  std::int64_t real_minus_mono_us_{0};
  std::uint32_t frames_since_offset_{0U};
  std::uint64_t last_read_us_{0U};
  bool read_since_taken_{false};
  std::uint64_t calls_{0U};
};

}  // namespace hal

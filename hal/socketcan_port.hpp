/**
 * @file socketcan_port.hpp
 * @brief CanPort on Linux SocketCAN raw sockets (vcan or a real controller).
 *
 * Raw CAN socket, CAN_RAW_FILTER for the ID filters, all error classes
 * received as error frames (bus-off included), kernel receive timestamps
 * (SO_TIMESTAMPNS, converted to the monotonic time base), the kernel's count
 * of frames the socket's full receive queue lost (SO_RXQ_OVFL, into
 * BusHealth::rx_overflows, learnt with the next frame received), poll-based waits
 * (receive with timeout 0 reads without polling),
 * non-blocking sends, optional CAN FD (CAN_RAW_FD_FRAMES). This is the only
 * file pair of the project that touches Linux socket headers, and only in
 * the .cpp.
 */
#pragma once

#include <cstdint>

#include "hal/can_port.hpp"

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

  [[nodiscard]] CanStatus send(const CanFrame& frame) override;
  [[nodiscard]] CanStatus receive(RxFrame& out, std::uint32_t timeout_us) override;
  [[nodiscard]] CanStatus set_filters(const CanFilter* filters, std::size_t count) override;
  [[nodiscard]] BusHealth health() const override { return health_; }

  /// The socket's file descriptor (to wait on several ports with poll), or -1.
  [[nodiscard]] int native_handle() const { return fd_; }

 private:
  static constexpr std::uint32_t kOffsetRefresh = 256U;
  int fd_{-1};
  bool fd_frames_{false};
  BusHealth health_{};
  std::int64_t real_minus_mono_us_{0};
  std::uint32_t frames_since_offset_{0U};
};

}  // namespace hal

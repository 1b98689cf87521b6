/**
 * @file error_frames.hpp
 * @brief Error frames on SocketCAN for can-inject: hal::SocketCanPort never
 * sends error frames (they are the controller's reports), so the injector
 * writes them through a raw socket of its own; and the bridge's own ports
 * are told to receive none (a wire forwards no error frames, and an injected
 * bus-off must not make the bridge's PLC-side port refuse to send).
 *
 * Whether the kernel delivers an error frame written by a raw socket to the
 * other sockets of the interface depends on the driver; vcan does (Linux
 * 6.1, checked by tests/inject/smoke_vcan.sh): every socket with a matching
 * CAN_RAW_ERR_FILTER mask receives it, sockets without one do not.
 */
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "hal/socketcan_port.hpp"

namespace inject {

/// A raw socket that only sends error frames (it receives nothing).
class ErrorFrameSender {
 public:
  ErrorFrameSender() = default;
  ~ErrorFrameSender();
  ErrorFrameSender(const ErrorFrameSender&) = delete;
  ErrorFrameSender& operator=(const ErrorFrameSender&) = delete;
  ErrorFrameSender(ErrorFrameSender&&) = delete;
  ErrorFrameSender& operator=(ErrorFrameSender&&) = delete;

  /**
   * @brief Open on @p ifname.
   * @return false with @p error (the system's reason) when it cannot
   */
  [[nodiscard]] bool open(const std::string& ifname, std::string& error);

  /**
   * @brief Write one error frame: can_id = CAN_ERR_FLAG | @p class_bits, DLC 8.
   * @return false with @p error when the kernel refused it
   */
  [[nodiscard]] bool send(std::uint32_t class_bits, const std::array<std::uint8_t, 8>& data,
                          std::string& error);

  [[nodiscard]] bool is_open() const { return fd_ >= 0; }

 private:
  int fd_{-1};
};

/**
 * @brief Make @p port receive no error frames (CAN_RAW_ERR_FILTER = 0).
 * @return false with @p error when the socket option was refused
 */
[[nodiscard]] bool mute_error_frames(hal::SocketCanPort& port, std::string& error);

}  // namespace inject

/**
 * @file socketcan_rx.hpp
 * @brief What the kernel hands a SocketCAN reader with each frame, decoded:
 * the frame, its receive stamp and the socket's drop count. Apart from the
 * port (socketcan_port.cpp) so that the decoding is tested on any host,
 * with messages built as the kernel builds them.
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/can_port.hpp"

struct msghdr;  // the kernel's message header (<sys/socket.h>)

namespace hal {

/// What decode_rx_message() found beside the frame.
enum class RxDecode : std::uint8_t {
  kStamped,    ///< the frame, with the kernel's receive time
  kUnstamped,  ///< the frame; the kernel gave no time: the caller stamps it
  kBadSize,    ///< @p bytes is neither a classic nor an FD frame: nothing decoded
};

/**
 * @brief Decode one message recvmsg(2)/recvmmsg(2) returned.
 * @param msg the message, its iovec holding one struct canfd_frame
 * @param bytes the length the kernel reported (CAN_MTU or CANFD_MTU)
 * @param real_minus_mono_us wall clock minus monotonic clock, to move the
 *        kernel's stamp (SCM_TIMESTAMPNS, wall clock) into the time base
 * @param out the frame; rx_time_us and rx_epoch_us when kStamped
 * @param health rx_overflows from the kernel's cumulative drop count
 *        (SO_RXQ_OVFL), one more when the control data was cut off (the
 *        count may be lost with it); error frames are noted
 */
[[nodiscard]] RxDecode decode_rx_message(msghdr& msg, std::size_t bytes,
                                         std::int64_t real_minus_mono_us, RxFrame& out,
                                         BusHealth& health);

/// Room for the control data decode_rx_message() reads (a stamp and a count).
inline constexpr std::size_t kRxControlBytes = 64U;

}  // namespace hal

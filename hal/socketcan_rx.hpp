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
  kStamped,     ///< the frame, with the kernel's receive time
  kStampAhead,  ///< the frame; its stamp lay after the read: given the read time
  kUnstamped,   ///< the frame; the kernel gave no time: the caller stamps it
  kBadSize,     ///< @p bytes is neither a classic nor an FD frame: nothing decoded
};

/// A receive time in the monotonic time base.
struct MonoStamp {
  std::uint64_t time_us{0U};
  bool ahead{false};  ///< the stamp lay after the read: time_us is the read time
};

/**
 * @brief Move a wall-clock receive stamp into the monotonic time base.
 *
 * The offset of the two clocks is taken now and then, and the wall clock can
 * step between (settimeofday, an NTP or PTP step, a resumed VM): a frame
 * then seems to come from the future, and every age judged from it (SCT,
 * SRVT, the peer deadline, the watchdog) would count too little time, for
 * as long as the step. No frame came after it was read, so the read time
 * bounds it; the caller takes the offset again. A step back makes frames
 * seem older than they are, which can only time them out early.
 * @param stamp_us the wall-clock stamp
 * @param real_minus_mono_us wall clock minus monotonic clock, as last taken
 * @param read_mono_us the monotonic time the frame was read at, or later
 */
[[nodiscard]] MonoStamp mono_of_stamp(std::uint64_t stamp_us, std::int64_t real_minus_mono_us,
                                      std::uint64_t read_mono_us);

/// A monotonic time as wall-clock time, by the offset as last taken (the
/// inverse of mono_of_stamp, for a frame the kernel did not stamp).
[[nodiscard]] std::uint64_t epoch_of_mono(std::uint64_t mono_us, std::int64_t real_minus_mono_us);

/**
 * @brief A frame of a chunk read across a forward step of the wall clock,
 * moved into the monotonic time base again with the offset taken anew. A
 * frame the kernel stamped (@p stamped) is converted from its stamp, so
 * that those stamped after the step keep their spacing (SRVT) and their age
 * (SCT), and those stamped before it now seem older. One the kernel did not
 * stamp has no stamp to convert: it keeps its read time, and its wall-clock
 * time becomes the read time's under the new offset.
 */
void restamp(RxFrame& frame, bool stamped, std::int64_t real_minus_mono_us,
             std::uint64_t read_mono_us);

/**
 * @brief Decode one message recvmsg(2)/recvmmsg(2) returned.
 * @param msg the message, its iovec holding one struct canfd_frame
 * @param bytes the length the kernel reported (CAN_MTU or CANFD_MTU)
 * @param real_minus_mono_us wall clock minus monotonic clock, to move the
 *        kernel's stamp (SCM_TIMESTAMPNS, wall clock) into the time base
 * @param read_mono_us the monotonic time the message was read at (or later):
 *        no receive time lies after it (mono_of_stamp)
 * @param out the frame; rx_time_us and rx_epoch_us when kStamped or kStampAhead
 * @param health rx_overflows from the kernel's cumulative drop count
 *        (SO_RXQ_OVFL), one more when the control data was cut off (the
 *        count may be lost with it); error frames are noted
 */
[[nodiscard]] RxDecode decode_rx_message(msghdr& msg, std::size_t bytes,
                                         std::int64_t real_minus_mono_us,
                                         std::uint64_t read_mono_us, RxFrame& out,
                                         BusHealth& health);

/// Room for the control data decode_rx_message() reads (a stamp and a count).
inline constexpr std::size_t kRxControlBytes = 64U;

}  // namespace hal

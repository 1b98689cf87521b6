/**
 * @file socketcan_rx.cpp
 * @brief Decoding of received SocketCAN messages: frame, stamp, drop count.
 */
#include "hal/socketcan_rx.hpp"

#include <linux/can.h>
#include <sys/socket.h>
#include <sys/uio.h>

#include <cstring>
#include <ctime>

namespace hal {
namespace {

constexpr std::uint64_t kUsPerS = 1000000U;
constexpr std::uint64_t kNsPerUs = 1000U;

static_assert(CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) <= kRxControlBytes,
              "the control buffer holds a stamp and a drop count");

/// A SocketCAN frame (classic or FD) into the project's frame.
void from_socketcan(const canfd_frame& in, bool is_fd, CanFrame& out) {
  out = CanFrame{};
  if ((in.can_id & CAN_ERR_FLAG) != 0U) {
    out.flags = kFlagError;
    out.id = in.can_id & CAN_ERR_MASK;
  } else if ((in.can_id & CAN_EFF_FLAG) != 0U) {
    out.flags = kFlagExtended;
    out.id = in.can_id & CAN_EFF_MASK;
  } else {
    out.id = in.can_id & CAN_SFF_MASK;
  }
  if ((in.can_id & CAN_RTR_FLAG) != 0U) {
    out.flags = static_cast<std::uint8_t>(out.flags | kFlagRemote);
  }
  if (is_fd) {
    std::uint8_t fd_flags = kFlagFd;
    if ((in.flags & CANFD_BRS) != 0U) {
      fd_flags = static_cast<std::uint8_t>(fd_flags | kFlagFdBrs);
    }
    if ((in.flags & CANFD_ESI) != 0U) {
      fd_flags = static_cast<std::uint8_t>(fd_flags | kFlagFdEsi);
    }
    out.flags = static_cast<std::uint8_t>(out.flags | fd_flags);
  }
  const std::uint8_t limit = is_fd ? kMaxPayload : kClassicMaxPayload;
  out.len = in.len > limit ? limit : in.len;
  if (!is_fd) {
    // The DLC code of an 8-byte classic frame, where the interface reports it
    // (CAN_CTRLMODE_CC_LEN8_DLC; vcan passes the sender's on).
    can_frame classic{};
    std::memcpy(&classic, &in, sizeof classic);
    if (classic.len == CAN_MAX_DLEN && classic.len8_dlc > CAN_MAX_DLEN &&
        classic.len8_dlc <= CAN_MAX_RAW_DLC) {
      out.flags = static_cast<std::uint8_t>(out.flags | kFlagDlcAbove8);
    }
  }
  std::memcpy(out.data.data(), in.data, out.len);
}

}  // namespace

MonoStamp mono_of_stamp(std::uint64_t stamp_us, std::int64_t real_minus_mono_us,
                        std::uint64_t read_mono_us) {
  const std::int64_t mono = static_cast<std::int64_t>(stamp_us) - real_minus_mono_us;
  const std::uint64_t t_us = mono > 0 ? static_cast<std::uint64_t>(mono) : 0U;
  if (t_us > read_mono_us) {
    return MonoStamp{read_mono_us, true};
  }
  return MonoStamp{t_us, false};
}

std::uint64_t epoch_of_mono(std::uint64_t mono_us, std::int64_t real_minus_mono_us) {
  return static_cast<std::uint64_t>(static_cast<std::int64_t>(mono_us) + real_minus_mono_us);
}

void restamp(RxFrame& frame, bool stamped, std::int64_t real_minus_mono_us,
             std::uint64_t read_mono_us) {
  if (stamped) {
    frame.rx_time_us = mono_of_stamp(frame.rx_epoch_us, real_minus_mono_us, read_mono_us).time_us;
    return;
  }
  frame.rx_epoch_us = epoch_of_mono(frame.rx_time_us, real_minus_mono_us);
}

RxDecode decode_rx_message(msghdr& msg, std::size_t bytes, std::int64_t real_minus_mono_us,
                           std::uint64_t read_mono_us, RxFrame& out, BusHealth& health) {
  if ((bytes != CAN_MTU && bytes != CANFD_MTU) || msg.msg_iovlen < 1U ||
      msg.msg_iov[0].iov_len < bytes) {
    return RxDecode::kBadSize;
  }
  canfd_frame in{};
  std::memcpy(&in, msg.msg_iov[0].iov_base, bytes);
  from_socketcan(in, bytes == CANFD_MTU, out.frame);

  bool stamped = false;
  bool ahead = false;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wcast-align"
  // CMSG_* are the kernel's macros; they cast internally.
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      const std::uint64_t stamp_us = static_cast<std::uint64_t>(ts.tv_sec) * kUsPerS +
                                     static_cast<std::uint64_t>(ts.tv_nsec) / kNsPerUs;
      out.rx_epoch_us = stamp_us;
      const MonoStamp t = mono_of_stamp(stamp_us, real_minus_mono_us, read_mono_us);
      out.rx_time_us = t.time_us;
      ahead = t.ahead;
      stamped = true;
    } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t dropped = 0U;
      std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
      health.rx_overflows = dropped;  // the kernel's count, cumulative per socket
    }
  }
#pragma GCC diagnostic pop
  if ((msg.msg_flags & MSG_CTRUNC) != 0) {
    ++health.rx_overflows;  // the count may have been cut off: take it as a loss
  }
  if ((out.frame.flags & kFlagError) != 0U) {
    note_error_frame(out.frame, health);
  }
  if (!stamped) {
    return RxDecode::kUnstamped;
  }
  return ahead ? RxDecode::kStampAhead : RxDecode::kStamped;
}

}  // namespace hal

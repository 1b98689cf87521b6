/**
 * @file socketcan_port.cpp
 * @brief SocketCAN backend: raw sockets, filters, error frames, timestamps.
 */
#include "hal/socketcan_port.hpp"

#include "hal/linux_clock.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>

namespace hal {
namespace {

constexpr std::uint64_t kUsPerS = 1000000U;
constexpr std::uint64_t kNsPerUs = 1000U;

CanStatus from_errno(int err) {
  switch (err) {
    case EAFNOSUPPORT:
    case EPROTONOSUPPORT:
    case ESOCKTNOSUPPORT:
      return CanStatus::kNoCanSupport;
    case ENODEV:
    case ENXIO:
      return CanStatus::kNoSuchInterface;
    case ENETDOWN:
      return CanStatus::kInterfaceDown;
    case EPERM:
    case EACCES:
      return CanStatus::kPermission;
    case EAGAIN:
    case ENOBUFS:
      return CanStatus::kTxFull;
    default:
      return CanStatus::kIoError;
  }
}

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
  std::memcpy(out.data.data(), in.data, out.len);
}

/// Wait up to @p timeout_us (> 0) for @p fd to be readable. @return kOk when it is
CanStatus wait_readable(int fd, std::uint32_t timeout_us) {
  pollfd pfd{fd, POLLIN, 0};
  const timespec timeout{static_cast<time_t>(timeout_us / kUsPerS),
                         static_cast<long>((timeout_us % kUsPerS) * kNsPerUs)};
  const int ready = ::ppoll(&pfd, 1U, &timeout, nullptr);
  if (ready < 0) {
    return errno == EINTR ? CanStatus::kTimeout : from_errno(errno);
  }
  if (ready == 0) {
    return CanStatus::kTimeout;
  }
  if ((pfd.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
    return CanStatus::kIoError;
  }
  return CanStatus::kOk;
}

/// What the kernel says beside a received frame.
struct RxControl {
  bool stamped{false};
  std::uint64_t stamp_us{0U};  ///< receive time (wall clock), SCM_TIMESTAMPNS
  bool counted{false};
  std::uint32_t dropped{0U};  ///< frames the socket's full queue lost so far, SO_RXQ_OVFL
};

/// Read the control messages of a received message.
RxControl read_control(msghdr& msg) {
  RxControl rc;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wcast-align"
  // CMSG_* are the kernel's macros; they cast internally.
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      rc.stamp_us = static_cast<std::uint64_t>(ts.tv_sec) * kUsPerS +
                    static_cast<std::uint64_t>(ts.tv_nsec) / kNsPerUs;
      rc.stamped = true;
    } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::memcpy(&rc.dropped, CMSG_DATA(c), sizeof rc.dropped);
      rc.counted = true;
    }
  }
#pragma GCC diagnostic pop
  return rc;
}

}  // namespace

SocketCanPort::~SocketCanPort() {
  close();
}

void SocketCanPort::close() {
  if (fd_ >= 0) {
    (void)::close(fd_);
    fd_ = -1;
  }
}

CanStatus SocketCanPort::open(const char* ifname, bool fd_frames) {
  close();
  health_ = BusHealth{};
  if (ifname == nullptr || std::strlen(ifname) >= IFNAMSIZ) {
    return CanStatus::kNoSuchInterface;
  }
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    return from_errno(errno);
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, ifname, std::strlen(ifname) + 1U);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): ioctl is the kernel's API
  if (::ioctl(s, SIOCGIFINDEX, &ifr) != 0) {
    const int err = errno;
    (void)::close(s);
    return err == ENODEV ? CanStatus::kNoSuchInterface : from_errno(err);
  }
  const int ifindex = ifr.ifr_ifindex;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg)
  if (::ioctl(s, SIOCGIFFLAGS, &ifr) != 0 || (ifr.ifr_flags & IFF_UP) == 0) {
    (void)::close(s);
    return CanStatus::kInterfaceDown;
  }
  const can_err_mask_t all_errors = CAN_ERR_MASK;
  const int on = 1;
  bool ok = ::setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &all_errors, sizeof all_errors) == 0 &&
            ::setsockopt(s, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0 &&
            ::setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) == 0;
  if (ok && fd_frames) {
    ok = ::setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  // The kernel's socket API takes the generic address type.
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast)
  ok = ok && ::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  if (!ok) {
    const int err = errno;
    (void)::close(s);
    return from_errno(err);
  }
  fd_ = s;
  fd_frames_ = fd_frames;
  return CanStatus::kOk;
}

CanStatus SocketCanPort::send(const CanFrame& frame) {
  if (fd_ < 0) {
    return CanStatus::kNotOpen;
  }
  if (health_.bus_off) {
    return CanStatus::kBusOff;
  }
  const bool is_fd = (frame.flags & kFlagFd) != 0U;
  if ((is_fd && !fd_frames_) || (frame.flags & kFlagError) != 0U ||
      frame.len > (is_fd ? kMaxPayload : kClassicMaxPayload)) {
    return CanStatus::kBadFrame;
  }
  canfd_frame out{};
  out.can_id = (frame.flags & kFlagExtended) != 0U ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG)
                                                   : (frame.id & CAN_SFF_MASK);
  if ((frame.flags & kFlagRemote) != 0U) {
    out.can_id |= CAN_RTR_FLAG;
  }
  out.len = frame.len;
  if (is_fd) {
    out.flags = static_cast<std::uint8_t>((((frame.flags & kFlagFdBrs) != 0U) ? CANFD_BRS : 0U) |
                                          (((frame.flags & kFlagFdEsi) != 0U) ? CANFD_ESI : 0U));
  }
  std::memcpy(out.data, frame.data.data(), frame.len);
  const std::size_t size = is_fd ? CANFD_MTU : CAN_MTU;
  const ssize_t n = ::write(fd_, &out, size);
  if (n < 0) {
    return from_errno(errno);
  }
  return static_cast<std::size_t>(n) == size ? CanStatus::kOk : CanStatus::kIoError;
}

CanStatus SocketCanPort::receive(RxFrame& out, std::uint32_t timeout_us) {
  if (fd_ < 0) {
    return CanStatus::kNotOpen;
  }
  // With no timeout there is nothing to wait for: read straight away (one
  // system call per frame instead of two; a non-blocking read says EAGAIN).
  if (timeout_us > 0U) {
    const CanStatus readable = wait_readable(fd_, timeout_us);
    if (readable != CanStatus::kOk) {
      return readable;
    }
  }
  canfd_frame in{};
  iovec iov{&in, sizeof in};
  alignas(cmsghdr)
      std::array<char, CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))>
          control{};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1U;
  msg.msg_control = control.data();
  msg.msg_controllen = control.size();
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    return errno == EAGAIN ? CanStatus::kTimeout : from_errno(errno);
  }
  const auto size = static_cast<std::size_t>(n);
  if (size != CAN_MTU && size != CANFD_MTU) {
    return CanStatus::kIoError;
  }
  from_socketcan(in, size == CANFD_MTU, out.frame);

  // Kernel receive time (wall clock), moved into the monotonic time base by
  // the offset between the two clocks, re-read every kOffsetRefresh frames
  // (clock reads are system calls on some kernels; the offset moves only
  // with NTP).
  if (frames_since_offset_ == 0U) {
    const std::uint64_t mono = MonotonicClock{}.now_us();
    const std::uint64_t real = epoch_now_us();
    real_minus_mono_us_ = static_cast<std::int64_t>(real) - static_cast<std::int64_t>(mono);
  }
  frames_since_offset_ = (frames_since_offset_ + 1U) % kOffsetRefresh;
  const RxControl rc = read_control(msg);
  if (rc.counted) {
    health_.rx_overflows = rc.dropped;  // the kernel's count, cumulative per socket
  }
  if ((msg.msg_flags & MSG_CTRUNC) != 0) {
    ++health_.rx_overflows;  // the count may have been cut off: take it as a loss
  }
  const std::uint64_t stamp = rc.stamped ? rc.stamp_us : epoch_now_us();
  out.rx_epoch_us = stamp;
  const std::int64_t mono = static_cast<std::int64_t>(stamp) - real_minus_mono_us_;
  out.rx_time_us = mono > 0 ? static_cast<std::uint64_t>(mono) : 0U;
  if ((out.frame.flags & kFlagError) != 0U) {
    note_error_frame(out.frame, health_);
  }
  return CanStatus::kOk;
}

CanStatus SocketCanPort::set_filters(const CanFilter* filters, std::size_t count) {
  if (fd_ < 0) {
    return CanStatus::kNotOpen;
  }
  if (count > kMaxFilters) {
    return CanStatus::kTooManyFilters;
  }
  std::array<can_filter, kMaxFilters> f{};
  for (std::size_t i = 0U; i < count; ++i) {
    // Standard identifiers only: an extended frame never passes.
    f[i].can_id = filters[i].id & CAN_SFF_MASK;
    f[i].can_mask = (filters[i].mask & CAN_SFF_MASK) | CAN_EFF_FLAG;
  }
  if (count == 0U) {
    f[0] = can_filter{0U, 0U};  // everything
    count = 1U;
  }
  const auto bytes = static_cast<socklen_t>(count * sizeof(can_filter));
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), bytes) != 0) {
    return from_errno(errno);
  }
  // From here on the socket receives what its user asked for: the frames it
  // lost before (nobody was reading yet) are the starting count, not a loss
  // the next frame would reveal.
  std::array<std::uint32_t, SK_MEMINFO_VARS> meminfo{};
  socklen_t meminfo_bytes = sizeof meminfo;
  if (::getsockopt(fd_, SOL_SOCKET, SO_MEMINFO, meminfo.data(), &meminfo_bytes) != 0 ||
      meminfo_bytes <= SK_MEMINFO_DROPS * sizeof(std::uint32_t)) {
    return from_errno(errno != 0 ? errno : EIO);
  }
  health_.rx_overflows = meminfo[SK_MEMINFO_DROPS];
  return CanStatus::kOk;
}

}  // namespace hal

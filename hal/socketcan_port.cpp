/**
 * @file socketcan_port.cpp
 * @brief SocketCAN backend: raw sockets, filters, error frames, timestamps.
 */
#include "hal/socketcan_port.hpp"

#include "hal/linux_clock.hpp"
#include "hal/socketcan_rx.hpp"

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

#include <algorithm>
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

/// The project's frame into a SocketCAN frame. @return kBadFrame for what
/// the socket cannot send
CanStatus to_socketcan(const CanFrame& frame, bool fd_frames, canfd_frame& out) {
  const bool is_fd = (frame.flags & kFlagFd) != 0U;
  // A DLC code above 8 is not kept in the frame: it cannot leave as it came.
  if ((is_fd && !fd_frames) || (frame.flags & (kFlagError | kFlagDlcAbove8)) != 0U ||
      frame.len > (is_fd ? kMaxPayload : kClassicMaxPayload)) {
    return CanStatus::kBadFrame;
  }
  out = canfd_frame{};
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
  return CanStatus::kOk;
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
  frames_since_offset_ = 0U;
  read_since_taken_ = false;
  calls_ = 0U;
  return CanStatus::kOk;
}

CanStatus SocketCanPort::send(const CanFrame& frame) {
  return send_batch(&frame, 1U).status;
}

BatchResult SocketCanPort::send_batch(const CanFrame* frames, std::size_t count) {
  if (fd_ < 0) {
    return BatchResult{0U, CanStatus::kNotOpen};
  }
  if (health_.bus_off) {
    return BatchResult{0U, CanStatus::kBusOff};
  }
  BatchResult r{0U, CanStatus::kOk};
  // Bounded: every pass sends at least one frame or returns.
  while (r.count < count) {
    std::array<canfd_frame, kMaxBatch> out{};
    std::array<iovec, kMaxBatch> iov{};
    std::array<mmsghdr, kMaxBatch> msgs{};
    std::size_t n = 0U;
    CanStatus refused = CanStatus::kOk;
    while (n < kMaxBatch && r.count + n < count) {
      refused = to_socketcan(frames[r.count + n], fd_frames_, out[n]);
      if (refused != CanStatus::kOk) {
        break;
      }
      iov[n] = iovec{&out[n], (frames[r.count + n].flags & kFlagFd) != 0U ? CANFD_MTU : CAN_MTU};
      msgs[n].msg_hdr.msg_iov = &iov[n];
      msgs[n].msg_hdr.msg_iovlen = 1U;
      ++n;
    }
    if (n == 0U) {
      r.status = refused;
      return r;
    }
    ++calls_;
    const int sent = ::sendmmsg(fd_, msgs.data(), static_cast<unsigned>(n), MSG_DONTWAIT);
    if (sent <= 0) {
      r.status = sent < 0 ? from_errno(errno) : CanStatus::kIoError;
      return r;
    }
    // A short count means the next frame failed; the next pass learns why.
    r.count += static_cast<std::size_t>(sent);
  }
  return r;
}

CanStatus SocketCanPort::receive(RxFrame& out, std::uint32_t timeout_us) {
  if (fd_ < 0) {
    return CanStatus::kNotOpen;
  }
  // With no timeout there is nothing to wait for: read straight away (one
  // system call per frame instead of two; a non-blocking read says EAGAIN).
  if (timeout_us > 0U) {
    ++calls_;
    const CanStatus readable = wait_readable(fd_, timeout_us);
    if (readable != CanStatus::kOk) {
      return readable;
    }
  }
  return receive_batch(&out, 1U).status;
}

bool SocketCanPort::refresh_offset(std::uint32_t frames, std::uint64_t read_us) {
  // Kernel receive times are wall-clock. NTP's slewing changes the rate of
  // the wall clock and the monotonic clock alike, so their offset moves only
  // when the wall clock steps; it is re-read every kOffsetRefresh frames, not
  // per read (clock reads are system calls on some kernels), and at once
  // after a stamp that lay after its read (receive_chunk): a step forward. A
  // step back makes stamps seem older until the next reading, up to
  // kOffsetRefresh frames: they time out early, and the PLC trips.
  if (frames_since_offset_ == 0U) {
    ++calls_;
    std::uint64_t real = 0U;
    if (!read_epoch_us(real)) {
      return false;  // the offset stays due
    }
    real_minus_mono_us_ = static_cast<std::int64_t>(real) - static_cast<std::int64_t>(read_us);
  }
  frames_since_offset_ += frames;
  if (frames_since_offset_ >= kOffsetRefresh) {
    frames_since_offset_ = 0U;
  }
  return true;
}

bool SocketCanPort::take_message(msghdr& msg, std::size_t bytes, std::uint64_t read_us,
                                 RxFrame& out, bool& ahead, bool& stamped) {
  const RxDecode d = decode_rx_message(msg, bytes, real_minus_mono_us_, read_us, out, health_);
  if (d == RxDecode::kBadSize) {
    return false;
  }
  ahead = ahead || d == RxDecode::kStampAhead;
  stamped = d != RxDecode::kUnstamped;
  if (!stamped) {
    out.rx_time_us = read_us;
    out.rx_epoch_us = epoch_of_mono(read_us, real_minus_mono_us_);
  }
  return true;
}

BatchResult SocketCanPort::receive_chunk(RxFrame* out, std::size_t want) {
  std::array<canfd_frame, kMaxBatch> in{};
  std::array<iovec, kMaxBatch> iov{};
  std::array<mmsghdr, kMaxBatch> msgs{};
  alignas(cmsghdr) std::array<std::array<char, kRxControlBytes>, kMaxBatch> control{};
  const std::size_t n = std::min(want, kMaxBatch);
  for (std::size_t i = 0U; i < n; ++i) {
    iov[i] = iovec{&in[i], sizeof(canfd_frame)};
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1U;
    msgs[i].msg_hdr.msg_control = control[i].data();
    msgs[i].msg_hdr.msg_controllen = control[i].size();
  }
  ++calls_;
  const int got = ::recvmmsg(fd_, msgs.data(), static_cast<unsigned>(n), MSG_DONTWAIT, nullptr);
  if (got <= 0) {
    const int err = got < 0 ? errno : EAGAIN;
    return BatchResult{0U,
                       err == EAGAIN || err == EWOULDBLOCK ? CanStatus::kTimeout : from_errno(err)};
  }
  BatchResult r{0U, CanStatus::kOk};
  // Read after the frames: no frame of this chunk came later than read_us,
  // which bounds every stamp (mono_of_stamp).
  ++calls_;
  std::uint64_t read_us = 0U;
  // Once any clock read of the process failed, none of its times is trusted
  // (one that reads well again may follow one that did not).
  if (!read_monotonic_us(read_us) || clock_failure() != 0 ||
      !refresh_offset(static_cast<std::uint32_t>(got), read_us)) {
    // Frames that cannot be timed are refused, not stamped 0: SRVT, SCT and
    // the cycle's own time all stand on their stamps.
    return BatchResult{0U, CanStatus::kIoError};
  }
  bool ahead = false;
  std::array<bool, kMaxBatch> stamped{};
  while (r.count < static_cast<std::size_t>(got)) {
    if (!take_message(msgs[r.count].msg_hdr, msgs[r.count].msg_len, read_us, out[r.count], ahead,
                      stamped[r.count])) {
      r.status = CanStatus::kIoError;  // the frames after it are lost with it: a doubt
      break;
    }
    ++r.count;
  }
  if (ahead) {
    // The wall clock stepped forward: the offset anew, and this chunk's
    // frames converted with it (restamp), so that those stamped after the
    // step keep their spacing (SRVT) and their age (SCT) instead of all
    // taking the read time.
    frames_since_offset_ = 0U;
    if (!refresh_offset(0U, read_us)) {
      return BatchResult{0U, CanStatus::kIoError};  // as above
    }
    for (std::size_t i = 0U; i < r.count; ++i) {
      restamp(out[i], stamped[i], real_minus_mono_us_, read_us);
    }
  }
  last_read_us_ = read_us;
  read_since_taken_ = true;
  return r;
}

bool SocketCanPort::take_read_time(std::uint64_t& latest_us) {
  if (!read_since_taken_) {
    return false;
  }
  read_since_taken_ = false;
  latest_us = last_read_us_ > latest_us ? last_read_us_ : latest_us;
  return true;
}

BatchResult SocketCanPort::receive_batch(RxFrame* out, std::size_t capacity) {
  if (fd_ < 0) {
    return BatchResult{0U, CanStatus::kNotOpen};
  }
  BatchResult r{0U, CanStatus::kTimeout};
  // Bounded: every pass but the last fills a whole chunk.
  while (r.count < capacity) {
    const std::size_t want = std::min(capacity - r.count, kMaxBatch);
    const BatchResult chunk = receive_chunk(out + r.count, want);
    r.count += chunk.count;
    if (chunk.status != CanStatus::kOk || chunk.count < want) {
      // A short chunk: the queue is empty; nothing at all: kTimeout.
      r.status =
          chunk.status == CanStatus::kTimeout && r.count > 0U ? CanStatus::kOk : chunk.status;
      return r;
    }
  }
  r.status = r.count > 0U ? CanStatus::kOk : CanStatus::kTimeout;
  return r;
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
  calls_ += 2U;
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

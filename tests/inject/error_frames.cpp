/**
 * @file error_frames.cpp
 * @brief Raw-socket error frames and the error mask of the bridge's ports.
 */
#include "tests/inject/error_frames.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace inject {

ErrorFrameSender::~ErrorFrameSender() {
  if (fd_ >= 0) {
    (void)::close(fd_);
  }
}

bool ErrorFrameSender::open(const std::string& ifname, std::string& error) {
  const unsigned index = ::if_nametoindex(ifname.c_str());
  if (index == 0U) {
    error = "error frames: no interface '" + ifname + "': " + std::strerror(errno);
    return false;
  }
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    error = std::string("error frames: raw CAN socket: ") + std::strerror(errno);
    return false;
  }
  // Receive nothing: no identifier filter, no error mask.
  const can_err_mask_t none = 0U;
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  // The kernel's socket API takes the generic address type.
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast)
  if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0U) != 0 ||
      ::setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &none, sizeof none) != 0 ||
      ::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    error = "error frames: socket on '" + ifname + "': " + std::strerror(errno);
    (void)::close(s);
    return false;
  }
  fd_ = s;
  return true;
}

bool ErrorFrameSender::send(std::uint32_t class_bits, const std::array<std::uint8_t, 8>& data,
                            std::string& error) {
  if (fd_ < 0) {
    error = "error frames: the socket is not open";
    return false;
  }
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | (class_bits & CAN_ERR_MASK);
  f.len = CAN_ERR_DLC;
  std::memcpy(f.data, data.data(), sizeof f.data);
  const ssize_t n = ::write(fd_, &f, sizeof f);
  if (n != static_cast<ssize_t>(sizeof f)) {
    error = std::string("error frame write: ") + (n < 0 ? std::strerror(errno) : "short write");
    return false;
  }
  return true;
}

bool mute_error_frames(hal::SocketCanPort& port, std::string& error) {
  const can_err_mask_t none = 0U;
  if (::setsockopt(port.native_handle(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &none, sizeof none) !=
      0) {
    error = std::string("CAN_RAW_ERR_FILTER: ") + std::strerror(errno);
    return false;
  }
  return true;
}

}  // namespace inject

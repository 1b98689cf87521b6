/**
 * @file can_frame.hpp
 * @brief One CAN frame as every layer of the project sees it (no OS headers).
 */
#pragma once

#include <array>
#include <cstdint>

namespace hal {

/// Largest payload: CAN FD carries up to 64 bytes, classic CAN up to 8.
inline constexpr std::uint8_t kMaxPayload = 64U;
inline constexpr std::uint8_t kClassicMaxPayload = 8U;

/// Frame flags; classic data frames have none set.
enum FrameFlag : std::uint8_t {
  kFlagExtended = 1U << 0U,  ///< 29-bit identifier
  kFlagRemote = 1U << 1U,    ///< remote transmission request (classic only)
  kFlagError = 1U << 2U,     ///< error frame reported by the controller/driver
  kFlagFd = 1U << 3U,        ///< CAN FD frame
  kFlagFdBrs = 1U << 4U,     ///< CAN FD bit-rate switch
  kFlagFdEsi = 1U << 5U,     ///< CAN FD error state indicator
  /// Classic frame whose DLC code is 9..15 (it carries 8 bytes, len is 8): a
  /// DLC no ICD frame has, kept so that receivers can refuse it.
  kFlagDlcAbove8 = 1U << 6U,
};

/// A CAN or CAN FD frame. For error frames `id` holds the error class bits.
struct CanFrame {
  std::uint32_t id{0U};  ///< 11 or 29 bit identifier, without flag bits
  std::uint8_t len{0U};  ///< payload length in bytes (classic: the DLC, 0..8)
  std::uint8_t flags{0U};
  std::array<std::uint8_t, kMaxPayload> data{};
};

/// Equal identifier, flags, length and the first `len` payload bytes.
[[nodiscard]] constexpr bool same_frame(const CanFrame& a, const CanFrame& b) {
  if (a.id != b.id || a.len != b.len || a.flags != b.flags || a.len > kMaxPayload) {
    return false;
  }
  for (std::uint8_t i = 0U; i < a.len; ++i) {
    if (a.data[i] != b.data[i]) {
      return false;
    }
  }
  return true;
}

}  // namespace hal

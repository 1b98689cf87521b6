/**
 * @file fingerprint.cpp
 * @brief Channel B: serialiser over its own layout and a bitwise CRC-32.
 */
#include "channel_b/fingerprint.hpp"

#include <array>
#include <cstring>

namespace chb {
namespace {

constexpr std::size_t kStreamBytes = 612U;  // docs/CONFIG.md, "Configuration signature"

/// Accumulates the canonical little-endian stream; sticky failure flag.
class Stream {
 public:
  void word(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) {
      put(static_cast<std::uint8_t>(v & 0xFFU));
      v >>= 8U;
    }
  }
  /// The canonical form is binary64; a value that is not exactly a double fails.
  void real64(real v) {
    const double d = static_cast<double>(v);
    exact_ = exact_ && static_cast<real>(d) == v;  // also refuses NaN
    std::uint64_t bits = 0U;
    std::memcpy(&bits, &d, sizeof bits);
    for (int i = 0; i < 8; ++i) {
      put(static_cast<std::uint8_t>(bits & 0xFFU));
      bits >>= 8U;
    }
  }
  void vec(Vec3 v) {
    real64(v.x);
    real64(v.y);
    real64(v.z);
  }
  [[nodiscard]] bool good() const { return exact_ && size_ == bytes_.size(); }
  [[nodiscard]] const std::uint8_t* bytes() const { return bytes_.data(); }

 private:
  void put(std::uint8_t b) {
    if (size_ < bytes_.size()) {
      bytes_[size_] = b;
    }
    ++size_;
  }
  std::array<std::uint8_t, kStreamBytes> bytes_{};
  std::size_t size_{0U};
  bool exact_{true};
};

}  // namespace

std::uint32_t crc32_bitwise(const std::uint8_t* data, std::size_t length) {
  std::uint32_t crc = 0xFFFFFFFFU;
  for (std::size_t i = 0U; i < length; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) {
      const std::uint32_t lsb_mask = 0U - (crc & 1U);
      crc = (crc >> 1U) ^ (0xEDB88320U & lsb_mask);
    }
  }
  return ~crc;
}

bool fingerprint(const Config& c, std::uint32_t& signature) {
  Stream s;
  s.word(1U);  // format version
  s.word(c.timing.cycle_us);
  s.word(c.timing.sct_us);
  s.word(c.timing.srvt_us);
  s.word(c.timing.discrepancy_us);
  for (const Axis& ax : c.axis) {
    s.real64(ax.dh_a_m);
    s.real64(ax.dh_alpha_rad);
    s.real64(ax.dh_d_m);
    s.real64(ax.dh_theta_rad);
  }
  s.vec(c.tool_m);
  // The canonical order is field by field across the joints, not joint by joint.
  for (const Axis& ax : c.axis) {
    s.real64(ax.lo_rad);
  }
  for (const Axis& ax : c.axis) {
    s.real64(ax.hi_rad);
  }
  for (const Axis& ax : c.axis) {
    s.real64(ax.rate_max_rad_s);
  }
  for (const Axis& ax : c.axis) {
    s.real64(ax.accel_max_rad_s2);
  }
  for (const Axis& ax : c.axis) {
    s.real64(ax.ref_rad);
  }
  for (const real r : c.link_radius_m) {
    s.real64(r);
  }
  s.real64(c.task.tcp_speed_max_m_s);
  s.real64(c.task.stop_time_s);
  // Defaults are serialised resolved, as the specification says.
  s.real64(c.task.min_distance_or_default_m());
  s.real64(c.task.max_approach_or_default_m_s());
  s.vec(c.human.handle_offset_m);
  s.word(c.human.offset_in_world ? 1U : 0U);
  s.real64(c.human.radius_m);
  s.real64(c.human.height_m);
  s.word(c.human.watched_links);
  if (!s.good()) {
    return false;
  }
  signature = crc32_bitwise(s.bytes(), kStreamBytes);
  return true;
}

}  // namespace chb

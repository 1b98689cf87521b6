/**
 * @file params.hpp
 * @brief Channel B's own parameter record (long double, SI units), organised per joint.
 *
 * Channel B is a leaf: it defines its own types and includes nothing of the
 * project outside channel_b/. firmware/adapt fills this record from the cell.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "channel_b/vec.hpp"

namespace chb {

inline constexpr std::size_t kAxes = 6U;
inline constexpr std::size_t kLinks = 7U;      ///< capsules: 6 links and the tool
inline constexpr std::size_t kEndPoints = 8U;  ///< base, frame 1..6 origins, TCP

/// One axis: its DH row and its motion limits.
struct Axis {
  real dh_a_m{0.0L};
  real dh_alpha_rad{0.0L};
  real dh_d_m{0.0L};
  real dh_theta_rad{0.0L};  ///< offset added to the joint position
  real lo_rad{0.0L};
  real hi_rad{0.0L};
  real rate_max_rad_s{0.0L};
  real accel_max_rad_s2{0.0L};
  real ref_rad{0.0L};  ///< q-bar of eq. (1)
};

/// Bus timing as channel B holds it.
struct Timing {
  std::uint32_t cycle_us{0U};
  std::uint32_t sct_us{0U};
  std::uint32_t srvt_us{0U};
  std::uint32_t discrepancy_us{0U};
};

/// The task limits; an optional threshold carries a flag saying it was given.
struct Task {
  real tcp_speed_max_m_s{0.0L};
  real stop_time_s{0.0L};
  real min_distance_m{0.0L};
  bool min_distance_set{false};
  real max_approach_m_s{0.0L};
  bool max_approach_set{false};

  /// The minimum distance: the one set, else the binary64 product of stop
  /// time and TCP speed, the value the signature holds (not a closer long
  /// double product: the channel uses what both channels signed).
  [[nodiscard]] real min_distance_or_default_m() const {
    return min_distance_set ? min_distance_m
                            : static_cast<real>(static_cast<double>(stop_time_s) *
                                                static_cast<double>(tcp_speed_max_m_s));
  }
  /// The approach bound: the one set, else the TCP speed bound.
  [[nodiscard]] real max_approach_or_default_m_s() const {
    return max_approach_set ? max_approach_m_s : tcp_speed_max_m_s;
  }
};

/// The operator's capsule and which links are watched against it.
struct Human {
  Vec3 handle_offset_m{};
  bool offset_in_world{false};  ///< false: offset is in the flange frame
  real radius_m{0.0L};
  real height_m{0.0L};
  std::uint8_t watched_links{0U};  ///< bit (k-1) for capsule k
};

/// Everything channel B needs, fixed size.
struct Config {
  Timing timing{};
  std::array<Axis, kAxes> axis{};
  Vec3 tool_m{};
  std::array<real, kLinks> link_radius_m{};
  Task task{};
  Human human{};
};

}  // namespace chb

/**
 * @file srdo_router.hpp
 * @brief A node's set of SRDO receivers: routes frames by COB-ID and counts
 * what belongs to none of them.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "can_protocol/srdo_receiver.hpp"

namespace canp {

inline constexpr std::size_t kMaxSrdos = 8U;
/// RoutedEvent::index of a frame that no receiver owns.
inline constexpr std::size_t kNoSrdo = kMaxSrdos;

/// The outcome of one frame: which receiver took it, and what it did.
struct RoutedEvent {
  std::size_t index{kNoSrdo};
  PairEvent event{};
};

/// Fixed set of up to kMaxSrdos receivers.
class SrdoRouter {
 public:
  /**
   * @brief Add a receiver; its index is the number of receivers added before.
   * @return false when full, when the configuration is refused, or when its
   * COB-IDs overlap a receiver already added
   */
  [[nodiscard]] bool add(const SrdoConfig& config, std::uint64_t now_us);

  /// Route one received frame. Error frames and foreign COB-IDs are counted.
  [[nodiscard]] RoutedEvent on_frame(const hal::CanFrame& frame, std::uint64_t rx_time_us);

  /**
   * @brief Advance every receiver's time (SRVT expiry, SCT outage counting).
   * @return how many waiting halves expired (srvt_timeout) in this call
   */
  [[nodiscard]] std::uint32_t poll(std::uint64_t now_us);
  /// True when poll(@p now_us) would reject or count something in any receiver.
  [[nodiscard]] bool expiry_due(std::uint64_t now_us) const;

  /// Reset every receiver (counters accepted anew, SCT restarted).
  void reset_all(std::uint64_t now_us);

  /// Reset receiver @p index alone (index < size()).
  void reset_one(std::size_t index, std::uint64_t now_us) {
    if (index < count_) {
      rx_[index].reset(now_us);
    }
  }

  [[nodiscard]] std::size_t size() const { return count_; }
  /// Receiver @p index (index < size()).
  [[nodiscard]] const SrdoReceiver& receiver(std::size_t index) const { return rx_[index]; }
  /// Rejections with @p cause over all receivers since start (their counters).
  [[nodiscard]] std::uint32_t rejections(Rejection cause) const;
  /// Frames with a COB-ID that no receiver owns.
  [[nodiscard]] std::uint32_t unknown_cob_ids() const { return unknown_; }
  /// Error frames reported by the controller.
  [[nodiscard]] std::uint32_t error_frames() const { return errors_; }

 private:
  std::array<SrdoReceiver, kMaxSrdos> rx_{};
  std::size_t count_{0U};
  std::uint32_t unknown_{0U};
  std::uint32_t errors_{0U};
};

/**
 * @brief The PLC's inputs on the field bus: encoders of axes 1..6 (indices
 * 0..5) and the handle (index 6), with the cell's SRVT and SCT.
 * @return false when a receiver is refused
 */
[[nodiscard]] bool add_plc_inputs(SrdoRouter& router, std::uint32_t srvt_us, std::uint32_t sct_us,
                                  std::uint64_t now_us);

/// Index of the handle receiver in a router set up by add_plc_inputs().
inline constexpr std::size_t kHandleSrdoIndex = 6U;

}  // namespace canp

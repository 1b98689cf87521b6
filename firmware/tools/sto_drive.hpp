/**
 * @file sto_drive.hpp
 * @brief The drives' Safe Torque Off logic, exactly as can_protocol/ICD.md
 * states it for the STO pair (SRDO 1: 0x101 normal from channel A, 0x102
 * inverted from channel B, DLC 4): the one drive model of the host-side
 * tools, the simulator's drive, plc-view's and the replay's (VirtualPlc).
 *
 * Torque is permitted only while the drive holds a valid STO pair (accepted by
 * a canp::SrdoReceiver) whose byte 0 is 0xA5 and which is not older than SCT.
 * No pair yet, a rejected pair (any rejection of the receiver), a timeout or a
 * command other than 0xA5 all mean safe torque off. After an SCT timeout the
 * receiver is reset, so that its next pair is accepted with any counter
 * (the ICD's resynchronisation). That pair, like the first after power-up,
 * only sets the counter and never permits torque: torque needs a pair in
 * sequence after it, which a sender stuck on an old pair cannot give. Time is
 * a parameter: the same logic runs in virtual time and on SocketCAN.
 */
#pragma once

#include <cstdint>

#include "can_protocol/icd.hpp"
#include "can_protocol/srdo_receiver.hpp"
#include "hal/can_frame.hpp"

namespace canp {

/// Changes of the drive's torque permission since the last take_changes().
struct TorqueChanges {
  bool went_off{false};
  std::uint64_t first_off_us{0U};  ///< when torque first went off in the window
  bool went_on{false};
  std::uint64_t last_on_us{0U};  ///< when torque last came on in the window
};

/// Counters of what the drive saw.
struct DriveStats {
  std::uint32_t accepted{0U};  ///< STO pairs accepted
  std::uint32_t rejected{0U};  ///< frames or pairs the receiver rejected
  std::uint32_t timeouts{0U};  ///< SCT timeouts (each followed by a receiver reset)
  /// Torque taken off by the drive itself, not by a command: a rejected
  /// pair or an SCT timeout while the held pair permitted torque (the PLC's
  /// halves came late or apart: a stall of the bus or the host).
  std::uint32_t torque_losses{0U};
  std::uint64_t first_loss_us{0U};       ///< the first of them; valid when torque_losses > 0
  const char* first_loss_cause{"none"};  ///< its rejection's name, or "sct_timeout"
  std::uint32_t torque_offs{0U};         ///< transitions from permitted to off
};

/// One STO pair as the drive accepted it.
struct StoSeen {
  bool valid{false};
  StoSample sample{};
  std::uint64_t time_us{0U};
  /// It followed the counter last taken: not the first after power-up or a resync.
  bool in_sequence{false};
};

/// A drive's STO input.
class StoDrive {
 public:
  /**
   * @brief Configure for the cell's SRVT and SCT and start at @p now_us with
   * torque off (no pair held).
   * @return false when the receiver refuses the configuration
   */
  [[nodiscard]] bool configure(std::uint32_t srvt_us, std::uint32_t sct_us, std::uint64_t now_us);

  /// A frame from the field bus received at @p rx_time_us (other COB-IDs are ignored).
  void on_frame(const hal::CanFrame& frame, std::uint64_t rx_time_us);

  /// Let time pass to @p now_us: SRVT expiry of a waiting half, SCT timeouts.
  void advance_to(std::uint64_t now_us);

  /// Torque permitted at the current time (after the last on_frame / advance_to).
  [[nodiscard]] bool torque_permitted() const { return permitted_; }

  /// The changes since the last call, and start a new window.
  [[nodiscard]] TorqueChanges take_changes();

  /// The last accepted STO pair (its state byte is the PLC state; 3 before any).
  [[nodiscard]] const StoSeen& last_pair() const { return last_; }

  [[nodiscard]] const DriveStats& stats() const { return stats_; }
  [[nodiscard]] const SrdoReceiver& receiver() const { return rx_; }

 private:
  void set_permitted(bool on, std::uint64_t t_us);
  /// Torque off by the drive itself at @p t_us (counted when it was on).
  void lose_torque(const char* cause, std::uint64_t t_us);
  void note(const PairEvent& e);

  SrdoReceiver rx_{};
  std::uint32_t sct_us_{0U};
  bool permitted_{false};
  StoSeen last_{};
  TorqueChanges changes_{};
  DriveStats stats_{};
};

}  // namespace canp

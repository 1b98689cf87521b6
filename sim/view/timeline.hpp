/**
 * @file timeline.hpp
 * @brief plc-view's data model (docs/VIEW.md): the cell as seen from the
 * field bus and the internal link, one sample per decided cycle.
 *
 * A monitor, not a safety function: nothing here feeds back into the PLC.
 * Frames go in, in receive order, from either bus (a log or the sockets);
 * the encoder and handle pairs are validated as a receiver does
 * (canp::SrdoReceiver: inverted image, CRC, counter, SRVT), the link
 * verdicts by their own CRCs; the STO pair as a drive holds it (canp::StoDrive,
 * on the same receiver), each STO half shown by its own CRC. Pose, capsules, distances and
 * the TCP speed are the simulator's (sim/plant_kinematics, sim/plant_geometry:
 * KDL), never a channel's.
 */
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"
#include "can_protocol/srdo_receiver.hpp"
#include "firmware/config/cell_config.hpp"
#include "firmware/tools/sto_drive.hpp"
#include "hal/can_frame.hpp"
#include "sim/plant_checks.hpp"
#include "sim/plant_kinematics.hpp"
#include "sim/vec3.hpp"

namespace view {

/// One STO half as the view last saw it.
enum class StoHalf : std::uint8_t { kMissing, kPermitted, kOff };

/// "missing", "permitted" or "off".
[[nodiscard]] const char* sto_half_name(StoHalf h);

/// One decided cycle (docs/VIEW.md, "sample").
struct Sample {
  double t_s{
      0.0};  ///< receive time of the cycle's last encoder frame, from the source's first frame
  std::uint8_t counter{0U};
  sim::Joints q_rad{};
  std::array<sim::Vec3, sim::kPoints> points_m{};  ///< P_0..P_7: capsule k is P_(k-1)..P_k
  sim::Vec3 operator_bottom_m{};
  sim::Vec3 operator_top_m{};
  std::uint32_t closest_capsule{0U};  ///< 1..7; 0 when no capsule is monitored
  sim::Vec3 closest_robot_m{};        ///< on capsule closest_capsule's axis
  sim::Vec3 closest_operator_m{};     ///< on the operator's axis
  double tcp_speed_m_s{0.0};
  double min_distance_m{0.0};  ///< radii subtracted; +inf when no capsule is monitored
  double approach_m_s{0.0};
  StoHalf sto_a{StoHalf::kMissing};
  StoHalf sto_b{StoHalf::kMissing};
  bool torque_permitted{false};
  const char* state{"unknown"};  ///< "run", "tripped", "fault", "startup", "unknown"
  const char* cause{nullptr};    ///< nullptr: JSON null (torque permitted, or never tripped)
};

/// What the page needs once (docs/VIEW.md, "scene").
struct Scene {
  std::string source;  ///< "log" or "bus"
  std::string name;
  double period_s{0.0};
  std::array<double, plc::kCapsuleCount> capsule_radius_m{};
  std::vector<std::uint32_t> monitored;  ///< capsules 1..7
  double operator_radius_m{0.0};
  double operator_height_m{0.0};
  sim::SimLimits limits{};
};

/// The scene of @p cell (its limits derived by the simulator's own eq. 1-2).
[[nodiscard]] Scene make_scene(const plc::CellConfig& cell, const sim::PlantKinematics& kin,
                               std::string source, std::string name);

/// Turns frames into samples, one per decided cycle.
class Timeline {
 public:
  /**
   * @brief Take the cell: kinematics, receivers, the SCT of the STO halves.
   * @return false (with @p error) when the cell's DH table or timing is unusable
   */
  [[nodiscard]] bool init(const plc::CellConfig& cell, std::string& error);

  /**
   * @brief One frame from either bus, received at @p rx_us (any epoch, never
   * earlier than the frame before).
   * @return true when it completed a cycle: @p out is its sample
   */
  [[nodiscard]] bool on_frame(const hal::CanFrame& frame, std::uint64_t rx_us, Sample& out);

  /// A valid verdict frame of the link has been seen.
  [[nodiscard]] bool link_seen() const { return link_seen_; }

  [[nodiscard]] const sim::PlantKinematics& kinematics() const { return kin_; }

 private:
  struct HalfSeen {
    bool valid{false};
    std::uint64_t at_us{0U};
    std::array<std::uint8_t, canp::kStoDlc> normal{};  ///< as the normal image (B: inverted back)
  };
  struct VerdictSeen {
    bool valid{false};
    std::uint64_t at_us{0U};
    std::uint8_t bits{0U};
  };
  struct HandleSeen {
    bool valid{false};
    std::uint64_t at_us{0U};
    bool estop_healthy{true};
  };

  void on_encoder(std::size_t axis, const hal::CanFrame& frame, std::uint64_t t_us);
  void on_handle(const hal::CanFrame& frame, std::uint64_t t_us);
  void on_sto_half(bool from_a, const hal::CanFrame& frame, std::uint64_t t_us);
  void on_verdict(bool from_a, const hal::CanFrame& frame, std::uint64_t t_us);
  /// Re-evaluate torque and state after an STO half for @p counter.
  void update_torque(std::uint8_t counter, std::uint64_t t_us);
  [[nodiscard]] const char* cause_of(std::uint8_t counter, std::uint64_t t_us) const;
  [[nodiscard]] bool fresh(std::uint64_t at_us, std::uint64_t t_us) const;
  [[nodiscard]] StoHalf half_view(const HalfSeen& h, std::uint64_t t_us) const;
  [[nodiscard]] std::uint8_t state_byte(std::uint64_t t_us) const;
  void fill(Sample& out, std::uint64_t t_us);
  static void feed(canp::SrdoReceiver& rx, const hal::CanFrame& frame, std::uint64_t t_us,
                   canp::PairEvent& ev);

  plc::CellConfig cell_{};
  sim::PlantKinematics kin_;
  bool started_{false};
  std::uint64_t first_us_{0U};
  std::uint64_t sct_us_{0U};
  std::uint64_t verdict_age_us_{0U};  ///< how old a verdict may be to count for its cycle

  std::array<canp::SrdoReceiver, canp::kAxisCount> encoder_rx_{};
  canp::SrdoReceiver handle_rx_{};
  std::array<canp::EncoderSample, canp::kAxisCount> encoder_{};
  std::uint8_t cycle_counter_{0U};
  std::uint8_t cycle_mask_{0U};  ///< axes of cycle_counter_ accepted (bit axis - 1)
  bool cycle_emitted_{false};

  std::array<HandleSeen, 256U> handle_of_{};                    ///< by counter
  std::array<std::array<VerdictSeen, 256U>, 2U> verdict_of_{};  ///< [A, B][counter]
  bool link_seen_{false};

  HalfSeen sto_a_{};
  HalfSeen sto_b_{};
  /// Torque as a drive built to the ICD holds it: the simulator's own drive.
  canp::StoDrive drive_{};
  bool permitted_{false};
  std::uint8_t last_state_{canp::state_byte(canp::PlcState::kStartup)};
  bool state_seen_{false};
  const char* cause_{nullptr};
};

}  // namespace view

/**
 * @file plant_checks.hpp
 * @brief The simulator's own evaluation of the paper's checks (docs/CHECKS.md,
 * docs/CONFIG.md "Derived limits"), on its own kinematics and geometry.
 *
 * The PLC decides; the simulator only uses this to say which check a trip
 * was for (the first whose value exceeded its bound) and for its CSV. It is
 * computed on the sample as the drives sent it (positions in whole µrad,
 * velocities in whole mrad/s) with q̈ = the difference of the sent velocities
 * over T, which is what channel B's input stage forms.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "can_protocol/link.hpp"
#include "firmware/config/cell_config.hpp"
#include "sim/plant_geometry.hpp"
#include "sim/plant_kinematics.hpp"

namespace sim {

/// The checks of eq. (3) and (4), in the paper's (and the voter's) order.
enum class Check : std::uint8_t {
  kTcpSpeed = 0U,
  kJointVelocity,
  kJointAcceleration,
  kMinDistance,
  kApproachVelocity,
};
inline constexpr std::size_t kCheckCount = static_cast<std::size_t>(Check::kApproachVelocity) + 1U;

// The simulator keeps its own list of the checks (it computes them itself),
// bound here to the bus's verdict bits (can_protocol/link.hpp), one by one:
// check k is bit k.
static_assert((1U << static_cast<unsigned>(Check::kTcpSpeed)) == canp::kVerdictTcp);
static_assert((1U << static_cast<unsigned>(Check::kJointVelocity)) == canp::kVerdictJointVel);
static_assert((1U << static_cast<unsigned>(Check::kJointAcceleration)) == canp::kVerdictJointAcc);
static_assert((1U << static_cast<unsigned>(Check::kMinDistance)) == canp::kVerdictRelDist);
static_assert((1U << static_cast<unsigned>(Check::kApproachVelocity)) == canp::kVerdictRelVel);

/// The name the PLC's event log uses ("tcp_speed", "joint_velocity", ...).
[[nodiscard]] const char* check_name(Check c);

/// Bounds derived from the cell by the simulator itself.
struct SimLimits {
  Joints qdot_ub_rad_s{};    ///< eq. (1)
  Joints qddot_ub_rad_s2{};  ///< eq. (2)
  double tcp_speed_max_m_s{0.0};
  double min_distance_m{0.0};        ///< given or stop_time * tcp_speed_max
  double max_rel_velocity_m_s{0.0};  ///< given or tcp_speed_max
};

/// Eq. (1), (2) and the defaults of docs/CONFIG.md, on the simulator's kinematics.
[[nodiscard]] SimLimits derive_limits(const plc::CellConfig& cell, const PlantKinematics& kin);

/// Every check's value for one joint state, and whether it failed.
struct CheckValues {
  double tcp_speed_m_s{0.0};
  double joint_vel_ratio{0.0};  ///< max |qd_k| / qdot_ub_k
  std::uint32_t joint_vel_joint{0U};
  double joint_acc_ratio{0.0};  ///< max |qdd_k| / qddot_ub_k
  std::uint32_t joint_acc_joint{0U};
  HumanRobotMetrics human{};
  std::array<bool, kCheckCount> failed{};  ///< indexed by Check
  PlantPose pose{};
};

/// Evaluate the five checks; every bound is inclusive, a NaN fails.
[[nodiscard]] CheckValues evaluate_checks(const plc::CellConfig& cell, const SimLimits& limits,
                                          const PlantKinematics& kin, const Joints& q_rad,
                                          const Joints& qd_rad_s, const Joints& qdd_rad_s2);

}  // namespace sim

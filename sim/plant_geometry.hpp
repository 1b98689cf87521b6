/**
 * @file plant_geometry.hpp
 * @brief The simulator's own human-robot geometry (docs/CHECKS.md): the
 * operator capsule, the true minimum distance between the monitored robot
 * capsules and the operator, and the maximum approach velocity.
 *
 * The segment-segment distance is this module's own: the distance from a point
 * moving along one segment to the other segment is a convex function of the
 * point's parameter, minimised by golden-section search (then refined at the
 * ends); a test holds it to the closed form within 1e-9 m.
 */
#pragma once

#include <cstdint>

#include "firmware/config/cell_config.hpp"
#include "sim/plant_kinematics.hpp"
#include "sim/vec3.hpp"

namespace sim {

/// Closest point of segment [a, b] to @p p.
[[nodiscard]] Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b);

/// Distance between segments [p0, p1] and [q0, q1] [m] (convex 1-D minimisation).
[[nodiscard]] double segment_distance_m(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                        const Vec3& q1);

/// Where two segments come closest: a point of each, and their distance.
struct SegmentClosest {
  Vec3 on_first_m{};       ///< on [p0, p1]
  Vec3 on_second_m{};      ///< on [q0, q1]: the closest point to on_first_m
  double distance_m{0.0};  ///< exactly segment_distance_m() of the same segments
};

/// The closest points of [p0, p1] and [q0, q1], by segment_distance_m()'s search.
[[nodiscard]] SegmentClosest segment_closest_points(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                                    const Vec3& q1);

/// The operator: a vertical capsule from the floor to height_m through the handle.
struct OperatorCapsule {
  Vec3 handle_m{};  ///< the handle point h
  Vec3 bottom_m{};  ///< (h_x, h_y, 0)
  Vec3 top_m{};     ///< (h_x, h_y, height_m)
  double radius_m{0.0};
};

/// The operator capsule of @p op with the arm at @p pose.
[[nodiscard]] OperatorCapsule operator_capsule(const plc::OperatorConfig& op,
                                               const PlantPose& pose);

/// What the monitoring of eq. (4) sees in one pose, computed by the simulator.
struct HumanRobotMetrics {
  double min_distance_m{0.0};    ///< minimum over the monitored capsules (radii subtracted)
  std::uint32_t capsule{0U};     ///< the capsule (1..7) at that minimum
  double max_approach_m_s{0.0};  ///< maximum approach velocity (positive: towards the operator)
  std::uint32_t point{0U};       ///< the end-point index (0..7) at that maximum
};

/**
 * @brief Distance and approach velocity of the monitored capsules of @p cell.
 * A point that lies on the operator's axis has no direction and is skipped
 * (docs/CHECKS.md); when every point is skipped max_approach_m_s is 0.
 */
[[nodiscard]] HumanRobotMetrics human_robot_metrics(const plc::CellConfig& cell,
                                                    const PlantPose& pose,
                                                    const PointVelocities& v);

}  // namespace sim

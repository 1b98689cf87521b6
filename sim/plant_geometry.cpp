/**
 * @file plant_geometry.cpp
 * @brief Operator capsule, segment distance by golden-section search, eq. (4) metrics.
 */
#include "sim/plant_geometry.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>

namespace sim {
namespace {

/// Golden-section steps: the bracket shrinks by 0.618 each, to below 1e-16 of the segment.
constexpr int kGoldenSteps = 80;
/// A point closer than this to the operator's axis has no approach direction [m].
constexpr double kOnAxis_m = 1e-12;

/// Distance from p0 + s (p1 - p0) to segment [q0, q1].
double distance_at(double s, const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 p = p0 + s * (p1 - p0);
  return norm(p - closest_on_segment(p, q0, q1));
}

}  // namespace

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = dot(ab, ab);
  if (!(len2 > 0.0)) {
    return a;
  }
  const double t = std::clamp(dot(p - a, ab) / len2, 0.0, 1.0);
  return a + t * ab;
}

double segment_distance_m(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  return segment_closest_points(p0, p1, q0, q1).distance_m;
}

SegmentClosest segment_closest_points(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                      const Vec3& q1) {
  // f(s) = dist(p0 + s (p1 - p0), [q0, q1]) is convex: the distance to a
  // convex set composed with an affine map. Golden-section search keeps a
  // bracket around its minimum; the ends are candidates too.
  constexpr double kInvPhi = 0.6180339887498949;
  double lo = 0.0;
  double hi = 1.0;
  double x1 = hi - kInvPhi * (hi - lo);
  double x2 = lo + kInvPhi * (hi - lo);
  double f1 = distance_at(x1, p0, p1, q0, q1);
  double f2 = distance_at(x2, p0, p1, q0, q1);
  for (int i = 0; i < kGoldenSteps; ++i) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - kInvPhi * (hi - lo);
      f1 = distance_at(x1, p0, p1, q0, q1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + kInvPhi * (hi - lo);
      f2 = distance_at(x2, p0, p1, q0, q1);
    }
  }
  // The candidates in the order std::min took them, the first of equal
  // values kept: the distance is the one the search always reported.
  const double mid = 0.5 * (lo + hi);
  const std::array<double, 5> s{x1, x2, mid, 0.0, 1.0};
  const std::array<double, 5> f{f1, f2, distance_at(mid, p0, p1, q0, q1),
                                distance_at(0.0, p0, p1, q0, q1), distance_at(1.0, p0, p1, q0, q1)};
  std::size_t best = 0U;
  for (std::size_t i = 1U; i < f.size(); ++i) {
    if (f[i] < f[best]) {
      best = i;
    }
  }
  SegmentClosest out;
  out.on_first_m = p0 + s[best] * (p1 - p0);
  out.on_second_m = closest_on_segment(out.on_first_m, q0, q1);
  out.distance_m = f[best];
  return out;
}

OperatorCapsule operator_capsule(const plc::OperatorConfig& op, const PlantPose& pose) {
  const Vec3 flange = pose.points_m[kJoints];
  const Vec3 offset{op.offset_m[0], op.offset_m[1], op.offset_m[2]};
  OperatorCapsule c;
  c.handle_m = op.offset_frame == plc::OffsetFrame::kFlange ? flange + pose.flange_rot.apply(offset)
                                                            : flange + offset;
  c.bottom_m = Vec3{c.handle_m.x, c.handle_m.y, 0.0};
  c.top_m = Vec3{c.handle_m.x, c.handle_m.y, op.height_m};
  c.radius_m = op.radius_m;
  return c;
}

HumanRobotMetrics human_robot_metrics(const plc::CellConfig& cell, const PlantPose& pose,
                                      const PointVelocities& v) {
  const OperatorCapsule op = operator_capsule(cell.op, pose);
  HumanRobotMetrics m;
  m.min_distance_m = std::numeric_limits<double>::infinity();
  m.max_approach_m_s = -std::numeric_limits<double>::infinity();
  std::array<bool, kPoints> point_seen{};
  for (std::uint32_t k = 1U; k <= plc::kCapsuleCount; ++k) {
    if ((cell.op.monitored_mask & (1U << (k - 1U))) == 0U) {
      continue;
    }
    const Vec3& a = pose.points_m[k - 1U];
    const Vec3& b = pose.points_m[k];
    const double d = segment_distance_m(a, b, op.bottom_m, op.top_m) -
                     cell.robot.capsule_radius_m[k - 1U] - op.radius_m;
    if (d < m.min_distance_m) {
      m.min_distance_m = d;
      m.capsule = k;
    }
    point_seen[k - 1U] = true;
    point_seen[k] = true;
  }
  for (std::uint32_t i = 0U; i < kPoints; ++i) {
    if (!point_seen[i]) {
      continue;
    }
    const Vec3 to_axis =
        closest_on_segment(pose.points_m[i], op.bottom_m, op.top_m) - pose.points_m[i];
    const double len = norm(to_axis);
    if (!(len > kOnAxis_m)) {
      continue;
    }
    const double approach = dot(v[i], (1.0 / len) * to_axis);
    if (approach > m.max_approach_m_s) {
      m.max_approach_m_s = approach;
      m.point = i;
    }
  }
  if (m.max_approach_m_s == -std::numeric_limits<double>::infinity()) {
    m.max_approach_m_s = 0.0;
  }
  return m;
}

}  // namespace sim

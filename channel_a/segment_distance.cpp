/**
 * @file segment_distance.cpp
 * @brief Ericson's ClosestPtSegmentSegment in double precision, one function
 * per case: both segments points, one of them a point, parallel segments, and
 * the general case; the last two are then checked against the end points.
 */
#include "channel_a/segment_distance.hpp"

#include <algorithm>
#include <cstddef>

namespace cha {
namespace {

double clamp01(double v) {
  return std::clamp(v, 0.0, 1.0);
}

/// The two segments, p1 + s d1 and p2 + t d2, with Ericson's dot products.
struct SegmentPair {
  const Eigen::Vector3d& p1;
  const Eigen::Vector3d& q1;
  const Eigen::Vector3d& p2;
  const Eigen::Vector3d& q2;
  Eigen::Vector3d d1;
  Eigen::Vector3d d2;
  Eigen::Vector3d r;  ///< p1 - p2
  double a;           ///< |d1|^2
  double e;           ///< |d2|^2
  double f;           ///< d2 . r

  SegmentPair(const Eigen::Vector3d& p1_in, const Eigen::Vector3d& q1_in,
              const Eigen::Vector3d& p2_in, const Eigen::Vector3d& q2_in)
      : p1{p1_in},
        q1{q1_in},
        p2{p2_in},
        q2{q2_in},
        d1{q1_in - p1_in},
        d2{q2_in - p2_in},
        r{p1_in - p2_in},
        a{d1.squaredNorm()},
        e{d2.squaredNorm()},
        f{d2.dot(r)} {}

  [[nodiscard]] bool first_is_point() const { return a <= kDegenerateLength2_m2; }
  [[nodiscard]] bool second_is_point() const { return e <= kDegenerateLength2_m2; }
};

/// Parameters (s, t) of a closest pair.
struct Params {
  double s;
  double t;
};

/// The points and their distance at (s, t).
SegmentClosest closest_at(const SegmentPair& g, Params st) {
  SegmentClosest out;
  out.s = st.s;
  out.t = st.t;
  out.c1 = g.p1 + g.d1 * out.s;
  out.c2 = g.p2 + g.d2 * out.t;
  out.distance_m = (out.c1 - out.c2).norm();
  return out;
}

Params both_are_points() {
  return Params{0.0, 0.0};
}

/// The first segment is a point: project it onto the second.
Params first_is_a_point(const SegmentPair& g) {
  return Params{0.0, clamp01(g.f / g.e)};
}

/// The second segment is a point: project it onto the first.
Params second_is_a_point(const SegmentPair& g, double c) {
  return Params{clamp01(-c / g.a), 0.0};
}

/// t of the point of the second segment's line closest to s, then both
/// clamped to the segments: a t outside [0, 1] is moved to the nearer end and
/// s recomputed for that end.
Params clamped_from_s(const SegmentPair& g, double b, double c, double s) {
  const double t = (b * s + g.f) / g.e;
  if (t < 0.0) {
    return Params{clamp01(-c / g.a), 0.0};
  }
  if (t > 1.0) {
    return Params{clamp01((b - c) / g.a), 1.0};
  }
  return Params{s, t};
}

/// Parallel segments: any s gives the same line distance; take s = 0 and let
/// the clamping find the closest pair of the actual segments.
Params parallel(const SegmentPair& g, double b, double c) {
  return clamped_from_s(g, b, c, 0.0);
}

/// Neither a point nor parallel: the closest points of the two lines, clamped.
Params general(const SegmentPair& g, double b, double c, double denom) {
  return clamped_from_s(g, b, c, clamp01((b * g.f - c * g.e) / denom));
}

/// Nearly parallel segments make the denominator cancel and s ill-conditioned.
/// The minimum lies either inside (where the closed form is accurate) or on
/// the border of [0,1]^2, where it is an end point's distance to the other
/// segment: keep the smallest of the five candidates, each an exact pair of
/// points on the two segments.
SegmentClosest nearest_of_closed_form_and_ends(const SegmentPair& g, SegmentClosest out) {
  const Eigen::Vector3d* ends[4][3] = {
      {&g.p1, &g.p2, &g.q2}, {&g.q1, &g.p2, &g.q2}, {&g.p2, &g.p1, &g.q1}, {&g.q2, &g.p1, &g.q1}};
  for (std::size_t i = 0U; i < 4U; ++i) {
    const Eigen::Vector3d& end = *ends[i][0];
    const Eigen::Vector3d other = closest_point_on_segment(end, *ends[i][1], *ends[i][2]);
    const double d = (other - end).norm();
    if (d < out.distance_m) {
      const bool end_on_first = i < 2U;
      const double s_end = i == 1U ? 1.0 : 0.0;
      const double t_end = i == 3U ? 1.0 : 0.0;
      out.c1 = end_on_first ? end : other;
      out.c2 = end_on_first ? other : end;
      out.s = end_on_first ? s_end : clamp01((other - g.p1).dot(g.d1) / g.a);
      out.t = end_on_first ? clamp01((other - g.p2).dot(g.d2) / g.e) : t_end;
      out.distance_m = d;
    }
  }
  return out;
}

}  // namespace

SegmentClosest closest_segment_segment(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1,
                                       const Eigen::Vector3d& p2, const Eigen::Vector3d& q2) {
  const SegmentPair g{p1, q1, p2, q2};
  if (g.first_is_point() && g.second_is_point()) {
    return closest_at(g, both_are_points());
  }
  if (g.first_is_point()) {
    return closest_at(g, first_is_a_point(g));
  }
  const double c = g.d1.dot(g.r);
  if (g.second_is_point()) {
    return closest_at(g, second_is_a_point(g, c));
  }
  const double b = g.d1.dot(g.d2);
  const double denom = g.a * g.e - b * b;  // >= 0; 0 when parallel
  const Params st = denom > 0.0 ? general(g, b, c, denom) : parallel(g, b, c);
  return nearest_of_closed_form_and_ends(g, closest_at(g, st));
}

Eigen::Vector3d closest_point_on_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= kDegenerateLength2_m2) {
    return a;
  }
  return a + ab * clamp01((p - a).dot(ab) / len2);
}

}  // namespace cha

/**
 * @file proximity.cpp
 * @brief Capsule support mapping for libccd and the MPR intersection query,
 * with a budget on the search so that every query ends, behind cheap tests
 * that settle the pairs far from the margin.
 *
 * Everything here works in libccd's double: the capsules are converted once
 * per query, and the cheap tests run on the converted values (channel B's
 * long double would cost more than the search it saves: x87 arithmetic).
 * Inputs are held to kMaxExtent_m, where rounding to double moves a point by
 * at most 6e-14 m, far inside MPR's own tolerance, so the tests and the
 * search judge the same shapes (and no product inside MPR can overflow).
 */
#include "channel_b/proximity.hpp"

#include <ccd/ccd.h>

#include <cmath>

namespace chb {
namespace {

/// libccd works in double; the capsule as libccd sees it, with the query's
/// count of support evaluations (libccd's MPR loops have no iteration limit).
struct CcdCapsule {
  ccd_vec3_t from;
  ccd_vec3_t to;
  ccd_real_t radius;
  unsigned long* support_calls;
};

/// Inside [0, kMaxExtent_m]; false for NaN too.
bool in_range(ccd_real_t x) {
  return x >= 0.0 && x <= kMaxExtent_m;
}

/// The converted value, or false when a coordinate is beyond kMaxExtent_m
/// (non-finite included: such a query is not trusted).
bool to_ccd(const Vec3& v, ccd_vec3_t& out) {
  out.v[0] = static_cast<ccd_real_t>(v.x);
  out.v[1] = static_cast<ccd_real_t>(v.y);
  out.v[2] = static_cast<ccd_real_t>(v.z);
  return in_range(std::fabs(out.v[0])) && in_range(std::fabs(out.v[1])) &&
         in_range(std::fabs(out.v[2]));
}

/// Both capsules as libccd sees them, b grown by the margin; false when a
/// coordinate, a radius or the margin is out of range (negative radius or
/// margin included).
bool to_ccd(const Capsule& a, const Capsule& b, real margin_m, unsigned long* calls, CcdCapsule& ca,
            CcdCapsule& cb) {
  const auto margin = static_cast<ccd_real_t>(margin_m);
  const auto radius_b = static_cast<ccd_real_t>(b.radius_m);
  ca = CcdCapsule{{}, {}, static_cast<ccd_real_t>(a.radius_m), calls};
  cb = CcdCapsule{{}, {}, radius_b + margin, calls};
  const bool points = to_ccd(a.from, ca.from) && to_ccd(a.to, ca.to) && to_ccd(b.from, cb.from) &&
                      to_ccd(b.to, cb.to);
  return points && in_range(ca.radius) && in_range(radius_b) && in_range(margin);
}

/// Support point of a capsule in direction dir: the farther end plus the
/// radius along dir. Once the query's budget is spent it answers a point far
/// behind dir instead, which makes every libccd loop stop with "no
/// intersection"; search() then sees the spent budget and does not trust
/// that answer.
void capsule_support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const auto* c = static_cast<const CcdCapsule*>(obj);
  const unsigned long calls = ++*c->support_calls;
  const ccd_real_t along_from = ccdVec3Dot(&c->from, dir);
  const ccd_real_t along_to = ccdVec3Dot(&c->to, dir);
  const ccd_vec3_t& end = along_to > along_from ? c->to : c->from;
  const ccd_real_t len = std::sqrt(ccdVec3Dot(dir, dir));
  ccd_real_t scale = len > 0.0 ? c->radius / len : 0.0;
  if (calls > 2UL * kSupportBudget) {
    scale = len > 0.0 ? -1e6 / len : 0.0;  // far behind the search direction
  }
  for (int i = 0; i < 3; ++i) {
    out->v[i] = end.v[i] + scale * dir->v[i];
  }
}

/// The capsule's centre (mid-segment): MPR's interior point.
void capsule_centre(const void* obj, ccd_vec3_t* out) {
  const auto* c = static_cast<const CcdCapsule*>(obj);
  for (int i = 0; i < 3; ++i) {
    out->v[i] = 0.5 * (c->from.v[i] + c->to.v[i]);
  }
}

/// The MPR search on converted capsules.
Proximity search(const CcdCapsule& ca, const CcdCapsule& cb, const unsigned long& calls) {
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = capsule_support;
  ccd.support2 = capsule_support;
  ccd.center1 = capsule_centre;
  ccd.center2 = capsule_centre;
  ccd.mpr_tolerance = kMprTolerance_m;
  if (ccdMPRIntersect(&ca, &cb, &ccd) != 0) {
    return Proximity::kWithin;
  }
  return calls > 2UL * kSupportBudget ? Proximity::kUndecided : Proximity::kClear;
}

/// The bounding boxes of a and b (each grown by its radius) are apart on axis i.
bool boxes_apart(const CcdCapsule& a, const CcdCapsule& b, int i) {
  const ccd_real_t a_lo = (a.from.v[i] < a.to.v[i] ? a.from.v[i] : a.to.v[i]) - a.radius;
  const ccd_real_t a_hi = (a.from.v[i] < a.to.v[i] ? a.to.v[i] : a.from.v[i]) + a.radius;
  const ccd_real_t b_lo = (b.from.v[i] < b.to.v[i] ? b.from.v[i] : b.to.v[i]) - b.radius;
  const ccd_real_t b_hi = (b.from.v[i] < b.to.v[i] ? b.to.v[i] : b.from.v[i]) + b.radius;
  return a_lo > b_hi || b_lo > a_hi;
}

/// Whether p is closer than sqrt(reach2) to the segment [from, to]; exactly
/// at it is not closer (every bound is inclusive: a capsule exactly at the
/// margin is clear). Off the ends the distance to the nearer end; between
/// them the distance to the line as |w x d|^2 < reach2 |d|^2: no division,
/// and no cancellation of two nearly equal terms (which |w|^2 |d|^2 - (w.d)^2
/// would suffer).
bool point_near_segment(const ccd_vec3_t& p, const ccd_vec3_t& from, const ccd_vec3_t& to,
                        ccd_real_t reach2) {
  ccd_vec3_t d;
  ccd_vec3_t w;
  ccdVec3Sub2(&d, &to, &from);
  ccdVec3Sub2(&w, &p, &from);
  const ccd_real_t along = ccdVec3Dot(&w, &d);
  if (along <= 0.0) {
    return ccdVec3Dot(&w, &w) < reach2;
  }
  const ccd_real_t dd = ccdVec3Dot(&d, &d);
  if (along >= dd) {
    return ccdVec3Dist2(&p, &to) < reach2;
  }
  ccd_vec3_t off;
  ccdVec3Cross(&off, &w, &d);
  return ccdVec3Dot(&off, &off) < reach2 * dd;
}

/// The cheap tests: true with @p out and @p by set when they settle the pair.
bool settled_without_search(const CcdCapsule& ca, const CcdCapsule& cb, Proximity& out,
                            SettledBy& by) {
  // Clear: the bounding boxes are apart on an axis (each box holds its capsule).
  if (boxes_apart(ca, cb, 0) || boxes_apart(ca, cb, 1) || boxes_apart(ca, cb, 2)) {
    out = Proximity::kClear;
    by = SettledBy::kBoxes;
    return true;
  }
  // Within: an end of one core segment is closer than both radii to the
  // other segment (b's radius holds the margin).
  const ccd_real_t reach = ca.radius + cb.radius;
  const ccd_real_t reach2 = reach * reach;
  if (point_near_segment(ca.from, cb.from, cb.to, reach2) ||
      point_near_segment(ca.to, cb.from, cb.to, reach2) ||
      point_near_segment(cb.from, ca.from, ca.to, reach2) ||
      point_near_segment(cb.to, ca.from, ca.to, reach2)) {
    out = Proximity::kWithin;
    by = SettledBy::kEnds;
    return true;
  }
  return false;
}

Proximity query(const Capsule& a, const Capsule& b, real margin_m, bool cheap_tests,
                SettledBy& by) {
  // Both shapes count into one budget: each MPR step asks each shape once.
  unsigned long calls = 0UL;
  CcdCapsule ca{};
  CcdCapsule cb{};
  by = SettledBy::kInput;
  if (!to_ccd(a, b, margin_m, &calls, ca, cb)) {
    return Proximity::kInvalid;
  }
  Proximity quick = Proximity::kUndecided;
  if (cheap_tests && settled_without_search(ca, cb, quick, by)) {
    return quick;
  }
  by = SettledBy::kSearch;
  return search(ca, cb, calls);
}

}  // namespace

Proximity capsules_within(const Capsule& a, const Capsule& b, real margin_m, SettledBy* by) {
  SettledBy path = SettledBy::kInput;
  const Proximity answer = query(a, b, margin_m, true, path);
  if (by != nullptr) {
    *by = path;
  }
  return answer;
}

Proximity mpr_within(const Capsule& a, const Capsule& b, real margin_m) {
  SettledBy path = SettledBy::kInput;
  return query(a, b, margin_m, false, path);
}

}  // namespace chb

/**
 * @file proximity.hpp
 * @brief Channel B's distance check: do two capsules come closer than a
 * margin? A yes/no test, no distance value: libccd's MPR (Minkowski portal
 * refinement) intersection test of the first capsule with the second
 * inflated by the margin, after two cheap tests that settle most pairs
 * without a search and can only give the right answer: bounding boxes apart
 * on an axis (clear), an end of one core segment closer than both radii plus
 * the margin to the other segment (within). On the benchmark's pool they settle
 * 85 % of the pairs; pairs near the threshold with interior closest points
 * go to the search (BENCHMARKS.md).
 *
 * Why MPR and not libccd's GJK: on curved shapes GJK's termination in libccd
 * 2.1 reports "no intersection" for penetrations of up to millimetres (seen
 * in 4 of 20,000 sphere-cap contacts 3 mm deep), which is the unsafe answer.
 * MPR with a boundary tolerance of 1e-9 m answers all 140,000 such contacts
 * from 1 nm to 3 mm deep right (tests/unit/test_proximity.cpp).
 * MPR keeps its portal on the stack (no allocation per call); the EPA
 * penetration depth, which allocates, is not used.
 */
#pragma once

#include "channel_b/vec.hpp"

namespace chb {

/// A capsule: the points within radius of the segment [from, to].
struct Capsule {
  Vec3 from{};
  Vec3 to{};
  real radius_m{0.0L};
};

/// Outcome of a proximity query.
enum class Proximity : unsigned char {
  kClear,      ///< further apart than the margin
  kWithin,     ///< closer than the margin (exactly at it is clear: the bound is inclusive)
  kInvalid,    ///< a coordinate, radius or margin out of range: treat as within
  kUndecided,  ///< the search budget ran out: treat as within
};

/// Which part of the query gave its answer (for the tests and the benchmark).
enum class SettledBy : unsigned char {
  kInput,   ///< the input check (kInvalid)
  kBoxes,   ///< bounding boxes apart on an axis (kClear)
  kEnds,    ///< an end of one core segment within reach of the other (kWithin)
  kSearch,  ///< the MPR search
};

/// Largest coordinate, radius and margin accepted [m]; beyond it (a cell is
/// a few metres) or below 0 for a radius or the margin, the query is kInvalid.
inline constexpr double kMaxExtent_m = 1000.0;

/// MPR's boundary tolerance: the answer may be "clear" for shapes that
/// overlap the margin by less than this [m].
inline constexpr double kMprTolerance_m = 1e-9;

/// Support evaluations allowed per query; MPR needs about 20 to 60 on capsules.
inline constexpr unsigned long kSupportBudget = 400UL;

/**
 * @brief Whether capsules @p a and @p b are within @p margin_m of each other,
 * i.e. whether a intersects b inflated by the margin. Anything but kClear
 * must be taken as "too close".
 * @param by when not nullptr, told which part of the query answered
 */
[[nodiscard]] Proximity capsules_within(const Capsule& a, const Capsule& b, real margin_m,
                                        SettledBy* by = nullptr);

/**
 * @brief The same question answered by the MPR search alone, without the
 * cheap tests; capsules_within() asks it for the pairs they do not settle.
 * Public so that the tests can hold the search itself to its contract.
 */
[[nodiscard]] Proximity mpr_within(const Capsule& a, const Capsule& b, real margin_m);

}  // namespace chb

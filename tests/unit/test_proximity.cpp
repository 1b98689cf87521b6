/**
 * @file test_proximity.cpp
 * @brief Channel B's capsule query: the MPR search alone and behind its
 * cheap tests, on contacts on the curved caps (where libccd's GJK fails),
 * random pairs a hair either side of the margin against a reference distance
 * computed here, separated and overlapping pairs, degenerate and bad input.
 */
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "channel_b/proximity.hpp"
#include "tests/support/cmocka.hpp"

namespace {

using chb::Capsule;
using chb::Proximity;
using chb::Vec3;

constexpr chb::real kMargin = 0.455L;

// The answers as ints, for assert_int_equal.
constexpr int kClearAnswer = static_cast<int>(Proximity::kClear);
constexpr int kWithinAnswer = static_cast<int>(Proximity::kWithin);
constexpr int kInvalidAnswer = static_cast<int>(Proximity::kInvalid);

int judged(const Capsule& a, const Capsule& b, chb::real margin) {
  return static_cast<int>(chb::capsules_within(a, b, margin));
}

/// A link whose end is the closest point to the top cap of a person capsule,
/// at distance (radii + margin - penetration) from the cap's centre.
struct CapContact {
  Capsule link;
  Capsule person;
};

CapContact cap_contact(std::mt19937& rng, double penetration_m) {
  std::uniform_real_distribution<double> u{-1.0, 1.0};
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double n2 = 0.0;
  do {
    x = u(rng);
    y = u(rng);
    z = std::fabs(u(rng));
    n2 = x * x + y * y + z * z;
  } while (n2 > 1.0 || n2 < 0.01 || z < 0.2 * std::sqrt(n2));
  const double n = std::sqrt(n2);
  x /= n;
  y /= n;
  z /= n;
  const Vec3 top{0.3L, -0.2L, 1.0L};
  const double reach = 0.05 + 0.2 + static_cast<double>(kMargin) - penetration_m;
  const auto ext = [](double v) { return static_cast<chb::real>(v); };
  const Vec3 end = top + ext(reach) * Vec3{ext(x), ext(y), ext(z)};
  // The link leaves its end away from the person, so the end is its closest point.
  const Vec3 away{ext(x + 0.3 * u(rng)), ext(y + 0.3 * u(rng)), ext(z + 0.3 * std::fabs(u(rng)))};
  return CapContact{Capsule{end, end + 0.3L * away, 0.05L},
                    Capsule{{top.x, top.y, 0.0L}, top, 0.2L}};
}

void cap_contacts_from_1_nm_to_3_mm_deep_are_all_within(void** /*state*/) {
  std::mt19937 rng{5U};
  int wrong_query = 0;
  int wrong_search = 0;
  for (const double pen : {1e-9, 1e-7, 1e-5, 1e-4, 3e-4, 1e-3, 3e-3}) {
    for (int i = 0; i < 20000; ++i) {
      const CapContact c = cap_contact(rng, pen);
      wrong_query += chb::capsules_within(c.link, c.person, kMargin) == Proximity::kClear ? 1 : 0;
      wrong_search += chb::mpr_within(c.link, c.person, kMargin) == Proximity::kClear ? 1 : 0;
    }
  }
  std::printf("cap contacts: %d (query) and %d (search alone) of 140000 answered clear\n",
              wrong_query, wrong_search);
  assert_int_equal(wrong_query, 0);
  assert_int_equal(wrong_search, 0);
}

/// Reference distance of two segments, with its own arithmetic (none of
/// either channel's): the distance from a point of [a0, a1] to [b0, b1]
/// (closed form) is convex along [a0, a1], so a golden-section search over it
/// finds the minimum. Every value it takes is a true point-pair distance, so
/// it can only overestimate (which would fail a test, never hide a miss).
struct P3 {
  long double v[3];
};

P3 p3(const Vec3& a) {
  return P3{{a.x, a.y, a.z}};
}

P3 lerp(const P3& a, const P3& b, long double t) {
  return P3{{a.v[0] + t * (b.v[0] - a.v[0]), a.v[1] + t * (b.v[1] - a.v[1]),
             a.v[2] + t * (b.v[2] - a.v[2])}};
}

long double inner(const P3& a0, const P3& a1, const P3& b0, const P3& b1) {
  long double sum = 0.0L;
  for (int i = 0; i < 3; ++i) {
    sum += (a1.v[i] - a0.v[i]) * (b1.v[i] - b0.v[i]);
  }
  return sum;
}

long double point_segment_distance(const P3& p, const P3& b0, const P3& b1) {
  const long double dd = inner(b0, b1, b0, b1);
  long double t = dd > 0.0L ? inner(b0, p, b0, b1) / dd : 0.0L;
  t = std::clamp(t, 0.0L, 1.0L);
  const P3 q = lerp(b0, b1, t);
  return std::sqrt(inner(q, p, q, p));
}

long double reference_distance(const Vec3& a0_in, const Vec3& a1_in, const Vec3& b0_in,
                               const Vec3& b1_in) {
  const P3 a0 = p3(a0_in);
  const P3 a1 = p3(a1_in);
  const P3 b0 = p3(b0_in);
  const P3 b1 = p3(b1_in);
  const auto at = [&](long double s) { return point_segment_distance(lerp(a0, a1, s), b0, b1); };
  const long double g = (std::sqrt(5.0L) - 1.0L) / 2.0L;
  long double lo = 0.0L;
  long double hi = 1.0L;
  for (int i = 0; i < 120; ++i) {
    const long double m1 = hi - g * (hi - lo);
    const long double m2 = lo + g * (hi - lo);
    if (at(m1) < at(m2)) {
      hi = m2;
    } else {
      lo = m1;
    }
  }
  return std::min({at(lo), at(hi), at(0.0L), at(1.0L)});
}

void random_pairs_a_hair_either_side_of_the_margin_are_judged_right(void** /*state*/) {
  std::mt19937 rng{7U};
  std::uniform_real_distribution<double> pos{-1.0, 1.0};
  std::uniform_real_distribution<double> rad{0.02, 0.3};
  std::uniform_real_distribution<double> decade{-7.0, -1.0};
  const auto point = [&] {
    return Vec3{static_cast<chb::real>(pos(rng)), static_cast<chb::real>(pos(rng)),
                static_cast<chb::real>(pos(rng))};
  };
  int pairs = 0;
  int wrong_query = 0;
  int wrong_search = 0;
  while (pairs < 50000) {
    const Capsule a{point(), point(), static_cast<chb::real>(rad(rng))};
    const Capsule b{point(), point(), static_cast<chb::real>(rad(rng))};
    const chb::real gap = reference_distance(a.from, a.to, b.from, b.to) - a.radius_m - b.radius_m;
    // The margin a hair (0.1 um to 10 cm) above or below the gap.
    const chb::real hair = static_cast<chb::real>(std::pow(10.0, decade(rng)));
    const bool within = (pairs % 2) == 0;
    const chb::real margin = within ? gap + hair : gap - hair;
    if (margin < 0.0L) {
      continue;
    }
    ++pairs;
    const Proximity expected = within ? Proximity::kWithin : Proximity::kClear;
    wrong_query += chb::capsules_within(a, b, margin) == expected ? 0 : 1;
    wrong_search += chb::mpr_within(a, b, margin) == expected ? 0 : 1;
  }
  std::printf("random pairs: %d (query) and %d (search alone) of %d judged wrong\n", wrong_query,
              wrong_search, pairs);
  assert_int_equal(wrong_query, 0);
  assert_int_equal(wrong_search, 0);
}

int answer(const Capsule& a, const Capsule& b, chb::real margin, chb::SettledBy expected_by) {
  chb::SettledBy by = chb::SettledBy::kInput;
  const Proximity p = chb::capsules_within(a, b, margin, &by);
  assert_int_equal(static_cast<int>(by), static_cast<int>(expected_by));
  return static_cast<int>(p);
}

void an_end_just_inside_the_reach_of_the_other_segment_is_within_without_a_search(
    void** /*state*/) {
  // The person's axis is x = y = 0; the link ends at x = radii + margin -+ 1e-7,
  // level with the axis' interior, and leaves away from it.
  const Capsule person{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 1.8L}, 0.25L};
  const chb::real reach = 0.25L + 0.1L + kMargin;
  const Capsule inside{{reach - 1e-7L, 0.0L, 1.0L}, {reach + 1.0L, 0.0L, 1.5L}, 0.1L};
  const Capsule outside{{reach + 1e-7L, 0.0L, 1.0L}, {reach + 1.0L, 0.0L, 1.5L}, 0.1L};
  assert_int_equal(answer(inside, person, kMargin, chb::SettledBy::kEnds), kWithinAnswer);
  assert_int_equal(answer(outside, person, kMargin, chb::SettledBy::kBoxes), kClearAnswer);
}

void boxes_apart_by_a_hair_on_one_axis_are_clear_without_a_search(void** /*state*/) {
  // Two spheres on the z axis: their boxes touch exactly at gap = margin.
  const Capsule low{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 0.0L}, 0.1L};
  const chb::real top = 0.1L + 0.2L + kMargin;
  const Capsule apart{{0.0L, 0.0L, top + 1e-7L}, {0.0L, 0.0L, top + 1e-7L}, 0.2L};
  const Capsule overlapping{{0.0L, 0.0L, top - 1e-7L}, {0.0L, 0.0L, top - 1e-7L}, 0.2L};
  assert_int_equal(answer(low, apart, kMargin, chb::SettledBy::kBoxes), kClearAnswer);
  assert_int_equal(answer(low, overlapping, kMargin, chb::SettledBy::kEnds), kWithinAnswer);
  // The same with the roles swapped (the margin grows the second capsule).
  const Capsule high_apart{{0.0L, 0.0L, top + 1e-7L}, {0.0L, 0.0L, top + 1e-7L}, 0.1L};
  const Capsule high_overlapping{{0.0L, 0.0L, top - 1e-7L}, {0.0L, 0.0L, top - 1e-7L}, 0.1L};
  const Capsule big_low{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 0.0L}, 0.2L};
  assert_int_equal(answer(high_apart, big_low, kMargin, chb::SettledBy::kBoxes), kClearAnswer);
  assert_int_equal(answer(high_overlapping, big_low, kMargin, chb::SettledBy::kEnds),
                   kWithinAnswer);
}

void spheres_exactly_at_the_margin_are_clear(void** /*state*/) {
  // Binary-exact numbers: gap 0.875 - 0.125 - 0.25 = 0.5 = the margin, which
  // passes (docs/CHECKS.md: every bound is inclusive).
  const Capsule low{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 0.0L}, 0.125L};
  const Capsule high{{0.0L, 0.0L, 0.875L}, {0.0L, 0.0L, 0.875L}, 0.25L};
  assert_int_equal(judged(low, high, 0.5L), kClearAnswer);
  assert_int_equal(judged(high, low, 0.5L), kClearAnswer);
}

void spheres_one_step_inside_the_margin_are_within(void** /*state*/) {
  // The margin one unit in the last place of the reach (0.875 m, in double)
  // larger: the gap is now short of it by the least the check can see.
  const Capsule low{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 0.0L}, 0.125L};
  const Capsule high{{0.0L, 0.0L, 0.875L}, {0.0L, 0.0L, 0.875L}, 0.25L};
  const chb::real margin = 0.5L + 0x1p-53L;
  assert_int_equal(judged(low, high, margin), kWithinAnswer);
  assert_int_equal(judged(high, low, margin), kWithinAnswer);
}

void random_pairs_whose_box_gap_is_their_distance_are_judged_right_on_every_axis(void** /*state*/) {
  // a's highest point along the axis is its end p, b's lowest its end q, and
  // q - p lies along the axis: the box gap is the true gap, so the box test
  // decides every "clear" pair here at a hair (0.1 um to 1 mm) from the margin.
  std::mt19937 rng{8U};
  std::uniform_real_distribution<double> pos{-1.0, 1.0};
  std::uniform_real_distribution<double> rad{0.02, 0.3};
  std::uniform_real_distribution<double> decade{-7.0, -3.0};
  std::uniform_real_distribution<double> gap_m{0.0, 1.0};
  const auto ext = [](double v) { return static_cast<chb::real>(v); };
  int wrong = 0;
  int by_boxes = 0;
  int clear_pairs = 0;
  for (int i = 0; i < 30000; ++i) {
    const int axis = i % 3;
    const bool a_below = ((i / 3) % 2) == 0;
    chb::real lo_end[3] = {ext(pos(rng)), ext(pos(rng)), ext(pos(rng))};
    chb::real lo_dir[3] = {ext(pos(rng)), ext(pos(rng)), ext(pos(rng))};
    chb::real hi_dir[3] = {ext(pos(rng)), ext(pos(rng)), ext(pos(rng))};
    lo_dir[axis] = -std::fabs(lo_dir[axis]);  // the lower capsule goes down from its end
    hi_dir[axis] = std::fabs(hi_dir[axis]);   // the upper one goes up from its end
    const chb::real r_lo = ext(rad(rng));
    const chb::real r_hi = ext(rad(rng));
    const chb::real centres = r_lo + r_hi + ext(gap_m(rng));
    chb::real hi_end[3] = {lo_end[0], lo_end[1], lo_end[2]};
    hi_end[axis] += centres;
    const Vec3 p{lo_end[0], lo_end[1], lo_end[2]};
    const Vec3 q{hi_end[0], hi_end[1], hi_end[2]};
    const Capsule lower{p, p + Vec3{lo_dir[0], lo_dir[1], lo_dir[2]}, r_lo};
    const Capsule upper{q, q + Vec3{hi_dir[0], hi_dir[1], hi_dir[2]}, r_hi};
    const chb::real gap = centres - r_lo - r_hi;
    const chb::real hair = ext(std::pow(10.0, decade(rng)));
    const bool within = ((i / 6) % 2) == 0;
    const chb::real margin = within ? gap + hair : gap - hair;
    if (margin < 0.0L) {
      continue;
    }
    const Capsule& first = a_below ? lower : upper;
    const Capsule& second = a_below ? upper : lower;
    chb::SettledBy by = chb::SettledBy::kInput;
    const Proximity got = chb::capsules_within(first, second, margin, &by);
    wrong += got == (within ? Proximity::kWithin : Proximity::kClear) ? 0 : 1;
    if (!within) {
      ++clear_pairs;
      by_boxes += by == chb::SettledBy::kBoxes ? 1 : 0;
    }
  }
  std::printf("box-gap pairs: %d judged wrong; %d of %d clear ones settled by the boxes\n", wrong,
              by_boxes, clear_pairs);
  assert_int_equal(wrong, 0);
  assert_int_equal(by_boxes, clear_pairs);
}

void overlapping_boxes_of_clear_diagonal_capsules_are_left_to_the_search(void** /*state*/) {
  // Two skew tilted diagonals whose boxes overlap on every axis and whose
  // ends are all > 1.4 m from the other segment: only the search can answer.
  // Their axes come 0.9 * 2 / sqrt(5) = 0.805 m close: a gap of 0.605 m.
  const Capsule a{{-1.0L, -1.0L, -0.5L}, {1.0L, 1.0L, 0.5L}, 0.1L};
  const Capsule b{{-1.0L, 1.0L, 1.4L}, {1.0L, -1.0L, 0.4L}, 0.1L};
  assert_int_equal(answer(a, b, 0.59L, chb::SettledBy::kSearch), kClearAnswer);
  assert_int_equal(answer(a, b, 0.62L, chb::SettledBy::kSearch), kWithinAnswer);
}

void cap_gaps_from_10_nm_up_are_all_clear(void** /*state*/) {
  std::mt19937 rng{6U};
  int wrong = 0;
  for (const double gap : {1e-8, 1e-6, 1e-4, 1e-2}) {
    for (int i = 0; i < 20000; ++i) {
      const CapContact c = cap_contact(rng, -gap);
      wrong += chb::capsules_within(c.link, c.person, kMargin) == Proximity::kClear ? 0 : 1;
    }
  }
  assert_int_equal(wrong, 0);
}

void side_by_side_capsules_are_judged_by_their_axis_distance(void** /*state*/) {
  const Capsule a{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 1.0L}, 0.1L};
  const Capsule b_far{{0.8L, 0.0L, 0.0L}, {0.8L, 0.0L, 1.0L}, 0.2L};   // gap 0.5
  const Capsule b_near{{0.7L, 0.0L, 0.0L}, {0.7L, 0.0L, 1.0L}, 0.2L};  // gap 0.4
  assert_int_equal(judged(a, b_far, kMargin), kClearAnswer);
  assert_int_equal(judged(a, b_near, kMargin), kWithinAnswer);
}

void a_zero_length_capsule_is_a_sphere(void** /*state*/) {
  const Capsule ball{{1.0L, 1.0L, 1.0L}, {1.0L, 1.0L, 1.0L}, 0.1L};
  const Capsule post{{0.0L, 1.0L, 0.0L}, {0.0L, 1.0L, 2.0L}, 0.1L};
  // Axis distance 1.0, radii 0.2: gap 0.8.
  assert_int_equal(judged(ball, post, 0.79L), kClearAnswer);
  assert_int_equal(judged(ball, post, 0.81L), kWithinAnswer);
}

void crossing_capsules_are_within(void** /*state*/) {
  const Capsule a{{-1.0L, 0.0L, 0.5L}, {1.0L, 0.0L, 0.5L}, 0.05L};
  const Capsule b{{0.0L, -1.0L, 0.0L}, {0.0L, 1.0L, 1.0L}, 0.05L};
  assert_int_equal(judged(a, b, 0.0L), kWithinAnswer);
}

void a_non_finite_input_is_invalid(void** /*state*/) {
  Capsule a{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 1.0L}, 0.1L};
  const Capsule b{{5.0L, 0.0L, 0.0L}, {5.0L, 0.0L, 1.0L}, 0.1L};
  a.to.y = std::numeric_limits<chb::real>::quiet_NaN();
  assert_int_equal(judged(a, b, kMargin), kInvalidAnswer);
  a.to.y = 0.0L;
  assert_int_equal(judged(a, b, std::numeric_limits<chb::real>::infinity()), kInvalidAnswer);
  assert_int_equal(judged(a, b, std::numeric_limits<chb::real>::quiet_NaN()), kInvalidAnswer);
  a.radius_m = std::numeric_limits<chb::real>::quiet_NaN();
  assert_int_equal(judged(a, b, kMargin), kInvalidAnswer);
}

void a_coordinate_beyond_the_accepted_extent_is_invalid(void** /*state*/) {
  // Finite in long double but not in double, and merely too large: far
  // outside any cell, where rounding and MPR's products are not trusted.
  const Capsule b{{5.0L, 0.0L, 0.0L}, {5.0L, 0.0L, 1.0L}, 0.1L};
  const Capsule huge{{1e400L, 0.0L, 0.0L}, {0.0L, 0.0L, 1.0L}, 0.1L};
  const Capsule far{{0.0L, 0.0L, 0.0L}, {0.0L, -1000.5L, 1.0L}, 0.1L};
  const Capsule edge{{0.0L, 0.0L, 0.0L}, {0.0L, -1000.0L, 1.0L}, 0.1L};
  assert_int_equal(judged(huge, b, kMargin), kInvalidAnswer);
  assert_int_equal(judged(far, b, kMargin), kInvalidAnswer);
  assert_int_equal(judged(edge, b, kMargin), kClearAnswer);
}

void a_negative_radius_or_margin_is_invalid(void** /*state*/) {
  const Capsule a{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 1.0L}, 0.1L};
  const Capsule b{{5.0L, 0.0L, 0.0L}, {5.0L, 0.0L, 1.0L}, 0.1L};
  const Capsule hollow{{5.0L, 0.0L, 0.0L}, {5.0L, 0.0L, 1.0L}, -0.1L};
  assert_int_equal(judged(a, b, -1e-9L), kInvalidAnswer);
  assert_int_equal(judged(a, hollow, kMargin), kInvalidAnswer);
  assert_int_equal(judged(hollow, a, kMargin), kInvalidAnswer);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(cap_contacts_from_1_nm_to_3_mm_deep_are_all_within),
      cmocka_unit_test(cap_gaps_from_10_nm_up_are_all_clear),
      cmocka_unit_test(random_pairs_a_hair_either_side_of_the_margin_are_judged_right),
      cmocka_unit_test(
          an_end_just_inside_the_reach_of_the_other_segment_is_within_without_a_search),
      cmocka_unit_test(boxes_apart_by_a_hair_on_one_axis_are_clear_without_a_search),
      cmocka_unit_test(spheres_exactly_at_the_margin_are_clear),
      cmocka_unit_test(spheres_one_step_inside_the_margin_are_within),
      cmocka_unit_test(random_pairs_whose_box_gap_is_their_distance_are_judged_right_on_every_axis),
      cmocka_unit_test(overlapping_boxes_of_clear_diagonal_capsules_are_left_to_the_search),
      cmocka_unit_test(side_by_side_capsules_are_judged_by_their_axis_distance),
      cmocka_unit_test(a_zero_length_capsule_is_a_sphere),
      cmocka_unit_test(crossing_capsules_are_within),
      cmocka_unit_test(a_non_finite_input_is_invalid),
      cmocka_unit_test(a_coordinate_beyond_the_accepted_extent_is_invalid),
      cmocka_unit_test(a_negative_radius_or_margin_is_invalid),
  };
  return cmocka_run_group_tests_name("channel B capsule query (cheap tests + MPR)", tests, nullptr,
                                     nullptr);
}

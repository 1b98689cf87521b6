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

/// Reference distance of two segments, independent of both channels: the
/// distance from a point of [a0, a1] to [b0, b1] (closed form) is convex
/// along [a0, a1], so a golden-section search over it finds the minimum.
chb::real point_segment_distance(const Vec3& p, const Vec3& b0, const Vec3& b1) {
  const Vec3 d = b1 - b0;
  const chb::real dd = chb::dot(d, d);
  chb::real t = dd > 0.0L ? chb::dot(p - b0, d) / dd : 0.0L;
  t = std::clamp(t, 0.0L, 1.0L);
  return chb::norm(p - (b0 + t * d));
}

chb::real reference_distance(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1) {
  const auto at = [&](chb::real s) { return point_segment_distance(a0 + s * (a1 - a0), b0, b1); };
  const chb::real g = (std::sqrt(5.0L) - 1.0L) / 2.0L;
  chb::real lo = 0.0L;
  chb::real hi = 1.0L;
  for (int i = 0; i < 120; ++i) {
    const chb::real m1 = hi - g * (hi - lo);
    const chb::real m2 = lo + g * (hi - lo);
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

void an_end_just_inside_the_reach_of_the_other_segment_is_within(void** /*state*/) {
  // The person's axis is x = y = 0; the link ends at x = radii + margin - 1e-7.
  const Capsule person{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 1.8L}, 0.25L};
  const chb::real reach = 0.25L + 0.1L + kMargin;
  const Capsule inside{{reach - 1e-7L, 0.0L, 1.0L}, {reach + 1.0L, 0.0L, 1.5L}, 0.1L};
  const Capsule outside{{reach + 1e-7L, 0.0L, 1.0L}, {reach + 1.0L, 0.0L, 1.5L}, 0.1L};
  assert_int_equal(static_cast<int>(chb::capsules_within(inside, person, kMargin)),
                   static_cast<int>(Proximity::kWithin));
  assert_int_equal(static_cast<int>(chb::capsules_within(outside, person, kMargin)),
                   static_cast<int>(Proximity::kClear));
}

void boxes_apart_by_a_hair_on_one_axis_are_clear_and_touching_boxes_are_within(void** /*state*/) {
  // Two spheres on the z axis: their boxes touch exactly at gap = margin.
  const Capsule low{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 0.0L}, 0.1L};
  const chb::real top = 0.1L + 0.2L + kMargin;
  const Capsule apart{{0.0L, 0.0L, top + 1e-7L}, {0.0L, 0.0L, top + 1e-7L}, 0.2L};
  const Capsule touching{{0.0L, 0.0L, top - 1e-7L}, {0.0L, 0.0L, top - 1e-7L}, 0.2L};
  assert_int_equal(static_cast<int>(chb::capsules_within(low, apart, kMargin)),
                   static_cast<int>(Proximity::kClear));
  assert_int_equal(static_cast<int>(chb::capsules_within(low, touching, kMargin)),
                   static_cast<int>(Proximity::kWithin));
  // The same with the roles swapped (the margin grows the second capsule).
  const Capsule high_apart{{0.0L, 0.0L, top + 1e-7L}, {0.0L, 0.0L, top + 1e-7L}, 0.1L};
  const Capsule high_touching{{0.0L, 0.0L, top - 1e-7L}, {0.0L, 0.0L, top - 1e-7L}, 0.1L};
  const Capsule big_low{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 0.0L}, 0.2L};
  assert_int_equal(static_cast<int>(chb::capsules_within(high_apart, big_low, kMargin)),
                   static_cast<int>(Proximity::kClear));
  assert_int_equal(static_cast<int>(chb::capsules_within(high_touching, big_low, kMargin)),
                   static_cast<int>(Proximity::kWithin));
}

void overlapping_boxes_of_clear_diagonal_capsules_are_left_to_the_search_and_clear(
    void** /*state*/) {
  // Two skew tilted diagonals whose boxes overlap on every axis and whose
  // ends are all > 1.4 m from the other segment: only the search can answer.
  // Their axes come 0.9 * 2 / sqrt(5) = 0.805 m close: a gap of 0.605 m.
  const Capsule a{{-1.0L, -1.0L, -0.5L}, {1.0L, 1.0L, 0.5L}, 0.1L};
  const Capsule b{{-1.0L, 1.0L, 1.4L}, {1.0L, -1.0L, 0.4L}, 0.1L};
  assert_int_equal(static_cast<int>(chb::capsules_within(a, b, 0.59L)),
                   static_cast<int>(Proximity::kClear));
  assert_int_equal(static_cast<int>(chb::capsules_within(a, b, 0.62L)),
                   static_cast<int>(Proximity::kWithin));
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
  assert_int_equal(static_cast<int>(chb::capsules_within(a, b_far, kMargin)),
                   static_cast<int>(Proximity::kClear));
  assert_int_equal(static_cast<int>(chb::capsules_within(a, b_near, kMargin)),
                   static_cast<int>(Proximity::kWithin));
}

void a_zero_length_capsule_is_a_sphere(void** /*state*/) {
  const Capsule ball{{1.0L, 1.0L, 1.0L}, {1.0L, 1.0L, 1.0L}, 0.1L};
  const Capsule post{{0.0L, 1.0L, 0.0L}, {0.0L, 1.0L, 2.0L}, 0.1L};
  // Axis distance 1.0, radii 0.2: gap 0.8.
  assert_int_equal(static_cast<int>(chb::capsules_within(ball, post, 0.79L)),
                   static_cast<int>(Proximity::kClear));
  assert_int_equal(static_cast<int>(chb::capsules_within(ball, post, 0.81L)),
                   static_cast<int>(Proximity::kWithin));
}

void crossing_capsules_are_within(void** /*state*/) {
  const Capsule a{{-1.0L, 0.0L, 0.5L}, {1.0L, 0.0L, 0.5L}, 0.05L};
  const Capsule b{{0.0L, -1.0L, 0.0L}, {0.0L, 1.0L, 1.0L}, 0.05L};
  assert_int_equal(static_cast<int>(chb::capsules_within(a, b, 0.0L)),
                   static_cast<int>(Proximity::kWithin));
}

void a_non_finite_input_is_invalid(void** /*state*/) {
  Capsule a{{0.0L, 0.0L, 0.0L}, {0.0L, 0.0L, 1.0L}, 0.1L};
  const Capsule b{{5.0L, 0.0L, 0.0L}, {5.0L, 0.0L, 1.0L}, 0.1L};
  a.to.y = std::numeric_limits<chb::real>::quiet_NaN();
  assert_int_equal(static_cast<int>(chb::capsules_within(a, b, kMargin)),
                   static_cast<int>(Proximity::kInvalid));
  a.to.y = 0.0L;
  assert_int_equal(
      static_cast<int>(chb::capsules_within(a, b, std::numeric_limits<chb::real>::infinity())),
      static_cast<int>(Proximity::kInvalid));
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(cap_contacts_from_1_nm_to_3_mm_deep_are_all_within),
      cmocka_unit_test(cap_gaps_from_10_nm_up_are_all_clear),
      cmocka_unit_test(random_pairs_a_hair_either_side_of_the_margin_are_judged_right),
      cmocka_unit_test(an_end_just_inside_the_reach_of_the_other_segment_is_within),
      cmocka_unit_test(boxes_apart_by_a_hair_on_one_axis_are_clear_and_touching_boxes_are_within),
      cmocka_unit_test(
          overlapping_boxes_of_clear_diagonal_capsules_are_left_to_the_search_and_clear),
      cmocka_unit_test(side_by_side_capsules_are_judged_by_their_axis_distance),
      cmocka_unit_test(a_zero_length_capsule_is_a_sphere),
      cmocka_unit_test(crossing_capsules_are_within),
      cmocka_unit_test(a_non_finite_input_is_invalid),
  };
  return cmocka_run_group_tests_name("channel B capsule query (cheap tests + MPR)", tests, nullptr,
                                     nullptr);
}

// 2D point validity against independent references: a brute-force minimum
// over a dense sampling of the viewcell (law-of-sines extents, acos angles)
// refined by golden-section search, the exact predicate at t(1 ± 1e-9),
// hand-computed values, and the 256-bit MPFR path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "geom/validity.h"
#include "geom/vec.h"
#include "validity_brute_force.h"

namespace {

using geom::kPi;
using geom::Vec2d;
using geom::Viewcell2;
using validity_bf::bf_angle;
using validity_bf::bf_error;
using validity_bf::bf_extent;
using validity_bf::bf_tv;
using validity_bf::kInf;

Vec2d rnd(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return {u(rng), u(rng)};
}

/// A random viewcell of kind k (0 point, 1 segment, 2 convex polygon, 3 two
/// segments), away from the box [-1,1]² where M is drawn.
Viewcell2 random_cell(std::mt19937_64& rng, int k) {
  std::uniform_real_distribution<double> u(0, 1);
  Vec2d c = rnd(rng, -1, 1);
  double ang = 2 * kPi * u(rng), dist = 2 + 4 * u(rng);
  Vec2d o{c[0] + dist * std::cos(ang), c[1] + dist * std::sin(ang)};
  switch (k) {
    case 0: return Viewcell2::point(o);
    case 1: return Viewcell2::segment(o, {o[0] + rnd(rng, -3, 3)[0], o[1] + rnd(rng, -3, 3)[1]});
    case 2: {
      std::vector<Vec2d> p;
      int n = 3 + int(u(rng) * 4);
      double r = 0.3 + u(rng), a0 = u(rng);
      for (int i = 0; i < n; ++i) {
        double a = a0 + 2 * kPi * (i + 0.3 * u(rng)) / n;
        p.push_back({o[0] + r * std::cos(a), o[1] + r * std::sin(a)});
      }
      return Viewcell2::polygon(p);
    }
    default: {
      Viewcell2 v = Viewcell2::segment(o, {o[0] + 1, o[1] - 2});
      v.segments.push_back({Vec2d{-o[0], -o[1]}, Vec2d{-o[0] + 2, -o[1] + 0.5}});
      return v;
    }
  }
}

/// The random extent query of `seed`: a viewcell of kind k, M ∈ [-1,1]²,
/// Θ ∈ [0.5°, 50.5°] and a unit direction d (drawn in that order).
struct ExtentCase {
  Viewcell2 cell;
  Vec2d m;
  double th;
  Vec2d d;
};
ExtentCase random_extent_case(uint64_t seed, int k) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  ExtentCase c{random_cell(rng, k), rnd(rng, -1, 1), 0, {}};
  c.th = (0.5 + 50 * u(rng)) * kPi / 180;
  const double g = 2 * kPi * u(rng);
  c.d = {std::cos(g), std::sin(g)};
  return c;
}

TEST(Validity2d, HandComputedLineAndPoint) {
  // Horizontal move above a line: the tangent circle gives t = 2 tan(Θ/2)·h,
  // the max viewpoint right below the middle of [M, S].
  const double th = 10 * kPi / 180;
  auto e = geom::validity_extent(Viewcell2::segment({-100, 0}, {100, 0}), {0, 2}, {1, 0}, th);
  ASSERT_TRUE(e.is_ok());
  ASSERT_TRUE(e->bounded);
  EXPECT_NEAR(e->t, 2 * std::tan(th / 2) * 2, 1e-14);
  EXPECT_NEAR(e->max_viewpoint[0], e->t / 2, 1e-13);
  EXPECT_NEAR(e->max_viewpoint[1], 0, 1e-14);
  // Single viewpoint below M moving sideways: tan Θ = t / h.
  auto p = geom::validity_extent(Viewcell2::point({0, 0}), {0, 3}, {1, 0}, th);
  ASSERT_TRUE(p.is_ok() && p->bounded);
  EXPECT_NEAR(p->t, 3 * std::tan(th), 1e-14);
  // Moving straight away from the single viewpoint never changes the angle.
  auto u = geom::validity_extent(Viewcell2::point({0, 0}), {0, 3}, {0, 1}, th);
  ASSERT_TRUE(u.is_ok());
  EXPECT_FALSE(u->bounded);
  // Straight towards it: the extent stops at the viewpoint.
  auto t = geom::validity_extent(Viewcell2::point({0, 0}), {0, 3}, {0, -1}, th);
  ASSERT_TRUE(t.is_ok() && t->bounded);
  EXPECT_NEAR(t->t, 3, 1e-14);
  // The error of a horizontal move seen from a point right below the middle.
  auto er = geom::simplification_error(Viewcell2::segment({-5, 0}, {5, 0}), {-1, 1}, {1, 1});
  ASSERT_TRUE(er.is_ok());
  EXPECT_NEAR(er->angle, kPi / 2, 1e-14);
  EXPECT_NEAR(er->max_viewpoint[0], 0, 1e-14);
}

TEST(Validity2d, ArgumentErrors) {
  EXPECT_FALSE(geom::validity_extent(Viewcell2{}, {0, 1}, {1, 0}, 0.1).is_ok());
  EXPECT_FALSE(geom::validity_extent(Viewcell2::point({0, 0}), {0, 1}, {0, 0}, 0.1).is_ok());
  EXPECT_FALSE(geom::validity_extent(Viewcell2::point({0, 0}), {0, 1}, {1, 0}, kPi / 2).is_ok());
  EXPECT_FALSE(geom::validity_extent(Viewcell2::point({0, 0}), {0, 1}, {1, 0}, 0).is_ok());
  EXPECT_EQ(geom::is_valid_exact(Viewcell2::point({0, 0}), {0, 1}, {1, 0}, -1).status().error(),
            geom::Error::kInvalidArgument);
}

TEST(Validity2d, ExtentsAgreeWithBruteForceAndExactPredicate) {
  int bounded = 0, unbounded = 0;
  for (int i = 0; i < 160; ++i) {
    const uint64_t seed = 1000 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto [cell, m, th, d] = random_extent_case(seed, i % 4);
    auto e = geom::validity_extent(cell, m, d, th);
    ASSERT_TRUE(e.is_ok()) << e.status().to_string();
    const double ref = bf_extent(cell, m, d, th);
    if (!std::isfinite(ref)) {
      EXPECT_FALSE(e->bounded) << e->t;
      ++unbounded;
      continue;
    }
    ++bounded;
    ASSERT_TRUE(e->bounded);
    EXPECT_NEAR(e->t, ref, 1e-9 * ref);
    // The max viewpoint fixes the extent: its own single-viewpoint extent.
    EXPECT_NEAR(bf_tv(m, e->max_viewpoint, d, th), e->t, 1e-8 * e->t);
    // Exact membership just inside and just outside.
    Vec2d in{m[0] + e->t * (1 - 1e-9) * d[0], m[1] + e->t * (1 - 1e-9) * d[1]};
    Vec2d out{m[0] + e->t * (1 + 1e-9) * d[0], m[1] + e->t * (1 + 1e-9) * d[1]};
    EXPECT_TRUE(*geom::is_valid_exact(cell, m, in, th));
    EXPECT_FALSE(*geom::is_valid_exact(cell, m, out, th));
  }
  EXPECT_GT(bounded, 100);
  EXPECT_GT(unbounded, 3);
}

TEST(Validity2d, ErrorAgreesWithBruteForceAndPredicate) {
  for (int i = 0; i < 120; ++i) {
    const uint64_t seed = 5000 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    Viewcell2 cell = random_cell(rng, i % 4);
    Vec2d m = rnd(rng, -1, 1), s = rnd(rng, -1.5, 1.5);
    auto e = geom::simplification_error(cell, m, s);
    ASSERT_TRUE(e.is_ok());
    const double ref = bf_error(cell, m, s);
    EXPECT_NEAR(e->angle, ref, 1e-9 * ref);
    EXPECT_NEAR(bf_angle(m, s, e->max_viewpoint), e->angle, 1e-9 * e->angle);
    // The exact predicate at bounds just above / below the error.
    if (e->angle < 1.5) {
      EXPECT_TRUE(*geom::is_valid_exact(cell, m, s, e->angle * (1 + 1e-9)));
      if (e->angle > 1e-6) {
        EXPECT_FALSE(*geom::is_valid_exact(cell, m, s, e->angle * (1 - 1e-9)));
      }
    }
  }
}

TEST(Validity2d, DegenerateConventions) {
  Viewcell2 seg = Viewcell2::segment({0, 0}, {4, 0});
  const double th = 0.2;
  // M on the viewcell: extent 0; S = M valid; S ≠ M on the viewcell invalid.
  auto e = geom::validity_extent(seg, {1, 0}, {0, 1}, th);
  ASSERT_TRUE(e.is_ok() && e->bounded);
  EXPECT_EQ(e->t, 0);
  EXPECT_TRUE(*geom::is_valid_exact(seg, {1, 1}, {1, 1}, th));
  EXPECT_FALSE(*geom::is_valid_exact(seg, {1, 1}, {2, 0}, th));
  EXPECT_FALSE(*geom::is_valid_exact(seg, {1, 1}, {1, -1}, th));  // [M,S] crosses the viewcell
  EXPECT_NEAR(geom::simplification_error(seg, {1, 1}, {1, -1})->angle, kPi, 0);
  // Inside a filled polygon: extent 0, error π.
  Viewcell2 sq = Viewcell2::polygon({{0, 0}, {2, 0}, {2, 2}, {0, 2}});
  EXPECT_EQ(geom::validity_extent(sq, {1, 1}, {1, 0}, th)->t, 0);
  EXPECT_FALSE(*geom::is_valid_exact(sq, {1, 1}, {1.5, 1}, th));
  EXPECT_FALSE(*geom::is_valid_exact(sq, {3, 1}, {1.5, 1}, th));
}

TEST(Validity2d, LineMaxViewpointClassification) {
  int contour = 0, interior = 0, none = 0;
  for (int i = 0; i < 200; ++i) {
    const uint64_t seed = 9000 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    Vec2d a = rnd(rng, -3, 3), b = rnd(rng, -3, 3), m = rnd(rng, -3, 3);
    const double th = (1 + 60 * u(rng)) * kPi / 180, g = 2 * kPi * u(rng);
    Vec2d d{std::cos(g), std::sin(g)};
    auto r = geom::line_max_viewpoints(a, b, m, d, th);
    ASSERT_TRUE(r.is_ok());
    for (const auto& c : *r) {
      if (c.kind == geom::LineMaxViewpoint::Kind::kNone) {
        ++none;
        continue;
      }
      Vec2d s{m[0] + c.t * d[0], m[1] + c.t * d[1]};
      const double ang = bf_angle(m, s, c.viewpoint);
      if (c.kind == geom::LineMaxViewpoint::Kind::kContour) {
        ++contour;
        EXPECT_NEAR(ang, th, 1e-8);
      } else {
        ++interior;
        EXPECT_NEAR(ang, kPi - th, 1e-8);
      }
    }
    // The line's own extent is the smaller contour t (brute force over a long segment).
    double best = kInf;
    for (const auto& c : *r)
      if (c.kind == geom::LineMaxViewpoint::Kind::kContour) best = std::min(best, c.t);
    Vec2d u2{(b[0] - a[0]) * 1e3, (b[1] - a[1]) * 1e3};
    auto e =
        geom::validity_extent(Viewcell2::segment({a[0] - u2[0], a[1] - u2[1]}, {a[0] + u2[0], a[1] + u2[1]}), m, d, th);
    ASSERT_TRUE(e->bounded);
    EXPECT_NEAR(e->t, best, 1e-9 * best);
  }
  EXPECT_GT(contour, 200);
  EXPECT_GT(interior, 20);
}

TEST(Validity2d, MpfrPathAgreesWithDouble) {
  geom::ValidityOptions mp;
  mp.max_rel_error = 0;  // always MPFR
  for (int i = 0; i < 60; ++i) {
    const uint64_t seed = 13000 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto [cell, m, th, d] = random_extent_case(seed, i % 4);
    auto a = geom::validity_extent(cell, m, d, th);
    auto b = geom::validity_extent(cell, m, d, th, mp);
    ASSERT_EQ(a->bounded, b->bounded);
    if (a->t != 0) {
      EXPECT_EQ(b->precision_bits, 256);  // t = 0: M inside a polygon, exact
    }
    if (a->bounded) {
      EXPECT_NEAR(a->t, b->t, 1e-13 * b->t);
    }
  }
}

TEST(Validity2d, SampledRegionIsConvexAndStarShaped) {
  auto r = geom::sample_region(Viewcell2::segment({-2, 0}, {2, 0}), {0.5, 1}, 0.15, 90);
  ASSERT_TRUE(r.is_ok());
  ASSERT_EQ(r->size(), 90u);
  for (const auto& s : *r) ASSERT_TRUE(s.extent.bounded);
  // Convexity: consecutive boundary points turn the same way.
  auto pt = [&](size_t k) {
    const auto& s = (*r)[k % r->size()];
    return Vec2d{0.5 + s.extent.t * std::cos(s.angle), 1 + s.extent.t * std::sin(s.angle)};
  };
  for (size_t k = 0; k < r->size(); ++k) {
    Vec2d a = pt(k), b = pt(k + 1), c = pt(k + 2);
    EXPECT_GE((b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]), -1e-12);
  }
}

}  // namespace

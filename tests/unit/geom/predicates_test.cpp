// geom/predicates.h against exact rational arithmetic (CGAL's Gmpq through
// Exact_predicates_exact_constructions_kernel): random points, points within
// a few ulps of a line or plane (where the double filter must hand over),
// huge, tiny and subnormal coordinates (overflow and underflow of the
// filter's products), and the segment–triangle predicate's degenerate cases.
#include "geom/predicates.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace {

using geom::Vec2d;
using geom::Vec3d;
using KE = CGAL::Exact_predicates_exact_constructions_kernel;

int exact2(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  const auto o = CGAL::orientation(KE::Point_2(a[0], a[1]), KE::Point_2(b[0], b[1]), KE::Point_2(c[0], c[1]));
  return o == CGAL::POSITIVE ? 1 : o == CGAL::NEGATIVE ? -1 : 0;
}
int exact3(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  auto p = [](const Vec3d& v) { return KE::Point_3(v[0], v[1], v[2]); };
  const auto o = CGAL::orientation(p(a), p(b), p(c), p(d));
  return o == CGAL::POSITIVE ? 1 : o == CGAL::NEGATIVE ? -1 : 0;
}

// Small integers times 2^e: every coordinate, difference and combination
// below is exact, so ties are real ties.
double lattice(std::mt19937_64& rng, int e) { return std::ldexp(double(int(rng() % 17) - 8), e); }

TEST(Predicates, Orient2dMatchesExactArithmetic) {
  int ties = 0;
  for (int e : {0, -500, 500, -1060, 960}) {  // -1060: subnormal differences; 960: overflowing products
    for (int i = 0; i < 4000; ++i) {
      std::mt19937_64 rng(uint64_t(i) * 7919 + uint64_t(e + 2000));
      SCOPED_TRACE("seed " + std::to_string(i) + " exponent " + std::to_string(e));
      const Vec2d a{lattice(rng, e), lattice(rng, e)}, b{lattice(rng, e), lattice(rng, e)};
      Vec2d c{lattice(rng, e), lattice(rng, e)};
      if (i % 2 == 0) {  // on the line through a and b, then nudged by a few ulps (or not)
        const double t = double(int(rng() % 9) - 4) / 2;
        c = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])};
        const int k = int(rng() % 5) - 2;
        for (int j = 0; j < std::abs(k); ++j) c[1] = std::nextafter(c[1], k > 0 ? INFINITY : -INFINITY);
      }
      const int x = exact2(a, b, c);
      ASSERT_EQ(geom::orient2d(a, b, c), x);
      ASSERT_EQ(geom::orient2d(b, c, a), x);
      ASSERT_EQ(geom::orient2d(b, a, c), -x);
      ASSERT_EQ(geom::collinear(a, b, c), x == 0);
      ties += x == 0;
    }
  }
  EXPECT_GT(ties, 1000);  // exact ties, which only the exact path can report as 0
  // Random doubles near a line: the double determinant is rounded, and wrong
  // in sign where the filter must hand over.
  for (int i = 0; i < 20000; ++i) {
    std::mt19937_64 rng(uint64_t(i) + 99);
    SCOPED_TRACE("near-line seed " + std::to_string(i));
    std::uniform_real_distribution<double> U(-1, 1);
    const Vec2d a{U(rng), U(rng)}, b{U(rng), U(rng)};
    const double t = U(rng) * 3;
    Vec2d c{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])};
    const int k = int(rng() % 5) - 2;
    for (int j = 0; j < std::abs(k); ++j) c[0] = std::nextafter(c[0], k > 0 ? INFINITY : -INFINITY);
    ASSERT_EQ(geom::orient2d(a, b, c), exact2(a, b, c));
  }
  EXPECT_EQ(geom::orient2d({0, 0}, {4e-320, 0}, {0, 4e-320}), 1);
  EXPECT_EQ(geom::orient2d({-1e200, -1e200}, {1e200, -1e200}, {0, 1e200}), 1);
}

TEST(Predicates, Orient3dMatchesExactArithmetic) {
  int ties = 0;
  for (int e : {0, -400, 400, -1060, 700}) {
    for (int i = 0; i < 3000; ++i) {
      std::mt19937_64 rng(uint64_t(i) * 104729 + uint64_t(e + 2000));
      SCOPED_TRACE("seed " + std::to_string(i) + " exponent " + std::to_string(e));
      auto r3 = [&] { return Vec3d{lattice(rng, e), lattice(rng, e), lattice(rng, e)}; };
      const Vec3d a = r3(), b = r3(), c = r3();
      Vec3d d = r3();
      if (i % 2 == 0) {  // on the plane through a, b, c, then nudged by a few ulps (or not)
        const double s = double(int(rng() % 9) - 4) / 2, t = double(int(rng() % 9) - 4) / 2;
        for (int k = 0; k < 3; ++k) d[k] = a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]);
        const int kk = int(rng() % 5) - 2;
        for (int j = 0; j < std::abs(kk); ++j) d[2] = std::nextafter(d[2], kk > 0 ? INFINITY : -INFINITY);
      }
      const int x = exact3(a, b, c, d);
      ASSERT_EQ(geom::orient3d(a, b, c, d), x);
      ASSERT_EQ(geom::orient3d(b, a, c, d), -x);
      ASSERT_EQ(geom::coplanar(a, b, c, d), x == 0);
      ties += x == 0;
    }
  }
  EXPECT_GT(ties, 1000);
  // A point one ulp above an exactly representable plane.
  EXPECT_EQ(geom::orient3d({0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {0.25, 0.75, 1}), 0);
  EXPECT_EQ(geom::orient3d({0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {0.25, 0.75, std::nextafter(1.0, 2.0)}), 1);
  EXPECT_EQ(geom::orient3d({0, 0, 0}, {3e-320, 0, 0}, {0, 3e-320, 0}, {0, 0, 3e-320}), 1);
}

TEST(Predicates, CollinearAndSegmentTriangle) {
  EXPECT_TRUE(geom::collinear(Vec3d{0, 0, 0}, Vec3d{1, 1, 1}, Vec3d{3, 3, 3}));
  EXPECT_FALSE(geom::collinear(Vec3d{0, 0, 0}, Vec3d{1, 1, 1}, Vec3d{3, 3, std::nextafter(3.0, 4.0)}));
  const Vec3d a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  // Through the interior, through an edge, through a vertex, touching at an endpoint, missing by an ulp.
  EXPECT_TRUE(geom::segment_meets_triangle({0.2, 0.2, -1}, {0.2, 0.2, 1}, a, b, c));
  EXPECT_TRUE(geom::segment_meets_triangle({0.5, 0.5, -1}, {0.5, 0.5, 1}, a, b, c));
  EXPECT_TRUE(geom::segment_meets_triangle({0, 0, -1}, {0, 0, 1}, a, b, c));
  EXPECT_TRUE(geom::segment_meets_triangle({0.2, 0.2, 0}, {0.2, 0.2, 1}, a, b, c));
  EXPECT_FALSE(
      geom::segment_meets_triangle({0.5, std::nextafter(0.5, 1.0), -1}, {0.5, std::nextafter(0.5, 1.0), 1}, a, b, c));
  EXPECT_FALSE(geom::segment_meets_triangle({0.2, 0.2, std::nextafter(0.0, 1.0)}, {0.2, 0.2, 1}, a, b, c));
  // Coplanar segment crossing the triangle; a degenerate (collinear) triangle is its segment; a point segment.
  EXPECT_TRUE(geom::segment_meets_triangle({-1, 0.1, 0}, {2, 0.1, 0}, a, b, c));
  EXPECT_TRUE(geom::segment_meets_triangle({0.5, -1, 0}, {0.5, 1, 0}, a, b, {2, 0, 0}));
  EXPECT_FALSE(geom::segment_meets_triangle({0.5, 0.1, -1}, {0.5, 0.1, 1}, a, b, {2, 0, 0}));
  EXPECT_TRUE(geom::segment_meets_triangle({0.1, 0.1, 0}, {0.1, 0.1, 0}, a, b, c));
  EXPECT_FALSE(geom::segment_meets_triangle({0.1, 0.1, 1e-300}, {0.1, 0.1, 1e-300}, a, b, c));
}

}  // namespace

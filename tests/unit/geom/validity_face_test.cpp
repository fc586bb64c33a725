// Face validity in 2D against a brute force (dense sampling of the face, each
// point's extent by dense sampling of the viewcell with the law of sines,
// both refined by golden-section search) and the exact point predicate on
// the projected face points; plus the pathology of fig. 5.21 (vertex checks
// are not enough).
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
using geom::lerp;
using geom::Vec2d;
using geom::Viewcell2;
using validity_bf::bf_extent;
using validity_bf::bf_min;
using validity_bf::kInf;

/// min over the face of ⟨P, n⟩ + t(P): the highest valid offset (300
/// samples and 80 refinement steps, on the face and on each viewcell edge).
double bf_upper(const Viewcell2& cell, const Vec2d& a, const Vec2d& b, const Vec2d& n, double theta) {
  return bf_min(
      [&](double al) {
        Vec2d p = lerp(a, b, al);
        return geom::dot(p, n) + bf_extent(cell, p, n, theta, 300, 80);
      },
      300, 80);
}

Vec2d project(const Vec2d& p, const Vec2d& n, double o) {
  const double k = o - geom::dot(p, n);
  return geom::add(p, geom::scale(n, k));
}

/// Every sampled face point projected on the line ⟨X,n⟩ = o is valid (exact).
bool all_valid(const Viewcell2& cell, const Vec2d& a, const Vec2d& b, const Vec2d& n, double o, double theta) {
  for (int i = 0; i <= 100; ++i) {
    Vec2d p = lerp(a, b, i / 100.0);
    if (!*geom::is_valid_exact(cell, p, project(p, n, o), theta)) return false;
  }
  return true;
}

TEST(ValidityFace, AgreesWithBruteForceAndExactPredicate) {
  int checked = 0;
  for (int i = 0; i < 24; ++i) {
    const uint64_t seed = 300 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    Viewcell2 cell = (i % 3 == 0)
                         ? Viewcell2::point({u(rng) * 4 - 2, -1 - u(rng)})
                         : Viewcell2::segment({-3 * u(rng) - 0.5, -1 - u(rng)}, {3 * u(rng) + 0.5, -1 - u(rng)});
    if (i % 3 == 2) cell.segments.push_back({Vec2d{-4, -3}, Vec2d{-2, 3}});
    Vec2d a{u(rng) * 4 - 2, 1 + u(rng) * 2}, b{u(rng) * 4 - 2, 1 + u(rng) * 2};
    double g = kPi / 2 + (u(rng) - 0.5) * 1.2;  // mostly upwards
    Vec2d n{std::cos(g), std::sin(g)};
    const double th = (1 + 20 * u(rng)) * kPi / 180;
    auto r = geom::face_validity(cell, a, b, n, th);
    ASSERT_TRUE(r.is_ok()) << r.status().to_string();
    const double ref_up = bf_upper(cell, a, b, n, th);
    const double ref_lo = -bf_upper(cell, a, b, {-n[0], -n[1]}, th);
    if (std::isfinite(ref_up)) {
      EXPECT_NEAR(r->upper, ref_up, 1e-9 * std::max(1.0, std::fabs(ref_up)));
    } else {
      EXPECT_EQ(r->upper, kInf);
    }
    if (std::isfinite(ref_lo)) {
      EXPECT_NEAR(r->lower, ref_lo, 1e-9 * std::max(1.0, std::fabs(ref_lo)));
    } else {
      EXPECT_EQ(r->lower, -kInf);
    }
    // The whole face stays valid just inside the offsets; just outside, the
    // point that fixes the offset is invalid.
    if (std::isfinite(r->upper) && std::isfinite(r->lower) && r->upper - r->lower > 1e-6) {
      ++checked;
      EXPECT_TRUE(all_valid(cell, a, b, n, r->upper - 1e-9, th));
      EXPECT_TRUE(all_valid(cell, a, b, n, r->lower + 1e-9, th));
      Vec2d pu = lerp(a, b, r->upper_alpha), pl = lerp(a, b, r->lower_alpha);
      EXPECT_FALSE(*geom::is_valid_exact(cell, pu, project(pu, n, r->upper + 1e-7), th));
      EXPECT_FALSE(*geom::is_valid_exact(cell, pl, project(pl, n, r->lower - 1e-7), th));
    }
  }
  EXPECT_GT(checked, 10);
}

// Fig. 5.21's lesson: checking the vertices is not enough. A long face right
// above a viewpoint: its endpoints can move far, but the points seen nearly
// straight on cannot, and a plane valid for both vertices breaks the face.
TEST(ValidityFace, Fig521VertexChecksAreNotEnough) {
  const double th = 5 * kPi / 180;
  Viewcell2 cell = Viewcell2::segment({-0.2, 0}, {0.2, 0});
  Vec2d a{-10, 1}, b{10, 1}, n{0, 1};
  auto r = geom::face_validity(cell, a, b, n, th);
  ASSERT_TRUE(r.is_ok());
  auto ea = geom::validity_extent(cell, a, n, th), eb = geom::validity_extent(cell, b, n, th);
  const double vertex_upper = std::min(1 + ea->t, 1 + eb->t);
  EXPECT_LT(r->upper, vertex_upper - 0.4);
  EXPECT_NEAR(r->upper, bf_upper(cell, a, b, n, th), 1e-9);
  const double o = 0.5 * (r->upper + vertex_upper);
  EXPECT_TRUE(*geom::is_valid_exact(cell, a, project(a, n, o), th));
  EXPECT_TRUE(*geom::is_valid_exact(cell, b, project(b, n, o), th));
  Vec2d p = lerp(a, b, r->upper_alpha);
  EXPECT_FALSE(*geom::is_valid_exact(cell, p, project(p, n, o), th));
  EXPECT_GT(r->upper_alpha, 0.01);
  EXPECT_LT(r->upper_alpha, 0.99);
}

// The excluded cases of the thesis' parametrization: a face parallel to the
// projection (vertical, cos γ = 0: it projects to one point) and a face
// nearly so; and a face crossing the viewcell's line.
TEST(ValidityFace, VerticalAndCrossingFaces) {
  const double th = 3 * kPi / 180;
  Viewcell2 cell = Viewcell2::segment({-1, 0}, {1, 0});
  for (double tilt : {0.0, 1e-9, 1e-4}) {
    SCOPED_TRACE("tilt " + std::to_string(tilt));
    Vec2d a{3, 1}, b{3 + tilt, 1.5}, n{0, 1};
    auto r = geom::face_validity(cell, a, b, n, th);
    ASSERT_TRUE(r.is_ok());
    EXPECT_NEAR(r->upper, bf_upper(cell, a, b, n, th), 1e-9);
    EXPECT_NEAR(r->lower, -bf_upper(cell, a, b, {0, -1}, th), 1e-9);
    EXPECT_TRUE(r->empty());  // [1, 1.5] cannot collapse to one point under 3°
  }
  // A face crossing the viewcell: the crossing point cannot move.
  auto r = geom::face_validity(cell, {0.5, -1}, {0.5, 1}, {1, 0}, th);
  ASSERT_TRUE(r.is_ok());
  EXPECT_NEAR(r->upper, 0.5, 1e-12);
  EXPECT_NEAR(r->lower, 0.5, 1e-12);
}

}  // namespace

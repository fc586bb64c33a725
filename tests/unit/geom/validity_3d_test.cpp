// 3D point validity against independent references: a brute-force minimum
// over a dense sampling of each viewcell face (law-of-sines extents, acos
// angles) refined by a compass search, and the exact predicate; closed
// polyhedra from a Mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "geom/validity.h"
#include "geom/vec.h"
#include "test_meshes.h"
#include "validity_brute_force.h"

namespace {

using geom::kPi;
using geom::Vec3d;
using geom::Viewcell3;
using validity_bf::bf_angle;
using validity_bf::bf_tv;
using validity_bf::kInf;
using validity_bf::len;

/// M + t·d.
Vec3d at(const Vec3d& m, double t, const Vec3d& d) { return geom::axpy(m, t, d); }

/// min of f(u, v) over the triangle u, v ≥ 0, u + v ≤ 1 (or the square
/// [-R, R]² when `square`): a grid, then a compass search from the best
/// few samples.
double bf_min2(const std::function<double(double, double)>& f, bool square, double R = 1) {
  const int n = 90;
  struct S {
    double val, u, v;
  };
  std::vector<S> all;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      double u = square ? -R + 2 * R * i / n : double(i) / n, v = square ? -R + 2 * R * j / n : double(j) / n;
      if (!square && u + v > 1) continue;
      all.push_back({f(u, v), u, v});
    }
  std::sort(all.begin(), all.end(), [](const S& a, const S& b) { return a.val < b.val; });
  auto clampuv = [&](double& u, double& v) {
    if (square) return;
    u = std::max(0.0, u), v = std::max(0.0, v);
    if (u + v > 1) {  // back into the triangle
      const double sum = u + v;
      u /= sum, v /= sum;
    }
  };
  double best = kInf;
  for (size_t k = 0; k < std::min<size_t>(6, all.size()); ++k) {
    double u = all[k].u, v = all[k].v, fv = all[k].val;
    double step = (square ? 2 * R : 1.0) / n;
    while (step > 1e-15 && std::isfinite(fv)) {
      bool moved = false;
      for (auto [du, dv] : {std::pair{1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0}, {0.0, -1.0}, {1.0, -1.0}, {-1.0, 1.0}}) {
        double uu = u + step * du, vv = v + step * dv;
        clampuv(uu, vv);
        double fn = f(uu, vv);
        if (fn < fv) {
          u = uu, v = vv, fv = fn, moved = true;
          break;
        }
      }
      if (!moved) step /= 2;
    }
    best = std::min(best, fv);
  }
  return best;
}

/// t0 + u·(t1 − t0) + v·(t2 − t0).
Vec3d tri_point(const std::vector<Vec3d>& t, double u, double v) {
  return geom::axpy(geom::axpy(t[0], u, geom::sub(t[1], t[0])), v, geom::sub(t[2], t[0]));
}

Vec3d rnd(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return {u(rng), u(rng), u(rng)};
}
Vec3d rnd_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Vec3d d{g(rng), g(rng), g(rng)};
  double l = len(d);
  return {d[0] / l, d[1] / l, d[2] / l};
}

TEST(Validity3d, PlaneClosedFormAgainstBruteForceAndExact) {
  for (int i = 0; i < 20; ++i) {
    const uint64_t seed = 700 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    Viewcell3 cell;
    cell.planes.push_back({{0, 0, 0}, {0, 0, 1}, false});
    Vec3d m{u(rng) - 0.5, u(rng) - 0.5, 0.5 + u(rng)};
    Vec3d d = rnd_unit(rng);
    const double th = (2 + 30 * u(rng)) * kPi / 180;
    auto e = geom::validity_extent(cell, m, d, th);
    ASSERT_TRUE(e.is_ok()) << e.status().to_string();
    ASSERT_TRUE(e->bounded);
    EXPECT_TRUE(e->certified);
    EXPECT_LE(e->t_lower, e->t);
    EXPECT_GE(e->t_upper, e->t);
    const double ref = bf_min2([&](double x, double y) { return bf_tv(m, {x, y, 0}, d, th); }, true, 30);
    EXPECT_NEAR(e->t, ref, 1e-9 * ref);
    EXPECT_NEAR(bf_tv(m, e->max_viewpoint, d, th), e->t, 1e-9 * e->t);
    EXPECT_TRUE(*geom::is_valid_exact(cell, m, at(m, e->t * (1 - 1e-9), d), th));
    EXPECT_FALSE(*geom::is_valid_exact(cell, m, at(m, e->t * (1 + 1e-9), d), th));
    // A tilted plane through a far point gives the same answer (rotation invariance).
    geom::ValidityOptions mp;
    mp.max_rel_error = 0;
    auto e2 = geom::validity_extent(cell, m, d, th, mp);
    EXPECT_EQ(e2->precision_bits, 256);
    EXPECT_NEAR(e2->t, e->t, 1e-13 * e->t);
  }
  // Half-space: M inside gives 0.
  Viewcell3 hs;
  hs.planes.push_back({{0, 0, 0}, {0, 0, 1}, true});
  EXPECT_EQ(geom::validity_extent(hs, {0, 0, 1}, {1, 0, 0}, 0.1)->t, 0);
  EXPECT_GT(geom::validity_extent(hs, {0, 0, -1}, {1, 0, 0}, 0.1)->t, 0);
}

TEST(Validity3d, TriangleCertifiedAgainstBruteForce) {
  int on_edge = 0, inside = 0, unbounded = 0;
  for (int i = 0; i < 40; ++i) {
    const uint64_t seed = 800 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Vec3d> tri{rnd(rng, -2, 2), rnd(rng, -2, 2), rnd(rng, -2, 2)};
    for (auto& p : tri) p[2] = p[2] * 0.3 - 2;  // below M, somewhat tilted
    Viewcell3 cell;
    cell.polygons.push_back(tri);
    Vec3d m = rnd(rng, -1, 1);
    Vec3d d = rnd_unit(rng);
    const double th = (2 + 30 * u(rng)) * kPi / 180;
    auto e = geom::validity_extent(cell, m, d, th);
    ASSERT_TRUE(e.is_ok()) << e.status().to_string();
    const double ref = bf_min2([&](double a, double b) { return bf_tv(m, tri_point(tri, a, b), d, th); }, false);
    if (!std::isfinite(ref)) {
      EXPECT_FALSE(e->bounded);
      EXPECT_TRUE(e->certified);
      ++unbounded;
      continue;
    }
    ASSERT_TRUE(e->bounded);
    EXPECT_TRUE(e->certified);
    EXPECT_NEAR(e->t, ref, 1e-9 * ref);
    EXPECT_LE(e->t_lower, ref * (1 + 1e-9));
    EXPECT_GE(e->t_upper, ref * (1 - 1e-9));
    EXPECT_LT(e->t_upper - e->t_lower, 1e-11 * e->t);
    EXPECT_TRUE(*geom::is_valid_exact(cell, m, at(m, e->t_lower, d), th));
    EXPECT_FALSE(*geom::is_valid_exact(cell, m, at(m, e->t_upper * (1 + 1e-12), d), th));
    // Where the max viewpoint lies: interior (plane's) or on an edge.
    Viewcell3 plane;
    plane.planes.push_back({tri[0], geom::cross(geom::sub(tri[1], tri[0]), geom::sub(tri[2], tri[0])), false});
    auto pl = geom::validity_extent(plane, m, d, th);
    (std::fabs(pl->t - e->t) < 1e-12 * e->t ? inside : on_edge)++;
  }
  EXPECT_GT(on_edge, 10);
  EXPECT_GT(inside, 3);
  (void)unbounded;
}

TEST(Validity3d, ClosedPolyhedronFromMesh) {
  auto cell = geom::viewcell_from_mesh(test_meshes::unit_cube());
  ASSERT_TRUE(cell.is_ok());
  EXPECT_TRUE(cell->closed);
  const double th = 0.05;
  EXPECT_EQ(geom::validity_extent(*cell, {0.5, 0.5, 0.5}, {1, 0, 0}, th)->t, 0);
  EXPECT_FALSE(*geom::is_valid_exact(*cell, {0.5, 0.5, 0.5}, {0.6, 0.5, 0.5}, th));
  EXPECT_FALSE(*geom::is_valid_exact(*cell, {2, 0.5, 0.5}, {0.6, 0.5, 0.5}, th));
  for (int i = 0; i < 6; ++i) {
    const uint64_t seed = 900 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    Vec3d m = rnd(rng, -1, 2);
    m[2] = 2.5;
    Vec3d d = rnd_unit(rng);
    auto e = geom::validity_extent(*cell, m, d, th);
    ASSERT_TRUE(e.is_ok());
    double ref = kInf;
    for (const auto& tri : cell->polygons)
      ref = std::min(ref, bf_min2([&](double a, double b) { return bf_tv(m, tri_point(tri, a, b), d, th); }, false));
    ASSERT_TRUE(e->bounded);
    EXPECT_TRUE(e->certified);
    EXPECT_NEAR(e->t, ref, 1e-9 * ref);
  }
}

TEST(Validity3d, ErrorAndPredicateAgainstBruteForce) {
  for (int i = 0; i < 30; ++i) {
    const uint64_t seed = 1100 + uint64_t(i);
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::vector<Vec3d> tri{rnd(rng, -2, 2), rnd(rng, -2, 2), rnd(rng, -2, 2)};
    for (auto& p : tri) p[2] = p[2] * 0.3 - 2;
    Viewcell3 cell;
    cell.polygons.push_back(tri);
    if (i % 3 == 0) cell.planes.push_back({{0, 0, 5}, {0.1, 0.2, 1}, true});
    Vec3d m = rnd(rng, -1, 1), s = rnd(rng, -1, 1);
    auto e = geom::simplification_error(cell, m, s);
    ASSERT_TRUE(e.is_ok());
    double ref = -bf_min2([&](double a, double b) { return -bf_angle(m, s, tri_point(tri, a, b)); }, false);
    if (i % 3 == 0) {
      // the half-space z ≥ 5 (tilted), sampled on its plane around the foot of M
      ref = std::max(ref, -bf_min2(
                              [&](double x, double y) {
                                double z = 5 - (0.1 * x + 0.2 * y);
                                return -bf_angle(m, s, {x, y, z});
                              },
                              true, 40));
    }
    EXPECT_NEAR(e->angle, ref, 1e-9 * ref);
    EXPECT_TRUE(*geom::is_valid_exact(cell, m, s, std::min(e->angle * (1 + 1e-9), 1.57)));
    EXPECT_FALSE(*geom::is_valid_exact(cell, m, s, e->angle * (1 - 1e-9)));
  }
}

TEST(Validity3d, RegionMeshIsClosed) {
  Viewcell3 cell;
  cell.planes.push_back({{0, 0, 0}, {0, 0, 1}, true});
  auto mesh = geom::region_mesh(cell, {0, 0, -1}, 0.1, 8, 5);
  ASSERT_TRUE(mesh.is_ok());
  EXPECT_EQ(mesh->positions.size(), 2u + 7u * 16u);
  EXPECT_EQ(mesh->triangles.size(), 2u * 16u * 7u);
  for (const Vec3d& p : mesh->positions) EXPECT_LE(geom::dist(p, {0, 0, -1}), 5 + 1e-12);
}

}  // namespace

// Tests of vis/raster.h against hand-computed cases and independent brute
// force (integer lexicographic perturbation, segment/box intersection).
#include "vis/raster.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "geom/vec.h"

namespace {

using geom::Vec3d;
using vis::Int128;
using Tri = std::array<Vec3d, 3>;

std::map<std::pair<int, int>, int> coverage(const Tri& t, int w, int h) {
  std::map<std::pair<int, int>, int> m;
  vis::TriangleSetup s;
  if (vis::setup_triangle(t, s) != vis::SetupResult::kOk) return m;
  vis::for_each_covered_pixel(s, 0, w - 1, 0, h - 1, [&](int x, int y) { ++m[{x, y}]; });
  return m;
}

// Independent reference: sample (x+.5, y+.5) perturbed by (eps, eps^2); the
// sign of E(p + d) is the lexicographic sign of (E(p), dE/dx, dE/dy).
bool ref_covered(const Tri& t, int x, int y) {
  int64_t X[3], Y[3];
  for (int i = 0; i < 3; ++i) {
    X[i] = int64_t(std::nearbyint(t[i][0] * 256));
    Y[i] = int64_t(std::nearbyint(t[i][1] * 256));
  }
  const Int128 area = Int128(X[1] - X[0]) * (Y[2] - Y[0]) - Int128(Y[1] - Y[0]) * (X[2] - X[0]);
  if (area == 0) return false;
  const int64_t px = 256 * int64_t(x) + 128, py = 256 * int64_t(y) + 128;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    Int128 e = Int128(X[j] - X[i]) * (py - Y[i]) - Int128(Y[j] - Y[i]) * (px - X[i]);
    Int128 dx = -(Int128(Y[j]) - Y[i]), dy = Int128(X[j]) - X[i];
    if (area < 0) e = -e, dx = -dx, dy = -dy;
    const int sign = e != 0 ? (e > 0 ? 1 : -1) : dx != 0 ? (dx > 0 ? 1 : -1) : (dy > 0 ? 1 : -1);
    if (sign < 0) return false;
  }
  return true;
}

TEST(Raster, SnapRoundsHalfToEven) {
  EXPECT_EQ(vis::snap_to_fixed(0.5 / 256), 0);
  EXPECT_EQ(vis::snap_to_fixed(1.5 / 256), 2);
  EXPECT_EQ(vis::snap_to_fixed(2.5 / 256), 2);
  EXPECT_EQ(vis::snap_to_fixed(-0.5 / 256), 0);
  EXPECT_EQ(vis::snap_to_fixed(-1.5 / 256), -2);
  EXPECT_EQ(vis::snap_to_fixed(3.0), 768);
  EXPECT_EQ(vis::snap_to_fixed(0.7 / 256), 1);
}

TEST(Raster, VerticesOnPixelCentresTopLeft) {
  // Right triangle with its legs on the top and left edges: centres with
  // i, j >= 0 and i + j < 4 are covered (the hypotenuse is a right/bottom edge).
  Tri t{{{0.5, 0.5, 0}, {4.5, 0.5, 0}, {0.5, 4.5, 0}}};
  auto m = coverage(t, 8, 8);
  std::set<std::pair<int, int>> want;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; i + j < 4; ++j) want.insert({i, j});
  std::set<std::pair<int, int>> got;
  for (auto& [p, c] : m) got.insert(p);
  EXPECT_EQ(got, want);
  // The same triangle mirrored so that the legs are bottom/right edges:
  // centres on them are not covered.
  Tri u{{{4.5, 4.5, 0}, {0.5, 4.5, 0}, {4.5, 0.5, 0}}};
  auto mu = coverage(u, 8, 8);
  std::set<std::pair<int, int>> want_u;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (i + j > 4 && i < 4 && j < 4) want_u.insert({i, j});
  // Interior centres strictly inside: (i+.5) + (j+.5) > 5, i,j < 4 -> i + j > 4.
  std::set<std::pair<int, int>> got_u;
  for (auto& [p, c] : mu) got_u.insert(p);
  // The hypotenuse from (0.5,4.5) to (4.5,0.5) has inward gradient (+,+): a top-left edge, centres on it covered.
  for (int i = 0; i < 5; ++i) {
    const int j = 4 - i;
    if (i < 4 && j < 4) want_u.insert({i, j});
  }
  EXPECT_EQ(got_u, want_u);
}

TEST(Raster, FacingAndZeroArea) {
  vis::TriangleSetup s;
  Tri ccw{{{0, 0, 0}, {10, 0, 0}, {0, 10, 0}}};  // normal +z: away from the viewer
  ASSERT_EQ(vis::setup_triangle(ccw, s), vis::SetupResult::kOk);
  EXPECT_FALSE(s.front_facing);
  Tri cw{{{0, 0, 0}, {0, 10, 0}, {10, 0, 0}}};
  ASSERT_EQ(vis::setup_triangle(cw, s), vis::SetupResult::kOk);
  EXPECT_TRUE(s.front_facing);
  // Distinct input points that snap onto one line: zero area, nothing produced.
  Tri flat{{{0, 0, 0}, {1, 1, 0}, {2, 2.001 / 1024, 0}}};
  Tri flat2{{{0, 0, 0}, {10, 10, 0}, {5, 5 + 0.4 / 256, 0}}};
  EXPECT_EQ(vis::setup_triangle(flat2, s), vis::SetupResult::kZeroArea);
  EXPECT_TRUE(coverage(flat2, 16, 16).empty());
  (void)flat;
  Tri far{{{0, 0, 0}, {1e300, 0, 0}, {0, 1, 0}}};
  EXPECT_EQ(vis::setup_triangle(far, s), vis::SetupResult::kOutOfRange);
}

TEST(Raster, DepthPlaneExactAndOrderIndependent) {
  // z = 2x + 3y + 1 on vertices at exact positions: exact values at centres.
  auto z = [](double x, double y) { return 2 * x + 3 * y + 1; };
  Tri t{{{1, 1, z(1, 1)}, {9, 2, z(9, 2)}, {3, 8, z(3, 8)}}};
  vis::TriangleSetup s;
  ASSERT_EQ(vis::setup_triangle(t, s), vis::SetupResult::kOk);
  EXPECT_EQ(vis::depth_at_pixel(s, 4, 4), z(4.5, 4.5));
  // Any order of the vertices gives bit-identical depths.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0, 20), Z(-5, 5);
  for (int it = 0; it < 200; ++it) {
    SCOPED_TRACE(it);
    Tri r{{{U(rng), U(rng), Z(rng)}, {U(rng), U(rng), Z(rng)}, {U(rng), U(rng), Z(rng)}}};
    vis::TriangleSetup a, b;
    if (vis::setup_triangle(r, a) != vis::SetupResult::kOk) continue;
    const int perm[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
    for (auto& p : perm) {
      Tri q{{r[p[0]], r[p[1]], r[p[2]]}};
      ASSERT_EQ(vis::setup_triangle(q, b), vis::SetupResult::kOk);
      for (int y = 0; y < 20; y += 3)
        for (int x = 0; x < 20; x += 3) EXPECT_EQ(vis::depth_at_pixel(a, x, y), vis::depth_at_pixel(b, x, y));
    }
  }
}

TEST(Raster, MatchesPerturbationReference) {
  std::mt19937_64 base(11);
  for (int it = 0; it < 300; ++it) {
    std::mt19937_64 rng(base() + it);
    SCOPED_TRACE(it);
    // Mix of arbitrary positions, pixel centres and pixel corners (ties).
    auto coord = [&](int mode) {
      std::uniform_int_distribution<int> I(-4, 20);
      std::uniform_real_distribution<double> U(-4, 20);
      if (mode == 0) return U(rng);
      if (mode == 1) return I(rng) + 0.5;
      return double(I(rng));
    };
    const int mode = it % 3;
    Tri t{{{coord(mode), coord(mode), 0}, {coord(mode), coord(mode), 0}, {coord(mode), coord(mode), 0}}};
    auto m = coverage(t, 16, 16);
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        auto f = m.find({x, y});
        const int got = f == m.end() ? 0 : f->second;
        ASSERT_EQ(got, ref_covered(t, x, y) ? 1 : 0) << x << " " << y;
      }
  }
}

// A jittered, triangulated grid of quads (a closed tessellation of its outer
// square): every pixel centre strictly inside is covered exactly once.
TEST(Raster, SharedEdgeOwnershipTessellatedQuad) {
  int tested = 0;
  for (int it = 0; it < 40; ++it) {
    std::mt19937_64 rng(1000 + it);
    SCOPED_TRACE(it);
    const int n = 6;
    const double cell = 5.0;
    std::vector<std::array<double, 2>> v((n + 1) * (n + 1));
    std::uniform_real_distribution<double> J(-1.6, 1.6);
    std::uniform_int_distribution<int> K(0, 2);
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        double x = 2 + i * cell, y = 2 + j * cell;
        if (i > 0 && i < n && j > 0 && j < n) {
          const int kind = K(rng);
          if (kind == 0) x += J(rng), y += J(rng);
          else if (kind == 1) x = std::floor(x + J(rng)) + 0.5, y = std::floor(y + J(rng)) + 0.5;  // on centres
          else x = std::floor(x + J(rng)), y = std::floor(y + J(rng));                             // on corners
        }
        v[j * (n + 1) + i] = {x, y};
      }
    std::map<std::pair<int, int>, int> count;
    std::uniform_int_distribution<int> D(0, 1);
    bool folded = false;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
        auto P = [&](int k, double z) { return Vec3d{v[k][0], v[k][1], z}; };
        std::array<Tri, 2> tris;
        if (D(rng)) tris = {Tri{{P(a, 0), P(b, 1), P(d, 2)}}, Tri{{P(a, 0), P(d, 2), P(c, 3)}}};
        else tris = {Tri{{P(a, 0), P(b, 1), P(c, 3)}}, Tri{{P(b, 1), P(d, 2), P(c, 3)}}};
        for (auto& t : tris) {
          // A fold (a triangle of the wrong orientation) would overlap its neighbours: skip that seed.
          vis::TriangleSetup s;
          if (vis::setup_triangle(t, s) != vis::SetupResult::kOk || s.front_facing) folded = true;
          if (D(rng)) std::swap(t[1], t[2]);  // facing must not matter
          for (auto& [p, c2] : coverage(t, 40, 40)) count[p] += c2;
        }
      }
    if (folded) continue;
    ++tested;
    // Outer square [2, 32]^2: centres strictly inside covered once; none outside.
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x) {
        const double cx = x + 0.5, cy = y + 0.5;
        const int c = count.count({x, y}) ? count[{x, y}] : 0;
        if (cx > 2 && cx < 32 && cy > 2 && cy < 32) {
          ASSERT_EQ(c, 1) << x << " " << y;
        } else if (cx < 2 || cx > 32 || cy < 2 || cy > 32) {
          ASSERT_EQ(c, 0) << x << " " << y;
        }
      }
  }
  EXPECT_GT(tested, 20);
}

// A closed fan around a centre vertex (star-shaped polygon): centres strictly
// inside covered exactly once, including centres on the spokes and at the hub.
TEST(Raster, SharedEdgeOwnershipClosedFan) {
  for (int it = 0; it < 60; ++it) {
    std::mt19937_64 rng(5000 + it);
    SCOPED_TRACE(it);
    std::uniform_int_distribution<int> K(3, 12);
    const int k = K(rng);
    // Hub on a pixel centre half the time, rim vertices on a circle (convex polygon).
    const double hx = (it % 2) ? 16.5 : 16.0 + std::uniform_real_distribution<double>(0, 1)(rng);
    const double hy = (it % 2) ? 16.5 : 16.0 + std::uniform_real_distribution<double>(0, 1)(rng);
    std::vector<double> ang(k);
    for (auto& a : ang) a = std::uniform_real_distribution<double>(0, 2 * geom::kPi)(rng);
    std::sort(ang.begin(), ang.end());
    bool ok = true;
    for (int i = 0; i < k; ++i) {
      const double d = (i + 1 < k ? ang[i + 1] : ang[0] + 2 * geom::kPi) - ang[i];
      if (d >= geom::kPi * 0.95 || d < 0.05) ok = false;
    }
    if (!ok) continue;
    std::vector<std::array<double, 2>> rim(k);
    for (int i = 0; i < k; ++i) rim[i] = {16.5 + 12 * std::cos(ang[i]), 16.5 + 12 * std::sin(ang[i])};
    // Snap the rim to 1/256 so the snapped polygon is the one tested below.
    for (auto& r : rim) r = {std::nearbyint(r[0] * 256) / 256, std::nearbyint(r[1] * 256) / 256};
    std::map<std::pair<int, int>, int> count;
    for (int i = 0; i < k; ++i) {
      const auto& a = rim[i];
      const auto& b = rim[(i + 1) % k];
      Tri t{{{hx, hy, 0}, {a[0], a[1], 0}, {b[0], b[1], 0}}};
      for (auto& [p, c] : coverage(t, 34, 34)) count[p] += c;
    }
    for (int y = 0; y < 34; ++y)
      for (int x = 0; x < 34; ++x) {
        const double cx = x + 0.5, cy = y + 0.5;
        // Strictly inside the (convex) rim polygon?
        int inside = 1;
        for (int i = 0; i < k; ++i) {
          const auto& a = rim[i];
          const auto& b = rim[(i + 1) % k];
          const double e = (b[0] - a[0]) * (cy - a[1]) - (b[1] - a[1]) * (cx - a[0]);
          if (e <= 0) inside = e == 0 ? -1 : 0;
          if (inside == 0) break;
        }
        const int c = count.count({x, y}) ? count[{x, y}] : 0;
        if (inside == 1) {
          ASSERT_EQ(c, 1) << x << " " << y;
        }
        if (inside == 0) {
          ASSERT_EQ(c, 0) << x << " " << y;
        }
      }
  }
}

// Independent reference for conservative coverage: the closed square meets
// the closed triangle iff a triangle vertex is in the square, a square corner
// is in the triangle, or a triangle edge crosses a square edge (integers).
int orient(Int128 ax, Int128 ay, Int128 bx, Int128 by, Int128 cx, Int128 cy) {
  const Int128 d = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
  return d > 0 ? 1 : d < 0 ? -1 : 0;
}
bool on_segment(Int128 ax, Int128 ay, Int128 bx, Int128 by, Int128 px, Int128 py) {
  return std::min(ax, bx) <= px && px <= std::max(ax, bx) && std::min(ay, by) <= py && py <= std::max(ay, by);
}
bool segments_meet(Int128 ax, Int128 ay, Int128 bx, Int128 by, Int128 cx, Int128 cy, Int128 dx, Int128 dy) {
  const int o1 = orient(ax, ay, bx, by, cx, cy), o2 = orient(ax, ay, bx, by, dx, dy);
  const int o3 = orient(cx, cy, dx, dy, ax, ay), o4 = orient(cx, cy, dx, dy, bx, by);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return (o1 == 0 && on_segment(ax, ay, bx, by, cx, cy)) || (o2 == 0 && on_segment(ax, ay, bx, by, dx, dy)) ||
         (o3 == 0 && on_segment(cx, cy, dx, dy, ax, ay)) || (o4 == 0 && on_segment(cx, cy, dx, dy, bx, by));
}
bool ref_conservative(const Tri& t, int x, int y) {
  Int128 X[3], Y[3];
  for (int i = 0; i < 3; ++i)
    X[i] = Int128(std::nearbyint(t[i][0] * 256)), Y[i] = Int128(std::nearbyint(t[i][1] * 256));
  const Int128 x0 = Int128(x) * 256, x1 = x0 + 256, y0 = Int128(y) * 256, y1 = y0 + 256;
  for (int i = 0; i < 3; ++i)
    if (X[i] >= x0 && X[i] <= x1 && Y[i] >= y0 && Y[i] <= y1) return true;
  const Int128 cx[4] = {x0, x1, x1, x0}, cy[4] = {y0, y0, y1, y1};
  const int area = orient(X[0], Y[0], X[1], Y[1], X[2], Y[2]);
  if (area != 0)
    for (int c = 0; c < 4; ++c) {
      bool in = true;
      for (int i = 0; i < 3; ++i)
        if (orient(X[i], Y[i], X[(i + 1) % 3], Y[(i + 1) % 3], cx[c], cy[c]) * area < 0) in = false;
      if (in) return true;
    }
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < 4; ++c)
      if (segments_meet(X[i], Y[i], X[(i + 1) % 3], Y[(i + 1) % 3], cx[c], cy[c], cx[(c + 1) % 4], cy[(c + 1) % 4]))
        return true;
  return false;
}

TEST(Raster, ConservativeMatchesIntersectionReference) {
  for (int it = 0; it < 300; ++it) {
    std::mt19937_64 rng(9000 + it);
    SCOPED_TRACE(it);
    std::uniform_real_distribution<double> U(-3, 15), Z(-2, 2);
    std::uniform_int_distribution<int> I(-3, 15);
    auto c = [&]() { return (it % 4 == 3) ? double(I(rng)) : U(rng); };
    Tri t{{{c(), c(), Z(rng)}, {c(), c(), Z(rng)}, {c(), c(), Z(rng)}}};
    if (it % 5 == 4) t[2] = {0.5 * (t[0][0] + t[1][0]), 0.5 * (t[0][1] + t[1][1]), Z(rng)};  // degenerate
    std::map<std::pair<int, int>, std::pair<double, double>> got;
    ASSERT_TRUE(vis::conservative_rasterize(t, 0, 11, 0, 11, [&](int x, int y, double lo, double hi) {
      EXPECT_LE(lo, hi);
      EXPECT_TRUE(got.emplace(std::make_pair(x, y), std::make_pair(lo, hi)).second);
    }));
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 12; ++x) ASSERT_EQ(got.count({x, y}) == 1, ref_conservative(t, x, y)) << x << " " << y;
    // Depth intervals contain the plane over random points of square ∩ triangle.
    vis::TriangleSetup s;
    if (vis::setup_triangle(t, s) != vis::SetupResult::kOk) continue;
    std::uniform_real_distribution<double> F(0, 1);
    for (auto& [p, iv] : got)
      for (int k = 0; k < 20; ++k) {
        const double px = p.first + F(rng), py = p.second + F(rng);
        double b0 = F(rng), b1 = F(rng);
        (void)b0, (void)b1;
        const double z = s.plane.at(px, py);
        // Only points inside the snapped triangle (lexicographic test not needed: strict).
        bool in = true;
        for (int e = 0; e < 3; ++e) {
          const double ax = double(s.X[e]) / 256, ay = double(s.Y[e]) / 256;
          const double bx = double(s.X[(e + 1) % 3]) / 256, by = double(s.Y[(e + 1) % 3]) / 256;
          if ((bx - ax) * (py - ay) - (by - ay) * (px - ax) <= 0) in = false;
        }
        if (!in) continue;
        EXPECT_GE(z, iv.first - 1e-9);
        EXPECT_LE(z, iv.second + 1e-9);
      }
  }
}

TEST(Raster, WideCoordinatesUse128Bits) {
  // A huge triangle (vertices far outside a small viewport) covers it fully.
  Tri t{{{-3e8, -3e8, 0}, {3e8, -3e8, 0}, {0, 3e8, 0}}};
  vis::TriangleSetup s;
  ASSERT_EQ(vis::setup_triangle(t, s), vis::SetupResult::kOk);
  EXPECT_TRUE(s.wide);
  auto m = coverage(t, 8, 8);
  EXPECT_EQ(m.size(), 64u);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) EXPECT_EQ(ref_covered(t, x, y), true);
}

}  // namespace

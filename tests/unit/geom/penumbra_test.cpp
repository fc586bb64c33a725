// Unit tests of geom/penumbra.h against brute force: sampled projections of
// light points through occluder points (independent long-double
// construction), brute-force hulls and support functions, cone generators
// of the projected ellipses, and segment-triangle tests for the umbra.
#include "geom/penumbra.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "geom/vec.h"

namespace {

using geom::Vec2d;
using geom::Vec3d;
using LD = long double;

Vec3d v3(double x, double y, double z) { return {x, y, z}; }

// Projection of p from s onto the frame's plane, in frame coordinates,
// computed in long double by a ray-plane intersection (independent of the
// library's (x, y, h) affine form). False when the ray does not reach it.
bool project(const geom::PlaneFrame& f, const Vec3d& s, const Vec3d& p, Vec2d* out) {
  LD n[3] = {f.normal[0], f.normal[1], f.normal[2]};
  LD hs = 0, hp = 0;
  for (int k = 0; k < 3; ++k) {
    hs += (LD(s[k]) - f.origin[k]) * n[k];
    hp += (LD(p[k]) - f.origin[k]) * n[k];
  }
  if (!(hs > hp) || hp < 0) return false;
  const LD t = hs / (hs - hp);  // X = s + t (p - s)
  LD x[3];
  for (int k = 0; k < 3; ++k) x[k] = s[k] + t * (LD(p[k]) - s[k]) - f.origin[k];
  (*out)[0] = double(x[0] * f.u[0] + x[1] * f.u[1] + x[2] * f.u[2]);
  (*out)[1] = double(x[0] * f.v[0] + x[1] * f.v[1] + x[2] * f.v[2]);
  return true;
}

// t0 + a·(t1 − t0) + b·(t2 − t0).
Vec3d lerp3(const std::array<Vec3d, 3>& t, double a, double b) {
  return geom::axpy(geom::axpy(t[0], a, geom::sub(t[1], t[0])), b, geom::sub(t[2], t[0]));
}

Vec3d random_in_triangle(const std::array<Vec3d, 3>& t, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  double a = U(rng), b = U(rng);
  if (a + b > 1) {
    a = 1 - a;
    b = 1 - b;
  }
  return lerp3(t, a, b);
}

Vec3d random_on_sphere(const Vec3d& c, double r, std::mt19937_64& rng) {
  std::normal_distribution<double> N(0, 1);
  double x = N(rng), y = N(rng), z = N(rng);
  const double l = std::sqrt(x * x + y * y + z * z);
  return {c[0] + r * x / l, c[1] + r * y / l, c[2] + r * z / l};
}

// A random point of the silhouette circle of the ball (c, r) seen from m:
// the tangent points S with (S - c) . (S - m) = 0, where the boundary of
// the region comes from.
Vec3d silhouette_point(const Vec3d& c, double r, const Vec3d& m, std::mt19937_64& rng) {
  Vec3d dm = geom::sub(m, c);
  const double d = geom::norm(dm);
  for (double& x : dm) x /= d;
  Vec3d w = random_on_sphere({0, 0, 0}, 1, rng);
  const double wd = geom::dot(w, dm);
  for (int k = 0; k < 3; ++k) w[k] -= wd * dm[k];
  const double wl = geom::norm(w);
  const double cosb = r / d, sinb = std::sqrt(1 - cosb * cosb);
  Vec3d sp;
  for (int k = 0; k < 3; ++k) sp[k] = c[k] + r * (cosb * dm[k] + sinb * w[k] / wl);
  return sp;
}

// u² + w² for x = centre + u·axis1 + w·axis2 (1 on the ellipse's boundary).
double ellipse_radius2(const geom::Ellipse2& e, const Vec2d& x) {
  const Vec2d d = geom::sub(x, e.center);
  const double u = geom::dot(d, e.axis1) / geom::dot(e.axis1, e.axis1);
  const double w = geom::dot(d, e.axis2) / geom::dot(e.axis2, e.axis2);
  return u * u + w * w;
}

// A random point of the triangle's boundary or a vertex.
Vec3d random_on_edges(const std::array<Vec3d, 3>& t, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  const int e = static_cast<int>(rng() % 4);
  if (e == 3) return t[rng() % 3];
  return geom::lerp(t[e], t[(e + 1) % 3], U(rng));
}

// Brute-force support of the region in direction th: max over the region's
// own description (polygon vertices, or inner vertices and ellipses).
double region_support(const geom::PenumbraRegion& r, double th) {
  const double ux = std::cos(th), uy = std::sin(th);
  double best = -1e300;
  const auto& pts = r.ellipses.empty() ? r.polygon2 : r.inner;
  for (const Vec2d& p : pts) best = std::max(best, p[0] * ux + p[1] * uy);
  for (const geom::Ellipse2& e : r.ellipses)
    best = std::max(best, e.center[0] * ux + e.center[1] * uy +
                              std::hypot(e.axis1[0] * ux + e.axis1[1] * uy, e.axis2[0] * ux + e.axis2[1] * uy));
  return best;
}

// Andrew's monotone chain in long double (the test's own hull).
std::vector<Vec2d> brute_hull(std::vector<Vec2d> p) {
  std::sort(p.begin(), p.end());
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  auto cr = [](const Vec2d& o, const Vec2d& a, const Vec2d& b) {
    return (LD(a[0]) - o[0]) * (LD(b[1]) - o[1]) - (LD(a[1]) - o[1]) * (LD(b[0]) - o[0]);
  };
  std::vector<Vec2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cr(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cr(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

double area(const std::vector<Vec2d>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) a += p[i][0] * p[(i + 1) % p.size()][1] - p[(i + 1) % p.size()][0] * p[i][1];
  return 0.5 * a;
}

// Segment [x, s] meets triangle t (Möller–Trumbore in long double; for
// points far from the boundaries only).
bool segment_hits(const Vec3d& x, const Vec3d& s, const std::array<Vec3d, 3>& t) {
  LD d[3], e1[3], e2[3], o[3];
  for (int k = 0; k < 3; ++k) {
    d[k] = LD(s[k]) - x[k];
    e1[k] = LD(t[1][k]) - t[0][k];
    e2[k] = LD(t[2][k]) - t[0][k];
    o[k] = LD(x[k]) - t[0][k];
  }
  auto cr = [](const LD* a, const LD* b, LD* c) {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
  };
  LD p[3], q[3];
  cr(d, e2, p);
  const LD det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
  if (det == 0) return false;
  const LD u = (o[0] * p[0] + o[1] * p[1] + o[2] * p[2]) / det;
  cr(o, e1, q);
  const LD v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det;
  const LD w = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det;
  return u >= 0 && v >= 0 && u + v <= 1 && w >= 0 && w <= 1;
}

geom::PlaneFrame frame_of(const geom::ReceiverPlane& p) { return geom::receiver_frame(p); }

struct Config {
  std::array<Vec3d, 3> tri;
  geom::ReceiverPlane recv;
};

// A random triangle between a receiver of random tilt and a light near (0,0,10).
Config random_config(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  Config c;
  c.recv.point = {U(rng), U(rng), -2 + 0.5 * U(rng)};
  c.recv.normal = {0.4 * U(rng), 0.4 * U(rng), 1};
  for (auto& p : c.tri) p = {2 * U(rng), 2 * U(rng), 3 + 1.5 * U(rng)};
  return c;
}

TEST(Penumbra, ParseBound) {
  EXPECT_EQ(geom::parse_penumbra_bound("exact")->bound, geom::PenumbraBound::kExact);
  EXPECT_EQ(geom::parse_penumbra_bound("kgon:16")->kgon_sides, 16);
  EXPECT_EQ(geom::parse_penumbra_bound("aabb")->bound, geom::PenumbraBound::kAabb);
  EXPECT_FALSE(geom::parse_penumbra_bound("kgon:2").is_ok());
  EXPECT_FALSE(geom::parse_penumbra_bound("kgon:x").is_ok());
  EXPECT_FALSE(geom::parse_penumbra_bound("circle").is_ok());
}

TEST(Penumbra, FrameIsRightHandedAndCanonical) {
  const auto f = frame_of({{0, 0, 0}, {0, 0, 2}});
  EXPECT_EQ(f.u, v3(1, 0, 0));
  EXPECT_EQ(f.v, v3(0, 1, 0));
  const auto g = frame_of({{1, 2, 3}, {1, 2, 3}});
  const Vec3d c{g.u[1] * g.v[2] - g.u[2] * g.v[1], g.u[2] * g.v[0] - g.u[0] * g.v[2],
                g.u[0] * g.v[1] - g.u[1] * g.v[0]};
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], g.normal[k], 1e-15);
}

// Rectangle light: the hull's vertices are projections of (light vertex,
// triangle vertex) pairs, and every sampled projection is inside.
TEST(Penumbra, RectHullMatchesBruteForce) {
  for (int it = 0; it < 40; ++it) {
    std::mt19937_64 rng(100 + it);
    SCOPED_TRACE(it);
    const Config c = random_config(rng);
    const geom::Light light = geom::rect_light({-1, -0.5, 10}, {2, 0, 0.3}, {0, 1, 0});
    const auto f = frame_of(c.recv);
    const auto r = geom::penumbra_region(c.tri, light, f);
    ASSERT_TRUE(r.has_value());
    ASSERT_FALSE(r->unbounded);
    std::vector<Vec2d> pts;
    for (const Vec3d& l : std::get<geom::PolygonLight>(light).vertices)
      for (const Vec3d& p : c.tri) {
        Vec2d x;
        ASSERT_TRUE(project(f, l, p, &x));
        pts.push_back(x);
      }
    const auto h = brute_hull(pts);
    ASSERT_EQ(h.size(), r->polygon2.size());
    EXPECT_NEAR(area(h), r->area, 1e-12 * std::abs(area(h)));
    for (const Vec2d& q : r->polygon2) {
      double best = 1e300;
      for (const Vec2d& p : h) best = std::min(best, std::hypot(p[0] - q[0], p[1] - q[1]));
      EXPECT_LT(best, 1e-12 * 10);
    }
    const auto& lv = std::get<geom::PolygonLight>(light).vertices;
    std::uniform_real_distribution<double> U(0, 1);
    for (int s = 0; s < 300; ++s) {
      const Vec3d sp = lerp3({lv[0], lv[1], lv[3]}, U(rng), U(rng));
      Vec2d x;
      ASSERT_TRUE(project(f, sp, random_in_triangle(c.tri, rng), &x));
      EXPECT_TRUE(geom::region_contains(*r, x));
    }
    // The 3D polygon lies in the receiver plane and is CCW about its normal.
    double turn = 0;
    for (size_t i = 0; i < r->polygon.size(); ++i) {
      const Vec3d& a = r->polygon[i];
      const Vec3d& b = r->polygon[(i + 1) % r->polygon.size()];
      EXPECT_NEAR(f.height(a), 0, 1e-12);
      turn += geom::dot(geom::cross(a, b), c.recv.normal);
    }
    EXPECT_GT(turn, 0);
  }
}

// The projected ellipse of each vertex: every generator of the tangent cone
// (sphere points seen tangentially from the vertex) lands on its boundary.
TEST(Penumbra, SphereEllipsesMatchConeGenerators) {
  for (int it = 0; it < 30; ++it) {
    std::mt19937_64 rng(200 + it);
    SCOPED_TRACE(it);
    const Config c = random_config(rng);
    const geom::SphereLight sl{{0.3, -0.2, 9}, 1.5};
    const auto f = frame_of(c.recv);
    const auto r = geom::penumbra_region(c.tri, sl, f);
    ASSERT_TRUE(r.has_value());
    ASSERT_EQ(r->ellipses.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      const Vec3d& m = c.tri[i];
      const geom::Ellipse2& e = r->ellipses[i];
      EXPECT_NEAR(e.axis1[0] * e.axis2[0] + e.axis1[1] * e.axis2[1], 0, 1e-12);
      for (int s = 0; s < 50; ++s) {
        // A tangent point: S on the sphere with (S - C) . (S - M) = 0.
        const Vec3d sp = silhouette_point(sl.center, sl.radius, m, rng);
        Vec2d x;
        ASSERT_TRUE(project(f, sp, m, &x));
        EXPECT_NEAR(ellipse_radius2(e, x), 1, 1e-9);
      }
    }
  }
}

// The thesis' equivalent disc (app. A, fig. A.1): seen from a vertex at
// distance d (in units of the radius) the sphere is a disc through its
// center, across the axis, of radius b = d / sqrt(d^2 - 1); its boundary
// projected through the vertex is the vertex's ellipse.
TEST(Penumbra, ThesisEquivalentDiscGivesTheEllipse) {
  std::mt19937_64 rng(250);
  const Config c = random_config(rng);
  const geom::SphereLight sl{{-0.4, 0.3, 9}, 1.3};
  const auto f = frame_of(c.recv);
  const auto r = geom::penumbra_region(c.tri, sl, f);
  ASSERT_TRUE(r.has_value());
  for (int i = 0; i < 3; ++i) {
    const Vec3d& m = c.tri[i];
    Vec3d ax = geom::sub(sl.center, m);
    const double dist = geom::norm(ax);
    for (double& x : ax) x /= dist;
    const double d = dist / sl.radius, b = d / std::sqrt(d * d - 1) * sl.radius;
    // An orthonormal pair across the axis.
    Vec3d e1 = std::abs(ax[0]) < 0.9 ? v3(1, 0, 0) : v3(0, 1, 0);
    const double p = geom::dot(e1, ax);
    for (int k = 0; k < 3; ++k) e1[k] -= p * ax[k];
    const double l = geom::norm(e1);
    for (double& x : e1) x /= l;
    const Vec3d e2 = geom::cross(ax, e1);
    const geom::Ellipse2& e = r->ellipses[i];
    for (int s = 0; s < 64; ++s) {
      const double t = 2 * geom::kPi * s / 64;
      Vec3d q;
      for (int k = 0; k < 3; ++k) q[k] = sl.center[k] + b * (std::cos(t) * e1[k] + std::sin(t) * e2[k]);
      Vec2d x;
      ASSERT_TRUE(project(f, q, m, &x));
      EXPECT_NEAR(ellipse_radius2(e, x), 1, 1e-9);
    }
  }
}

// The exact sphere region: sampled projections are inside, its support
// function matches the brute-force one of dense samples, and its area the
// brute-force hull's.
TEST(Penumbra, SphereExactMatchesBruteForce) {
  for (int it = 0; it < 12; ++it) {
    std::mt19937_64 rng(300 + it);
    SCOPED_TRACE(it);
    const Config c = random_config(rng);
    const geom::SphereLight sl{{0.5, 0.1, 8}, 2.0};
    const auto f = frame_of(c.recv);
    const auto r = geom::penumbra_region(c.tri, sl, f);
    ASSERT_TRUE(r.has_value());
    std::vector<Vec2d> samples;
    for (int s = 0; s < 6000; ++s) {
      Vec2d x;
      const Vec3d p = s % 2 == 0 ? random_on_edges(c.tri, rng) : random_in_triangle(c.tri, rng);
      const Vec3d sp =
          s % 2 == 0 ? silhouette_point(sl.center, sl.radius, p, rng) : random_on_sphere(sl.center, sl.radius, rng);
      ASSERT_TRUE(project(f, sp, p, &x));
      samples.push_back(x);
      EXPECT_TRUE(geom::region_contains(*r, x));
    }
    const auto bh = brute_hull(samples);
    EXPECT_NEAR(area(bh) / r->area, 1, 5e-3);
    EXPECT_LE(area(bh), r->area * (1 + 1e-12));
    double scl = 0;
    for (const Vec2d& p : r->polygon2) scl = std::max(scl, std::hypot(p[0], p[1]));
    for (int k = 0; k < 64; ++k) {
      const double th = k * 2 * geom::kPi / 64;
      double b = -1e300;
      for (const Vec2d& p : bh) b = std::max(b, p[0] * std::cos(th) + p[1] * std::sin(th));
      const double h = region_support(*r, th);
      EXPECT_LE(b, h + 1e-12 * scl);
      EXPECT_GT(b, h - 5e-3 * scl);
    }
    // The outer polygon contains the region; the hull bound is that polygon.
    geom::PenumbraOptions o;
    o.bound = geom::PenumbraBound::kHull;
    const auto rh = geom::penumbra_region(c.tri, sl, f, o);
    ASSERT_TRUE(rh.has_value());
    EXPECT_GE(rh->area, r->area);
    EXPECT_LT(rh->area, r->area * 1.03);
    for (const Vec2d& x : samples) EXPECT_TRUE(geom::region_contains(*rh, x));
  }
}

// k-gon and AABB bounds contain the exact region and tighten with k.
TEST(Penumbra, BoundsContainExactAndTighten) {
  for (int it = 0; it < 10; ++it) {
    std::mt19937_64 rng(400 + it);
    SCOPED_TRACE(it);
    const Config c = random_config(rng);
    const geom::SphereLight sl{{-0.3, 0.2, 7}, 1.0};
    const auto f = frame_of(c.recv);
    const auto ex = geom::penumbra_region(c.tri, sl, f);
    ASSERT_TRUE(ex.has_value());
    double prev = 1e300;
    for (int k : {4, 6, 8, 16, 32, 128}) {
      geom::PenumbraOptions o;
      o.bound = geom::PenumbraBound::kKgon;
      o.kgon_sides = k;
      const auto kr = geom::penumbra_region(c.tri, sl, f, o);
      ASSERT_TRUE(kr.has_value());
      ASSERT_FALSE(kr->unbounded);
      EXPECT_GE(kr->area, ex->area * (1 - 1e-12));
      if (k % 4 == 0) {  // nested for k | 2k
        EXPECT_LE(kr->area, prev * (1 + 1e-12));
      }
      prev = kr->area;
      if (k == 128) {
        EXPECT_LT(kr->area / ex->area, 1.002);
      }
      for (int s = 0; s < 400; ++s) {
        Vec2d x;
        ASSERT_TRUE(project(f, random_on_sphere(sl.center, sl.radius, rng), random_in_triangle(c.tri, rng), &x));
        EXPECT_TRUE(geom::region_contains(*kr, x));
      }
    }
    geom::PenumbraOptions o;
    o.bound = geom::PenumbraBound::kAabb;
    const auto ab = geom::penumbra_region(c.tri, sl, f, o);
    ASSERT_TRUE(ab.has_value());
    EXPECT_GE(ab->area, ex->area);
    // The AABB touches the exact region on all four sides.
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const geom::Ellipse2& e : ex->ellipses)
      for (int k = 0; k < 20000; ++k) {
        const double t = k * 2 * geom::kPi / 20000;
        const double x = e.center[0] + std::cos(t) * e.axis1[0] + std::sin(t) * e.axis2[0];
        const double y = e.center[1] + std::cos(t) * e.axis1[1] + std::sin(t) * e.axis2[1];
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    EXPECT_NEAR(ab->polygon2[0][0], x0, 1e-6);
    EXPECT_NEAR(ab->polygon2[0][1], y0, 1e-6);
    EXPECT_NEAR(ab->polygon2[2][0], x1, 1e-6);
    EXPECT_NEAR(ab->polygon2[2][1], y1, 1e-6);
    EXPECT_LE(ab->polygon2[0][0], x0);
    EXPECT_GE(ab->polygon2[2][1], y1);
  }
}

// An ellipsoid whose axes are r times the identity gives the sphere's
// region; a general one contains all sampled projections.
TEST(Penumbra, EllipsoidByVirtualScaling) {
  std::mt19937_64 rng(500);
  const Config c = random_config(rng);
  const auto f = frame_of(c.recv);
  const geom::SphereLight sl{{0.2, 0.3, 8}, 1.7};
  const geom::EllipsoidLight el{sl.center, {v3(0, 1.7, 0), v3(0, 0, 1.7), v3(1.7, 0, 0)}};
  const auto rs = geom::penumbra_region(c.tri, sl, f);
  const auto re = geom::penumbra_region(c.tri, el, f);
  ASSERT_TRUE(rs && re);
  EXPECT_NEAR(re->area / rs->area, 1, 1e-12);
  // A rotated, stretched ellipsoid.
  const double ca = std::cos(0.7), sa = std::sin(0.7);
  const geom::EllipsoidLight e2{{0, 0, 8}, {v3(2.5 * ca, 2.5 * sa, 0), v3(-0.8 * sa, 0.8 * ca, 0), v3(0, 0, 0.5)}};
  const auto r2 = geom::penumbra_region(c.tri, e2, f);
  ASSERT_TRUE(r2.has_value());
  std::vector<Vec2d> samples;
  for (int s = 0; s < 6000; ++s) {
    // Silhouette points of the ellipsoid seen from p: the images of the unit
    // sphere's silhouette seen from p's preimage (affine covariance).
    const Vec3d p = s % 2 ? c.tri[s % 3] : random_on_edges(c.tri, rng);
    const double det = e2.axes[0][0] * (e2.axes[1][1] * e2.axes[2][2] - e2.axes[1][2] * e2.axes[2][1]) -
                       e2.axes[1][0] * (e2.axes[0][1] * e2.axes[2][2] - e2.axes[0][2] * e2.axes[2][1]) +
                       e2.axes[2][0] * (e2.axes[0][1] * e2.axes[1][2] - e2.axes[0][2] * e2.axes[1][1]);
    ASSERT_NE(det, 0);
    // The axes are orthogonal here: the preimage is (p - c) . a_i / |a_i|^2.
    Vec3d pu;
    for (int i = 0; i < 3; ++i) {
      const auto& a = e2.axes[i];
      pu[i] = geom::dot(geom::sub(p, e2.center), a) / geom::dot(a, a);
    }
    const Vec3d q = silhouette_point({0, 0, 0}, 1, pu, rng);
    Vec3d sp;
    for (int k = 0; k < 3; ++k)
      sp[k] = e2.center[k] + q[0] * e2.axes[0][k] + q[1] * e2.axes[1][k] + q[2] * e2.axes[2][k];
    Vec2d x;
    ASSERT_TRUE(project(f, sp, p, &x));
    samples.push_back(x);
    EXPECT_TRUE(geom::region_contains(*r2, x));
  }
  EXPECT_NEAR(area(brute_hull(samples)) / r2->area, 1, 5e-3);
}

// Umbra: points inside see every light sample blocked; points of the
// penumbra outside the umbra see some.
TEST(Penumbra, UmbraAgainstSegmentTests) {
  const std::array<Vec3d, 3> tri{v3(-2, -2, 4), v3(3, -1.5, 4.2), v3(0, 3, 3.8)};
  const geom::ReceiverPlane rp{{0, 0, 0}, {0, 0.1, 1}};
  const auto f = frame_of(rp);
  geom::PenumbraOptions o;
  o.umbra = true;
  std::mt19937_64 rng(600);
  const geom::PolygonLight rect = geom::rect_light({-0.5, -0.5, 9}, {1, 0, 0}, {0, 1, 0.1});
  const geom::SphereLight sph{{0, 0, 9}, 0.6};
  for (int which = 0; which < 2; ++which) {
    SCOPED_TRACE(which);
    const geom::Light light = which ? geom::Light(sph) : geom::Light(rect);
    const auto r = geom::penumbra_region(tri, light, f, o);
    ASSERT_TRUE(r.has_value());
    ASSERT_GE(r->umbra2.size(), 3u);
    EXPECT_GT(r->umbra_area, 0);
    EXPECT_LT(r->umbra_area, r->area);
    std::vector<Vec3d> ls;
    for (int s = 0; s < 400; ++s) {
      if (which) {
        // Points inside the ball (uniform by rejection).
        std::uniform_real_distribution<double> U(-1, 1);
        Vec3d q;
        do q = {U(rng), U(rng), U(rng)};
        while (geom::dot(q, q) > 1);
        ls.push_back(
            {sph.center[0] + sph.radius * q[0], sph.center[1] + sph.radius * q[1], sph.center[2] + sph.radius * q[2]});
      } else {
        const auto& v = rect.vertices;
        std::uniform_real_distribution<double> U(0, 1);
        ls.push_back(lerp3({v[0], v[1], v[3]}, U(rng), U(rng)));
      }
    }
    if (which)  // and the sphere's surface, where the umbra is decided
      for (int s = 0; s < 400; ++s) ls.push_back(random_on_sphere(sph.center, sph.radius, rng));
    int in_umbra = 0, penumbra_only = 0;
    std::uniform_real_distribution<double> U(-8, 8);
    for (int s = 0; s < 3000; ++s) {
      const Vec2d x{U(rng), U(rng)};
      const Vec3d x3 = f.to_3d(x);
      int hidden = 0;
      for (const Vec3d& l : ls) hidden += segment_hits(x3, l, tri);
      const bool inside = geom::region_contains(*r, x);
      const bool umbra = geom::umbra_contains(*r, x);
      if (umbra) {
        ++in_umbra;
        EXPECT_EQ(hidden, int(ls.size()));
      }
      if (hidden > 0) {
        EXPECT_TRUE(inside);
      }
      if (inside && !umbra && hidden == int(ls.size())) {
        // Only allowed within sampling distance of the umbra's boundary.
        ++penumbra_only;
      }
    }
    EXPECT_GT(in_umbra, 20);
    EXPECT_LT(penumbra_only, 30);
  }
}

// One-sided: the cut keeps the half behind the triangle; projections from
// light points in front of it land there.
TEST(Penumbra, OneSidedCut) {
  // A steep triangle: the rect light straddles its plane.
  const std::array<Vec3d, 3> tri{v3(0, -1, 2), v3(0, 1, 2), v3(0.5, 0, 4)};
  const geom::PolygonLight rect = geom::rect_light({-2, -1, 8}, {4, 0, 0}, {0, 2, 0});
  const auto f = frame_of({{0, 0, 0}, {0, 0, 1}});
  geom::PenumbraOptions o;
  o.one_sided = true;
  const auto two = geom::penumbra_region(tri, rect, f);
  const auto one = geom::penumbra_region(tri, rect, f, o);
  ASSERT_TRUE(two && one);
  ASSERT_TRUE(one->cut.has_value());
  EXPECT_LT(one->area, two->area);
  EXPECT_GT(one->area, 0);
  // Front normal of tri: (b-a) x (c-a).
  const Vec3d n{2 * 2 - 0, 0 - 0, 0 - 2 * 0.5};
  std::mt19937_64 rng(700);
  std::uniform_real_distribution<double> U(0, 1);
  for (int s = 0; s < 2000; ++s) {
    const auto& v = rect.vertices;
    const Vec3d sp = lerp3({v[0], v[1], v[3]}, U(rng), U(rng));
    const double side = (sp[0] - tri[0][0]) * n[0] + (sp[1] - tri[0][1]) * n[1] + (sp[2] - tri[0][2]) * n[2];
    Vec2d x;
    if (!project(f, sp, random_in_triangle(tri, rng), &x)) continue;
    if (side > 1e-9) {
      EXPECT_TRUE(geom::region_contains(*one, x));
    }
    EXPECT_TRUE(geom::region_contains(*two, x));
  }
}

TEST(Penumbra, SpecialCases) {
  const auto f = frame_of({{0, 0, 0}, {0, 0, 1}});
  const geom::SphereLight sl{{0, 0, 5}, 1};
  // A vertex at or above the sphere's bottom: unbounded.
  auto r = geom::penumbra_region({v3(3, 0, 4), v3(-1, 0, 1), v3(0, 1, 1)}, sl, f);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->unbounded);
  EXPECT_TRUE(std::isinf(r->area));
  // Entirely above the light: empty.
  EXPECT_FALSE(geom::penumbra_region({v3(3, 0, 7), v3(-1, 0, 6.5), v3(0, 1, 8)}, sl, f).has_value());
  // Entirely below the receiver: empty.
  EXPECT_FALSE(geom::penumbra_region({v3(3, 0, -1), v3(-1, 0, -1), v3(0, 1, -2)}, sl, f).has_value());
  // Crossing the receiver: clipped, and the part on the plane is in the region.
  r = geom::penumbra_region({v3(1, 0, -1), v3(-1, 0, 1), v3(0, 1, 1)}, sl, f);
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(r->unbounded);
  EXPECT_TRUE(geom::region_contains(*r, {0, 0}));
  // Fig. A.5: a vertex whose ellipse lies inside another's (straight below
  // it, nearer the receiver) does not shape the region: no arc of it.
  r = geom::penumbra_region({v3(0, 0, 3), v3(0.01, 0, 1.5), v3(2, 0.5, 3)}, sl, f);
  ASSERT_TRUE(r.has_value());
  ASSERT_FALSE(r->arcs.empty());
  for (const auto& a : r->arcs) EXPECT_NE(a.ellipse, 1u);
  // Degenerate triangles (a segment, a point) give a thin / small region.
  r = geom::penumbra_region({v3(0, 0, 1), v3(1, 0, 1), v3(2, 0, 1)}, sl, f);
  ASSERT_TRUE(r.has_value());
  EXPECT_GT(r->area, 0);
  r = geom::penumbra_region({v3(0, 0, 1), v3(0, 0, 1), v3(0, 0, 1)}, sl, f);
  ASSERT_TRUE(r.has_value());
  // A point at height 1 under a sphere at 5, radius 1 -> a disc of radius
  // 1 / sqrt(15) (tan asin(1/4) times the height 1), area pi / 15.
  EXPECT_NEAR(r->area, geom::kPi / 15, 1e-12);
  // The mesh API: light on the negative side flips the frame and orders the
  // 3D polygon counter-clockwise about the caller's normal.
  geom::Mesh m;
  m.positions = {v3(0, 0, -1), v3(1, 0, -1), v3(0, 1, -1)};
  m.triangles = {{0, 1, 2}};
  const geom::PolygonLight down = geom::rect_light({0, 0, -5}, {1, 0, 0}, {0, 1, 0});
  auto res = geom::compute_penumbra(m, down, {{0, 0, 0}, {0, 0, 1}});
  ASSERT_TRUE(res.is_ok());
  EXPECT_TRUE(res->normal_flipped);
  ASSERT_EQ(res->regions.size(), 1u);
  const auto& p = res->regions[0].polygon;
  double turn = 0;
  for (size_t i = 0; i < p.size(); ++i) turn += p[i][0] * p[(i + 1) % p.size()][1] - p[(i + 1) % p.size()][0] * p[i][1];
  EXPECT_GT(turn, 0);
  // A light crossing the receiver is refused.
  EXPECT_FALSE(geom::compute_penumbra(m, geom::SphereLight{{0, 0, 0.5}, 1}, {{0, 0, 0}, {0, 0, 1}}).is_ok());
  EXPECT_FALSE(geom::compute_penumbra(m, geom::SphereLight{{0, 0, 5}, -1}, {{0, 0, 0}, {0, 0, 1}}).is_ok());
}

}  // namespace

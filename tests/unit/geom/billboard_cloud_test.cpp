// Tests of geom::billboard_cloud. Known answers (a box's six faces, a
// subdivided plane, two parallel planes nearer or farther than ε); on every
// result the invariants are recomputed here: each face on exactly one
// billboard, its vertices within ε of that plane (original), the rectangle
// holding every projected vertex and as small as the brute-force minimum over
// all point-pair directions; for the view-dependent method every projected
// vertex and interior sample decided by the exact predicate
// geom::is_valid_exact, and the angle between a point and its projection
// measured directly from many viewpoints of the viewcell, ≤ Θ.
#include "geom/billboard_cloud.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "geom/io.h"
#include "geom/vec.h"
#include "test_meshes.h"
#include "test_paths.h"

namespace {

using geom::Vec2d;
using geom::Vec3d;

// A w×w square in the plane z = 0 of the frame (origin o, axes u, v), split in n×n quads.
geom::Mesh grid_plane(int n, const Vec3d& o, const Vec3d& u, const Vec3d& v, double w) {
  geom::Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.positions.push_back(geom::axpy(geom::axpy(o, w * i / n, u), w * j / n, v));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  return m;
}

// A small city: nx × ny boxes of seeded random heights on a grid, no bottoms.
geom::Mesh city(int nx, int ny, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> h(2, 12), inset(0.5, 1.5);
  geom::Mesh m;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double a = inset(rng), b = inset(rng);
      geom::Mesh box = test_meshes::box({10.0 * i + a, 10.0 * j + b, 0}, {10 - 2 * a, 10 - 2 * b, h(rng)});
      box.triangles.erase(box.triangles.begin(), box.triangles.begin() + 2);  // the bottom (z = lo)
      test_meshes::append(m, box);
    }
  return m;
}

double plane_distance(const geom::Billboard& b, const Vec3d& p) { return std::fabs(geom::dot(p, b.normal) - b.offset); }

// The brute-force minimal rectangle area of points: the optimum has a side along a hull edge, i.e. along the
// direction of some pair of points; try them all.
double brute_min_rectangle_area(const std::vector<Vec2d>& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = i + 1; j < p.size(); ++j) {
      Vec2d d = geom::sub(p[j], p[i]);
      const double l = geom::norm(d);
      if (l == 0) continue;
      d = geom::scale(d, 1 / l);
      const Vec2d e{-d[1], d[0]};
      double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
      for (const Vec2d& q : p) {
        a0 = std::min(a0, geom::dot(q, d)), a1 = std::max(a1, geom::dot(q, d));
        b0 = std::min(b0, geom::dot(q, e)), b1 = std::max(b1, geom::dot(q, e));
      }
      best = std::min(best, (a1 - a0) * (b1 - b0));
    }
  return best;
}

// The invariants every result has, recomputed from the mesh.
void check_invariants(const geom::Mesh& m, const geom::BillboardCloud& c, const geom::BillboardStats& st) {
  std::vector<int> seen(m.triangles.size(), 0);
  for (size_t b = 0; b < c.billboards.size(); ++b) {
    const auto& bb = c.billboards[b];
    EXPECT_NEAR(geom::norm(bb.normal), 1, 1e-12);
    ASSERT_FALSE(bb.faces.empty()) << "billboard " << b;
    for (uint32_t f : bb.faces) {
      ASSERT_LT(f, m.triangles.size());
      ++seen[f];
      EXPECT_EQ(c.face_billboard[f], int32_t(b));
    }
    // The rectangle: in the plane, a rectangle, holding every projected vertex.
    const Vec3d e0 = geom::sub(bb.quad[1], bb.quad[0]), e1 = geom::sub(bb.quad[3], bb.quad[0]);
    const double scale = std::max({geom::norm(e0), geom::norm(e1), 1e-300});
    for (const Vec3d& q : bb.quad) EXPECT_LE(plane_distance(bb, q), 1e-9 * std::max(1.0, std::fabs(bb.offset)));
    EXPECT_NEAR(geom::dot(e0, e1), 0, 1e-9 * scale * scale);
    EXPECT_NEAR(geom::norm(geom::sub(geom::add(bb.quad[0], geom::sub(bb.quad[2], bb.quad[1])), bb.quad[3])), 0,
                1e-9 * scale);
    // Counter-clockwise about the normal.
    EXPECT_GE(geom::dot(geom::cross(e0, e1), bb.normal), -1e-12 * scale * scale);
    const Vec3d u = geom::any_perpendicular(bb.normal), w = geom::cross(bb.normal, u);
    std::vector<Vec2d> pts;
    for (uint32_t f : bb.faces)
      for (uint32_t v : m.triangles[f]) {
        const Vec3d p = geom::project_on_billboard(bb, m.positions[v]);
        pts.push_back({geom::dot(p, u), geom::dot(p, w)});
        const Vec3d r = geom::sub(p, bb.quad[0]);
        const double a = geom::dot(r, e0) / std::max(geom::dot(e0, e0), 1e-300);
        const double b2 = geom::dot(r, e1) / std::max(geom::dot(e1, e1), 1e-300);
        if (geom::dot(e0, e0) > 0) {
          EXPECT_GE(a, -1e-9) << "billboard " << b;
          EXPECT_LE(a, 1 + 1e-9) << "billboard " << b;
        }
        if (geom::dot(e1, e1) > 0) {
          EXPECT_GE(b2, -1e-9) << "billboard " << b;
          EXPECT_LE(b2, 1 + 1e-9) << "billboard " << b;
        }
      }
    if (pts.size() <= 600) {
      const double brute = brute_min_rectangle_area(pts);
      EXPECT_LE(bb.quad_area, brute * (1 + 1e-9) + 1e-12 * scale * scale) << "billboard " << b;
      EXPECT_GE(bb.quad_area, brute * (1 - 1e-9) - 1e-12 * scale * scale) << "billboard " << b;
    }
  }
  size_t kept = 0;
  for (size_t f = 0; f < seen.size(); ++f) {
    EXPECT_LE(seen[f], 1) << "face " << f;
    if (seen[f] == 0) {
      EXPECT_EQ(c.face_billboard[f], -1);
      ++kept;
    }
  }
  EXPECT_EQ(kept, st.kept);
  EXPECT_EQ(st.planes, c.billboards.size());
  size_t decided = 0;
  for (size_t d : st.decisions) decided += d;
  EXPECT_EQ(decided, st.assigned);
}

geom::BillboardOptions original(double eps) {
  geom::BillboardOptions o;
  o.method = geom::BillboardMethod::kOriginal;
  o.epsilon = eps;
  return o;
}

// Every face's vertices within ε·R of its plane, recomputed.
void check_epsilon(const geom::Mesh& m, const geom::BillboardCloud& c, double eps_abs) {
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    if (c.face_billboard[f] < 0) continue;
    for (uint32_t v : m.triangles[f])
      EXPECT_LE(plane_distance(c.billboards[size_t(c.face_billboard[f])], m.positions[v]), eps_abs * (1 + 1e-12))
          << "face " << f;
  }
}

TEST(BillboardCloud, BoxGivesItsSixFaces) {
  const geom::Mesh m = test_meshes::box({-1, -2, -0.5}, {2, 3, 1.5});
  geom::BillboardStats st;
  auto r = geom::billboard_cloud(m, {}, original(0.01), &st);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  check_invariants(m, *r, st);
  check_epsilon(m, *r, st.epsilon_abs);
  ASSERT_EQ(r->billboards.size(), 6u);
  for (const auto& b : r->billboards) {
    EXPECT_EQ(b.faces.size(), 2u);
    // Axis-aligned, outward (the faces' orientation), and the rectangle is the face itself.
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::fabs(b.normal[size_t(k)]) > std::fabs(b.normal[size_t(axis)])) axis = k;
    EXPECT_NEAR(std::fabs(b.normal[size_t(axis)]), 1, 1e-12);
    EXPECT_NEAR(b.quad_area, b.faces_area, 1e-9);
  }
}

TEST(BillboardCloud, SubdividedPlaneGivesOnePlane) {
  const Vec3d u = geom::normalized(Vec3d{1, 2, 0.5}), v = geom::normalized(geom::cross(u, Vec3d{0.3, -0.2, 1}));
  const geom::Mesh m = grid_plane(12, {0.3, -1, 2}, u, v, 3);
  geom::BillboardStats st;
  auto r = geom::billboard_cloud(m, {}, original(0.001), &st);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  check_invariants(m, *r, st);
  check_epsilon(m, *r, st.epsilon_abs);
  ASSERT_EQ(r->billboards.size(), 1u);
  EXPECT_EQ(r->billboards[0].faces.size(), m.triangles.size());
  // The least-squares plane of a planar mesh is its plane: the rectangle is the square.
  EXPECT_NEAR(std::fabs(geom::dot(r->billboards[0].normal, geom::cross(u, v))), 1, 1e-12);
  EXPECT_NEAR(r->billboards[0].quad_area, 9, 1e-9);
  EXPECT_LE(st.max_distance, 1e-12);
}

TEST(BillboardCloud, ParallelPlanesMergeOnlyWithinEpsilon) {
  for (double gap_in_eps : {0.8, 3.0}) {
    const double eps = 0.02;
    // R depends on the gap: find it, then place the second square.
    geom::Mesh m = grid_plane(4, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
    const double guess_gap = 0.1;
    double gap = guess_gap;
    for (int it = 0; it < 50; ++it) gap = gap_in_eps * eps * 0.5 * std::sqrt(8 + gap * gap);
    test_meshes::append(m, grid_plane(4, {0, 0, gap}, {1, 0, 0}, {0, 1, 0}, 2));
    geom::BillboardStats st;
    auto r = geom::billboard_cloud(m, {}, original(eps), &st);
    ASSERT_TRUE(r.is_ok()) << r.status().to_string();
    check_invariants(m, *r, st);
    check_epsilon(m, *r, st.epsilon_abs);
    EXPECT_NEAR(gap, gap_in_eps * st.epsilon_abs, 1e-12);
    EXPECT_EQ(r->billboards.size(), gap_in_eps < 2 ? 1u : 2u) << "gap " << gap_in_eps << " eps";
  }
}

TEST(BillboardCloud, RealMeshInvariantsAndThreadIndependence) {
  auto m = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(m.is_ok()) << m.status().to_string();
  geom::BillboardOptions o = original(0.05);
  o.bins = {24, 12, 24};
  geom::BillboardStats st;
  auto r = geom::billboard_cloud(*m, {}, o, &st);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  check_invariants(*m, *r, st);
  check_epsilon(*m, *r, st.epsilon_abs);
  EXPECT_EQ(st.assigned, m->triangles.size());
  EXPECT_LE(st.max_distance, st.epsilon_abs);
  EXPECT_GT(r->billboards.size(), 4u);
  EXPECT_LT(r->billboards.size(), 200u);
  geom::BillboardCloud one;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    auto r1 = geom::billboard_cloud(*m, {}, o);
    ASSERT_TRUE(r1.is_ok());
    one = std::move(*r1);
  }
  ASSERT_EQ(one.billboards.size(), r->billboards.size());
  EXPECT_EQ(one.face_billboard, r->face_billboard);
  for (size_t b = 0; b < one.billboards.size(); ++b) {
    EXPECT_EQ(one.billboards[b].normal, r->billboards[b].normal);
    EXPECT_EQ(one.billboards[b].offset, r->billboards[b].offset);
  }
}

TEST(BillboardCloud, MaxPlanesKeepsTheRestAsTriangles) {
  const geom::Mesh m = city(3, 3, 5);
  geom::BillboardOptions o = original(0.001);
  o.max_planes = 4;
  geom::BillboardStats st;
  auto r = geom::billboard_cloud(m, {}, o, &st);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  check_invariants(m, *r, st);
  EXPECT_EQ(r->billboards.size(), 4u);
  EXPECT_GT(st.kept, 0u);
  const geom::Mesh out = geom::billboard_mesh(m, *r);
  EXPECT_EQ(out.triangles.size(), 2 * 4 + st.kept);
  EXPECT_EQ(out.triangle_materials.size(), out.triangles.size());
  EXPECT_EQ(out.normals.size(), out.positions.size());
  // The kept triangles are the input's, exactly.
  for (size_t t = 8; t < out.triangles.size(); ++t)
    for (uint32_t v : out.triangles[t]) {
      bool found = false;
      for (const Vec3d& p : m.positions) found = found || p == out.positions[v];
      EXPECT_TRUE(found);
    }
}

TEST(BillboardCloud, MinAreaRectangleAgainstBruteForce) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 3 + trial * 2;
    std::vector<Vec2d> p;
    for (int i = 0; i < n; ++i) p.push_back({3 * g(rng) + 10, g(rng) * (0.2 + trial * 0.05) - 4});
    const auto r = geom::min_area_rectangle(p);
    const Vec2d e0 = geom::sub(r[1], r[0]), e1 = geom::sub(r[3], r[0]);
    const double area = geom::norm(e0) * geom::norm(e1);
    const double brute = brute_min_rectangle_area(p);
    EXPECT_NEAR(area, brute, 1e-9 * brute) << "trial " << trial;
    EXPECT_GE(geom::cross(e0, e1), 0);
    for (const Vec2d& q : p) {
      const double a = geom::dot(geom::sub(q, r[0]), e0) / geom::dot(e0, e0);
      const double b = geom::dot(geom::sub(q, r[0]), e1) / geom::dot(e1, e1);
      EXPECT_GE(a, -1e-9);
      EXPECT_LE(a, 1 + 1e-9);
      EXPECT_GE(b, -1e-9);
      EXPECT_LE(b, 1 + 1e-9);
    }
  }
  // Degenerate inputs: a point and collinear points.
  const auto pt = geom::min_area_rectangle({{1, 2}, {1, 2}});
  for (const Vec2d& q : pt) EXPECT_EQ(q, (Vec2d{1, 2}));
  const auto seg = geom::min_area_rectangle({{0, 0}, {1, 1}, {3, 3}});
  EXPECT_NEAR(geom::cross(geom::sub(seg[1], seg[0]), geom::sub(seg[3], seg[0])), 0, 1e-12);
}

// ------------------------------------------------------------- view-dependent

// Viewpoints of the viewcell, sampled here (not with the library's sampler): half-spaces and planes on
// polar rings around the scene's foot from 1e-3 to 1e3 scene radii and on layers inside; polygons on a
// barycentric grid and along their edges.
std::vector<Vec3d> test_viewpoints(const geom::Viewcell3& cell, const geom::Mesh& m) {
  const geom::Box3 box = geom::bounding_box(m);
  const Vec3d c = geom::midpoint(box.min, box.max);
  const double r = 0.5 * geom::dist(box.min, box.max);
  std::vector<Vec3d> out = cell.points;
  for (const auto& pl : cell.planes) {
    const Vec3d n = geom::normalized(pl.normal), u = geom::any_perpendicular(n), w = geom::cross(n, u);
    const double h = geom::dot(geom::sub(c, pl.point), n);
    const Vec3d foot = geom::axpy(c, -h, n);
    for (double layer : {0.0, 0.01, 0.3, 2.0}) {
      if (layer > 0 && !pl.halfspace) continue;
      const Vec3d base = geom::axpy(foot, layer * (std::fabs(h) + r), n);
      out.push_back(base);
      for (int ring = 0; ring <= 60; ++ring) {
        const double rho = r * std::pow(10.0, -3 + 6.0 * ring / 60);
        for (int a = 0; a < 72; ++a) {
          const double phi = 2 * geom::kPi * (a + 0.5 * (ring % 2)) / 72;
          out.push_back(geom::axpy(geom::axpy(base, rho * std::cos(phi), u), rho * std::sin(phi), w));
        }
      }
    }
  }
  for (const auto& poly : cell.polygons) {
    const int k = 20;
    for (size_t i = 0; i < poly.size(); ++i)
      for (int j = 0; j < k; ++j) out.push_back(geom::lerp(poly[i], poly[(i + 1) % poly.size()], double(j) / k));
    for (size_t t = 1; t + 1 < poly.size(); ++t)
      for (int a = 1; a < k; ++a)
        for (int b = 1; a + b < k; ++b)
          out.push_back(geom::axpy(geom::axpy(geom::scale(poly[0], 1 - double(a + b) / k), double(a) / k, poly[t]),
                                   double(b) / k, poly[t + 1]));
  }
  return out;
}

struct VdCheck {
  size_t exact_checked = 0, exact_invalid = 0;
  double max_sampled_angle = 0;
};

// Every vertex of every assigned face and `interior` seeded points inside it: the exact predicate on
// (point, projection), and the angle seen from each test viewpoint.
VdCheck check_view_dependent(const geom::Mesh& m, const geom::BillboardCloud& c, const geom::Viewcell3& cell,
                             double theta, int interior) {
  VdCheck out;
  const auto views = test_viewpoints(cell, m);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uni(0, 1);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    if (c.face_billboard[f] < 0) continue;
    const auto& b = c.billboards[size_t(c.face_billboard[f])];
    const auto& t = m.triangles[f];
    std::vector<Vec3d> pts = {m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]};
    for (int i = 0; i < interior; ++i) {
      double x = uni(rng), y = uni(rng);
      if (x + y > 1) x = 1 - x, y = 1 - y;
      pts.push_back(geom::axpy(geom::axpy(geom::scale(pts[0], 1 - x - y), x, pts[1]), y, pts[2]));
    }
    for (const Vec3d& p : pts) {
      const Vec3d s = geom::project_on_billboard(b, p);
      auto v = geom::is_valid_exact(cell, p, s, theta);
      ++out.exact_checked;
      if (!v.is_ok() || !*v) ++out.exact_invalid;
      for (const Vec3d& e : views) {
        const Vec3d a = geom::sub(p, e), q = geom::sub(s, e);
        if (geom::dot(a, a) == 0 || geom::dot(q, q) == 0) continue;
        out.max_sampled_angle =
            std::max(out.max_sampled_angle, std::atan2(geom::norm(geom::cross(a, q)), geom::dot(a, q)));
      }
    }
  }
  return out;
}

geom::BillboardOptions view_dependent(double theta_deg) {
  geom::BillboardOptions o;
  o.method = geom::BillboardMethod::kViewDependent;
  o.theta = geom::deg_to_rad(theta_deg);
  o.bins = {24, 12, 24};
  return o;
}

TEST(BillboardCloudVd, HalfspaceCityProvenAndRechecked) {
  const geom::Mesh m = city(6, 5, 9);  // 30 boxes, 300 triangles, 60 x 50 x 12
  geom::Viewcell3 cell;
  cell.planes.push_back({{0, -20, 0}, {0, -1, 0}, true});  // viewers at y <= -20
  for (double theta_deg : {0.1, 1.0}) {
    geom::BillboardStats st;
    auto r = geom::billboard_cloud(m, cell, view_dependent(theta_deg), &st);
    ASSERT_TRUE(r.is_ok()) << r.status().to_string();
    check_invariants(m, *r, st);
    EXPECT_EQ(st.assigned, m.triangles.size());
    // Planes viewcells are decided from the vertices: no other path.
    EXPECT_EQ(st.decisions[size_t(geom::BillboardDecision::kDistance)], 0u);
    EXPECT_EQ(st.decisions[size_t(geom::BillboardDecision::kHalfspace)], 0u);
    EXPECT_EQ(st.decisions[size_t(geom::BillboardDecision::kSubdivided)], 0u);
    EXPECT_EQ(st.decisions[size_t(geom::BillboardDecision::kEpsilon)], 0u);
    const double theta = geom::deg_to_rad(theta_deg);
    const VdCheck ch = check_view_dependent(m, *r, cell, theta, 3);
    EXPECT_EQ(ch.exact_invalid, 0u) << "of " << ch.exact_checked << " at " << theta_deg << " deg";
    EXPECT_LE(ch.max_sampled_angle, theta * (1 + 1e-9)) << theta_deg << " deg";
    // The method must simplify: far fewer planes than faces (each box has 5 faces).
    EXPECT_LT(r->billboards.size(), theta_deg < 0.5 ? 150u : 60u) << theta_deg << " deg";
    EXPECT_GT(ch.max_sampled_angle, 0.2 * theta) << "the bound is used";
  }
}

TEST(BillboardCloudVd, LargerThetaNeverNeedsMorePlanesOnACity) {
  const geom::Mesh m = city(5, 4, 21);
  geom::Viewcell3 cell;
  cell.planes.push_back({{0, -10, 0}, {0, -1, 0}, true});
  size_t prev = std::numeric_limits<size_t>::max();
  for (double t : {0.05, 0.5, 5.0}) {
    auto r = geom::billboard_cloud(m, cell, view_dependent(t));
    ASSERT_TRUE(r.is_ok());
    EXPECT_LE(r->billboards.size(), prev) << t << " deg";
    prev = r->billboards.size();
  }
}

TEST(BillboardCloudVd, PolygonViewcellCertifiedAndRechecked) {
  const geom::Mesh m = city(4, 3, 17);
  geom::Viewcell3 cell;
  // A square of viewpoints in front of the city, at street level.
  cell.polygons.push_back({{10, -30, 1}, {30, -30, 1}, {30, -30, 6}, {10, -30, 6}});
  geom::BillboardStats st;
  auto r = geom::billboard_cloud(m, cell, view_dependent(0.5), &st);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  check_invariants(m, *r, st);
  EXPECT_EQ(st.assigned, m.triangles.size());
  EXPECT_EQ(st.decisions[size_t(geom::BillboardDecision::kPlaneDouble)], 0u);
  EXPECT_EQ(st.decisions[size_t(geom::BillboardDecision::kPlaneExact)], 0u);
  const size_t bounded = st.decisions[size_t(geom::BillboardDecision::kDistance)] +
                         st.decisions[size_t(geom::BillboardDecision::kHalfspace)] +
                         st.decisions[size_t(geom::BillboardDecision::kSubdivided)];
  EXPECT_GT(bounded, 0u);
  EXPECT_EQ(bounded + st.decisions[size_t(geom::BillboardDecision::kIdentity)], st.assigned);
  EXPECT_LT(r->billboards.size(), m.triangles.size() / 2);
  const VdCheck ch = check_view_dependent(m, *r, cell, geom::deg_to_rad(0.5), 6);
  EXPECT_EQ(ch.exact_invalid, 0u) << "of " << ch.exact_checked;
  EXPECT_LE(ch.max_sampled_angle, geom::deg_to_rad(0.5) * (1 + 1e-9));
}

TEST(BillboardCloudVd, FacesInsideTheViewcellStayPut) {
  // A box that straddles the half-space's plane: the faces touching the viewcell can only keep their place.
  const geom::Mesh m = test_meshes::box({0, -1, 0}, {2, 2, 2});
  geom::Viewcell3 cell;
  cell.planes.push_back({{0, 0, 0}, {0, -1, 0}, true});
  geom::BillboardStats st;
  auto r = geom::billboard_cloud(m, cell, view_dependent(1), &st);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  check_invariants(m, *r, st);
  const VdCheck ch = check_view_dependent(m, *r, cell, geom::deg_to_rad(1), 2);
  EXPECT_EQ(ch.exact_invalid, 0u);
  EXPECT_GE(r->billboards.size(), 6u);
}

TEST(BillboardCloud, RejectsBadRequests) {
  const geom::Mesh m = test_meshes::unit_cube();
  EXPECT_EQ(geom::billboard_cloud(m, {}, view_dependent(1)).status().error(), geom::Error::kInvalidArgument);
  geom::Viewcell3 cell;
  cell.planes.push_back({{0, 0, -5}, {0, 0, -1}, true});
  auto o = view_dependent(1);
  o.theta = geom::kPi / 2;
  EXPECT_EQ(geom::billboard_cloud(m, cell, o).status().error(), geom::Error::kInvalidArgument);
  EXPECT_EQ(geom::billboard_cloud(m, {}, original(0)).status().error(), geom::Error::kInvalidArgument);
  auto b = original(0.1);
  b.bins = {1, 8, 8};
  EXPECT_EQ(geom::billboard_cloud(m, {}, b).status().error(), geom::Error::kInvalidArgument);
  EXPECT_EQ(geom::billboard_cloud(geom::Mesh{}, {}, original(0.1)).status().error(), geom::Error::kInvalidArgument);
  geom::Mesh bad = m;
  bad.triangles[0][0] = 99;
  EXPECT_EQ(geom::billboard_cloud(bad, {}, original(0.1)).status().error(), geom::Error::kInvalidArgument);
}

}  // namespace

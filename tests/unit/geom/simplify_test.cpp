// Tests of geom::simplify. Method vd is rechecked point by point with the
// exact predicate geom::is_valid_exact (rational arithmetic, independent of
// the piece certification), its images are checked to lie on the output
// triangles, and the pieces of every original triangle must cover it.
#include "geom/simplify.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "geom/io.h"
#include "geom/vec.h"
#include "test_meshes.h"
#include "test_paths.h"

namespace {

using geom::Vec3d;

double triangle_area(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  return 0.5 * geom::norm(geom::cross(geom::sub(b, a), geom::sub(c, a)));
}
double polygon_area(const std::vector<Vec3d>& p) {
  double a = 0;
  for (size_t k = 1; k + 1 < p.size(); ++k) a += triangle_area(p[0], p[k], p[k + 1]);
  return a;
}
// Distance from x to triangle (a, b, c), brute force over the plane and the edges.
double point_triangle_distance(const Vec3d& x, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d n = geom::cross(geom::sub(b, a), geom::sub(c, a));
  const double nn = geom::dot(n, n);
  auto seg = [&](const Vec3d& p, const Vec3d& q) {
    const Vec3d d = geom::sub(q, p);
    const double t = std::clamp(geom::dot(geom::sub(x, p), d) / std::max(geom::dot(d, d), 1e-300), 0.0, 1.0);
    return geom::norm(geom::sub(x, geom::axpy(p, t, d)));
  };
  double best = std::min({seg(a, b), seg(b, c), seg(c, a)});
  if (nn > 0) {
    const Vec3d f = geom::axpy(x, -geom::dot(geom::sub(x, a), n) / nn, n);
    const double u = geom::dot(geom::cross(geom::sub(b, a), geom::sub(f, a)), n);
    const double v = geom::dot(geom::cross(geom::sub(c, b), geom::sub(f, b)), n);
    const double w = geom::dot(geom::cross(geom::sub(a, c), geom::sub(f, c)), n);
    if (u >= 0 && v >= 0 && w >= 0) best = std::min(best, geom::norm(geom::sub(x, f)));
  }
  return best;
}

struct Checked {
  size_t points = 0, invalid = 0;
  double max_offset = 0, worst_coverage = 0;
};

// What every proven output must give: no invalid point, images on their triangles, the input covered.
void expect_proven_mapping(const Checked& c) {
  EXPECT_EQ(c.invalid, 0u) << "of " << c.points;
  EXPECT_LT(c.max_offset, 1e-12);
  EXPECT_LT(c.worst_coverage, 1e-6);
}

// Every piece: corners, centroid and seeded random points inside, decided exactly.
Checked recheck(const geom::Mesh& in, const geom::SimplifyResult& r, const geom::Viewcell3& cell, double theta,
                size_t max_points) {
  Checked c;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(0, 1);
  const size_t stride = std::max<size_t>(1, r.pieces.size() * 6 / max_points);
  std::map<uint32_t, double> covered;
  for (size_t i = 0; i < r.pieces.size(); ++i) {
    const auto& p = r.pieces[i];
    covered[p.original_triangle] += polygon_area(p.points);
    const geom::Tri& t = r.mesh.triangles[p.triangle];
    for (const Vec3d& q : p.images)
      c.max_offset = std::max(c.max_offset, point_triangle_distance(q, r.mesh.positions[t[0]], r.mesh.positions[t[1]],
                                                                    r.mesh.positions[t[2]]));
    if (i % stride) continue;
    std::vector<std::pair<Vec3d, Vec3d>> pts;
    for (size_t k = 0; k < p.points.size(); ++k) pts.push_back({p.points[k], p.images[k]});
    for (int s = 0; s < 2; ++s) {
      // A random point of the fan triangle (0, k, k+1), mapped by the same weights.
      const size_t k = 1 + size_t(uni(rng) * double(p.points.size() - 2)) % (p.points.size() - 2);
      double a = uni(rng), b = uni(rng);
      if (a + b > 1) a = 1 - a, b = 1 - b;
      auto mix = [&](const std::vector<Vec3d>& v) {
        return geom::axpy(geom::axpy(geom::axpy({0, 0, 0}, 1 - a - b, v[0]), a, v[k]), b, v[k + 1]);
      };
      pts.push_back({mix(p.points), mix(p.images)});
    }
    for (const auto& [m, s] : pts) {
      ++c.points;
      auto v = geom::is_valid_exact(cell, m, s, theta);
      if (!v || !*v) ++c.invalid;
    }
  }
  for (uint32_t t = 0; t < in.triangles.size(); ++t) {
    const auto& f = in.triangles[t];
    const double area = triangle_area(in.positions[f[0]], in.positions[f[1]], in.positions[f[2]]);
    if (area == 0) continue;
    c.worst_coverage = std::max(c.worst_coverage, std::fabs(covered[t] - area) / area);
  }
  return c;
}

struct Case {
  const char* name;
  geom::Viewcell3 cell;
  double theta_deg;
  size_t recheck_points;  // the exact predicate costs ~1 ms per point for a plane, ~30 ms for a box
};

std::vector<Case> viewcells() {
  std::vector<Case> cases;
  geom::Viewcell3 half;
  half.planes.push_back({{0, 0, -6}, {0, 0, -1}, true});
  cases.push_back({"halfspace", half, 0.5, 1500});
  geom::Viewcell3 eye;
  eye.points.push_back({0.3, -0.2, -4});
  cases.push_back({"eye", eye, 0.5, 6000});
  auto box = geom::viewcell_from_mesh(test_meshes::box({-0.5, -0.5, -7}, {1, 1, 1}));
  cases.push_back({"box", *box, 1.0, 200});
  return cases;
}

TEST(Simplify, VdIsValidEverywhereOnASphere) {
  const geom::Mesh sphere = test_meshes::icosphere(2);
  for (const Case& k : viewcells())
    for (auto order : {geom::CollapseOrder::kBatched, geom::CollapseOrder::kGreedy}) {
      SCOPED_TRACE(std::string(k.name) + " " + geom::to_string(order));
      geom::SimplifyOptions o;
      o.order = order;
      o.theta = geom::deg_to_rad(k.theta_deg);
      geom::SimplifyStats st;
      auto r = geom::simplify(sphere, k.cell, o, &st);
      ASSERT_TRUE(r) << r.status().to_string();
      EXPECT_LT(st.output_triangles, sphere.num_triangles());
      EXPECT_GT(st.refused_error + st.refused_undecided, 0u) << "the bound never bit: the test proves little";
      EXPECT_LE(st.proven_error, o.theta);
      const Checked c = recheck(sphere, *r, k.cell, o.theta, k.recheck_points);
      expect_proven_mapping(c);
      ASSERT_EQ(r->vertex_images.size(), sphere.positions.size());
    }
}

// A half-space whose viewers reach into the mesh: pieces on the viewers' side can be seen from
// arbitrarily near (error π) and must never be proven by the plane distance bound (a review found
// the distance shortcut accepting them with asin(r/d)).
TEST(Simplify, HalfspaceThroughTheMeshProvesNothingOnItsViewersSide) {
  const geom::Mesh sphere = test_meshes::icosphere(2);
  geom::Viewcell3 cell;
  cell.planes.push_back({{0, 0, 0.5}, {0, 0, 1}, true});  // viewers at z >= 0.5
  geom::SimplifyOptions o;
  o.theta = geom::deg_to_rad(10.0);
  geom::SimplifyStats st;
  auto r = geom::simplify(sphere, cell, o, &st);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_LT(st.output_triangles, sphere.num_triangles()) << "the cap below the plane should still simplify";
  EXPECT_LE(st.proven_error, o.theta);
  const Checked c = recheck(sphere, *r, cell, o.theta, 3000);
  EXPECT_EQ(c.invalid, 0u) << "of " << c.points;
  EXPECT_LT(c.worst_coverage, 1e-6);
  // Every output vertex above the plane is an input vertex: nothing there may move.
  std::set<std::array<double, 3>> input(sphere.positions.begin(), sphere.positions.end());
  for (const Vec3d& v : r->mesh.positions)
    if (v[2] > 0.5) EXPECT_TRUE(input.count(v)) << v[0] << " " << v[1] << " " << v[2];
}

TEST(Simplify, ClosestImagesStayValidEverywhere) {
  // The pieces mapped by orthogonal projection instead of the star's, original triangles made one
  // piece again: rechecked exactly as above (the coverage check sees a triangle merged while some of
  // its pieces lay outside the star), and each input vertex's image (the mapping file) too, since it
  // is now a corner of such a piece.
  // A bumpy sphere: orthogonal projections onto the coarse triangles are then often too far.
  geom::Mesh sphere = test_meshes::icosphere(3);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> bump(0.97, 1.03);
  for (Vec3d& p : sphere.positions) p = geom::scale(p, bump(rng));
  for (const Case& k : viewcells()) {
    if (std::string(k.name) == "box") continue;  // the polygon path is the same code after the map
    SCOPED_TRACE(k.name);
    geom::SimplifyOptions o;
    o.theta = geom::deg_to_rad(k.theta_deg);
    o.closest_images = true;
    geom::SimplifyStats st;
    auto r = geom::simplify(sphere, k.cell, o, &st);
    ASSERT_TRUE(r) << r.status().to_string();
    EXPECT_LT(st.output_triangles, sphere.num_triangles());
    EXPECT_GT(st.pieces_relaxed, 0u) << "no piece took the orthogonal projection: the test proves little";
    EXPECT_LE(st.proven_error, o.theta);
    const Checked c = recheck(sphere, *r, k.cell, o.theta, k.recheck_points);
    expect_proven_mapping(c);
    ASSERT_EQ(r->vertex_images.size(), sphere.positions.size());
    size_t invalid = 0;
    double offset = 0;
    for (size_t v = 0; v < sphere.positions.size(); ++v) {
      auto ok = geom::is_valid_exact(k.cell, sphere.positions[v], r->vertex_images[v], o.theta);
      if (!ok || !*ok) ++invalid;
      double d = 1e300;
      for (const auto& t : r->mesh.triangles)
        d = std::min(d, point_triangle_distance(r->vertex_images[v], r->mesh.positions[t[0]], r->mesh.positions[t[1]],
                                                r->mesh.positions[t[2]]));
      offset = std::max(offset, d);
    }
    EXPECT_EQ(invalid, 0u);
    EXPECT_LT(offset, 1e-12);
    // And it is the image of a proven piece: some piece has the vertex as a corner with that image.
    std::map<std::array<double, 3>, std::set<std::array<double, 3>>> corner_images;
    for (const auto& p : r->pieces)
      for (size_t j = 0; j < p.points.size(); ++j) corner_images[p.points[j]].insert(p.images[j]);
    size_t unproven = 0;
    for (size_t v = 0; v < sphere.positions.size(); ++v) {
      const auto it = corner_images.find(sphere.positions[v]);
      if (it == corner_images.end() || !it->second.count(r->vertex_images[v])) ++unproven;
    }
    EXPECT_EQ(unproven, 0u);
  }
}

TEST(Simplify, VdOnARealClosedMeshStaysClosedAndValid) {
  auto mesh = geom::read_mesh(testing_paths::shared("cad/gears.stl"));
  ASSERT_TRUE(mesh) << mesh.status().to_string();
  // The gears scaled into the unit box, a half-space viewcell below.
  const geom::Box3 b = geom::bounding_box(*mesh);
  const double s = 1 / std::max({b.max[0] - b.min[0], b.max[1] - b.min[1], b.max[2] - b.min[2]});
  for (Vec3d& p : mesh->positions)
    for (int k = 0; k < 3; ++k) p[size_t(k)] = (p[size_t(k)] - b.min[size_t(k)]) * s;
  geom::Viewcell3 half;
  half.planes.push_back({{0, 0, -3}, {0.2, 0.1, -1}, true});
  geom::SimplifyOptions o;
  o.theta = geom::deg_to_rad(0.2);
  o.target_triangles = 3000;
  geom::SimplifyStats st;
  auto r = geom::simplify(*mesh, half, o, &st);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_LT(st.output_triangles, mesh->num_triangles());
  const Checked c = recheck(*mesh, *r, half, o.theta, 1500);
  expect_proven_mapping(c);
  // Closed stays closed: every edge has exactly two triangles.
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const auto& f : r->mesh.triangles)
    for (int k = 0; k < 3; ++k) ++edges[std::minmax(f[size_t(k)], f[size_t((k + 1) % 3)])];
  for (const auto& [e, n] : edges) ASSERT_EQ(n, 2);
}

TEST(Simplify, StopsBeforeTheMappingOutgrowsItsMemory) {
  const geom::Mesh sphere = test_meshes::icosphere(3);
  geom::Viewcell3 half;
  half.planes.push_back({{0, 0, -6}, {0, 0, -1}, true});
  geom::SimplifyOptions o;
  o.theta = geom::deg_to_rad(0.5);
  o.max_mapping_bytes = 400 << 10;
  geom::SimplifyStats st;
  auto r = geom::simplify(sphere, half, o, &st);
  ASSERT_TRUE(r);
  EXPECT_TRUE(st.stopped_by_memory);
  EXPECT_LE(st.mapping_bytes, o.max_mapping_bytes);
  EXPECT_LT(st.output_triangles, sphere.num_triangles());
  const Checked c = recheck(sphere, *r, half, o.theta, 800);
  EXPECT_EQ(c.invalid, 0u);
  EXPECT_LT(c.worst_coverage, 1e-6);
}

geom::Mesh flat_grid(int n) {
  geom::Mesh grid;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) grid.positions.push_back({x / double(n), y / double(n), 0});
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const uint32_t v = uint32_t(y * (n + 1) + x);
      grid.triangles.push_back({v, v + 1, v + uint32_t(n) + 2});
      grid.triangles.push_back({v, v + uint32_t(n) + 2, v + uint32_t(n) + 1});
    }
  return grid;
}

TEST(Simplify, BoundariesStayWhereTheyAre) {
  // A flat grid: its border vertices must all survive, unmoved.
  const geom::Mesh grid = flat_grid(12);
  for (auto method : {geom::SimplifyMethod::kVd, geom::SimplifyMethod::kQem}) {
    geom::Viewcell3 eye;
    eye.points.push_back({0.5, 0.5, 3});
    geom::SimplifyOptions o;
    o.method = method;
    o.theta = geom::deg_to_rad(1);
    o.target_triangles = 10;
    auto r = geom::simplify(grid, eye, o);
    ASSERT_TRUE(r);
    EXPECT_LT(r->mesh.num_triangles(), grid.num_triangles());
    for (const Vec3d& p : grid.positions) {
      const bool border = p[0] == 0 || p[0] == 1 || p[1] == 0 || p[1] == 1;
      if (!border) continue;
      EXPECT_NE(std::find(r->mesh.positions.begin(), r->mesh.positions.end(), p), r->mesh.positions.end());
    }
  }
}

// The vertices no collapse may move, by their definition: on an edge that is not shared by exactly
// two triangles in opposite directions.
std::vector<Vec3d> irregular_edge_vertices(const geom::Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, std::vector<int>> edges;  // directions
  for (uint32_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = m.triangles[t][size_t(k)], b = m.triangles[t][size_t((k + 1) % 3)];
      edges[std::minmax(a, b)].push_back(a < b ? 1 : -1);
    }
  std::vector<Vec3d> out;
  for (const auto& [e, l] : edges)
    if (l.size() != 2 || l[0] == l[1]) out.push_back(m.positions[e.first]), out.push_back(m.positions[e.second]);
  return out;
}

// A closed "pillow" (two 12×12 grids, the top one bulging, joined along their borders) whose
// triangles are split into a left and a right half at x = 0.5: by material, or by corner UVs
// (uv = (x, y) on the left, (x + 10, y) on the right: a seam).
geom::Mesh pillow(bool uv_seam) {
  const int n = 12;
  geom::Mesh m;
  auto id = [&](int side, int x, int y) -> uint32_t {
    const bool border = x == 0 || y == 0 || x == n || y == n;
    return border ? uint32_t(y * (n + 1) + x) : uint32_t((side + 1) * (n + 1) * (n + 1) + y * (n + 1) + x);
  };
  for (int side = -1; side < 2; ++side)
    for (int y = 0; y <= n; ++y)
      for (int x = 0; x <= n; ++x) {
        const double u = x / double(n), v = y / double(n);
        const double h = side < 0 ? 0 : (side == 0 ? 0.3 : -0.2) * std::sin(u * geom::kPi) * std::sin(v * geom::kPi);
        m.positions.push_back({u, v, h});
      }
  for (int side = 0; side < 2; ++side)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const uint32_t a = id(side, x, y), b = id(side, x + 1, y), c = id(side, x + 1, y + 1), d = id(side, x, y + 1);
        // The two corner cells whose diagonal a-c would join three border vertices use b-d.
        const bool flip = (x == n - 1 && y == 0) || (x == 0 && y == n - 1);
        std::array<geom::Tri, 2> q = flip ? std::array<geom::Tri, 2>{geom::Tri{a, b, d}, geom::Tri{b, c, d}}
                                          : std::array<geom::Tri, 2>{geom::Tri{a, b, c}, geom::Tri{a, c, d}};
        for (geom::Tri t : q) {
          if (side == 1) std::swap(t[1], t[2]);
          m.triangles.push_back(t);
        }
      }
  for (const geom::Tri& t : m.triangles) {
    const double cx = (m.positions[t[0]][0] + m.positions[t[1]][0] + m.positions[t[2]][0]) / 3;
    if (!uv_seam) {
      m.triangle_materials.push_back(cx < 0.5 ? 0 : 1);
      continue;
    }
    for (uint32_t v : t) m.corner_uvs.push_back({m.positions[v][0] + (cx < 0.5 ? 0 : 10), m.positions[v][1]});
  }
  if (!uv_seam) m.materials = {{"left"}, {"right"}};
  return m;
}

TEST(Simplify, SeamsAndMaterialBordersSlideButStayBorders) {
  // A seam vertex may only slide along the seam onto its neighbour: the border stays the line
  // x = 0.5 through original vertices (fewer of them), no triangle crosses it, the UVs on each side
  // stay the linear function they were (checked at every output corner), and the mesh stays closed.
  for (bool uv_seam : {false, true})
    for (auto order : {geom::CollapseOrder::kBatched, geom::CollapseOrder::kGreedy})
      for (auto method : {geom::SimplifyMethod::kQem, geom::SimplifyMethod::kVd}) {
        SCOPED_TRACE(std::string(uv_seam ? "uv seam " : "materials ") + geom::to_string(order) + " " +
                     geom::to_string(method));
        const geom::Mesh m = pillow(uv_seam);
        geom::Viewcell3 eye;
        eye.points.push_back({0.5, 0.5, 4});
        geom::SimplifyOptions o;
        o.method = method;
        o.order = order;
        o.theta = geom::deg_to_rad(2);
        o.target_triangles = 40;
        auto r = geom::simplify(m, eye, o);
        ASSERT_TRUE(r) << r.status().to_string();
        const geom::Mesh& out = r->mesh;
        EXPECT_LT(out.num_triangles(), m.num_triangles() / 3);
        size_t border_in = 0, border_out = 0;
        for (const Vec3d& p : m.positions) border_in += p[0] == 0.5;
        std::set<std::pair<double, double>> border_points;
        for (const Vec3d& p : out.positions)
          if (p[0] == 0.5) border_points.insert({p[1], p[2]});
        border_out = border_points.size();
        EXPECT_LT(border_out, border_in) << "nothing slid along the border";
        for (uint32_t t = 0; t < out.num_triangles(); ++t) {
          const geom::Tri& f = out.triangles[t];
          const double cx = (out.positions[f[0]][0] + out.positions[f[1]][0] + out.positions[f[2]][0]) / 3;
          for (int k = 0; k < 3; ++k) {
            const Vec3d& p = out.positions[f[size_t(k)]];
            EXPECT_TRUE(cx < 0.5 ? p[0] <= 0.5 : p[0] >= 0.5) << "triangle " << t << " crosses the border";
            if (p[0] == 0.5)
              EXPECT_NE(std::find(m.positions.begin(), m.positions.end(), p), m.positions.end())
                  << "a border vertex moved";
            if (uv_seam) {
              // Per corner as in the input. Each side keeps its own chart: on the border exactly the
              // input's UVs, elsewhere interpolated on that side (near (x, y) + the side's offset).
              ASSERT_EQ(out.corner_uvs.size(), 3 * out.num_triangles());
              const geom::Vec2d& uv = out.corner_uvs[3 * t + size_t(k)];
              const double tol = p[0] == 0.5 ? 0 : 0.25;
              EXPECT_NEAR(uv[0], p[0] + (cx < 0.5 ? 0 : 10), tol);
              EXPECT_NEAR(uv[1], p[1], tol);
            } else {
              EXPECT_EQ(out.triangle_materials[t], cx < 0.5 ? 0 : 1);
            }
          }
        }
        // Closed by index (positions stay shared across the seam): every edge has two triangles.
        std::map<std::pair<uint32_t, uint32_t>, int> edges;
        for (const auto& f : out.triangles)
          for (int k = 0; k < 3; ++k) ++edges[std::minmax(f[size_t(k)], f[size_t((k + 1) % 3)])];
        for (const auto& [e, c] : edges) ASSERT_EQ(c, 2);
      }
}

TEST(Simplify, NonManifoldEdgesStayWhereTheyAre) {
  // A fin standing on a flat grid: three triangles at two of its edges.
  const int n = 12;
  geom::Mesh m = flat_grid(n);
  const uint32_t row = uint32_t(n / 2 * (n + 1)), top = uint32_t(m.positions.size());
  m.positions.push_back({0.25, 0.5, 0.3});
  m.triangles.push_back({row + 2, row + 3, top});
  const std::vector<Vec3d> fixed = irregular_edge_vertices(m);
  ASSERT_GT(fixed.size(), 4u * n);
  for (auto order : {geom::CollapseOrder::kBatched, geom::CollapseOrder::kGreedy}) {
    geom::SimplifyOptions o;
    o.method = geom::SimplifyMethod::kQem;
    o.order = order;
    o.target_triangles = 8;
    auto r = geom::simplify(m, geom::Viewcell3{}, o);
    ASSERT_TRUE(r) << r.status().to_string();
    EXPECT_LT(r->mesh.num_triangles(), m.num_triangles() / 2);
    for (const Vec3d& p : fixed)
      EXPECT_NE(std::find(r->mesh.positions.begin(), r->mesh.positions.end(), p), r->mesh.positions.end())
          << geom::to_string(order) << ": (" << p[0] << ", " << p[1] << ", " << p[2] << ") moved";
  }
}

// Largest distance from a sample of the input's vertices to the output surface (brute force).
double max_vertex_distance(const geom::Mesh& in, const geom::Mesh& out, size_t stride) {
  double worst = 0;
  for (size_t v = 0; v < in.positions.size(); v += stride) {
    double best = INFINITY;
    for (const geom::Tri& t : out.triangles)
      best = std::min(best, point_triangle_distance(in.positions[v], out.positions[t[0]], out.positions[t[1]],
                                                    out.positions[t[2]]));
    worst = std::max(worst, best);
  }
  return worst;
}

TEST(Simplify, BatchedOrderKeepsTheGreedyOrdersQuality) {
  // The batched passes reorder collapses among neighbours only: on a real scan the distance of the
  // input to the output stays close to strict quadric order's, and both reach the target.
  auto mesh = geom::read_mesh(testing_paths::shared("scans/bunny-closed.off"));
  ASSERT_TRUE(mesh) << mesh.status().to_string();
  const geom::Box3 b = geom::bounding_box(*mesh);
  const double diag = geom::norm(geom::sub(b.max, b.min));
  double dist[2] = {0, 0};
  size_t tris[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    geom::SimplifyOptions o;
    o.method = geom::SimplifyMethod::kQem;
    o.order = k == 0 ? geom::CollapseOrder::kBatched : geom::CollapseOrder::kGreedy;
    o.target_triangles = mesh->num_triangles() / 20;
    geom::SimplifyStats st;
    auto r = geom::simplify(*mesh, geom::Viewcell3{}, o, &st);
    ASSERT_TRUE(r) << r.status().to_string();
    EXPECT_TRUE(st.reached_target);
    tris[k] = r->mesh.num_triangles();
    dist[k] = max_vertex_distance(*mesh, r->mesh, 7) / diag;
  }
  EXPECT_LE(dist[0], 1.5 * dist[1]) << "batched " << dist[0] << " greedy " << dist[1] << " of the diagonal";
  EXPECT_GT(dist[1], 0);
  EXPECT_NEAR(double(tris[0]), double(tris[1]), 2);
}

TEST(Simplify, BaselinesReachTheirTarget) {
  const geom::Mesh sphere = test_meshes::icosphere(4);
  for (auto method : {geom::SimplifyMethod::kQem, geom::SimplifyMethod::kOpenMesh, geom::SimplifyMethod::kMeshopt}) {
    geom::SimplifyOptions o;
    o.method = method;
    o.target_triangles = 500;
    geom::SimplifyStats st;
    auto r = geom::simplify(sphere, geom::Viewcell3{}, o, &st);
    ASSERT_TRUE(r) << geom::to_string(method);
    EXPECT_LE(r->mesh.num_triangles(), 500u) << geom::to_string(method);
    EXPECT_GE(r->mesh.num_triangles(), 400u) << geom::to_string(method);
    EXPECT_TRUE(std::isnan(st.proven_error));
  }
}

TEST(Simplify, RefusesWhatItCannotDo) {
  const geom::Mesh sphere = test_meshes::icosphere(1);
  geom::SimplifyOptions o;
  EXPECT_EQ(geom::simplify(sphere, geom::Viewcell3{}, o).status().error(), geom::Error::kInvalidArgument);
  o.theta = 0.01;
  EXPECT_EQ(geom::simplify(sphere, geom::Viewcell3{}, o).status().error(), geom::Error::kInvalidArgument);
  geom::Viewcell3 eye;
  eye.points.push_back({0, 0, 5});
  o.theta = 2;  // ≥ π/2
  EXPECT_EQ(geom::simplify(sphere, eye, o).status().error(), geom::Error::kInvalidArgument);
  geom::Mesh bad = sphere;
  bad.positions[0][0] = std::nan("");
  o.theta = 0.01;
  EXPECT_EQ(geom::simplify(bad, eye, o).status().error(), geom::Error::kInvalidArgument);
}

}  // namespace

// Diagnostics against hand-built cases, a brute-force edge count on random
// soups, and CGAL's Polygon_mesh_processing on real closed meshes.
#include "geom/diagnostics.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "geom/io.h"
#include "test_meshes.h"
#include "test_paths.h"

namespace {

using geom::Mesh;

using test_meshes::unit_cube;  // outward counter-clockwise faces, two per side, the bottom first

TEST(Diagnostics, UnitCubeIsClosedWithVolumeOne) {
  auto d = geom::diagnose(unit_cube());
  EXPECT_EQ(d.vertices, 8u);
  EXPECT_EQ(d.triangles, 12u);
  EXPECT_EQ(d.edges, 18u);
  EXPECT_EQ(d.components, 1u);
  EXPECT_EQ(d.boundary_edges, 0u);
  EXPECT_EQ(d.non_manifold_edges, 0u);
  EXPECT_EQ(d.non_manifold_vertices, 0u);
  EXPECT_TRUE(d.closed);
  EXPECT_TRUE(d.consistently_oriented);
  EXPECT_DOUBLE_EQ(d.area, 6.0);
  ASSERT_TRUE(d.volume.has_value());
  EXPECT_DOUBLE_EQ(*d.volume, 1.0);
}

TEST(Diagnostics, FarFromOriginVolumeKeepsPrecision) {
  Mesh m = unit_cube();
  for (auto& p : m.positions)
    for (double& c : p) c = c * 1e-3 + 1e6;
  auto d = geom::diagnose(m);
  ASSERT_TRUE(d.volume.has_value());
  // The represented cube's edge is the exact difference of the two doubles.
  const double e = (1e6 + 1e-3) - 1e6;
  EXPECT_NEAR(*d.volume, e * e * e, 1e-12 * e * e * e);
}

// A small cube inside a big one, inverted (a hollow solid's inner shell), and a
// separate inverted cube: the total volume stays positive, each shell's own
// sign is counted (unit_cube: one vertex-connected component).
TEST(Diagnostics, InwardComponentsAreCountedPerShell) {
  Mesh m = unit_cube();
  EXPECT_EQ(geom::diagnose(m).inward_components, 0u);
  const Mesh small = unit_cube();
  for (int copy = 0; copy < 2; ++copy) {
    const uint32_t base = uint32_t(m.positions.size());
    for (auto p : small.positions) {
      for (double& c : p) c = copy == 0 ? 3 + 0.25 * c : 10 + 0.5 * c;
      m.positions.push_back(p);
    }
    for (auto t : small.triangles) m.triangles.push_back({base + t[0], base + t[2], base + t[1]});  // inverted
  }
  for (auto& p : m.positions)
    if (p[0] < 2) p = {p[0] * 5, p[1] * 5, p[2] * 5};  // the first cube grows to [0, 5]^3 around the second
  const auto d = geom::diagnose(m);
  EXPECT_EQ(d.components, 3u);
  ASSERT_TRUE(d.volume.has_value());
  EXPECT_NEAR(*d.volume, 125.0 - 0.25 * 0.25 * 0.25 - 0.125, 1e-12);
  EXPECT_EQ(d.inward_components, 2u);
}

TEST(Diagnostics, FlippedFaceIsInconsistent) {
  Mesh m = unit_cube();
  std::swap(m.triangles[3][0], m.triangles[3][1]);
  auto d = geom::diagnose(m);
  EXPECT_FALSE(d.consistently_oriented);
  EXPECT_EQ(d.inconsistent_edges, 3u);
  EXPECT_TRUE(d.closed);
}

TEST(Diagnostics, OpenCubeHasOneBoundaryLoop) {
  Mesh m = unit_cube();
  m.triangles.erase(m.triangles.begin(), m.triangles.begin() + 2);  // remove the bottom
  auto d = geom::diagnose(m);
  EXPECT_EQ(d.boundary_edges, 4u);
  EXPECT_EQ(d.boundary_loops, 1u);
  EXPECT_FALSE(d.closed);
  EXPECT_FALSE(d.volume.has_value());
}

TEST(Diagnostics, BowtieVertexIsNonManifold) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  auto d = geom::diagnose(m);
  EXPECT_EQ(d.non_manifold_vertices, 1u);
  EXPECT_EQ(d.non_manifold_edges, 0u);
  EXPECT_EQ(d.components, 1u);
  EXPECT_EQ(d.boundary_loops, 1u);  // the two loops touch at vertex 0
}

TEST(Diagnostics, ThreeTrianglesOnOneEdge) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  auto d = geom::diagnose(m);
  EXPECT_EQ(d.non_manifold_edges, 1u);
  EXPECT_EQ(d.non_manifold_vertices, 2u);
  EXPECT_EQ(d.boundary_edges, 6u);
}

TEST(Diagnostics, DegenerateDecidedExactly) {
  Mesh m;
  // Exactly collinear (representable), nearly collinear (not), repeated index.
  m.positions = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3.0000000000000004}, {0.1, 0.2, 0.3}, {0.3, 0.6, 0.9}};
  m.triangles = {{0, 1, 2}, {0, 1, 3}, {0, 0, 1}, {0, 4, 5}};
  auto d = geom::diagnose(m);
  // 0.1*3 != 0.3 in binary: {0, 4, 5} is not exactly collinear although it looks it.
  const bool t3_collinear = (0.3 == 3 * 0.1) && (0.6 == 3 * 0.2) && (0.9 == 3 * 0.3);
  EXPECT_EQ(d.degenerate_triangles, t3_collinear ? 3u : 2u);
}

TEST(Diagnostics, DuplicatesInAnyOrder) {
  Mesh m = unit_cube();
  m.triangles.push_back({2, 1, 0});
  m.triangles.push_back({1, 0, 2});
  auto d = geom::diagnose(m);
  EXPECT_EQ(d.duplicate_triangles, 2u);
  EXPECT_EQ(d.non_manifold_edges, 3u);
}

// Brute force: count sides per undirected edge with a map, O(T log T) but
// written independently of the sort-and-scan of diagnose().
TEST(Diagnostics, EdgeCountsMatchBruteForceOnRandomSoups) {
  for (uint64_t i = 0; i < 200; ++i) {
    std::mt19937_64 rng(1234 + i);
    SCOPED_TRACE("seed " + std::to_string(1234 + i));
    Mesh m;
    const int nv = 4 + int(rng() % 12);
    for (int v = 0; v < nv; ++v) m.positions.push_back({double(rng() % 7), double(rng() % 7), double(rng() % 7)});
    const int nt = 1 + int(rng() % 30);
    for (int t = 0; t < nt; ++t)
      m.triangles.push_back({uint32_t(rng() % nv), uint32_t(rng() % nv), uint32_t(rng() % nv)});
    std::map<std::pair<uint32_t, uint32_t>, int> count;
    std::set<std::array<uint32_t, 3>> seen;
    size_t dup = 0;
    for (const auto& t : m.triangles) {
      for (int k = 0; k < 3; ++k) {
        uint32_t a = t[k], b = t[(k + 1) % 3];
        if (a != b) ++count[{std::min(a, b), std::max(a, b)}];
      }
      auto s = t;
      std::sort(s.begin(), s.end());
      if (!seen.insert(s).second) ++dup;
    }
    size_t bnd = 0, nm = 0;
    for (auto& [e, c] : count) {
      bnd += c == 1;
      nm += c >= 3;
    }
    auto d = geom::diagnose(m);
    EXPECT_EQ(d.edges, count.size());
    EXPECT_EQ(d.boundary_edges, bnd);
    EXPECT_EQ(d.non_manifold_edges, nm);
    EXPECT_EQ(d.duplicate_triangles, dup);
    const geom::EdgeUseCounts c = geom::count_edge_uses(m);  // the closed? shortcut, same brute force
    EXPECT_EQ(c.boundary_edges, bnd);
    EXPECT_EQ(c.non_manifold_edges, nm);
  }
}

// CGAL's measure functions on a Surface_mesh built from the same soup.
void expect_matches_cgal(const std::string& rel) {
  auto mesh = geom::read_mesh(testing_paths::shared(rel));
  ASSERT_TRUE(mesh) << mesh.status().to_string();
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using SM = CGAL::Surface_mesh<K::Point_3>;
  std::vector<K::Point_3> pts;
  for (auto& p : mesh->positions) pts.emplace_back(p[0], p[1], p[2]);
  std::vector<std::vector<std::size_t>> polys;
  for (auto& t : mesh->triangles) polys.push_back({t[0], t[1], t[2]});
  SM sm;
  namespace PMP = CGAL::Polygon_mesh_processing;
  ASSERT_TRUE(PMP::is_polygon_soup_a_polygon_mesh(polys));
  PMP::polygon_soup_to_polygon_mesh(pts, polys, sm);
  auto d = geom::diagnose(*mesh);
  EXPECT_TRUE(d.closed);
  EXPECT_TRUE(CGAL::is_closed(sm));
  EXPECT_NEAR(d.area, PMP::area(sm), 1e-9 * d.area);
  ASSERT_TRUE(d.volume.has_value());
  EXPECT_NEAR(*d.volume, PMP::volume(sm), 1e-9 * std::abs(*d.volume));
  EXPECT_EQ(*d.volume > 0, PMP::is_outward_oriented(sm));
}

TEST(DiagnosticsReal, SpotMatchesCgal) { expect_matches_cgal("cad/spot.obj"); }
TEST(DiagnosticsReal, FandiskMatchesCgal) { expect_matches_cgal("cad/fandisk.obj"); }
TEST(DiagnosticsReal, ArmadilloMatchesCgal) { expect_matches_cgal("scans/armadillo.obj"); }

TEST(DiagnosticsReal, StanfordBunnyCounts) {
  auto mesh = geom::read_mesh(testing_paths::shared("scans/stanford-bunny.obj"));
  ASSERT_TRUE(mesh) << mesh.status().to_string();
  auto d = geom::diagnose(*mesh);
  // Counts from ../shared/data/README.md (independent script).
  EXPECT_EQ(d.triangles, 69451u);
  EXPECT_EQ(d.boundary_edges, 223u);
  EXPECT_EQ(d.non_manifold_edges, 0u);
  EXPECT_EQ(d.components, 1u);
  EXPECT_FALSE(d.closed);
}

}  // namespace

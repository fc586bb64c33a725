// geom::WindingTree (winding.h) against the O(T) generalized winding number
// (the exact sum of solid angles, geom::generalized_winding_number): real
// closed and open meshes of ../shared/data at random and near-surface
// points, and overlapping generated shells (winding 2 where they overlap).
#include "geom/winding.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "geom/io.h"
#include "geom/vec.h"
#include "geom/watertight.h"
#include "test_meshes.h"

namespace {

using geom::Mesh;
using geom::Vec3d;

// Points in the bounding box widened by 20 %, half of them within 1 % of the
// diagonal of a random triangle's centroid (where the tree must expand).
std::vector<Vec3d> probe_points(const Mesh& m, int n, uint32_t seed) {
  Vec3d lo = m.positions[0], hi = lo;
  for (const Vec3d& p : m.positions)
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], p[d]), hi[d] = std::max(hi[d], p[d]);
  const double diag = geom::norm(geom::sub(hi, lo));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1), s(-0.01, 0.01);
  std::uniform_int_distribution<size_t> tri(0, m.triangles.size() - 1);
  std::vector<Vec3d> q;
  for (int i = 0; i < n; ++i) {
    if (i % 2 == 0) {
      Vec3d p;
      for (int d = 0; d < 3; ++d) p[d] = lo[d] - 0.2 * (hi[d] - lo[d]) + u(rng) * 1.4 * (hi[d] - lo[d]);
      q.push_back(p);
    } else {
      const geom::Tri& t = m.triangles[tri(rng)];
      Vec3d p;
      for (int d = 0; d < 3; ++d)
        p[d] = (m.positions[t[0]][d] + m.positions[t[1]][d] + m.positions[t[2]][d]) / 3 + s(rng) * diag;
      q.push_back(p);
    }
  }
  return q;
}

double worst_error(const Mesh& m, const std::vector<Vec3d>& q, double beta) {
  const geom::WindingTree tree(m.positions, m.triangles, beta);
  double worst = 0;
  for (const Vec3d& p : q) worst = std::max(worst, std::fabs(tree.at(p) - geom::generalized_winding_number(m, p)));
  return worst;
}

Mesh shared_mesh(const std::string& rel) {
  auto m = geom::read_mesh(std::string(VISCELL_SHARED_DATA) + "/" + rel);
  if (!m) return {};
  return std::move(*m);
}

TEST(WindingTree, MatchesTheExactSumOnRealMeshes) {
  for (const char* rel : {"cad/spot.obj", "scans/stanford-bunny.obj", "broken/mech-holes-shark.off"}) {
    const Mesh m = shared_mesh(rel);
    if (m.triangles.empty()) GTEST_SKIP() << rel << " not found";
    const auto q = probe_points(m, 400, 7);
    const double e2 = worst_error(m, q, 2.0), e4 = worst_error(m, q, 4.0);
    // The first-order (dipole) term's error falls with the opening
    // distance: measured worst 0.069 (beta 2) and 0.016 (beta 4) over
    // these meshes, most of it at points within 1 % of the diagonal of the
    // surface.
    EXPECT_LT(e2, 0.1) << rel;
    EXPECT_LT(e4, 0.025) << rel;
    EXPECT_LE(e4, e2 + 1e-12) << rel;
    // Far from everything, every node is a dipole: still within the bound.
    const geom::WindingTree tree(m.positions, m.triangles);
    EXPECT_NEAR(tree.at({1e3, -2e3, 5e2}), 0.0, 1e-6) << rel;
  }
}

// at_pair walks the tree once for two points: it must give at()'s bits for each, for pairs as the
// arrangement probes them (both sides of a triangle, close together) and for pairs far apart (the
// walks then share little: most nodes are visited for one point only).
TEST(WindingTree, PairIsBitIdenticalToTwoSingleQueries) {
  const Mesh m = shared_mesh("scans/stanford-bunny.obj");
  if (m.triangles.empty()) GTEST_SKIP() << "stanford-bunny.obj not found";
  for (double beta : {2.0, 4.0}) {
    const geom::WindingTree tree(m.positions, m.triangles, beta);
    const auto far = probe_points(m, 200, 11);
    size_t checked = 0;
    for (size_t f = 0; f < m.triangles.size(); f += 97) {
      const geom::Tri& t = m.triangles[f];
      const Vec3d &p = m.positions[t[0]], &q = m.positions[t[1]], &r = m.positions[t[2]];
      const Vec3d n = geom::cross(geom::sub(q, p), geom::sub(r, p));
      const Vec3d c{(p[0] + q[0] + r[0]) / 3, (p[1] + q[1] + r[1]) / 3, (p[2] + q[2] + r[2]) / 3};
      const Vec3d u = geom::scale(n, 1e-4);
      const std::pair<Vec3d, Vec3d> pairs[2] = {{geom::add(c, u), geom::sub(c, u)}, {c, far[f % far.size()]}};
      for (const auto& [a, b] : pairs) {
        double wa = -7, wb = -7;
        tree.at_pair(a, b, &wa, &wb);
        ASSERT_EQ(wa, tree.at(a)) << "triangle " << f;
        ASSERT_EQ(wb, tree.at(b)) << "triangle " << f;
        ++checked;
      }
    }
    EXPECT_GT(checked, 1000u);
  }
}

TEST(WindingTree, CountsOverlappingShells) {
  Mesh m = test_meshes::box_between({0, 0, 0}, {2, 2, 2});
  test_meshes::append(m, test_meshes::box_between({1, 1, 1}, {3, 3, 3}));
  const geom::WindingTree tree(m.positions, m.triangles);
  EXPECT_NEAR(tree.at({1.5, 1.5, 1.5}), 2.0, 1e-9);  // inside both (near leaves: exact)
  EXPECT_NEAR(tree.at({0.5, 0.5, 0.5}), 1.0, 1e-9);
  EXPECT_NEAR(tree.at({2.5, 2.5, 2.5}), 1.0, 1e-9);
  EXPECT_NEAR(tree.at({0.5, 2.5, 0.5}), 0.0, 1e-9);
  // Flipped: -1.
  const geom::WindingTree inv(m.positions, test_meshes::flipped(m).triangles);
  EXPECT_NEAR(inv.at({0.5, 0.5, 0.5}), -1.0, 1e-9);
}

TEST(WindingTree, EmptyAndDegenerateInputs) {
  const geom::WindingTree empty({}, {});
  EXPECT_EQ(empty.at({0, 0, 0}), 0.0);
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  m.triangles = {{0, 1, 2}};  // collinear
  const geom::WindingTree line(m.positions, m.triangles);
  EXPECT_EQ(line.at({0.5, 1, 0}), 0.0);
}

}  // namespace

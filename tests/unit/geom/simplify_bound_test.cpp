// Method vd with the bound function (a displacement bound per triangle instead of the pieces),
// checked against the pieces themselves: the same run tracks them beside the bound (audit_pieces),
// every piece corner's displacement must lie within its triangle's bound, and the pieces' points
// and images are rechecked by the exact predicate geom::is_valid_exact at the bound's Θ.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "geom/simplify.h"
#include "geom/vec.h"
#include "internal/simplify_collapse.h"
#include "test_meshes.h"

namespace {

using geom::Vec3d;

struct Outcome {
  geom::SimplifyResult r;
  geom::SimplifyStats st;
};

Outcome run(const geom::Mesh& mesh, const geom::Viewcell3& cell, double theta, size_t target, bool bound, bool audit) {
  geom::detail::CollapseOptions o;
  o.cell = &cell;
  o.theta = theta;
  o.target_triangles = target;
  o.bound_only = bound;
  o.audit_pieces = audit;
  Outcome out;
  auto r = geom::detail::collapse_simplify(mesh, o, out.st);
  EXPECT_TRUE(r) << r.status().to_string();
  if (r) out.r = std::move(*r);
  return out;
}

struct Audit {
  size_t corners = 0, outside = 0, points = 0, invalid = 0;
  double tightest = 0;  // the largest |q − p| / bound over the corners
};

// Every piece corner within its triangle's bound; corners and centroids decided exactly at theta.
Audit audit(const Outcome& o, const geom::Viewcell3& cell, double theta, size_t max_points) {
  Audit a;
  const size_t stride = std::max<size_t>(1, o.r.pieces.size() * 5 / max_points);
  for (size_t i = 0; i < o.r.pieces.size(); ++i) {
    const auto& p = o.r.pieces[i];
    const double bound = o.r.triangle_drift.at(p.triangle);
    Vec3d cp{0, 0, 0}, cq{0, 0, 0};
    for (size_t k = 0; k < p.points.size(); ++k) {
      const double d = geom::norm(geom::sub(p.images[k], p.points[k]));
      ++a.corners;
      if (!(d <= bound)) ++a.outside;
      if (bound > 0) a.tightest = std::max(a.tightest, d / bound);
      cp = geom::axpy(cp, 1.0 / double(p.points.size()), p.points[k]);
      cq = geom::axpy(cq, 1.0 / double(p.points.size()), p.images[k]);
    }
    if (theta <= 0 || i % stride) continue;
    std::vector<std::pair<Vec3d, Vec3d>> pts = {{cp, cq}};
    for (size_t k = 0; k < p.points.size(); ++k) pts.push_back({p.points[k], p.images[k]});
    for (const auto& [m, s] : pts) {
      ++a.points;
      auto v = geom::is_valid_exact(cell, m, s, theta);
      if (!v || !*v) ++a.invalid;
    }
  }
  return a;
}

struct Case {
  const char* name;
  geom::Viewcell3 cell;
  size_t max_points;  // rechecked exactly (~1 ms a point for a plane, ~30 ms for a box)
};

std::vector<Case> cases() {
  std::vector<Case> c;
  geom::Viewcell3 half, plane, eye;
  half.planes.push_back({{0, 0, -6}, {0.1, 0.2, -1}, true});
  c.push_back({"halfspace", half, 1500});
  plane.planes.push_back({{0, 0, -3}, {0, 0.3, 1}, false});
  c.push_back({"plane", plane, 1500});
  eye.points.push_back({0.3, -0.2, -4});
  c.push_back({"eye", eye, 6000});
  c.push_back({"box", *geom::viewcell_from_mesh(test_meshes::box({-0.5, -0.5, -7}, {1, 1, 1})), 150});
  return c;
}

// Without Θ both functions make the same collapses: the bound run carries the pieces beside it, and
// the pieces (the function itself, as method vd with pieces computes it) must stay within the bound.
TEST(SimplifyBound, EveryPieceStaysWithinItsTrianglesBound) {
  for (uint64_t seed = 1; seed <= 1; ++seed) {
    const geom::Mesh mesh = test_meshes::bumpy_sphere(3, 0.04, seed);
    for (const Case& k : cases()) {
      if (!k.cell.polygons.empty()) continue;  // the pieces' polygon bounds take minutes without Θ
      SCOPED_TRACE(std::string(k.name) + " seed " + std::to_string(seed));
      const auto t0 = std::chrono::steady_clock::now();
      const Outcome pieces = run(mesh, k.cell, 0, 160, false, false);
      const Outcome bound = run(mesh, k.cell, 0, 160, true, true);
      EXPECT_GT(bound.st.collapses, 500u);
      // The same collapses, mesh and vertex images as with the pieces.
      ASSERT_EQ(bound.r.mesh.triangles, pieces.r.mesh.triangles);
      ASSERT_EQ(bound.r.mesh.positions, pieces.r.mesh.positions);
      ASSERT_EQ(bound.r.vertex_images, pieces.r.vertex_images);
      ASSERT_EQ(bound.r.pieces.size(), pieces.r.pieces.size());
      ASSERT_EQ(bound.r.triangle_drift.size(), bound.r.mesh.triangles.size());
      // A bound, so no tighter than what the pieces' closed forms prove.
      EXPECT_GE(bound.st.proven_error, pieces.st.proven_error);
      const double theta = bound.st.proven_error < geom::kPi / 2 ? bound.st.proven_error : 0;
      const Audit a = audit(bound, k.cell, theta, k.max_points);
      EXPECT_EQ(a.outside, 0u) << "of " << a.corners << " corners";
      EXPECT_GT(a.tightest, 0.2) << "the bound is never near the displacement: the test proves little";
      if (k.cell.points.size() + k.cell.planes.size() > 0) {
        EXPECT_GT(theta, 0) << "nothing proven";
      }
      EXPECT_EQ(a.invalid, 0u) << "of " << a.points << " points at " << geom::rad_to_deg(theta) << " deg";
      std::printf("%s seed %d: %.0f ms, tightest %.3f, proven %.4g deg (pieces %.4g deg), %zu points\n", k.name,
                  int(seed), std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
                  a.tightest, geom::rad_to_deg(bound.st.proven_error), geom::rad_to_deg(pieces.st.proven_error),
                  a.points);
    }
  }
}

// With Θ: every accepted collapse is proven by the bound; the pieces beside it are rechecked at Θ.
TEST(SimplifyBound, ProvenWithinThetaByTheExactPredicate) {
  const geom::Mesh mesh = test_meshes::bumpy_sphere(3, 0.03, 5);
  for (const Case& k : cases()) {
    SCOPED_TRACE(k.name);
    const double theta = geom::deg_to_rad(k.cell.polygons.empty() ? 0.5 : 2.0);
    const Outcome bound = run(mesh, k.cell, theta, 0, true, true);
    EXPECT_GT(bound.st.collapses, 50u);
    EXPECT_GT(bound.st.refused_undecided, 0u) << "the bound never bit: the test proves little";
    EXPECT_GT(bound.st.triangles_bounded, 0u);
    EXPECT_LE(bound.st.proven_error, theta);
    const auto t0 = std::chrono::steady_clock::now();
    const Audit a = audit(bound, k.cell, theta, k.max_points);
    EXPECT_EQ(a.outside, 0u) << "of " << a.corners << " corners";
    EXPECT_EQ(a.invalid, 0u) << "of " << a.points << " points";
    std::printf("%s: %zu collapses, %zu undecided, recheck %.0f ms, %zu points\n", k.name, bound.st.collapses,
                bound.st.refused_undecided,
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(), a.points);
  }
}

// A half-space whose viewers reach into the mesh: nothing on their side may move (error π there).
TEST(SimplifyBound, HalfspaceThroughTheMeshProvesNothingOnItsViewersSide) {
  const geom::Mesh sphere = test_meshes::icosphere(3);
  geom::Viewcell3 cell;
  cell.planes.push_back({{0, 0, 0.5}, {0, 0, 1}, true});  // viewers at z >= 0.5
  geom::SimplifyOptions o;
  o.theta = geom::deg_to_rad(10.0);
  o.function = geom::SimplifyFunction::kBound;
  geom::SimplifyStats st;
  auto r = geom::simplify(sphere, cell, o, &st);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_LT(st.output_triangles, sphere.num_triangles()) << "the cap below the plane should still simplify";
  EXPECT_LE(st.proven_error, o.theta);
  EXPECT_TRUE(r->pieces.empty());
  std::set<std::array<double, 3>> input(sphere.positions.begin(), sphere.positions.end());
  for (const Vec3d& v : r->mesh.positions)
    if (v[2] > 0.5) {
      EXPECT_TRUE(input.count(v)) << v[0] << " " << v[1] << " " << v[2];
    }
}

TEST(SimplifyBound, RefusesClosestImages) {
  geom::Viewcell3 eye;
  eye.points.push_back({0, 0, -4});
  geom::SimplifyOptions o;
  o.theta = 0.01;
  o.function = geom::SimplifyFunction::kBound;
  o.closest_images = true;
  EXPECT_FALSE(geom::simplify(test_meshes::icosphere(1), eye, o));
}

}  // namespace

// The star index of method vd (which old pieces are clipped against which new triangle, each new
// piece proven as it is made, planes decided by the distance bound first) against brute force:
// every old piece clipped against every new triangle, all proven afterwards by the closed forms.
// The two must give bitwise the same mesh, mapping, proven bounds and decisions.
#include <gtest/gtest.h>

#include <random>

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

Outcome run(const geom::Mesh& mesh, const geom::Viewcell3& cell, double theta, size_t target, bool brute) {
  geom::detail::CollapseOptions o;
  o.cell = &cell;
  o.theta = theta;
  o.target_triangles = target;
  o.brute_force_star = brute;
  Outcome out;
  auto r = geom::detail::collapse_simplify(mesh, o, out.st);
  EXPECT_TRUE(r) << r.status().to_string();
  if (r) out.r = std::move(*r);
  return out;
}

void expect_same(const Outcome& a, const Outcome& b) {
  EXPECT_EQ(a.st.collapses, b.st.collapses);
  EXPECT_EQ(a.st.evaluated, b.st.evaluated);
  EXPECT_EQ(a.st.refused_error, b.st.refused_error);
  EXPECT_EQ(a.st.refused_undecided, b.st.refused_undecided);
  EXPECT_EQ(a.st.refused_fold, b.st.refused_fold);
  EXPECT_EQ(a.st.pieces, b.st.pieces);
  EXPECT_EQ(a.st.proven_error, b.st.proven_error);
  ASSERT_EQ(a.r.mesh.triangles, b.r.mesh.triangles);
  ASSERT_EQ(a.r.mesh.positions, b.r.mesh.positions);
  ASSERT_EQ(a.r.vertex_images, b.r.vertex_images);
  ASSERT_EQ(a.r.pieces.size(), b.r.pieces.size());
  for (size_t i = 0; i < a.r.pieces.size(); ++i) {
    const auto &p = a.r.pieces[i], &q = b.r.pieces[i];
    ASSERT_EQ(p.original_triangle, q.original_triangle) << "piece " << i;
    ASSERT_EQ(p.triangle, q.triangle) << "piece " << i;
    ASSERT_EQ(p.points, q.points) << "piece " << i;
    ASSERT_EQ(p.images, q.images) << "piece " << i;
  }
}

TEST(Simplify, StarIndexClipsWhatBruteForceClips) {
  geom::Viewcell3 half, eye, box;
  half.planes.push_back({{0, 0, -6}, {0.1, 0.2, -1}, true});
  eye.points.push_back({0.3, -0.2, -4});
  box = *geom::viewcell_from_mesh(test_meshes::box({-0.5, -0.5, -7}, {1, 1, 1}));
  struct Case {
    const char* name;
    const geom::Viewcell3* cell;
    double theta_deg;
    size_t target;
  };
  // With Θ (the bound refuses some collapses, so refused stars are compared too) and without
  // (a size target only: every bound is computed at the output).
  const Case cases[] = {{"halfspace", &half, 0.5, 0},
                        {"halfspace, no theta", &half, 0, 150},
                        {"eye", &eye, 0.5, 0},
                        {"box", &box, 2.0, 400}};
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const geom::Mesh mesh = test_meshes::bumpy_sphere(3, 0.02 * double(seed), seed);
    for (const Case& k : cases) {
      SCOPED_TRACE(std::string(k.name) + " seed " + std::to_string(seed));
      const Outcome fast = run(mesh, *k.cell, geom::deg_to_rad(k.theta_deg), k.target, false);
      const Outcome brute = run(mesh, *k.cell, geom::deg_to_rad(k.theta_deg), k.target, true);
      EXPECT_GT(fast.st.collapses, 100u);
      if (k.theta_deg > 0 && k.target == 0) {
        EXPECT_GT(fast.st.refused_error + fast.st.refused_undecided, 0u);
      }
      expect_same(fast, brute);
    }
  }
}

}  // namespace

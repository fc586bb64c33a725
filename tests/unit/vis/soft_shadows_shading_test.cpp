// Shading of the soft-shadow image (thesis ch. 13 §3.3.3 bent normals, app. B
// edge filter): the bent terms against brute force over all faces, the leak
// of interpolated vertex normals into light-back-facing faces that bent
// normals remove, and the filter against the analytic values at a step.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_meshes.h"
#include "vis/soft_shadows.h"

namespace {

using geom::Vec3d;

TEST(BentNormals, TermsEqualBruteForceOverFaces) {
  geom::Mesh m =
      test_meshes::transformed(test_meshes::icosphere(1), test_meshes::rotation(0.2, 0.4, 0.1), {1, 2, 0}, 2);
  const Vec3d light{6, -3, 5};
  const std::vector<double> lb = vis::bent_light_terms(m, light);
  ASSERT_EQ(lb.size(), m.positions.size());
  for (size_t v = 0; v < m.positions.size(); ++v) {
    double best = INFINITY;
    for (const auto& t : m.triangles) {
      bool has = false;
      for (uint32_t k : t) has = has || m.positions[k] == m.positions[v];
      if (!has) continue;
      const Vec3d n = geom::normalized(geom::cross(geom::sub(m.positions[t[1]], m.positions[t[0]]),
                                                   geom::sub(m.positions[t[2]], m.positions[t[0]])));
      best = std::min(best, geom::dot(geom::normalized(geom::sub(light, m.positions[v])), n));
    }
    EXPECT_NEAR(lb[v], best, 1e-12) << "vertex " << v;
  }
}

// A coarse sphere lit from the side: smooth vertex normals light some pixels of light-back-facing faces
// (the leak of fig. 13.9); the bent term is zero on every one of them.
TEST(BentNormals, NoLightLeaksIntoLightBackFacingFaces) {
  const geom::Mesh m = test_meshes::icosphere(1);
  const Vec3d light{5, 1, 0.5};
  vis::ShadowCamera cam{{1, -5, 0.3}, {0, 0, 0}, {0, 0, 0}, 30, 96, 96};
  auto v = vis::compute_view_samples(m, cam);
  ASSERT_TRUE(v.is_ok());
  std::vector<float> ones(v->triangle.size(), 1.0f);
  vis::ShadingOptions lambert, bent;
  lambert.mode = vis::ShadowShading::kLambert;
  bent.mode = vis::ShadowShading::kBent;
  const std::vector<float> sl = vis::shade_visible_fraction(m, *v, ones, light, lambert);
  const std::vector<float> sb = vis::shade_visible_fraction(m, *v, ones, light, bent);
  int back = 0, leaks = 0, front_lit = 0;
  for (size_t pix = 0; pix < ones.size(); ++pix) {
    const uint32_t t = v->triangle[pix];
    if (t == vis::kNoHit) {
      EXPECT_EQ(sl[pix], 1.0f);  // no hit: the input value is kept (NaN in the command)
      continue;
    }
    const auto& tr = m.triangles[t];
    const Vec3d n = geom::cross(geom::sub(m.positions[tr[1]], m.positions[tr[0]]),
                                geom::sub(m.positions[tr[2]], m.positions[tr[0]]));
    if (geom::dot(n, geom::sub(light, m.positions[tr[0]])) < 0) {
      ++back;
      leaks += sl[pix] > 0.02f;
      EXPECT_EQ(sb[pix], 0.0f) << "pixel " << pix;
    } else {
      front_lit += sb[pix] > 0.1f;
    }
    EXPECT_GE(sb[pix], 0.0f);
    EXPECT_LE(sb[pix], 1.0f);
  }
  EXPECT_GT(back, 100);
  EXPECT_GT(leaks, 10);  // the artefact exists with plain vertex normals
  EXPECT_GT(front_lit, 500);
}

TEST(EdgeFilter, QuarterHalfQuarterAcrossAStep) {
  const int w = 6, h = 4;
  std::vector<float> img(size_t(w * h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img[size_t(y * w + x)] = x < 3 ? 0.0f : 1.0f;
  const std::vector<float> f = vis::edge_filter(img, w, h, 0.25);
  for (int y = 0; y < h; ++y) {
    EXPECT_EQ(f[size_t(y * w + 0)], 0.0f);
    EXPECT_EQ(f[size_t(y * w + 1)], 0.0f);
    EXPECT_FLOAT_EQ(f[size_t(y * w + 2)], 0.25f);  // 1/4 of the right neighbour
    EXPECT_FLOAT_EQ(f[size_t(y * w + 3)], 0.75f);
    EXPECT_EQ(f[size_t(y * w + 4)], 1.0f);
  }
  // A NaN neighbour is left out and the weights renormalized: column 2 without its lower-left neighbour.
  img[size_t(2 * w + 1)] = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> g = vis::edge_filter(img, w, h, 0.25);
  EXPECT_TRUE(std::isnan(g[size_t(2 * w + 1)]));
  // Row 1, column 2: weights 1/16 of the NaN pixel removed: (4/16 · 1) / (15/16) of the right column.
  EXPECT_FLOAT_EQ(g[size_t(1 * w + 2)], float((0.25) / (15.0 / 16)));
}

}  // namespace

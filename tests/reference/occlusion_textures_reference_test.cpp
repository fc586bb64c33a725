// vis::occlusion_texture_visibility (thesis ch. 11, orthographic slices, SAT,
// probabilistic fusion) against the analytic visibility integral of an
// aligned scene (ground, square occluder and rect light all parallel: the
// occluded fraction of the light is the overlap of two squares) and against
// vis::compute_shadows (exact, 32² grid light samples).
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "vis/occlusion_textures.h"
#include "vis/soft_shadows.h"

namespace {

using geom::Vec3d;

constexpr double kLightZ = 3, kOccZ = 1;

// Ground [-3, 3]² at z = 0 (triangles 0, 1), the occluder [-h, h]² at z = kOccZ.
geom::Mesh scene(double h) {
  geom::Mesh m;
  m.positions = {{-3, -3, 0},     {3, -3, 0},     {3, 3, 0},     {-3, 3, 0},
                 {-h, -h, kOccZ}, {h, -h, kOccZ}, {h, h, kOccZ}, {-h, h, kOccZ}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
  return m;
}

// The unit square light [-½, ½]² at z = kLightZ (times `size`).
vis::ShadowLight light(double size = 1) {
  vis::ShadowLight l;
  l.kind = vis::ShadowLightKind::kRect;
  l.origin = {-size / 2, -size / 2, kLightZ};
  l.axes = {Vec3d{size, 0, 0}, Vec3d{0, size, 0}, Vec3d{0, 0, 0}};
  return l;
}

vis::ShadowCamera camera() {
  vis::ShadowCamera c;
  c.eye = {0, -5, 6};
  c.target = {0, 0, 0};
  c.fov_deg = 50;
  c.width = c.height = 128;
  return c;
}

double overlap(double a0, double a1, double b0, double b1) {
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}

// V of a ground point (x, y, 0) exactly: the rays to the light cross z = kOccZ
// in the square of side size·kOccZ/kLightZ centred at (1 − kOccZ/kLightZ)·(x, y).
double analytic_v(double x, double y, double h, double size) {
  const double t = kOccZ / kLightZ, s = size * t, cx = (1 - t) * x, cy = (1 - t) * y;
  return 1 - overlap(cx - s / 2, cx + s / 2, -h, h) * overlap(cy - s / 2, cy + s / 2, -h, h) / (s * s);
}

struct Errors {
  double mean = 0, max = 0;
  size_t n = 0;
};

struct Solved {
  geom::Mesh mesh;
  vis::ViewSamples views;
  std::vector<float> v;
  vis::OcclusionTextureStats st;
};

Solved solve(double h, int slices, int res, double size = 1) {
  Solved s;
  s.mesh = scene(h);
  auto views = vis::compute_view_samples(s.mesh, camera());
  EXPECT_TRUE(views.is_ok());
  s.views = *views;
  vis::OcclusionTextureOptions o;
  o.slices = slices, o.tex_res = res;
  auto v = vis::occlusion_texture_visibility(s.mesh, s.views, light(size), o, &s.st);
  EXPECT_TRUE(v.is_ok()) << v.status().message();
  s.v = *v;
  return s;
}

bool on_ground(const Solved& s, size_t j) { return s.views.triangle[j] == 0 || s.views.triangle[j] == 1; }

Errors against_analytic(const Solved& s, double h, double size = 1) {
  Errors e;
  for (size_t j = 0; j < s.v.size(); ++j) {
    if (!on_ground(s, j)) continue;
    const Vec3d& p = s.views.point[j];
    const double d = std::abs(double(s.v[j]) - analytic_v(p[0], p[1], h, size));
    e.mean += d, e.max = std::max(e.max, d), ++e.n;
  }
  e.mean /= double(std::max<size_t>(e.n, 1));
  return e;
}

TEST(OcclusionTextures, SmallOccluderNearTheAnalyticIntegralAndTheExactMethod) {
  const double h = 0.5;
  const Solved s = solve(h, 16, 256);
  ASSERT_EQ(s.v.size(), 128u * 128u);
  const Errors a = against_analytic(s, h);
  ASSERT_GT(a.n, 8000u);
  // Exact method, 1024 grid samples, same view samples.
  const vis::ShadowLight l = light();
  auto uv = vis::make_source_samples(vis::SamplePattern::kGrid, 1024, 1);
  ASSERT_TRUE(uv.is_ok());
  const std::vector<Vec3d> samples = vis::light_sample_points(l, *uv);
  auto map = vis::compute_shadows(s.mesh, s.views, l, samples);
  ASSERT_TRUE(map.is_ok()) << map.status().message();
  const std::vector<float> ex = vis::visible_fraction(*map, s.views);
  Errors e, ea;
  for (size_t j = 0; j < s.v.size(); ++j) {
    ASSERT_EQ(std::isnan(s.v[j]), std::isnan(ex[j])) << j;  // the same view samples
    if (!on_ground(s, j)) continue;
    const Vec3d& p = s.views.point[j];
    const double d = std::abs(double(s.v[j]) - ex[j]);
    e.mean += d, e.max = std::max(e.max, d), ++e.n;
    const double dx = std::abs(double(ex[j]) - analytic_v(p[0], p[1], h, 1));
    ea.mean += dx, ea.max = std::max(ea.max, dx), ++ea.n;
  }
  e.mean /= double(e.n), ea.mean /= double(ea.n);
  std::printf(
      "K 16 R 256: vs analytic mean %.5f max %.4f; vs exact N=1024 mean %.5f max %.4f; exact vs analytic "
      "mean %.5f max %.4f (%zu ground pixels)\n",
      a.mean, a.max, e.mean, e.max, ea.mean, ea.max, a.n);
  // Measured: vs analytic mean 0.0042, max 0.113; vs exact mean 0.0042, max
  // 0.123 (exact itself is within 0.0004 / 0.019 of the integral). The error
  // is the slicing's bias, not the filter's: the occluder (depth 2 = the near
  // plane of slab 0) is projected on the slab's far plane 2 + 1/16, so its
  // kernels are 6% too small and the shadow's outer edge moves in from |x| = 1
  // to 0.955, where the analytic V is 0.9 (the max error 0.1); the penumbra band
  // is about 1/12 of the ground in view, hence the mean. Bounds: 1.4x the mean,
  // 1.3x the max.
  EXPECT_LT(a.mean, 0.006);
  EXPECT_LT(a.max, 0.15);
  EXPECT_LT(e.mean, 0.006);
  EXPECT_LT(e.max, 0.16);
}

TEST(OcclusionTextures, ErrorShrinksWithMoreSlicesAndTexels) {
  const double h = 0.5;
  const Errors coarse = against_analytic(solve(h, 4, 64), h);
  const Errors fine = against_analytic(solve(h, 64, 1024), h);
  std::printf("vs analytic: K 4 R 64 mean %.5f max %.4f; K 64 R 1024 mean %.5f max %.4f\n", coarse.mean, coarse.max,
              fine.mean, fine.max);
  EXPECT_LT(fine.mean, coarse.mean / 2);
  // Measured: K 4 R 64 mean 0.0143, max 0.41; K 64 R 1024 mean 0.0011, max
  // 0.029 (the bias falls as 1/K: the occluder moves by one slab thickness).
  EXPECT_LT(fine.mean, 0.0015);
  EXPECT_LT(fine.max, 0.04);
}

TEST(OcclusionTextures, LitFarOutsideThePenumbraAndDarkInTheUmbra) {
  {
    const double h = 0.5;  // penumbra on the ground: |x|, |y| < 1 (analytic)
    const Solved s = solve(h, 16, 256);
    size_t far = 0;
    for (size_t j = 0; j < s.v.size(); ++j) {
      if (!on_ground(s, j)) continue;
      const Vec3d& p = s.views.point[j];
      if (std::max(std::abs(p[0]), std::abs(p[1])) < 1.1) continue;
      ++far;
      EXPECT_GT(s.v[j], 1 - 1e-6) << p[0] << " " << p[1];
    }
    EXPECT_GT(far, 5000u);
  }
  {
    const double h = 2;  // umbra on the ground: |x|, |y| < 2.25 (analytic); the top of the occluder is lit
    const Solved s = solve(h, 16, 256);
    size_t umbra = 0, top = 0;
    for (size_t j = 0; j < s.v.size(); ++j) {
      const Vec3d& p = s.views.point[j];
      if (!on_ground(s, j)) {
        if (s.views.triangle[j] != vis::kNoHit) {
          ++top;
          EXPECT_EQ(s.v[j], 1.0f);
        }
        continue;
      }
      if (std::max(std::abs(p[0]), std::abs(p[1])) > 2.5) continue;
      ++umbra;
      EXPECT_LT(s.v[j], 1e-6) << p[0] << " " << p[1];
    }
    EXPECT_GT(umbra, 100u);
    EXPECT_GT(top, 1000u);
  }
}

TEST(OcclusionTextures, LargerLightWiderPenumbra) {
  const double h = 0.5;
  for (double size : {0.5, 2.0}) {
    const Errors a = against_analytic(solve(h, 16, 256, size), h, size);
    std::printf("light %.1f: vs analytic mean %.5f max %.4f\n", size, a.mean, a.max);
    EXPECT_LT(a.mean, 0.006) << size;  // measured 0.0042 (0.5), 0.0045 (2)
  }
}

void add_square(geom::Mesh& m, double x0, double x1, double y0, double y1, double z) {
  const uint32_t b = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}});
  m.triangles.push_back({b, b + 1, b + 2});
  m.triangles.push_back({b, b + 2, b + 3});
}

// Eq. 11.5: with two occluders in different slabs, V is the product of the
// V of each alone (same slabs and texels: both scenes hold the other one far
// away, where its shadow misses the ground), not their minimum nor 1 − the sum.
TEST(OcclusionTextures, TwoOccludersFuseByProduct) {
  auto make = [](bool first, bool second) {
    geom::Mesh m;
    add_square(m, -3, 3, -3, 3, 0);                                    // ground: triangles 0, 1
    add_square(m, first ? -0.5 : 8, first ? 0.5 : 8.1, -0.5, 0.5, 1);  // depth 2
    add_square(m, second ? 0 : 8, second ? 1 : 8.1, -0.5, 0.5, 2);     // depth 1
    add_square(m, 8, 8.1, -0.5, 0.5, first ? 2 : 1);                   // the bounding box stays the same
    return m;
  };
  std::vector<float> v[3];
  std::vector<uint32_t> tri[3];
  const geom::Mesh meshes[3] = {make(true, false), make(false, true), make(true, true)};
  vis::OcclusionTextureOptions o;
  o.slices = 8, o.tex_res = 512;
  for (int i = 0; i < 3; ++i) {
    auto views = vis::compute_view_samples(meshes[i], camera());
    ASSERT_TRUE(views.is_ok());
    auto r = vis::occlusion_texture_visibility(meshes[i], *views, light(), o);
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    v[i] = *r, tri[i] = views->triangle;
  }
  size_t both = 0, compared = 0;
  for (size_t j = 0; j < v[2].size(); ++j) {
    if (tri[0][j] > 1 || tri[1][j] > 1 || tri[2][j] > 1) continue;  // ground in all three
    ++compared;
    EXPECT_NEAR(v[2][j], double(v[0][j]) * v[1][j], 1e-6) << j;
    if (v[0][j] > 0.1 && v[0][j] < 0.9 && v[1][j] > 0.1 && v[1][j] < 0.9) ++both;
  }
  EXPECT_GT(compared, 5000u);
  EXPECT_GT(both, 50u);  // pixels where min and product differ by more than 0.01
}

TEST(OcclusionTextures, SameResultForAnyThreadCount) {
  const Solved a = solve(0.5, 16, 256);
  Solved b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = solve(0.5, 16, 256);
  }
  ASSERT_EQ(a.v.size(), b.v.size());
  for (size_t j = 0; j < a.v.size(); ++j)
    if (!std::isnan(a.v[j])) ASSERT_EQ(a.v[j], b.v[j]) << j;
  EXPECT_EQ(a.st.covered_texels, b.st.covered_texels);
}

TEST(OcclusionTextures, RefusesOtherLightsAndBadParameters) {
  const geom::Mesh m = scene(0.5);
  auto views = vis::compute_view_samples(m, camera());
  ASSERT_TRUE(views.is_ok());
  vis::ShadowLight p;
  p.kind = vis::ShadowLightKind::kPoint;
  p.origin = {0, 0, 3};
  EXPECT_EQ(vis::occlusion_texture_visibility(m, *views, p).status().error(), geom::Error::kInvalidArgument);
  vis::OcclusionTextureOptions o;
  o.slices = 0;
  EXPECT_FALSE(vis::occlusion_texture_visibility(m, *views, light(), o).is_ok());
  o.slices = 4, o.tex_res = 8;
  EXPECT_FALSE(vis::occlusion_texture_visibility(m, *views, light(), o).is_ok());
}

}  // namespace

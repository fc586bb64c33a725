// vis::occlusion_texture_visibility (thesis ch. 11: orthographic and
// perspective slices, the three filters and fusion rules, rect and distant
// lights) against the analytic visibility integral of an aligned scene
// (ground, square occluder and light all parallel: the occluded fraction of
// the light is the overlap of two squares) and against vis::compute_shadows
// (exact, 32² grid light samples).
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

vis::OcclusionTextureOptions opts(int slices, int res, vis::OcclusionFilter filter = vis::OcclusionFilter::kSat,
                                  vis::OcclusionProjection projection = vis::OcclusionProjection::kOrthographic) {
  vis::OcclusionTextureOptions o;
  o.slices = slices, o.tex_res = res, o.filter = filter, o.projection = projection;
  return o;
}

Solved solve_with(double h, const vis::OcclusionTextureOptions& o, double size = 1) {
  Solved s;
  s.mesh = scene(h);
  auto views = vis::compute_view_samples(s.mesh, camera());
  EXPECT_TRUE(views.is_ok());
  s.views = *views;
  auto v = vis::occlusion_texture_visibility(s.mesh, s.views, light(size), o, &s.st);
  EXPECT_TRUE(v.is_ok()) << v.status().message();
  s.v = *v;
  return s;
}

Solved solve(double h, int slices, int res, double size = 1) { return solve_with(h, opts(slices, res), size); }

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
// away, where its shadow misses the ground), not their minimum nor 1 − the sum;
// --fusion sum and max give 1 − (o1 + o2) (clamped) and 1 − max(o1, o2).
TEST(OcclusionTextures, TwoOccludersFuseByEachRule) {
  auto make = [](bool first, bool second) {
    geom::Mesh m;
    add_square(m, -3, 3, -3, 3, 0);                                    // ground: triangles 0, 1
    add_square(m, first ? -0.5 : 8, first ? 0.5 : 8.1, -0.5, 0.5, 1);  // depth 2
    add_square(m, second ? 0 : 8, second ? 1 : 8.1, -0.5, 0.5, 2);     // depth 1
    add_square(m, 8, 8.1, -0.5, 0.5, first ? 2 : 1);                   // the bounding box stays the same
    return m;
  };
  std::vector<float> v[3], sum, max;
  std::vector<uint32_t> tri[3];
  const geom::Mesh meshes[3] = {make(true, false), make(false, true), make(true, true)};
  vis::OcclusionTextureOptions o = opts(8, 512);
  for (int i = 0; i < 3; ++i) {
    auto views = vis::compute_view_samples(meshes[i], camera());
    ASSERT_TRUE(views.is_ok());
    auto r = vis::occlusion_texture_visibility(meshes[i], *views, light(), o);
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    v[i] = *r, tri[i] = views->triangle;
    if (i == 2) {
      vis::OcclusionTextureOptions os = o, om = o;
      os.fusion = vis::OcclusionFusion::kSum, om.fusion = vis::OcclusionFusion::kMax;
      sum = *vis::occlusion_texture_visibility(meshes[i], *views, light(), os);
      max = *vis::occlusion_texture_visibility(meshes[i], *views, light(), om);
    }
  }
  size_t both = 0, compared = 0;
  for (size_t j = 0; j < v[2].size(); ++j) {
    if (tri[0][j] > 1 || tri[1][j] > 1 || tri[2][j] > 1) continue;  // ground in all three
    ++compared;
    const double a = v[0][j], b = v[1][j];
    EXPECT_NEAR(v[2][j], a * b, 1e-6) << j;
    EXPECT_NEAR(sum[j], std::max(0.0, a + b - 1), 1e-6) << j;  // 1 − ((1 − a) + (1 − b))
    EXPECT_NEAR(max[j], std::min(a, b), 1e-6) << j;
    if (a > 0.1 && a < 0.9 && b > 0.1 && b < 0.9) ++both;
  }
  EXPECT_GT(compared, 5000u);
  EXPECT_GT(both, 50u);  // pixels where min, product and sum differ by more than 0.01
}

// §1.2: NBuffers and mipmaps in place of the exact SAT, and the perspective
// slicing of §1.4, on the aligned scene. The slicing bias (0.0042 with SAT)
// dominates; the approximate filters add their own error.
TEST(OcclusionTextures, EveryFilterAndProjectionNearTheAnalyticIntegral) {
  const double h = 0.5;
  using F = vis::OcclusionFilter;
  using P = vis::OcclusionProjection;
  struct Case {
    F f;
    P p;
    double mean, max;  // bounds: measured × about 1.4
  };
  // Measured (K 16, R 256), mean / max vs analytic: orthographic sat 0.0042 / 0.113, nbuffers 0.0042 / 0.125,
  // mipmap 0.0122 / 0.375; perspective sat 0.0015 / 0.099, nbuffers 0.0021 / 0.108, mipmap 0.0050 / 0.172 (the
  // perspective projection from the COP enlarges the occluder's image on the slab's far plane by
  // (D + z_far) / (D + d) = 1.024, which offsets most of the kernel's shrinking by the slicing).
  for (const Case& c :
       {Case{F::kSat, P::kOrthographic, 0.006, 0.15}, Case{F::kNBuffers, P::kOrthographic, 0.006, 0.17},
        Case{F::kMipmap, P::kOrthographic, 0.017, 0.5}, Case{F::kSat, P::kPerspective, 0.0025, 0.14},
        Case{F::kNBuffers, P::kPerspective, 0.003, 0.15}, Case{F::kMipmap, P::kPerspective, 0.007, 0.24}}) {
    const Solved s = solve_with(h, opts(16, 256, c.f, c.p));
    const Errors a = against_analytic(s, h);
    std::printf("%s %s: vs analytic mean %.5f max %.4f (levels %d, COP %.3f)\n", vis::to_string(c.f),
                vis::to_string(c.p), a.mean, a.max, s.st.levels, s.st.cop_distance);
    EXPECT_LT(a.mean, c.mean) << vis::to_string(c.f) << " " << vis::to_string(c.p);
    EXPECT_LT(a.max, c.max) << vis::to_string(c.f) << " " << vis::to_string(c.p);
    if (c.p == P::kPerspective) {
      // The frustum through the light holds the ground's corners (±3, ±3) at depth 3: D = 3 / (2·3 − 1).
      EXPECT_NEAR(s.st.cop_distance, 0.6, 1e-12);
      // The light window [−½, ½]² spans the texture (up to the padding).
      EXPECT_NEAR(s.st.texel * 256, 1.0, 1e-6);
    } else {
      EXPECT_EQ(s.st.cop_distance, 0.0);
    }
  }
}

// A distant square light straight down: a ground point (x, y) sees the
// occluder's plane z = 1 through the square of side 2·tan(α/2)·1 centred at
// (x, y).
double analytic_sun_v(double x, double y, double h, double spread) {
  const double s = spread * kOccZ;
  return 1 - overlap(x - s / 2, x + s / 2, -h, h) * overlap(y - s / 2, y + s / 2, -h, h) / (s * s);
}

TEST(OcclusionTextures, SunNearTheAnalyticIntegral) {
  const double h = 0.5, spread = 0.5;
  const geom::Mesh m = scene(h);
  auto views = vis::compute_view_samples(m, camera());
  ASSERT_TRUE(views.is_ok());
  vis::OcclusionSun sun;
  sun.direction = {0, 0, -2};
  sun.angle_rad = 2 * std::atan(spread / 2);
  for (vis::OcclusionFilter f : {vis::OcclusionFilter::kSat, vis::OcclusionFilter::kNBuffers}) {
    vis::OcclusionTextureOptions o = opts(16, 256, f);
    vis::OcclusionTextureStats st;
    auto v = vis::occlusion_texture_visibility(m, *views, sun, o, &st);
    ASSERT_TRUE(v.is_ok()) << v.status().message();
    EXPECT_DOUBLE_EQ(st.depth_min, -1.0);  // depth n·x, n = (0, 0, −1): the occluder at −1, the ground at 0
    EXPECT_DOUBLE_EQ(st.depth_max, 0.0);
    Errors e;
    size_t penumbra = 0, lit_top = 0;
    for (size_t j = 0; j < v->size(); ++j) {
      if (views->triangle[j] == vis::kNoHit) continue;
      if (views->triangle[j] > 1) {  // the occluder's top: nothing above it
        EXPECT_EQ((*v)[j], 1.0f);
        ++lit_top;
        continue;
      }
      const Vec3d& p = views->point[j];
      const double exact = analytic_sun_v(p[0], p[1], h, spread);
      const double d = std::abs(double((*v)[j]) - exact);
      e.mean += d, e.max = std::max(e.max, d), ++e.n;
      penumbra += exact > 0.05 && exact < 0.95;
    }
    e.mean /= double(e.n);
    std::printf("sun %s: vs analytic mean %.5f max %.4f over %zu ground pixels (%zu in the penumbra)\n",
                vis::to_string(f), e.mean, e.max, e.n, penumbra);
    EXPECT_GT(penumbra, 300u);
    EXPECT_GT(lit_top, 200u);
    EXPECT_LT(e.mean, 0.0025);  // measured sat 0.00078, nbuffers 0.0015
    EXPECT_LT(e.max, 0.14);     // measured sat 0.046, nbuffers 0.096
  }
  vis::OcclusionTextureOptions persp =
      opts(16, 256, vis::OcclusionFilter::kSat, vis::OcclusionProjection::kPerspective);
  EXPECT_EQ(vis::occlusion_texture_visibility(m, *views, sun, persp).status().error(), geom::Error::kInvalidArgument);
  sun.angle_rad = 0;
  EXPECT_FALSE(vis::occlusion_texture_visibility(m, *views, sun, opts(16, 256)).is_ok());
}

// §1.4 light leaks: a plate tilted through four slabs fully hides the light
// from the ground below it (exact V = 0); cut into slabs and projected on
// their far planes it lets light through between the strips (orthographic);
// projecting each slab on its successor closes those gaps.
TEST(OcclusionTextures, ProjectionOnTheSuccessorClosesLightLeaks) {
  geom::Mesh m;
  add_square(m, -3, 3, -3, 3, 0);  // ground: triangles 0, 1
  const uint32_t b = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {{-2, -2, 1}, {2, -2, 1}, {2, 2, 2}, {-2, 2, 2}});  // z = 1.5 + y / 4
  m.triangles.push_back({b, b + 1, b + 2});
  m.triangles.push_back({b, b + 2, b + 3});
  vis::ShadowCamera low;  // under the plate, looking at the ground beneath it
  low.eye = {3.5, 0, 0.5}, low.target = {0, 0, 0}, low.fov_deg = 40, low.width = low.height = 256;
  auto views = vis::compute_view_samples(m, low);
  ASSERT_TRUE(views.is_ok());
  auto leak = [&](vis::OcclusionProjection p, bool successor) {
    vis::OcclusionTextureOptions o = opts(8, 512, vis::OcclusionFilter::kSat, p);
    o.successor_projection = successor;
    auto v = vis::occlusion_texture_visibility(m, *views, light(), o);
    EXPECT_TRUE(v.is_ok());
    double sum = 0;
    size_t n = 0;
    for (size_t j = 0; j < v->size(); ++j) {
      const Vec3d& q = views->point[j];
      if (views->triangle[j] > 1 || std::max(std::abs(q[0]), std::abs(q[1])) > 1) continue;  // ground, |x|,|y| <= 1
      sum += (*v)[j], ++n;
    }
    EXPECT_GT(n, 1000u);
    return sum / double(std::max<size_t>(n, 1));
  };
  // Exact: every ray from |x|, |y| <= 1 to the light crosses the plate (it spans the light's cone there).
  const double ortho = leak(vis::OcclusionProjection::kOrthographic, false);
  const double ortho_fixed = leak(vis::OcclusionProjection::kOrthographic, true);
  const double persp = leak(vis::OcclusionProjection::kPerspective, false);
  const double persp_fixed = leak(vis::OcclusionProjection::kPerspective, true);
  std::printf(
      "mean V under the tilted plate (exact 0): orthographic %.4f, + successor %.4f; perspective %.4f, + "
      "successor %.4f\n",
      ortho, ortho_fixed, persp, persp_fixed);
  // Measured: orthographic 0.074 -> 0.0000 with the successor; perspective 0.074 -> 0.0000 (the COP does not help
  // here: the plate's strips leak between slab planes, not along lines away from the light's centre).
  EXPECT_GT(ortho, 0.03);  // the leak exists
  EXPECT_LT(ortho_fixed, 0.001);
  EXPECT_LT(persp_fixed, 0.001);
}

// The receiver-plane term: a vertical wall x = 0 facing the eye (+x) under
// the light [−½, ½]² sees exactly half of the light in front of its plane
// (nothing occludes: the wall is parallel to the light's normal and projects
// to nothing); a horizontal sun seen from the ground, half of its square.
TEST(OcclusionTextures, ReceiverPlaneHidesTheLightBehindIt) {
  geom::Mesh m;
  m.positions = {{0, -1, 0.5}, {0, 1, 0.5}, {0, 1, 2}, {0, -1, 2}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  vis::ShadowCamera side;
  side.eye = {5, 0, 1.2}, side.target = {0, 0, 1.2}, side.fov_deg = 40, side.width = side.height = 64;
  auto views = vis::compute_view_samples(m, side);
  ASSERT_TRUE(views.is_ok());
  for (bool on : {true, false}) {
    vis::OcclusionTextureOptions o = opts(8, 64);
    o.receiver_plane = on;
    auto v = vis::occlusion_texture_visibility(m, *views, light(), o);
    ASSERT_TRUE(v.is_ok()) << v.status().message();
    size_t n = 0;
    for (size_t j = 0; j < v->size(); ++j)
      if (views->triangle[j] != vis::kNoHit) {
        ++n;
        EXPECT_NEAR((*v)[j], on ? 0.5 : 1.0, 1e-6) << j;
      }
    EXPECT_GT(n, 500u);
  }
  const geom::Mesh g = scene(0.5);
  auto gv = vis::compute_view_samples(g, camera());
  ASSERT_TRUE(gv.is_ok());
  vis::OcclusionSun sun;
  sun.direction = {1, 0, 0}, sun.angle_rad = 0.3;
  auto v = vis::occlusion_texture_visibility(g, *gv, sun, opts(8, 64));
  ASSERT_TRUE(v.is_ok()) << v.status().message();
  size_t n = 0;
  for (size_t j = 0; j < v->size(); ++j) {
    const Vec3d& p = gv->point[j];
    // Ground away from the occluder's shadow (cast towards +x): only the plane term.
    if (gv->triangle[j] > 1 || p[0] > -1 || std::abs(p[1]) < 1) continue;
    ++n;
    EXPECT_NEAR((*v)[j], 0.5, 1e-6) << p[0] << " " << p[1];
  }
  EXPECT_GT(n, 1000u);
}

TEST(OcclusionTextures, SameResultForAnyThreadCount) {
  using F = vis::OcclusionFilter;
  for (F f : {F::kSat, F::kNBuffers, F::kMipmap})
    for (auto p : {vis::OcclusionProjection::kOrthographic, vis::OcclusionProjection::kPerspective}) {
      vis::OcclusionTextureOptions o = opts(16, 256, f, p);
      o.successor_projection = p == vis::OcclusionProjection::kPerspective;
      const Solved a = solve_with(0.5, o);
      Solved b;
      {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        b = solve_with(0.5, o);
      }
      ASSERT_EQ(a.v.size(), b.v.size());
      size_t diff = 0;
      for (size_t j = 0; j < a.v.size(); ++j)
        if (!std::isnan(a.v[j])) diff += a.v[j] != b.v[j];
      EXPECT_EQ(diff, 0u) << vis::to_string(f) << " " << vis::to_string(p);
      EXPECT_EQ(a.st.covered_texels, b.st.covered_texels);
      EXPECT_EQ(a.st.lookups, b.st.lookups);
    }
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

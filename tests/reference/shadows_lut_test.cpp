// The lut method of vis::compute_shadows (thesis ch. 13 §3.2) against brute
// force: the table's masks against the exact side of each sample for random
// planes (every sample farther than ShadowLut::cell_error() from the plane
// agrees), and the whole pipeline against the exact brute-force answer: every
// differing bit must belong to a light sample within one cell of an edge
// plane of some caster (checked over all triangles, independently of the
// lists and regions), so a sample far from every plane agrees exactly.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <bit>
#include <cmath>
#include <optional>
#include <random>

#include "check/shadows_check.h"
#include "geom/diagnostics.h"
#include "geom/predicates.h"
#include "shadow_scenes.h"
#include "test_meshes.h"
#include "vis/soft_shadows.h"

namespace {

using geom::Vec3d;

bool bit(const std::vector<uint64_t>& m, size_t i) { return (m[i / 64] >> (i % 64)) & 1; }

class ShadowLutTable : public ::testing::TestWithParam<vis::ShadowLightKind> {};

// Random planes through random points around the light: far samples exact,
// near ones few (at most the samples within the cell error).
TEST_P(ShadowLutTable, FarSamplesExactNearOnesBounded) {
  const vis::ShadowLight light = shadow_scenes::light(GetParam(), {3, -2, 7});
  const std::vector<Vec3d> samples = shadow_scenes::poisson_samples(light, 300, 5);
  for (int res : {32, 64, 128}) {
    SCOPED_TRACE("res " + std::to_string(res));
    auto lut = vis::build_shadow_lut(light, samples, res);
    ASSERT_TRUE(lut.is_ok()) << lut.status().message();
    EXPECT_LE(lut->rho, 1 + 1e-9);
    EXPECT_EQ(lut->bytes(), vis::estimate_lut_bytes(samples.size(), res));
    const double eps = lut->cell_error();
    std::mt19937_64 rng{static_cast<uint64_t>(res)};
    std::normal_distribution<double> g(0, 1);
    std::uniform_real_distribution<double> u(-1, 1);
    uint64_t wrong = 0, near = 0, far = 0;
    std::vector<uint64_t> mask(size_t(lut->words));
    for (int k = 0; k < 3000; ++k) {
      const Vec3d n{g(rng), g(rng), g(rng)};
      // Planes that cut the light: through a point near its centre.
      const Vec3d p = geom::add(lut->center, {0.8 * u(rng), 0.8 * u(rng), 0.5 * u(rng)});
      ASSERT_TRUE(vis::lut_plane_mask(*lut, n, p, mask.data()));
      for (size_t i = 0; i < samples.size(); ++i) {
        const double d = vis::lut_plane_distance(*lut, n, p, samples[i]);
        const bool truth = geom::dot(n, geom::sub(samples[i], p)) >= 0;
        if (std::fabs(d) > eps) {
          ++far;
          if (bit(mask, i) != truth && wrong++ < 5)
            ADD_FAILURE() << "plane " << k << " sample " << i << ": distance " << d << " > " << eps;
        } else {
          near += bit(mask, i) != truth;
        }
      }
    }
    EXPECT_EQ(wrong, 0u);
    EXPECT_GT(far, 100000u);
    EXPECT_GT(near, 0u);  // the table is approximate (the test is not vacuous)
    // The bits past N stay zero.
    if (samples.size() % 64) EXPECT_EQ(mask.back() >> (samples.size() % 64), 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(Lights, ShadowLutTable,
                         ::testing::Values(vis::ShadowLightKind::kRect, vis::ShadowLightKind::kDisc,
                                           vis::ShadowLightKind::kSphere, vis::ShadowLightKind::kEllipsoid),
                         [](const auto& info) { return std::string(vis::to_string(info.param)); });

TEST(ShadowLut, RejectsBadInput) {
  const vis::ShadowLight sphere = shadow_scenes::light(vis::ShadowLightKind::kSphere, {0, 0, 0});
  const std::vector<Vec3d> s = shadow_scenes::poisson_samples(sphere, 16, 1);
  EXPECT_FALSE(vis::build_shadow_lut(sphere, s, 33).is_ok());
  EXPECT_FALSE(vis::build_shadow_lut(sphere, s, 14).is_ok());
  EXPECT_FALSE(vis::build_shadow_lut(sphere, {}, 32).is_ok());
  EXPECT_FALSE(vis::build_shadow_lut(shadow_scenes::light(vis::ShadowLightKind::kPoint, {0, 0, 0}), s, 32).is_ok());
}

// --- The pipeline.

using shadow_scenes::Problem;

struct Result {
  vis::ViewSamples views;
  vis::HiddenMap lut;
  vis::ShadowStats stats;
  std::optional<vis::ShadowLut> table;
};

Result solve(const Problem& p, int res) {
  Result r;
  auto v = vis::compute_view_samples(p.mesh, p.cam);
  EXPECT_TRUE(v.is_ok());
  r.views = std::move(*v);
  vis::ShadowOptions o;
  o.backface_culling = p.culling;
  o.method = vis::ShadowMethod::kLut;
  o.lut_res = res;
  auto m = vis::compute_shadows(p.mesh, r.views, p.light, p.samples, o, &r.stats);
  EXPECT_TRUE(m.is_ok()) << m.status().message();
  r.lut = std::move(*m);
  auto table = vis::build_shadow_lut(p.light, p.samples, res);
  EXPECT_TRUE(table.is_ok());
  r.table = std::move(*table);
  return r;
}

// Whether light sample s at view sample p lies within the cell error of an
// edge plane of some caster T whose ε-grown wedge holds it (all three
// normalized distances ≥ −ε, one ≤ ε) and whose plane the segment [s, p]
// meets (with culling: T seen from behind by s): the only bits the table may
// get wrong. Brute force over every triangle.
bool near_some_plane(const Problem& p, const Result& r, size_t pix, const Vec3d& s) {
  const double eps = r.table->cell_error();
  const Vec3d& q = r.views.point[pix];
  for (size_t t = 0; t < p.mesh.triangles.size(); ++t) {
    if (t == r.views.triangle[pix]) continue;
    const Vec3d& a = p.mesh.positions[p.mesh.triangles[t][0]];
    const Vec3d& b = p.mesh.positions[p.mesh.triangles[t][1]];
    const Vec3d& c = p.mesh.positions[p.mesh.triangles[t][2]];
    if (geom::collinear(a, b, c)) continue;
    const int ss = geom::orient3d(a, b, c, s), sq = geom::orient3d(a, b, c, q);
    if (sq == 0) continue;  // p in T's plane: the exact predicate, no table
    if (p.culling && ss >= 0) continue;
    if (ss == sq) continue;  // strictly on one side: the segment misses T's plane
    const Vec3d v[3] = {a, b, c};
    double lo = INFINITY, closest = INFINITY;
    for (int j = 0; j < 3; ++j) {
      Vec3d n = geom::cross(geom::sub(v[j], q), geom::sub(v[(j + 1) % 3], q));
      if (geom::dot(n, geom::sub(v[(j + 2) % 3], q)) < 0) n = geom::scale(n, -1.0);
      const double d = vis::lut_plane_distance(*r.table, n, q, s);
      lo = std::min(lo, d);
      closest = std::min(closest, std::fabs(d));
    }
    if (lo >= -eps && closest <= eps) return true;
  }
  return false;
}

struct Comparison {
  uint64_t differing = 0, unexplained = 0, hidden_truth = 0, pixels_over_bound = 0;
};

// Every bit against brute force (check::exact_shadow_pair); each differing
// bit must be near a plane, and per pixel the differing bits are at most the
// samples near a plane.
Comparison compare(const Problem& p, const Result& r) {
  Comparison c;
  const int W = r.views.width;
  for (size_t pix = 0; pix < r.views.triangle.size(); ++pix) {
    const int x = int(pix % size_t(W)), y = int(pix / size_t(W));
    uint64_t diff = 0, near = 0;
    for (size_t i = 0; i < p.samples.size(); ++i) {
      const bool truth = check::exact_shadow_pair(p.mesh, r.views, pix, p.samples[i], p.culling);
      c.hidden_truth += truth;
      const bool ours = r.lut.hidden(x, y, int(i));
      if (ours == truth) continue;
      ++diff;
      if (!near_some_plane(p, r, pix, p.samples[i]) && c.unexplained++ < 5)
        ADD_FAILURE() << "pixel (" << x << ", " << y << ") sample " << i << ": lut " << ours << ", exact " << truth
                      << ", farther than one cell (" << r.table->cell_error() << ") from every edge plane";
    }
    if (diff == 0) continue;
    for (size_t i = 0; i < p.samples.size(); ++i) near += near_some_plane(p, r, pix, p.samples[i]);
    c.pixels_over_bound += diff > near;
    c.differing += diff;
  }
  return c;
}

Problem open_problem(vis::ShadowLightKind kind, int n) {
  Problem p;
  p.mesh = shadow_scenes::open_scene({0, 0, 0}, /*small_box=*/false);
  p.cam = {{5, -6, 5}, {0, 0, 0.5}, {0, 0, 0}, 50, 40, 32};
  p.light = shadow_scenes::light(kind, {-1, 1.5, 5});
  p.samples = shadow_scenes::poisson_samples(p.light, n, 7);
  return p;
}

class ShadowLutPipeline : public ::testing::TestWithParam<vis::ShadowLightKind> {};

TEST_P(ShadowLutPipeline, DifferingBitsOnlyNearEdgePlanes) {
  const Problem p = open_problem(GetParam(), 64);
  for (int res : {16, 64}) {
    SCOPED_TRACE("res " + std::to_string(res));
    const Result r = solve(p, res);
    EXPECT_EQ(r.stats.lut_res, res);
    EXPECT_GT(r.stats.lut_lookups, 0u);
    const Comparison c = compare(p, r);
    EXPECT_EQ(c.unexplained, 0u);
    EXPECT_EQ(c.pixels_over_bound, 0u);
    EXPECT_GT(c.hidden_truth, 1000u);
    // The error is small against the shadow itself (it shrinks with the cells).
    EXPECT_LT(double(c.differing), 0.05 * double(c.hidden_truth)) << c.differing;
  }
}

INSTANTIATE_TEST_SUITE_P(Lights, ShadowLutPipeline,
                         ::testing::Values(vis::ShadowLightKind::kRect, vis::ShadowLightKind::kDisc,
                                           vis::ShadowLightKind::kSphere, vis::ShadowLightKind::kEllipsoid),
                         [](const auto& info) { return std::string(vis::to_string(info.param)); });

TEST(ShadowLutPipeline, ClosedCastersWithCulling) {
  Problem p;
  p.mesh = test_meshes::transformed(test_meshes::icosphere(2), test_meshes::rotation(0.3, 0.2, 0.1), {0, 0, 1}, 1);
  test_meshes::append(p.mesh, test_meshes::box({-2, -2, -1.5}, {4, 4, 0.5}));
  test_meshes::append(p.mesh, test_meshes::box({1.2, 0.5, -1}, {0.5, 0.5, 2.5}));
  ASSERT_TRUE(geom::diagnose(p.mesh).closed);
  p.cam = {{4, -5, 4}, {0, 0, 0}, {0, 0, 0}, 45, 40, 30};
  p.light = shadow_scenes::light(vis::ShadowLightKind::kSphere, {-1, 2, 5});
  p.samples = shadow_scenes::poisson_samples(p.light, 130, 11);
  p.culling = true;
  const Result r = solve(p, 32);
  EXPECT_GT(r.stats.culled_backface, 0u);
  const Comparison c = compare(p, r);
  EXPECT_EQ(c.unexplained, 0u);
  EXPECT_EQ(c.pixels_over_bound, 0u);
  EXPECT_GT(c.differing, 0u);  // res 32 is coarse: the test sees the approximation
}

TEST(ShadowLutPipeline, SameBitsForAnyThreadCountWithAndWithoutAvx2) {
  const Problem p = open_problem(vis::ShadowLightKind::kDisc, 130);
  vis::ShadowOptions o;
  o.method = vis::ShadowMethod::kLut;
  o.lut_res = 64;
  auto views = vis::compute_view_samples(p.mesh, p.cam);
  ASSERT_TRUE(views.is_ok());
  std::vector<uint64_t> one, two, scalar;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = vis::compute_shadows(p.mesh, *views, p.light, p.samples, o)->bits;
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    two = vis::compute_shadows(p.mesh, *views, p.light, p.samples, o)->bits;
    vis::detail::use_avx2_shadow_lut(false);
    scalar = vis::compute_shadows(p.mesh, *views, p.light, p.samples, o)->bits;
    vis::detail::use_avx2_shadow_lut(true);
  }
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, scalar);
}

TEST(ShadowLutPipeline, PointLightRunsExact) {
  Problem p = open_problem(vis::ShadowLightKind::kPoint, 1);
  p.samples = {p.light.origin};
  const Result r0 = [&] {
    Result r;
    auto v = vis::compute_view_samples(p.mesh, p.cam);
    r.views = std::move(*v);
    vis::ShadowOptions o;
    o.method = vis::ShadowMethod::kLut;
    r.lut = *vis::compute_shadows(p.mesh, r.views, p.light, p.samples, o, &r.stats);
    return r;
  }();
  EXPECT_EQ(r0.stats.lut_res, 0);
  for (size_t pix = 0; pix < r0.views.triangle.size(); ++pix)
    ASSERT_EQ(r0.lut.hidden(int(pix % 40), int(pix / 40), 0),
              check::exact_shadow_pair(p.mesh, r0.views, pix, p.samples[0], false));
}

}  // namespace

// The restricted computations of vis::compute_shadows (thesis ch. 13 §3.3.2:
// view samples outside every silhouette edge's influence region decided by
// one test from the light's centre) give the same bits as the per-sample
// test of every listed view sample, and as brute force over every (pixel,
// light sample, triangle), on open and closed scenes, with ties (light
// samples in the planes of box faces, a camera on the grid's axes), broken
// topology (flipped faces, unwelded seams, a non-manifold fin, coplanar
// duplicates) and a light touching the geometry (restriction refused).
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <string>

#include "check/shadows_check.h"
#include "geom/diagnostics.h"
#include "geom/io.h"
#include "shadow_scenes.h"
#include "test_meshes.h"
#include "test_paths.h"
#include "vis/soft_shadows.h"

namespace {

using geom::Vec3d;

using shadow_scenes::Problem;

struct Solved {
  vis::HiddenMap map;
  vis::ShadowStats stats;
};

Solved solve(const Problem& p, const vis::ViewSamples& views, bool marks) {
  vis::ShadowOptions o;
  o.backface_culling = p.culling;
  o.silhouette_marks = marks;
  Solved s;
  auto m = vis::compute_shadows(p.mesh, views, p.light, p.samples, o, &s.stats);
  EXPECT_TRUE(m.is_ok()) << m.status().message();
  if (m) s.map = std::move(*m);
  return s;
}

uint64_t brute_force_mismatches(const Problem& p, const vis::ViewSamples& views, const vis::HiddenMap& map) {
  uint64_t bad = 0;
  for (size_t pix = 0; pix < views.triangle.size(); ++pix) {
    const int x = int(pix % size_t(views.width)), y = int(pix / size_t(views.width));
    for (size_t i = 0; i < p.samples.size(); ++i) {
      const bool ours = map.hidden(x, y, int(i));
      const bool truth = check::exact_shadow_pair(p.mesh, views, pix, p.samples[i], p.culling);
      if (ours != truth && bad++ < 5)
        ADD_FAILURE() << "pixel (" << x << ", " << y << ") sample " << i << ": ours " << ours << ", exact " << truth;
    }
  }
  return bad;
}

// Restricted == unrestricted == brute force; returns the restricted run's stats.
vis::ShadowStats expect_same_bits(const Problem& p, bool brute_force = true) {
  auto v = vis::compute_view_samples(p.mesh, p.cam);
  EXPECT_TRUE(v.is_ok()) << v.status().message();
  const Solved on = solve(p, *v, true), off = solve(p, *v, false);
  EXPECT_EQ(on.map.bits, off.map.bits);
  EXPECT_EQ(std::string(off.stats.restriction), "off");
  EXPECT_EQ(off.stats.uniform_samples, 0u);
  EXPECT_EQ(on.stats.hidden_bits, off.stats.hidden_bits);
  if (brute_force) {
    EXPECT_EQ(brute_force_mismatches(p, *v, on.map), 0u);
  }
  std::printf("restriction %s: %llu uniform (%llu hidden), %llu penumbra samples, %llu / %llu silhouette edges\n",
              on.stats.restriction, (unsigned long long)on.stats.uniform_samples,
              (unsigned long long)on.stats.uniform_hidden, (unsigned long long)on.stats.penumbra_samples,
              (unsigned long long)on.stats.silhouette_edges, (unsigned long long)on.stats.edges_total);
  return on.stats;
}

class RestrictLights : public ::testing::TestWithParam<vis::ShadowLightKind> {};

TEST_P(RestrictLights, OpenSceneSameBits) {
  Problem p;
  p.mesh = shadow_scenes::open_scene();
  p.cam = {{5, -6, 5}, {0, 0, 0.5}, {0, 0, 0}, 50, 48, 40};
  p.light = shadow_scenes::light(GetParam(), {-1, 1.5, 5});
  p.samples = shadow_scenes::poisson_samples(p.light, 150, 7);  // >= 128: clusters of light samples too
  const vis::ShadowStats s = expect_same_bits(p);
  EXPECT_EQ(std::string(s.restriction), "silhouettes");
  EXPECT_GT(s.cluster_broadcasts, 0u);
  EXPECT_GT(s.uniform_samples, s.listed_samples / 4);
  EXPECT_GT(s.uniform_hidden, 0u);
  EXPECT_GT(s.penumbra_samples, 0u);
}

TEST_P(RestrictLights, ClosedCastersWithCullingSameBits) {
  Problem p;
  p.mesh = test_meshes::transformed(test_meshes::icosphere(2), test_meshes::rotation(0.3, 0.2, 0.1), {0, 0, 1}, 1);
  test_meshes::append(p.mesh, test_meshes::box({-2, -2, -1.5}, {4, 4, 0.5}));
  test_meshes::append(p.mesh, test_meshes::box({1.2, 0.5, -1}, {0.5, 0.5, 2.5}));
  ASSERT_TRUE(geom::diagnose(p.mesh).closed);
  p.cam = {{4, -5, 4}, {0, 0, 0}, {0, 0, 0}, 45, 40, 32};
  p.light = shadow_scenes::light(GetParam(), {-1, 2, 5});
  p.samples = shadow_scenes::poisson_samples(p.light, 140, 11);
  p.culling = true;
  const vis::ShadowStats s = expect_same_bits(p);
  EXPECT_GT(s.cluster_broadcasts, 0u);
  EXPECT_GT(s.uniform_samples, 0u);
  EXPECT_GT(s.uniform_hidden, 0u);
}

TEST_P(RestrictLights, FarFromOriginSameBits) {
  const Vec3d shift{1e5, -2e5, 3e4};
  Problem p;
  p.mesh = shadow_scenes::open_scene();
  for (Vec3d& x : p.mesh.positions) x = geom::add(x, shift);
  p.cam = {geom::add(shift, {5, -6, 5}), geom::add(shift, {0, 0, 0.5}), {0, 0, 0}, 50, 24, 20};
  p.light = shadow_scenes::light(GetParam(), geom::add(shift, {-1, 1.5, 5}));
  p.samples = shadow_scenes::poisson_samples(p.light, 128, 3);
  const vis::ShadowStats s = expect_same_bits(p);
  EXPECT_GT(s.uniform_samples, 0u);
}

INSTANTIATE_TEST_SUITE_P(Lights, RestrictLights,
                         ::testing::Values(vis::ShadowLightKind::kRect, vis::ShadowLightKind::kDisc,
                                           vis::ShadowLightKind::kSphere, vis::ShadowLightKind::kEllipsoid),
                         [](const auto& info) { return std::string(vis::to_string(info.param)); });

// Ties: boxes on integer and dyadic coordinates, a rect light whose 8 x 8 grid samples (dyadic) lie exactly in
// the planes of box faces, a camera looking straight down the grid's axes (view samples on edges and planes).
TEST(Restrict, LightSamplesInFacePlanesAndAxisAlignedViewSameBits) {
  for (int n : {8, 16}) {  // n x n grid samples (16 x 16 = 256: clusters of light samples too)
    const double step = 2.0 / n;
    auto at = [&](double k) { return -1 + (k + 0.5) * step; };  // a sample coordinate, exact (dyadic)
    for (bool culling : {false, true}) {
      SCOPED_TRACE(std::string(culling ? "culling" : "no culling") + ", n " + std::to_string(n));
      Problem p;
      p.mesh = test_meshes::box({-4, -4, -1}, {8, 8, 1});  // the floor slab, closed
      test_meshes::append(p.mesh, test_meshes::box({at(n / 2), -0.5, 0}, {at(n / 2 + n / 8) - at(n / 2), 1, 1}));
      test_meshes::append(p.mesh, test_meshes::box({-1.125, at(5 * n / 8), 0}, {at(n / 8) + 1.125, 0.5, 2}));
      test_meshes::append(p.mesh, test_meshes::box({-0.5, -0.5, 1.0}, {0.5, 0.25, 0.5}));  // floating
      p.light.kind = vis::ShadowLightKind::kRect;
      p.light.origin = {-1, -1, 4};
      p.light.axes = {Vec3d{2, 0, 0}, Vec3d{0, 2, 0}, Vec3d{}};  // samples at x, y = at(a), exact
      auto uv = vis::make_source_samples(vis::SamplePattern::kGrid, n * n, 1);
      ASSERT_TRUE(uv.is_ok());
      p.samples = vis::light_sample_points(p.light, *uv);
      EXPECT_EQ(p.samples[size_t(n / 2)][0], at(n / 2));  // a sample exactly in a box face's plane
      p.cam = {{0, 0, 8}, {0, 0, 0}, {0, 1, 0}, 60, 40, 40};
      p.culling = culling;
      const vis::ShadowStats s = expect_same_bits(p);
      EXPECT_GT(s.uniform_samples, 0u);
      EXPECT_GT(s.penumbra_samples, 0u);
      // A second view, oblique.
      p.cam = {{3, -2.5, 2.5}, {0, 0, 0.5}, {0, 0, 0}, 60, 40, 40};
      expect_same_bits(p);
    }
  }
}

// Topology the silhouette classification must not trust: a flipped box (inconsistent with nothing but itself),
// a box with one face's vertices duplicated (an unwelded seam: welded by coordinates), a box with one face
// flipped (inconsistent edges), a non-manifold fin and a coplanar duplicate of a ground triangle.
TEST(Restrict, BrokenTopologySameBits) {
  Problem p;
  p.mesh.positions = {{-4, -4, 0}, {4, -4, 0}, {4, 4, 0}, {-4, 4, 0}};
  p.mesh.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 1, 2}};
  test_meshes::append(p.mesh, test_meshes::flipped(test_meshes::box({-2, -1, 0}, {1, 1, 1})));
  geom::Mesh seam = test_meshes::box({0.5, 0.5, 0}, {1, 1, 1.2});
  {
    const uint32_t base = uint32_t(seam.positions.size());
    for (int k = 0; k < 3; ++k) seam.positions.push_back(seam.positions[seam.triangles[0][size_t(k)]]);
    seam.triangles[0] = {base, base + 1, base + 2};
  }
  test_meshes::append(p.mesh, seam);
  geom::Mesh bad = test_meshes::box({-0.5, -2.5, 0}, {0.8, 0.8, 0.8});
  std::swap(bad.triangles[3][0], bad.triangles[3][1]);
  test_meshes::append(p.mesh, bad);
  {
    const uint32_t b = uint32_t(p.mesh.positions.size());
    p.mesh.positions.insert(p.mesh.positions.end(),
                            {{1.5, -1.5, 0.5}, {2.5, -1.5, 0.5}, {2, -1, 1.5}, {2, -2, 1.5}, {2, -1.5, 0.2}});
    p.mesh.triangles.insert(p.mesh.triangles.end(), {{b, b + 1, b + 2}, {b + 1, b, b + 3}, {b, b + 1, b + 4}});
  }
  p.light = shadow_scenes::light(vis::ShadowLightKind::kSphere, {-1, 1.5, 5});
  p.samples = shadow_scenes::poisson_samples(p.light, 130, 5);
  p.cam = {{5, -6, 5}, {0, 0, 0.5}, {0, 0, 0}, 50, 48, 40};
  const vis::ShadowStats s = expect_same_bits(p);
  EXPECT_GT(s.uniform_samples, 0u);
  EXPECT_GT(s.silhouette_edges, 0u);
}

// A light that touches a triangle: the argument does not hold, the restriction is refused.
TEST(Restrict, LightTouchingATriangleIsRefused) {
  Problem p;
  p.mesh = shadow_scenes::open_scene();
  p.light = shadow_scenes::light(vis::ShadowLightKind::kSphere, {-0.2, 1.6, 2.05});  // meets the floating triangle
  p.samples = shadow_scenes::poisson_samples(p.light, 30, 2);
  p.cam = {{5, -6, 5}, {0, 0, 0.5}, {0, 0, 0}, 50, 32, 24};
  const vis::ShadowStats s = expect_same_bits(p);
  EXPECT_EQ(std::string(s.restriction), "off: a triangle comes near the ball of the light samples");
  EXPECT_EQ(s.uniform_samples, 0u);
}

TEST(Restrict, SameBitsAndCountersForAnyThreadCount) {
  Problem p;
  p.mesh = shadow_scenes::open_scene();
  p.cam = {{5, -6, 5}, {0, 0, 0.5}, {0, 0, 0}, 50, 64, 48};
  p.light = shadow_scenes::light(vis::ShadowLightKind::kDisc, {-1, 1.5, 5});
  p.samples = shadow_scenes::poisson_samples(p.light, 130, 4);
  auto v = vis::compute_view_samples(p.mesh, p.cam);
  ASSERT_TRUE(v.is_ok());
  Solved one, two;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = solve(p, *v, true);
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    two = solve(p, *v, true);
  }
  EXPECT_EQ(one.map.bits, two.map.bits);
  EXPECT_EQ(one.stats.uniform_samples, two.stats.uniform_samples);
  EXPECT_EQ(one.stats.hard_fragments, two.stats.hard_fragments);
  EXPECT_EQ(one.stats.fragments, two.stats.fragments);
  EXPECT_EQ(one.stats.silhouette_region_texels, two.stats.silhouette_region_texels);
}

// Real closed meshes with culling: same bits, and agreement with Embree except at classified ties.
void expect_real_mesh(const std::string& file, vis::ShadowLightKind kind, double light_scale) {
  auto mesh = geom::read_mesh(testing_paths::shared(file));
  ASSERT_TRUE(mesh.is_ok()) << mesh.status().message();
  const geom::Box3 b = geom::bounding_box(*mesh);
  const Vec3d c = geom::scale(geom::add(b.min, b.max), 0.5);
  const double r = geom::dist(b.min, b.max);
  Problem p;
  p.mesh = std::move(*mesh);
  p.cam = {geom::add(c, {0.3 * r, -1.2 * r, 0.5 * r}), c, {0, 0, 0}, 40, 64, 64};
  p.light.kind = kind;
  p.light.origin = geom::add(c, {-0.8 * r, -0.6 * r, 1.2 * r});
  p.light.radius = light_scale * r;
  if (kind == vis::ShadowLightKind::kRect)
    p.light.axes = {Vec3d{2 * light_scale * r, 0, 0}, Vec3d{0, 2 * light_scale * r, 0.3 * light_scale * r}, Vec3d{}};
  p.samples = shadow_scenes::poisson_samples(p.light, 256, 5);
  p.culling = geom::diagnose(p.mesh).closed;
  const vis::ShadowStats s = expect_same_bits(p, /*brute_force=*/false);
  EXPECT_GT(s.uniform_samples, s.listed_samples / 2);
  auto v = vis::compute_view_samples(p.mesh, p.cam);
  ASSERT_TRUE(v.is_ok());
  const Solved on = solve(p, *v, true);
  check::ShadowCheckOptions o;
  o.backface_culling = p.culling;
  auto chk = check::check_shadows_with_embree(p.mesh, *v, p.samples, on.map, o);
  ASSERT_TRUE(chk.is_ok()) << chk.status().message();
  EXPECT_EQ(chk->ours_wrong, 0u);
  EXPECT_LE(chk->disagreements, chk->pairs / 1000);
}

TEST(RestrictReal, BunnyClosedSphere) {
  expect_real_mesh("scans/bunny-closed.off", vis::ShadowLightKind::kSphere, 0.08);
}
TEST(RestrictReal, SpotRect) { expect_real_mesh("cad/spot.obj", vis::ShadowLightKind::kRect, 0.1); }

}  // namespace

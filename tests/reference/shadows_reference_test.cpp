// vis::compute_shadows (view-sample lists, influence regions, exact kernel)
// against brute force over every (pixel, light sample, triangle) and against
// Embree shadow rays with every disagreement classified exactly.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <random>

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
  vis::ViewSamples views;
  vis::HiddenMap map;
  vis::ShadowStats stats;
};

Solved solve(const Problem& p, const vis::ShadowOptions& base = {}) {
  Solved s;
  auto v = vis::compute_view_samples(p.mesh, p.cam);
  EXPECT_TRUE(v.is_ok()) << v.status().message();
  s.views = std::move(*v);
  vis::ShadowOptions o = base;
  o.backface_culling = p.culling;
  auto m = vis::compute_shadows(p.mesh, s.views, p.light, p.samples, o, &s.stats);
  EXPECT_TRUE(m.is_ok()) << m.status().message();
  s.map = std::move(*m);
  return s;
}

// Every bit against brute force; returns the number of differing bits.
uint64_t brute_force_mismatches(const Problem& p, const Solved& s) {
  uint64_t bad = 0;
  for (size_t pix = 0; pix < s.views.triangle.size(); ++pix) {
    const int x = int(pix % size_t(s.views.width)), y = int(pix / size_t(s.views.width));
    for (size_t i = 0; i < p.samples.size(); ++i) {
      const bool ours = s.map.hidden(x, y, int(i));
      const bool truth = check::exact_shadow_pair(p.mesh, s.views, pix, p.samples[i], p.culling);
      if (ours != truth && bad++ < 5)
        ADD_FAILURE() << "pixel (" << x << ", " << y << ") sample " << i << ": ours " << ours << ", exact " << truth;
    }
  }
  return bad;
}

Problem open_problem(vis::ShadowLightKind kind, int w, int h, int n, Vec3d shift = {0, 0, 0}) {
  Problem p;
  p.mesh = shadow_scenes::open_scene(shift);
  p.cam.eye = geom::add(shift, {5, -6, 5});
  p.cam.target = geom::add(shift, {0, 0, 0.5});
  p.cam.fov_deg = 50;
  p.cam.width = w;
  p.cam.height = h;
  p.light = shadow_scenes::light(kind, geom::add(shift, {-1, 1.5, 5}));
  p.samples = shadow_scenes::poisson_samples(p.light, n, 7);
  return p;
}

class ShadowsBruteForce : public ::testing::TestWithParam<vis::ShadowLightKind> {};

TEST_P(ShadowsBruteForce, OpenSceneEqualsBruteForce) {
  const Problem p = open_problem(GetParam(), 40, 32, 37);
  const Solved s = solve(p);
  EXPECT_GT(s.stats.view_samples, 500u);
  EXPECT_GT(s.stats.hidden_bits, 0u);
  EXPECT_EQ(brute_force_mismatches(p, s), 0u);
}

TEST_P(ShadowsBruteForce, FarFromOriginEqualsBruteForce) {
  const Problem p = open_problem(GetParam(), 24, 20, 16, {1e5, -2e5, 3e4});
  const Solved s = solve(p);
  EXPECT_GT(s.stats.hidden_bits, 0u);
  EXPECT_EQ(brute_force_mismatches(p, s), 0u);
}

TEST_P(ShadowsBruteForce, LightAmongTheObjectsEqualsBruteForce) {
  // The light between the boxes: view samples on every side of it (the near list, unbounded regions).
  Problem p = open_problem(GetParam(), 32, 24, 20);
  p.light = shadow_scenes::light(GetParam(), {0.2, 0.0, 1.1});
  if (GetParam() == vis::ShadowLightKind::kRect) p.light.origin = {-0.4, -0.4, 1.1};
  p.light.radius = std::min(p.light.radius, 0.25);
  if (GetParam() == vis::ShadowLightKind::kEllipsoid)
    p.light.axes = {Vec3d{0.2, 0.05, 0}, Vec3d{-0.02, 0.1, 0}, Vec3d{0, 0, 0.08}};
  if (GetParam() == vis::ShadowLightKind::kRect) p.light.axes = {Vec3d{0.4, 0, 0.05}, Vec3d{0, 0.3, 0}, Vec3d{}};
  p.samples = shadow_scenes::poisson_samples(p.light, 20, 3);
  p.cam.eye = {0.5, -0.3, 1.4};  // among the objects too
  p.cam.target = {-3, 3, 0};
  p.cam.fov_deg = 100;
  const Solved s = solve(p);
  EXPECT_GT(s.stats.near_samples + s.stats.unbounded_regions, 0u);
  EXPECT_EQ(brute_force_mismatches(p, s), 0u);
}

INSTANTIATE_TEST_SUITE_P(Lights, ShadowsBruteForce,
                         ::testing::Values(vis::ShadowLightKind::kPoint, vis::ShadowLightKind::kRect,
                                           vis::ShadowLightKind::kDisc, vis::ShadowLightKind::kSphere,
                                           vis::ShadowLightKind::kEllipsoid),
                         [](const auto& info) { return std::string(vis::to_string(info.param)); });

TEST(Shadows, ClosedCastersWithCullingEqualBruteForce) {
  Problem p;
  p.mesh = test_meshes::transformed(test_meshes::icosphere(2), test_meshes::rotation(0.3, 0.2, 0.1), {0, 0, 1}, 1);
  test_meshes::append(p.mesh, test_meshes::box({-2, -2, -1.5}, {4, 4, 0.5}));
  test_meshes::append(p.mesh, test_meshes::box({1.2, 0.5, -1}, {0.5, 0.5, 2.5}));
  ASSERT_TRUE(geom::diagnose(p.mesh).closed);
  p.cam = {{4, -5, 4}, {0, 0, 0}, {0, 0, 0}, 45, 40, 30};
  p.light = shadow_scenes::light(vis::ShadowLightKind::kSphere, {-1, 2, 5});
  p.samples = shadow_scenes::poisson_samples(p.light, 70, 11);
  p.culling = true;
  const Solved s = solve(p);
  EXPECT_GT(s.stats.culled_backface, 0u);
  EXPECT_GT(s.stats.hidden_bits, 0u);
  EXPECT_EQ(brute_force_mismatches(p, s), 0u);
}

TEST(Shadows, SameBitsForAnyThreadCountAndWithoutEarlyOut) {
  const Problem p = open_problem(vis::ShadowLightKind::kDisc, 64, 48, 130);
  Solved one, two, no_early;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = solve(p);
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    two = solve(p);
    vis::ShadowOptions o;
    o.early_out = false;
    no_early = solve(p, o);
  }
  EXPECT_EQ(one.map.bits, two.map.bits);
  EXPECT_EQ(one.stats.fragments, two.stats.fragments);
  EXPECT_EQ(one.stats.early_outs, two.stats.early_outs);
  EXPECT_EQ(one.views.point, two.views.point);
  EXPECT_EQ(one.map.bits, no_early.map.bits);
  EXPECT_GT(one.stats.early_outs, 0u);
  EXPECT_EQ(no_early.stats.early_outs, 0u);
}

TEST(Shadows, LightGridSizeDoesNotChangeBits) {
  const Problem p = open_problem(vis::ShadowLightKind::kRect, 48, 40, 64);
  const Solved a = solve(p);
  for (int g : {1, 7, 300}) {
    vis::ShadowOptions o;
    o.light_grid = g;
    const Solved b = solve(p, o);
    EXPECT_EQ(a.map.bits, b.map.bits) << "grid " << g;
  }
}

// Per-pixel decorrelation: every bit equals brute force with the pixel's own copy of the pattern.
TEST(Shadows, DecorrelatedCopiesEqualBruteForcePerPixel) {
  Problem p = open_problem(vis::ShadowLightKind::kDisc, 40, 32, 25);
  auto uv = vis::make_source_samples(vis::SamplePattern::kGrid, 25, 1);
  ASSERT_TRUE(uv.is_ok());
  const auto offsets = vis::decorrelation_offsets(5, uv->size(), 42);
  ASSERT_EQ(offsets.size(), 5u);
  EXPECT_EQ(offsets[0], (std::array<double, 2>{0, 0}));
  std::vector<std::vector<Vec3d>> copies;
  for (const auto& d : offsets) {
    EXPECT_LE(std::max(std::fabs(d[0]), std::fabs(d[1])), 0.5 / 5);
    copies.push_back(vis::light_sample_points(p.light, vis::translated_pattern(*uv, d)));
  }
  EXPECT_NE(copies[1], copies[2]);
  auto views = vis::compute_view_samples(p.mesh, p.cam);
  ASSERT_TRUE(views.is_ok());
  const std::vector<uint32_t> of = vis::decorrelation_pattern_of_pixels(40, 32, 5, 42);
  std::vector<int> used(5, 0);
  for (uint32_t k : of) used[k] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 1), 5);
  vis::ShadowStats st;
  auto map = vis::compute_shadows_decorrelated(p.mesh, *views, p.light, copies, of, {}, &st);
  ASSERT_TRUE(map.is_ok()) << map.status().message();
  EXPECT_GT(st.hidden_bits, 0u);
  uint64_t bad = 0, differs_from_copy0 = 0;
  for (size_t pix = 0; pix < of.size(); ++pix) {
    const int x = int(pix % 40), y = int(pix / 40);
    for (size_t i = 0; i < 25; ++i) {
      const bool truth = check::exact_shadow_pair(p.mesh, *views, pix, copies[of[pix]][i], false);
      bad += map->hidden(x, y, int(i)) != truth;
      differs_from_copy0 += truth != check::exact_shadow_pair(p.mesh, *views, pix, copies[0][i], false);
    }
  }
  EXPECT_EQ(bad, 0u);
  EXPECT_GT(differs_from_copy0, 20u);  // the copies do change bits: the test can tell them apart
  // One copy: the plain computation.
  auto one = vis::compute_shadows_decorrelated(p.mesh, *views, p.light, std::span(copies).first(1),
                                               std::vector<uint32_t>(of.size(), 0));
  auto plain = vis::compute_shadows(p.mesh, *views, p.light, copies[0]);
  ASSERT_TRUE(one.is_ok() && plain.is_ok());
  EXPECT_EQ(one->bits, plain->bits);
}

// The view samples are the first hits: Embree's first hit agrees (same
// triangle, or a hit at the same distance within float precision).
TEST(Shadows, ViewSamplesAreFirstHits) {
  const Problem p = open_problem(vis::ShadowLightKind::kPoint, 64, 48, 1);
  auto v = vis::compute_view_samples(p.mesh, p.cam);
  ASSERT_TRUE(v.is_ok());
  auto ref = check::EmbreeReference::build(p.mesh);
  ASSERT_TRUE(ref.is_ok());
  const Vec3d e = p.cam.eye;
  size_t differ = 0, hits = 0;
  for (size_t pix = 0; pix < v->triangle.size(); ++pix) {
    // Direction of the pixel's ray as the SPEC formula writes it.
    const int x = int(pix % 64), y = int(pix / 64);
    const Vec3d f = geom::normalized(geom::sub(p.cam.target, e));
    const Vec3d r = geom::normalized(geom::cross(f, {0, 0, 1}));
    const Vec3d u = geom::cross(r, f);
    const double t = std::tan(geom::deg_to_rad(p.cam.fov_deg) / 2);
    const double a = ((x + 0.5) / 64 * 2 - 1) * t * (64.0 / 48), b = ((y + 0.5) / 48 * 2 - 1) * t;
    const Vec3d d = geom::sub(geom::add(f, geom::scale(r, a)), geom::scale(u, b));
    auto h = ref->first_hit(e, d);
    ASSERT_EQ(h.has_value(), v->triangle[pix] != vis::kNoHit) << "pixel " << x << ", " << y;
    if (!h) continue;
    ++hits;
    if (h->triangle != v->triangle[pix]) {
      ++differ;
      const Vec3d q = geom::axpy(e, h->t, d);
      EXPECT_LT(geom::dist(q, v->point[pix]), 1e-4);
    }
  }
  EXPECT_GT(hits, 1000u);
  EXPECT_LT(differ, hits / 50);
}

// Real meshes: ours equal to Embree except at exactly classified ties.
void expect_agrees_with_embree(const Problem& p, uint64_t min_hidden) {
  const Solved s = solve(p);
  check::ShadowCheckOptions o;
  o.backface_culling = p.culling;
  auto c = check::check_shadows_with_embree(p.mesh, s.views, p.samples, s.map, o);
  ASSERT_TRUE(c.is_ok()) << c.status().message();
  EXPECT_EQ(c->ours_wrong, 0u);
  EXPECT_GT(c->ours_hidden, min_hidden);
  EXPECT_LE(c->disagreements, c->pairs / 1000) << "too many ties: suspicious";
  std::printf(
      "pairs %llu, ours hidden %llu, embree hidden %llu, disagreements %llu (edge %llu, tie %llu, elsewhere %llu)\n",
      (unsigned long long)c->pairs, (unsigned long long)c->ours_hidden, (unsigned long long)c->embree_hidden,
      (unsigned long long)c->disagreements, (unsigned long long)c->embree_wrong_at_edge_or_vertex,
      (unsigned long long)c->tie, (unsigned long long)c->embree_wrong_elsewhere);
}

TEST(ShadowsEmbree, OpenSceneAllLights) {
  for (auto kind : {vis::ShadowLightKind::kPoint, vis::ShadowLightKind::kRect, vis::ShadowLightKind::kSphere}) {
    SCOPED_TRACE(vis::to_string(kind));
    expect_agrees_with_embree(open_problem(kind, 96, 72, 64), kind == vis::ShadowLightKind::kPoint ? 100 : 1000);
  }
}

TEST(ShadowsEmbree, ClosedBunnyWithCulling) {
  auto mesh = geom::read_mesh(testing_paths::shared("scans/bunny-closed.off"));
  ASSERT_TRUE(mesh.is_ok()) << mesh.status().message();
  const geom::Box3 b = geom::bounding_box(*mesh);
  const Vec3d c = geom::scale(geom::add(b.min, b.max), 0.5);
  const double r = geom::dist(b.min, b.max);
  Problem p;
  p.mesh = std::move(*mesh);
  p.cam = {geom::add(c, {0.2 * r, -1.2 * r, 0.5 * r}), c, {0, 0, 0}, 40, 64, 64};
  vis::ShadowLight l;
  l.kind = vis::ShadowLightKind::kSphere;
  l.origin = geom::add(c, {-0.8 * r, -0.6 * r, 1.2 * r});
  l.radius = 0.1 * r;
  p.light = l;
  p.samples = shadow_scenes::poisson_samples(l, 64, 5);
  p.culling = true;
  expect_agrees_with_embree(p, 10000);
}

TEST(ShadowsEmbree, SpotWithRectLightNoCulling) {
  auto mesh = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(mesh.is_ok()) << mesh.status().message();
  const geom::Box3 b = geom::bounding_box(*mesh);
  const Vec3d c = geom::scale(geom::add(b.min, b.max), 0.5);
  const double r = geom::dist(b.min, b.max);
  Problem p;
  p.mesh = std::move(*mesh);
  p.cam = {geom::add(c, {1.0 * r, -1.0 * r, 0.6 * r}), c, {0, 0, 0}, 40, 64, 64};
  p.light = shadow_scenes::light(vis::ShadowLightKind::kRect, geom::add(c, {-0.5 * r, 0.3 * r, 1.5 * r}));
  p.samples = shadow_scenes::poisson_samples(p.light, 64, 9);
  expect_agrees_with_embree(p, 10000);
}

}  // namespace

// Bitmask visibility sampling against a brute force over every (sample,
// texel, triangle) with CGAL's exact segment-triangle predicate.
#include "vis/bitmask.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bitmask_brute_force.h"
#include "geom/vec.h"
#include "test_meshes.h"
#include "visibility_scenes.h"

namespace {

using geom::Vec3d;
using test_meshes::box_between;
using vis::Patch;
using visibility_scenes::grid;
using visibility_scenes::kRec;
using visibility_scenes::kSrc;

// The brute-force reference: eq. 12.1 evaluated pair by pair (tests/support).
vis::HiddenMap brute(const geom::Mesh& m, const Patch& src, const std::vector<vis::SourceSample>& smp, const Patch& rec,
                     int W, int H) {
  return bitmask_brute_force::hidden_map(m, src, smp, rec, W, H);
}
size_t diff(const vis::HiddenMap& a, const vis::HiddenMap& b) { return bitmask_brute_force::count_differences(a, b); }

TEST(BitmaskSamples, GridOrderAndPositions) {
  auto s = grid(16);
  ASSERT_EQ(s.size(), 16u);
  EXPECT_DOUBLE_EQ(s[0][0], 0.125);
  EXPECT_DOUBLE_EQ(s[1][0], 0.375);  // index b·n + a: a runs first
  EXPECT_DOUBLE_EQ(s[4][1], 0.375);
  EXPECT_FALSE(vis::make_source_samples(vis::SamplePattern::kGrid, 15, 1));
  auto p = *vis::make_source_samples(vis::SamplePattern::kPoisson, 200, 3);
  ASSERT_EQ(p.size(), 200u);
  auto j = *vis::make_source_samples(vis::SamplePattern::kJitter, 64, 3);
  for (size_t i = 0; i < j.size(); ++i) {  // each jittered sample in its own cell
    EXPECT_GE(j[i][0] * 8, double(i % 8));
    EXPECT_LE(j[i][0] * 8, double(i % 8 + 1));
    EXPECT_GE(j[i][1] * 8, double(i / 8));
  }
}

TEST(BitmaskHough, TableMatchesDirectHalfPlanes) {
  auto s = *vis::make_source_samples(vis::SamplePattern::kPoisson, 100, 5);
  vis::HoughTable t(s, 64, 32);
  // At a texel's own (θ, r), the mask is the half-plane p·n ≤ r, computed here independently.
  for (int i = 0; i < 64; i += 7)
    for (int k = 0; k < 32; k += 5) {
      const double th = -geom::kPi + (i + 0.5) * 2 * geom::kPi / 64, r = -M_SQRT1_2 + (k + 0.5) * M_SQRT2 / 32;
      const std::vector<uint64_t> m = t.lookup(th, r);
      const std::vector<uint64_t> m2 = t.lookup(th + 2 * geom::kPi, r);  // repeat in θ
      for (size_t j = 0; j < s.size(); ++j) {
        const bool in = (s[j][0] - 0.5) * std::cos(th) + (s[j][1] - 0.5) * std::sin(th) <= r;
        EXPECT_EQ(bool((m[j >> 6] >> (j & 63)) & 1), in);
        EXPECT_EQ(m[j >> 6], m2[j >> 6]);
      }
    }
  // Clamp in r: far outside the square every sample is inside.
  const std::vector<uint64_t> all = t.lookup(0.3, 5.0);
  EXPECT_EQ(std::popcount(all[0]) + std::popcount(all[1]), 100);
}

TEST(BitmaskHough, AngleWithinItsStatedErrorOfAtan2) {
  // The polynomial that seeds the θ texel walk: within 1e-9 rad of atan2 in
  // every octant, on the axes and diagonals, and exact at 0 and ±π.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = U(rng), y = U(rng);
    worst = std::max(worst, std::fabs(vis::HoughTable::angle(y, x) - std::atan2(y, x)));
  }
  for (double x : {-1.0, 0.0, 1.0})
    for (double y : {-1.0, 0.0, 1.0})
      if (x != 0 || y != 0) worst = std::max(worst, std::fabs(vis::HoughTable::angle(y, x) - std::atan2(y, x)));
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(vis::HoughTable::angle(0.0, 1.0), 0.0);
  EXPECT_EQ(vis::HoughTable::angle(0.0, -1.0), geom::kPi);
  EXPECT_EQ(vis::HoughTable::angle(-0.0, -1.0), -geom::kPi);
}

TEST(BitmaskExact, BoxBetweenPatchesMatchesBruteForce) {
  const geom::Mesh m = box_between({0.2, 0.3, 0.8}, {0.7, 0.6, 1.3});
  const auto s = grid(16);
  const auto ref = brute(m, kSrc, s, kRec, 12, 10);
  for (int variant = 0; variant < 5; ++variant) {
    SCOPED_TRACE(variant);
    vis::VisibilityOptions o;
    o.shaft_culling = variant != 1;
    o.bound = variant == 2 ? vis::RegionBound::kHull : vis::RegionBound::kAabb;
    o.early_out = variant != 3;
    o.backface_culling = variant == 4;
    o.band_rows = 3;
    vis::VisibilityStats st;
    auto h = vis::compute_hidden_samples(m, kSrc, s, kRec, 12, 10, o, &st);
    ASSERT_TRUE(h) << h.status().message();
    EXPECT_EQ(diff(*h, ref), 0u);
    EXPECT_GT(st.hidden_bits, 0u);
    if (variant == 4) {
      EXPECT_EQ(st.culled_backface, 2u);  // the bottom face (z = 0.8) faces the whole source
    }
  }
  // The shadow is the fraction of visible samples.
  const auto sh = vis::shadow_from_hidden(ref);
  size_t hidden = 0;
  for (int i = 0; i < 16; ++i) hidden += ref.hidden(6, 5, i);
  EXPECT_FLOAT_EQ(sh[5 * 12 + 6], float((16.0 - hidden) / 16.0));
}

TEST(BitmaskExact, CullingCountsAndTighterHull) {
  geom::Mesh m = box_between({0.2, 0.3, 0.8}, {0.7, 0.6, 1.3});
  // A triangle far outside the shaft (x > 5) and a zero-area one.
  const uint32_t b = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {{6, 0, 1}, {7, 0, 1}, {6, 1, 1}, {0.5, 0.5, 1}, {0.6, 0.5, 1}, {0.7, 0.5, 1}});
  m.triangles.push_back({b, b + 1, b + 2});
  m.triangles.push_back({b + 3, b + 4, b + 5});
  const auto s = grid(16);
  vis::VisibilityStats a, h;
  vis::VisibilityOptions o;
  auto ra = vis::compute_hidden_samples(m, kSrc, s, kRec, 16, 16, o, &a);
  o.bound = vis::RegionBound::kHull;
  auto rh = vis::compute_hidden_samples(m, kSrc, s, kRec, 16, 16, o, &h);
  ASSERT_TRUE(ra && rh);
  EXPECT_EQ(diff(*ra, *rh), 0u);
  EXPECT_EQ(diff(*ra, brute(m, kSrc, s, kRec, 16, 16)), 0u);
  EXPECT_EQ(a.culled_shaft, 1u);
  EXPECT_EQ(a.culled_degenerate, 1u);
  EXPECT_EQ(a.processed_triangles, 12u);
  EXPECT_LT(h.region_texels, a.region_texels);
  EXPECT_EQ(a.fragments + a.early_out_fragments, a.region_texels);
}

TEST(BitmaskExact, OneSidedRegionsOfClosedCastersMatchBruteForce) {
  // Closed outward boxes straddling the source's normal cone: many triangle planes
  // cut the source, so their one-sided regions are smaller than the hulls.
  geom::Mesh m = box_between({0.1, 0.2, 0.4}, {0.5, 0.5, 0.9});
  test_meshes::append(m, box_between({0.55, 0.1, 1.1}, {0.9, 0.7, 1.5}));
  const auto s = grid(64);
  const Patch src{{-0.2, -0.1, 0}, {1.4, 0, 0.1}, {0, 1.2, 0}};
  for (auto method : {vis::BitmaskMethod::kExact, vis::BitmaskMethod::kHough}) {
    vis::VisibilityOptions o;
    o.method = method;
    o.backface_culling = true;
    o.bound = vis::RegionBound::kHull;
    vis::VisibilityStats hull, one;
    auto rh = vis::compute_hidden_samples(m, src, s, kRec, 20, 20, o, &hull);
    o.bound = vis::RegionBound::kHullOneSided;
    auto ro = vis::compute_hidden_samples(m, src, s, kRec, 20, 20, o, &one);
    ASSERT_TRUE(rh && ro);
    if (method == vis::BitmaskMethod::kExact) {
      EXPECT_EQ(diff(*ro, brute(m, src, s, kRec, 20, 20)), 0u);
      EXPECT_EQ(diff(*ro, *rh), 0u);  // the cut removes only texels other triangles cover
    } else {
      // Hough's near-edge errors are not covered the same way by other triangles.
      EXPECT_LT(double(diff(*ro, *rh)), 0.01 * 20 * 20 * 64);
    }
    EXPECT_LT(one.region_texels, hull.region_texels);
  }
  vis::VisibilityOptions bad;
  bad.bound = vis::RegionBound::kHullOneSided;  // without back-face culling: refused
  EXPECT_FALSE(vis::compute_hidden_samples(m, src, s, kRec, 20, 20, bad));
}

TEST(BitmaskExact, EdgesAndVerticesThroughSamples) {
  // n = 2: samples at x ∈ {0.25, 0.75}; texel centres (W = 2) at x ∈ {0.25, 0.75}
  // on a receiver [0,1]² at z = 2: the segment (0.25 → 0.75) crosses z = 1 at x = 0.5 exactly.
  const Patch rec{{0, 0, 2}, {1, 0, 0}, {0, 1, 0}};
  geom::Mesh m;
  m.positions = {{0.5, -1, 1}, {0.5, 2, 1}, {2, 0.5, 1}, {0.5, 0.5, 1}, {-1, 0.5, 1}, {-1, -1, 1}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};  // an edge on x = 0.5; a vertex at (0.5, 0.5, 1)
  const auto s = grid(4);
  const auto ref = brute(m, kSrc, s, rec, 2, 2);
  auto h = vis::compute_hidden_samples(m, kSrc, s, rec, 2, 2);
  ASSERT_TRUE(h);
  EXPECT_EQ(diff(*h, ref), 0u);
  EXPECT_TRUE(ref.hidden(1, 0, 0));   // through the edge x = 0.5: closed triangles hide it
  EXPECT_TRUE(ref.hidden(1, 1, 0));   // through the vertex (0.5, 0.5, 1)
  EXPECT_TRUE(ref.hidden(0, 0, 0));   // (0.25, 0.25, 1) lies on the edge y = x of the second triangle
  EXPECT_FALSE(ref.hidden(0, 1, 2));  // (0.25, 0.75, 1) misses both
}

TEST(BitmaskExact, TrianglesCrossingAndTouchingThePlanes) {
  const geom::Mesh m = visibility_scenes::planes_mesh();
  const auto s = grid(25);
  const auto ref = brute(m, kSrc, s, kRec, 9, 9);
  auto h = vis::compute_hidden_samples(m, kSrc, s, kRec, 9, 9);
  ASSERT_TRUE(h);
  EXPECT_EQ(diff(*h, ref), 0u);
  // One sample.
  const std::vector<vis::SourceSample> one{{0.5, 0.5}};
  auto h1 = vis::compute_hidden_samples(m, kSrc, one, kRec, 9, 9);
  ASSERT_TRUE(h1);
  EXPECT_EQ(diff(*h1, brute(m, kSrc, one, kRec, 9, 9)), 0u);
}

TEST(BitmaskExact, RandomScenesTiltedFarFromOrigin) {
  for (int it = 0; it < 6; ++it) {
    SCOPED_TRACE(100 + it);
    const auto scene = visibility_scenes::random_tilted_scene(100 + it, it % 2, 12);
    const Patch& src = scene.src;
    const Patch& rec = scene.rec;
    const geom::Mesh& m = scene.mesh;
    const auto s = *vis::make_source_samples(vis::SamplePattern::kJitter, 36, it);
    const auto ref = brute(m, src, s, rec, 10, 8);
    for (auto bound : {vis::RegionBound::kAabb, vis::RegionBound::kHull}) {
      vis::VisibilityOptions o;
      o.bound = bound;
      auto h = vis::compute_hidden_samples(m, src, s, rec, 10, 8, o);
      ASSERT_TRUE(h);
      EXPECT_EQ(diff(*h, ref), 0u);
    }
  }
}

TEST(BitmaskHough, CloseToExactAndImprovesWithResolution) {
  const geom::Mesh m = box_between({0.2, 0.3, 0.8}, {0.7, 0.6, 1.3});
  const auto s = grid(64);
  auto ex = vis::compute_hidden_samples(m, kSrc, s, kRec, 24, 24);
  ASSERT_TRUE(ex);
  double prev = 1;
  for (int res : {16, 64, 256}) {
    vis::VisibilityOptions o;
    o.method = vis::BitmaskMethod::kHough;
    o.hough_theta = o.hough_r = res;
    auto h = vis::compute_hidden_samples(m, kSrc, s, kRec, 24, 24, o);
    ASSERT_TRUE(h);
    const double rate = double(diff(*h, *ex)) / (24.0 * 24 * 64);
    // 16² cells are 22.5° wide: the box's axis-aligned edges fall on cell boundaries.
    EXPECT_LT(rate, 0.06) << res;
    EXPECT_LE(rate, prev + 1e-3) << res;
    prev = rate;
  }
  EXPECT_LT(prev, 0.01);
}

TEST(BitmaskErrors, RejectsBadInput) {
  const geom::Mesh m = box_between({0, 0, 1}, {1, 1, 1.5});
  const auto s = grid(4);
  EXPECT_FALSE(vis::compute_hidden_samples(m, kSrc, s, kRec, 0, 4));
  EXPECT_FALSE(vis::compute_hidden_samples(m, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, s, kRec, 4, 4));
  const std::vector<vis::SourceSample> bad{{1.5, 0}};
  EXPECT_FALSE(vis::compute_hidden_samples(m, kSrc, bad, kRec, 4, 4));
}

}  // namespace

// The box filters of vis/occlusion_textures.h (summed-area tables, NBuffers,
// mipmaps) against a brute-force box average over random binary textures, and
// the fusion rules against hand-computed values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "vis/occlusion_textures.h"

namespace {

// Random occlusion-like textures: `rects` random filled rectangles (blobs of
// matter, as slices of a scene give), or white noise when rects = 0.
std::vector<uint8_t> random_texture(int R, int rects, std::mt19937_64& rng) {
  std::vector<uint8_t> t(size_t(R) * R, 0);
  std::uniform_int_distribution<int> pos(0, R - 1), len(1, std::max(1, R / 4));
  if (rects == 0) {
    std::bernoulli_distribution coin(0.5);
    for (uint8_t& x : t) x = coin(rng);
    return t;
  }
  for (int r = 0; r < rects; ++r) {
    const int x0 = pos(rng), y0 = pos(rng), x1 = std::min(R, x0 + len(rng)), y1 = std::min(R, y0 + len(rng));
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) t[size_t(y) * R + x] = 1;
  }
  return t;
}

// The exact mean over [cx − w/2, cx + w/2]² (texels outside: 0), texel by texel.
double brute_mean(const std::vector<uint8_t>& t, int R, double cx, double cy, double w) {
  const double x0 = cx - w / 2, x1 = cx + w / 2, y0 = cy - w / 2, y1 = cy + w / 2;
  double s = 0;
  for (int y = std::max(0, int(std::floor(y0))); y < std::min(R, int(std::ceil(y1)) + 1); ++y) {
    const double oy = std::max(0.0, std::min(y1, y + 1.0) - std::max(y0, double(y)));
    if (oy <= 0) continue;
    for (int x = std::max(0, int(std::floor(x0))); x < std::min(R, int(std::ceil(x1)) + 1); ++x) {
      if (!t[size_t(y) * R + x]) continue;
      s += oy * std::max(0.0, std::min(x1, x + 1.0) - std::max(x0, double(x)));
    }
  }
  return s / (w * w);
}

vis::BoxFilterTexture build(vis::OcclusionFilter f, int R, const std::vector<uint8_t>& t, int levels) {
  auto r = vis::build_box_filter(f, R, t, levels);
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  return *r;
}

TEST(OcclusionTextureFilters, SummedAreaTablesAreExact) {
  for (int i = 0; i < 20; ++i) {
    std::mt19937_64 rng(100 + i);
    SCOPED_TRACE(100 + i);
    const int R = i % 2 ? 64 : 37;
    const std::vector<uint8_t> t = random_texture(R, i % 3 == 0 ? 0 : 6, rng);
    const vis::BoxFilterTexture f = build(vis::OcclusionFilter::kSat, R, t, 0);
    std::uniform_real_distribution<double> c(-10, R + 10), w(0.01, 1.5 * R);
    for (int q = 0; q < 400; ++q) {
      const double cx = c(rng), cy = c(rng), ww = w(rng);
      ASSERT_NEAR(vis::box_filter_mean(f, t.data(), cx, cy, ww), brute_mean(t, R, cx, cy, ww), 1e-9)
          << cx << " " << cy << " " << ww;
    }
  }
}

// NBuffers: exact at the dyadic sides anywhere (not only on texel corners),
// the blend of the two dyadic means in between, always within
// nbuffers_error_bound of the exact mean.
TEST(OcclusionTextureFilters, NBuffersExactAtDyadicSidesAndWithinTheirBound) {
  double sum_err = 0, max_err = 0, max_bound_used = 0;
  size_t n = 0;
  for (int i = 0; i < 12; ++i) {
    std::mt19937_64 rng(200 + i);
    SCOPED_TRACE(200 + i);
    const int R = i % 2 ? 64 : 45, L = i % 2 ? 6 : 4;  // also a pyramid cut below log2 R
    const std::vector<uint8_t> t = random_texture(R, i % 4 == 0 ? 0 : 8, rng);
    const vis::BoxFilterTexture f = build(vis::OcclusionFilter::kNBuffers, R, t, L);
    ASSERT_EQ(f.levels, L);
    std::uniform_real_distribution<double> c(-8, R + 8), u(0, 1);
    for (int l = 0; l <= L; ++l)
      for (int q = 0; q < 60; ++q) {
        const double cx = c(rng), cy = c(rng), w = double(1 << l);
        ASSERT_NEAR(vis::box_filter_mean(f, t.data(), cx, cy, w), brute_mean(t, R, cx, cy, w), 1e-9) << l;
        EXPECT_EQ(vis::nbuffers_error_bound(w, L), 0.0);
      }
    for (int q = 0; q < 400; ++q) {
      const double cx = c(rng), cy = c(rng), w = std::exp2(u(rng) * (L + 1.5) - 0.5);
      const double got = vis::box_filter_mean(f, t.data(), cx, cy, w), exact = brute_mean(t, R, cx, cy, w);
      const double bound = vis::nbuffers_error_bound(w, L);
      EXPECT_LE(std::abs(got - exact), bound + 1e-9) << w;
      EXPECT_LE(bound, 0.75);
      // The definition: λ = log2 w, the two dyadic means blended (w < 1: the side-1 mean; above L: side 2^L).
      const double lam = std::clamp(std::log2(std::max(w, 1.0)), 0.0, double(L));
      const int l = std::min(int(std::floor(lam)), L);
      const double fr = lam - l;
      const double lo = brute_mean(t, R, cx, cy, double(1 << l));
      const double blend = fr > 0 ? (1 - fr) * lo + fr * brute_mean(t, R, cx, cy, double(2 << l)) : lo;
      ASSERT_NEAR(got, blend, 1e-9) << w;
      sum_err += std::abs(got - exact), max_err = std::max(max_err, std::abs(got - exact)), ++n;
      max_bound_used = std::max(max_bound_used, bound);
    }
  }
  std::printf("nbuffers vs exact box mean: mean %.4f max %.4f (bound up to %.3f)\n", sum_err / double(n), max_err,
              max_bound_used);
  EXPECT_GT(max_err, 0.0);  // the blend is not exact between the dyadic sides
}

// Mipmaps: exact for a side-2^l kernel centred on a level-l texel centre and
// inside constant regions; blocky elsewhere, worse than NBuffers on average.
TEST(OcclusionTextureFilters, MipmapsExactWhenAlignedAndCoarserThanNBuffers) {
  double mip_err = 0, nb_err = 0, mip_max = 0;
  size_t n = 0;
  for (int i = 0; i < 12; ++i) {
    std::mt19937_64 rng(300 + i);
    SCOPED_TRACE(300 + i);
    const int R = i % 2 ? 64 : 48, L = 6;  // 48: padded to a pyramid of 64
    const std::vector<uint8_t> t = random_texture(R, i % 4 == 0 ? 0 : 8, rng);
    const vis::BoxFilterTexture m = build(vis::OcclusionFilter::kMipmap, R, t, L);
    const vis::BoxFilterTexture nb = build(vis::OcclusionFilter::kNBuffers, R, t, L);
    ASSERT_EQ(m.pyramid, 64);
    ASSERT_EQ(m.levels, 6);
    for (int l = 0; l <= L; ++l) {
      const int s = 1 << l;
      for (int y = 0; y < 64 / s; y += std::max(1, 16 / s))
        for (int x = 0; x < 64 / s; x += std::max(1, 16 / s)) {
          const double cx = (x + 0.5) * s, cy = (y + 0.5) * s;
          ASSERT_NEAR(vis::box_filter_mean(m, t.data(), cx, cy, s), brute_mean(t, R, cx, cy, s), 1e-9)
              << l << " " << x << " " << y;
        }
    }
    std::uniform_real_distribution<double> c(0, R), u(0, 1);
    for (int q = 0; q < 400; ++q) {
      const double cx = c(rng), cy = c(rng), w = std::exp2(u(rng) * 5);
      const double exact = brute_mean(t, R, cx, cy, w);
      const double em = std::abs(vis::box_filter_mean(m, t.data(), cx, cy, w) - exact);
      mip_err += em, mip_max = std::max(mip_max, em);
      nb_err += std::abs(vis::box_filter_mean(nb, t.data(), cx, cy, w) - exact);
      ++n;
    }
  }
  mip_err /= double(n), nb_err /= double(n);
  std::printf("random kernels (side 1..32): mean |error| mipmap %.4f (max %.3f), nbuffers %.4f\n", mip_err, mip_max,
              nb_err);
  EXPECT_LT(nb_err, mip_err);
  EXPECT_LT(mip_err, 0.05);  // measured 0.035 (nbuffers 0.0085) on these textures (docs/ACCURACY.md)
  // A constant region: an all-covered texture gives 1 away from its border, whatever the kernel.
  const int R = 64;
  const std::vector<uint8_t> full(size_t(R) * R, 1);
  const vis::BoxFilterTexture m = build(vis::OcclusionFilter::kMipmap, R, full, 6);
  for (double w : {0.3, 1.0, 1.7, 3.2, 5.9})
    for (double c : {20.0, 31.3, 40.9}) EXPECT_NEAR(vis::box_filter_mean(m, full.data(), c, c + 1.1, w), 1.0, 1e-9);
}

TEST(OcclusionTextureFilters, PyramidLevelsFollowTheLargestKernel) {
  EXPECT_EQ(vis::box_filter_levels(256, 1), 0);
  EXPECT_EQ(vis::box_filter_levels(256, 40), 6);   // 2^6 = 64 ≥ 40
  EXPECT_EQ(vis::box_filter_levels(256, 1e9), 8);  // capped at log2 R
  EXPECT_EQ(vis::box_filter_levels(100, 1e9), 7);  // ⌈log2 100⌉
  EXPECT_FALSE(vis::build_box_filter(vis::OcclusionFilter::kSat, 16, std::vector<uint8_t>(15), 0).is_ok());
}

TEST(OcclusionTextureFilters, FusionRulesByHand) {
  using vis::OcclusionFusion;
  const std::vector<double> a{0.5, 0.25};
  EXPECT_DOUBLE_EQ(vis::fuse_occlusion(OcclusionFusion::kProbabilistic, a), 0.375);  // 0.5 · 0.75
  EXPECT_DOUBLE_EQ(vis::fuse_occlusion(OcclusionFusion::kSum, a), 0.25);             // 1 − 0.75
  EXPECT_DOUBLE_EQ(vis::fuse_occlusion(OcclusionFusion::kMax, a), 0.5);              // 1 − 0.5
  const std::vector<double> b{0.7, 0.6, 0.1};
  EXPECT_NEAR(vis::fuse_occlusion(OcclusionFusion::kProbabilistic, b), 0.3 * 0.4 * 0.9, 1e-15);
  EXPECT_EQ(vis::fuse_occlusion(OcclusionFusion::kSum, b), 0.0);  // saturates
  EXPECT_NEAR(vis::fuse_occlusion(OcclusionFusion::kMax, b), 0.3, 1e-15);
  const std::vector<double> none;
  for (auto f : {OcclusionFusion::kProbabilistic, OcclusionFusion::kSum, OcclusionFusion::kMax}) {
    EXPECT_EQ(vis::fuse_occlusion(f, none), 1.0);
    EXPECT_EQ(vis::fuse_occlusion(f, std::vector<double>{1.0, 0.2}), 0.0);  // a full occluder hides the light
    EXPECT_EQ(vis::fuse_occlusion(f, std::vector<double>{0.0, 0.0}), 1.0);
  }
}

}  // namespace

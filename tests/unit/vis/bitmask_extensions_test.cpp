// The extensions of the bitmask visibility sampling (thesis ch. 12 §3.6,
// §4): per-receiver decorrelation of the source samples, height-field
// receivers and the swapped orientation of the problem. Every hidden map is
// compared bit for bit with the brute force over vis::PairPoints' points.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <random>
#include <set>
#include <utility>

#include "bitmask_brute_force.h"
#include "geom/vec.h"
#include "test_meshes.h"
#include "vis/bitmask.h"
#include "visibility_scenes.h"

namespace {

using bitmask_brute_force::hidden_count;
using bitmask_brute_force::same_bits;
using bitmask_brute_force::triangle_soup;
using geom::Vec3d;
using vis::Patch;
using vis::SourceSample;
using vis::VisibilityOptions;
using visibility_scenes::kRec;  // normal +z
using visibility_scenes::kSrc;  // unit square: sample (u, v) is the point (u, v, 0)

std::vector<SourceSample> samples(vis::SamplePattern p, int n, uint64_t seed) {
  auto s = vis::make_source_samples(p, n, seed);
  EXPECT_TRUE(s) << s.status().message();
  return s ? *s : std::vector<SourceSample>{};
}

vis::HiddenMap compute(const geom::Mesh& m, const Patch& src, const std::vector<SourceSample>& smp, const Patch& rec,
                       int W, int H, const VisibilityOptions& o, vis::VisibilityStats* st = nullptr) {
  auto h = vis::compute_hidden_samples(m, src, smp, rec, W, H, o, st);
  EXPECT_TRUE(h) << h.status().message();
  return h ? *h : vis::HiddenMap{};
}

// Exact method vs the brute force, both region bounds; `what` names the case
// in the failure. Every scene here hides some pairs but not all.
void expect_exact(const geom::Mesh& m, const Patch& src, const std::vector<SourceSample>& smp, const Patch& rec, int W,
                  int H, VisibilityOptions o, const std::string& what) {
  SCOPED_TRACE(what);
  o.method = vis::BitmaskMethod::kExact;
  const vis::PairPoints pts(src, smp, rec, W, H, o);
  const vis::HiddenMap ref = bitmask_brute_force::hidden_map(m, pts, smp.size(), W, H);
  EXPECT_GT(hidden_count(ref), 0u);
  EXPECT_LT(hidden_count(ref), size_t(W) * size_t(H) * smp.size());
  for (auto bound : {vis::RegionBound::kAabb, vis::RegionBound::kHull}) {
    o.bound = bound;
    EXPECT_TRUE(same_bits(compute(m, src, smp, rec, W, H, o), ref, &pts))
        << (bound == vis::RegionBound::kHull ? "hull" : "aabb");
  }
}

// Triangles inside the shaft: centred on a random point of a random segment
// between the patches at a fraction t ∈ [t0, t1] of the way to the receiver.
geom::Mesh shaft_triangles(std::mt19937_64& rng, const Patch& src, const Patch& rec, int count, double size,
                           double t0 = 0.15, double t1 = 0.85) {
  std::uniform_real_distribution<double> U(0, 1), D(-1, 1), T(t0, t1);
  std::vector<std::array<Vec3d, 3>> tris;
  for (int k = 0; k < count; ++k) {
    const Vec3d s = src.at(U(rng), U(rng)), r = rec.at(U(rng), U(rng));
    const Vec3d c = geom::lerp(s, r, T(rng));
    std::array<Vec3d, 3> t;
    for (auto& v : t) v = {c[0] + size * D(rng), c[1] + size * D(rng), c[2] + size * D(rng)};
    tris.push_back(t);
  }
  return triangle_soup(tris);
}

const Patch kAbove{{0, 0, 2}, {1, 0, 0}, {0, 1, 0}};  // the source's shaft is the box [0,1]² × [0,2]

// ---------------------------------------------------------------- PairPoints

TEST(BitmaskDecorrelation, OffsetsDeterministicBoundedAndDifferentPerTexel) {
  for (int n : {1, 16, 64, 100, 1024}) {
    SCOPED_TRACE(n);
    const auto smp = samples(n == 100 ? vis::SamplePattern::kPoisson : vis::SamplePattern::kGrid, n, 3);
    VisibilityOptions o;
    o.decorrelate = true;
    o.decorrelation_seed = 11;
    const vis::PairPoints p(kSrc, smp, kRec, 32, 32, o), again(kSrc, smp, kRec, 32, 32, o);
    o.decorrelation_seed = 12;
    const vis::PairPoints other(kSrc, smp, kRec, 32, 32, o);
    const double h = 0.5 / std::sqrt(double(n));
    EXPECT_DOUBLE_EQ(p.max_offset(), h);
    std::set<double> du_seen, dv_seen;
    int same_as_other_seed = 0;
    double sum = 0, sum_abs = 0, sum_uv = 0, sum_uu = 0, sum_vv = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const auto d = p.offset(x, y);
        EXPECT_EQ(d, again.offset(x, y));  // a function of (seed, x, y) only
        ASSERT_TRUE(d[0] >= -h && d[0] <= h && d[1] >= -h && d[1] <= h) << x << "," << y << ": " << d[0] << " " << d[1];
        du_seen.insert(d[0]), dv_seen.insert(d[1]);
        same_as_other_seed += d == other.offset(x, y);
        sum += d[0] + d[1], sum_abs += std::fabs(d[0]) + std::fabs(d[1]);
        sum_uv += d[0] * d[1], sum_uu += d[0] * d[0], sum_vv += d[1] * d[1];
        // The definition of the decorrelated sample point (on the unit square: (u + du, v + dv, 0)).
        for (size_t i = 0; i < smp.size(); i += 37)
          EXPECT_EQ(p.sample(i, x, y), kSrc.at(smp[i][0] + d[0], smp[i][1] + d[1]));
      }
    // 53 random bits per component: 1024 texels give 1024 distinct values (a collision has probability ~1e-10).
    EXPECT_EQ(du_seen.size(), 1024u);
    EXPECT_EQ(dv_seen.size(), 1024u);
    EXPECT_EQ(same_as_other_seed, 0);
    // Uniform on [−h, h]: mean 0 (standard error h/√(3·2048) ≈ 0.013 h), E|d| = h/2, du and dv uncorrelated.
    EXPECT_LT(std::fabs(sum / 2048), 0.07 * h);
    EXPECT_NEAR(sum_abs / 2048, 0.5 * h, 0.05 * h);
    EXPECT_LT(std::fabs(sum_uv / std::sqrt(sum_uu * sum_vv)), 0.15);
  }
}

TEST(BitmaskDecorrelation, OffFixedAndGridSamplesStayOnTheSource) {
  const auto smp = samples(vis::SamplePattern::kGrid, 64, 1);
  const vis::PairPoints off(kSrc, smp, kRec, 8, 8, VisibilityOptions{});
  EXPECT_EQ(off.max_offset(), 0.0);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      EXPECT_EQ(off.offset(x, y), (std::array<double, 2>{0, 0}));
      EXPECT_EQ(off.sample(9, x, y), kSrc.at(smp[9][0], smp[9][1]));
    }
  // h is half a grid cell: a grid pattern, translated, never leaves [0, 1]².
  for (int n : {1, 4, 16, 64, 256, 1024}) {
    const auto g = samples(vis::SamplePattern::kGrid, n, 1);
    for (uint64_t seed : {0u, 1u, 99u}) {
      VisibilityOptions o;
      o.decorrelate = true;
      o.decorrelation_seed = seed;
      const vis::PairPoints p(kSrc, g, kRec, 64, 64, o);
      for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
          for (size_t i : {size_t(0), g.size() - 1, g.size() / 2}) {
            const Vec3d s = p.sample(i, x, y);
            ASSERT_TRUE(s[0] >= 0 && s[0] <= 1 && s[1] >= 0 && s[1] <= 1)
                << "n " << n << " seed " << seed << " texel " << x << "," << y << " sample " << i << ": " << s[0] << " "
                << s[1];
          }
    }
  }
}

TEST(BitmaskHeightField, TexelsLiftedAlongTheUnitNormal) {
  const Patch rec{{0.25, -1, 3}, {0.5, 0.25, 1}, {-2, 0.75, 0.5}};
  std::vector<double> heights(6 * 5);
  for (size_t k = 0; k < heights.size(); ++k) heights[k] = 0.37 * double(k) - 4.1;
  VisibilityOptions o;
  o.receiver_heights = heights;
  const auto smp = samples(vis::SamplePattern::kGrid, 4, 1);
  const vis::PairPoints p(kSrc, smp, rec, 6, 5, o);
  const Vec3d n = geom::cross(rec.u, rec.v);
  const Vec3d nh = geom::scale(n, 1 / geom::norm(n));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(p.receiver_normal()[k], nh[k], 1e-15);
  EXPECT_DOUBLE_EQ(p.min_height(), -4.1);
  EXPECT_DOUBLE_EQ(p.max_height(), 0.37 * 29 - 4.1);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 6; ++x) {
      const Vec3d r = rec.at((x + 0.5) / 6, (y + 0.5) / 5);
      const double h = heights[size_t(y) * 6 + size_t(x)];
      const Vec3d& nn = p.receiver_normal();
      EXPECT_EQ(p.texel(x, y), (Vec3d{r[0] + h * nn[0], r[1] + h * nn[1], r[2] + h * nn[2]}));
    }
}

// --------------------------------------------------------------- decorrelation

TEST(BitmaskDecorrelation, ExactEqualsBruteForceOverPairPoints) {
  struct Pattern {
    vis::SamplePattern p;
    int n;
  };
  const Pattern patterns[] = {{vis::SamplePattern::kGrid, 16},
                              {vis::SamplePattern::kJitter, 36},
                              {vis::SamplePattern::kPoisson, 50},
                              {vis::SamplePattern::kGrid, 100}};  // two words
  for (uint64_t seed = 0; seed < 12; ++seed) {
    std::mt19937_64 rng(700 + seed);
    std::uniform_real_distribution<double> D(-1, 1);
    const Patch src{
        {D(rng) * 0.1, D(rng) * 0.1, 0}, {1, 0.1 * D(rng), 0.1 * D(rng)}, {0.1 * D(rng), 0.8, 0.2 * D(rng)}};
    const Patch rec{{-0.6, -0.6, 1.8 + 0.1 * D(rng)}, {2.2, 0, 0.2 * D(rng)}, {0.1 * D(rng), 2.1, 0.3 * D(rng)}};
    const geom::Mesh m = shaft_triangles(rng, src, rec, 14, 0.2);
    const Pattern& pat = patterns[seed % 4];
    const auto smp = samples(pat.p, pat.n, seed);
    VisibilityOptions o;
    o.decorrelate = true;
    o.decorrelation_seed = 1000 + seed;
    o.band_rows = int(seed) + 1;
    expect_exact(m, src, smp, rec, 13, 11, o, "random scene, seed " + std::to_string(700 + seed));
    // Not vacuous: decorrelation changes the answer, and the scene hides some samples but not all.
    const auto dec = bitmask_brute_force::hidden_map(m, src, smp, rec, 13, 11, o);
    const auto fixed = bitmask_brute_force::hidden_map(m, src, smp, rec, 13, 11, {});
    EXPECT_GT(bitmask_brute_force::count_differences(dec, fixed), 0u);
    EXPECT_GT(hidden_count(dec), 0u);
    EXPECT_LT(hidden_count(dec), size_t(13 * 11) * smp.size());
  }
}

TEST(BitmaskDecorrelation, SamplesPushedOffTheSourceStillCount) {
  // Non-grid samples on the source's border, translated by up to h = 0.25
  // (N = 4) beyond it: the triangles just outside the source's shaft hide
  // only those translated samples, so neither shaft culling nor the
  // influence regions may be built from the source's corners alone.
  const std::vector<SourceSample> smp{{1, 0.5}, {0, 0.5}, {0.5, 1}, {1, 1}};
  const geom::Mesh m = triangle_soup({
      {{{1.001, -0.5, 0.004}, {1.3, -0.5, 0.004}, {1.15, 1.6, 0.006}}},  // beside the source, x > 1
      {{{-0.3, 0.2, 0.01}, {-0.002, 0.2, 0.01}, {-0.15, 0.9, 0.01}}},    // x < 0
      {{{-0.2, 1.002, 0.02}, {1.2, 1.002, 0.02}, {0.5, 1.25, 0.03}}},    // y > 1
  });
  for (uint64_t seed : {5u, 6u, 7u}) {
    VisibilityOptions o;
    o.decorrelate = true;
    o.decorrelation_seed = seed;
    const auto ref = bitmask_brute_force::hidden_map(m, kSrc, smp, kAbove, 12, 12, o);
    EXPECT_GT(hidden_count(ref), 20u) << "the scene must hide translated samples";
    for (bool shaft : {true, false}) {
      o.shaft_culling = shaft;
      expect_exact(m, kSrc, smp, kAbove, 12, 12, o, "seed " + std::to_string(seed) + (shaft ? " shaft" : " no shaft"));
    }
    // Without decorrelation nothing is hidden: every triangle lies outside the shaft.
    EXPECT_EQ(hidden_count(bitmask_brute_force::hidden_map(m, kSrc, smp, kAbove, 12, 12, {})), 0u);
  }
}

TEST(BitmaskDecorrelation, TranslationsUpToTheFullOffset) {
  // Samples on the source's side u = 1 and triangles in the strip
  // 1 + 0.97 h ≤ x ≤ 1 + h + 1e-3 just above the source plane: only texels whose
  // offset is within 3% of h see them. A culling or region bound built with
  // a smaller translation than h, or none, misses them.
  const std::vector<SourceSample> smp{{1, 0.1},   {1, 0.3}, {1, 0.5}, {1, 0.7}, {1, 0.9},
                                      {0.5, 0.5}, {0, 0.5}, {0.5, 0}, {0.5, 1}};
  const double h = 0.5 / 3;  // N = 9
  const geom::Mesh m = triangle_soup({
      {{{1 + 0.97 * h, -0.5, 1e-4}, {1 + h + 1e-3, -0.5, 1e-4}, {1 + h + 1e-3, 1.5, 1e-4}}},
      {{{1 + 0.97 * h, -0.5, 1e-4}, {1 + h + 1e-3, 1.5, 1e-4}, {1 + 0.97 * h, 1.5, 1e-4}}},
      {{{-h - 1e-3, -0.5, 2e-4}, {-0.97 * h, -0.5, 2e-4}, {-0.97 * h, 1.5, 2e-4}}},  // the side u = 0
  });
  VisibilityOptions o;
  o.decorrelate = true;
  o.decorrelation_seed = 8;
  const vis::PairPoints pts(kSrc, smp, kAbove, 24, 24, o);
  int near_full = 0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x) near_full += std::fabs(pts.offset(x, y)[0]) > 0.975 * h;
  ASSERT_GT(near_full, 3) << "the seed must give some offsets near ±h";
  const auto ref = bitmask_brute_force::hidden_map(m, pts, smp.size(), 24, 24);
  EXPECT_GT(hidden_count(ref), 3u);
  for (bool shaft : {true, false}) {
    o.shaft_culling = shaft;
    expect_exact(m, kSrc, smp, kAbove, 24, 24, o, shaft ? "shaft culling" : "no culling");
  }
}

TEST(BitmaskExactCells, ManySamplesMatchBruteForce) {
  // Enough samples for the exact method to accept or reject whole cells of
  // samples: large triangles cover many cells, small ones straddle few.
  struct Case {
    vis::SamplePattern p;
    int n, W, H;
  };
  const Case cases[] = {{vis::SamplePattern::kJitter, 256, 9, 8},
                        {vis::SamplePattern::kGrid, 1024, 7, 6},
                        {vis::SamplePattern::kPoisson, 1500, 6, 5},
                        {vis::SamplePattern::kJitter, 4096, 4, 4}};
  for (uint64_t seed = 0; seed < 8; ++seed) {
    const Case& k = cases[seed % 4];
    std::mt19937_64 rng(1200 + seed);
    std::uniform_real_distribution<double> D(-1, 1);
    const Patch src{{0, 0, 0}, {1, 0.05 * D(rng), 0.1 * D(rng)}, {0.05 * D(rng), 0.9, 0.1 * D(rng)}};
    geom::Mesh m = shaft_triangles(rng, src, kRec, 6, 0.5, 0.1, 0.6);
    const geom::Mesh small = shaft_triangles(rng, src, kRec, 10, 0.08, 0.05, 0.9);
    for (const auto& t : small.triangles) {
      const auto b = uint32_t(m.positions.size());
      for (int q = 0; q < 3; ++q) m.positions.push_back(small.positions[t[size_t(q)]]);
      m.triangles.push_back({b, b + 1, b + 2});
    }
    const auto smp = samples(k.p, k.n, seed);
    for (bool dec : {false, true}) {
      VisibilityOptions o;
      o.decorrelate = dec;
      o.decorrelation_seed = seed;
      o.early_out = seed % 2 == 0;
      expect_exact(
          m, src, smp, kRec, k.W, k.H, o,
          std::to_string(k.n) + " samples, seed " + std::to_string(1200 + seed) + (dec ? ", decorrelated" : ""));
    }
  }
}

TEST(BitmaskDecorrelation, EdgesThroughTranslatedSamples) {
  // Triangles with an edge whose midpoint is exactly a translated sample
  // point S (edge S ± d, d a multiple of 2^-30, exact): the segment from S
  // starts on the closed triangle, yet the double orientation of S against
  // the triangle's plane is rounding noise. On a flat and a tilted source.
  const Patch tilted{{0.1, 0.05, 0.2}, {0.9, 0.1, 0.3}, {-0.1, 0.8, 0.35}};
  for (const Patch* src : {&kSrc, &tilted}) {
    const auto smp = samples(vis::SamplePattern::kJitter, 25, 5);
    VisibilityOptions o;
    o.decorrelate = true;
    o.decorrelation_seed = 31;
    const int W = 9, H = 8;
    const vis::PairPoints pts(*src, smp, kRec, W, H, o);
    const Vec3d d{0x1p-30 * 3, -0x1p-30 * 5, 0x1p-30 * 7};
    std::vector<std::array<Vec3d, 3>> tris;
    std::vector<std::array<int, 3>> touched;  // texel x, y, sample
    for (int k = 0; k < 10; ++k) {
      const int x = (k * 4) % W, y = (k * 3) % H, i = (k * 7) % 25;
      const Vec3d S = pts.sample(size_t(i), x, y);
      const Vec3d lo = geom::sub(S, d), hi = geom::add(S, d);
      if (geom::sub(hi, d) != S || geom::add(lo, d) != S) continue;  // not exact: skip (rare)
      tris.push_back({lo, hi, geom::add(S, {0.1 * (k % 3) - 0.1, 0.25, 0.5})});
      touched.push_back({x, y, i});
    }
    ASSERT_GE(touched.size(), 8u);
    const geom::Mesh m = triangle_soup(tris);
    const auto ref = bitmask_brute_force::hidden_map(m, pts, smp.size(), W, H);
    for (const auto& t : touched) EXPECT_TRUE(ref.hidden(t[0], t[1], t[2])) << t[0] << "," << t[1] << " " << t[2];
    expect_exact(m, *src, smp, kRec, W, H, o, src == &kSrc ? "flat source" : "tilted source");
  }
}

TEST(BitmaskDecorrelation, SameBitsForAnyThreadCountAndBandRows) {
  std::mt19937_64 rng(42);
  geom::Mesh m = shaft_triangles(rng, kSrc, kRec, 40, 0.15);
  const auto smp = samples(vis::SamplePattern::kPoisson, 130, 4);  // three words
  std::vector<double> heights(size_t(45) * 37);
  std::uniform_real_distribution<double> H(-0.3, 0.3);
  for (double& h : heights) h = H(rng);
  for (auto method : {vis::BitmaskMethod::kExact, vis::BitmaskMethod::kHough}) {
    for (bool lifted : {false, true}) {
      SCOPED_TRACE(std::string(method == vis::BitmaskMethod::kExact ? "exact" : "hough") + (lifted ? " heights" : ""));
      VisibilityOptions o;
      o.method = method;
      o.hough_theta = o.hough_r = 128;
      o.decorrelate = true;
      o.decorrelation_seed = 3;
      if (lifted) o.receiver_heights = heights;
      vis::HiddenMap first;
      for (int threads : {1, 2}) {
        tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
        for (int band : {1, 2, 7, 8, 64, 1000}) {
          o.band_rows = band;
          o.early_out = band != 7;  // a full mask stays full: early-out changes no bit
          vis::VisibilityStats st;
          const auto h = compute(m, kSrc, smp, kRec, 45, 37, o, &st);
          if (first.bits.empty()) {
            first = h;
            EXPECT_GT(hidden_count(first), 0u);
            continue;
          }
          EXPECT_TRUE(same_bits(h, first, nullptr, "this run", "first run")) << threads << " threads, band " << band;
          EXPECT_EQ(st.hidden_bits, hidden_count(first));
        }
      }
    }
  }
}

TEST(BitmaskDecorrelation, HoughCloseToExact) {
  // The Hough lookup errs on samples within about a table cell of an edge
  // line; translating the pattern per texel moves the samples but not the
  // density of edges over them, so the mismatch rate stays near that of the
  // fixed pattern. Measured (this scene, 64 grid samples, 48² texels, 512²
  // table; recorded as properties): 0.36% fixed, 0.49% decorrelated. Bounds:
  // 1% (twice the measurement) and twice the fixed rate + 0.1%. Ignoring the
  // offset in the clipped (general) backprojection alone gives 1.4%.
  std::mt19937_64 rng(9);
  // A box, triangles between the patches and triangles crossing the receiver's
  // and the source's planes (the clipped, general backprojection).
  geom::Mesh m = test_meshes::box({0.2, 0.3, 0.8}, {0.5, 0.3, 0.5});
  for (const geom::Mesh& extra :
       {shaft_triangles(rng, kSrc, kRec, 12, 0.25), shaft_triangles(rng, kSrc, kRec, 6, 0.3, 0.9, 1.0),
        shaft_triangles(rng, kSrc, kRec, 3, 0.3, 0.0, 0.05)})
    for (const auto& t : extra.triangles) {
      const auto b = uint32_t(m.positions.size());
      for (int k = 0; k < 3; ++k) m.positions.push_back(extra.positions[t[size_t(k)]]);
      m.triangles.push_back({b, b + 1, b + 2});
    }
  const auto smp = samples(vis::SamplePattern::kGrid, 64, 1);
  const double pairs = 48.0 * 48 * 64;
  double rates[2];
  for (bool dec : {false, true}) {
    VisibilityOptions o;
    o.decorrelate = dec;
    o.decorrelation_seed = 21;
    const auto ex = compute(m, kSrc, smp, kRec, 48, 48, o);
    o.method = vis::BitmaskMethod::kHough;
    o.hough_theta = o.hough_r = 512;
    const auto hough = compute(m, kSrc, smp, kRec, 48, 48, o);
    rates[dec] = double(bitmask_brute_force::count_differences(hough, ex)) / pairs;
    EXPECT_GT(hidden_count(ex), size_t(pairs / 20));
  }
  RecordProperty("hough512_mismatch_fixed", std::to_string(rates[0]));
  RecordProperty("hough512_mismatch_decorrelated", std::to_string(rates[1]));
  EXPECT_LT(rates[0], 0.01);
  EXPECT_LT(rates[1], 0.01);
  EXPECT_LT(rates[1], 2 * rates[0] + 1e-3);
}

// ---------------------------------------------------------------- height field

// Heights: random in [−a, a], or smooth waves of amplitude a.
std::vector<double> heights_for(int W, int H, double a, bool smooth, uint64_t seed) {
  std::vector<double> h(static_cast<size_t>(W) * static_cast<size_t>(H));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-a, a);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      h[size_t(y) * size_t(W) + size_t(x)] =
          smooth ? a * std::sin(0.9 * x + 0.3 * double(seed)) * std::cos(0.7 * y) : U(rng);
  return h;
}

TEST(BitmaskHeightField, RandomAndSmoothHeightsMatchBruteForce) {
  const int W = 14, H = 12;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    std::mt19937_64 rng(300 + seed);
    std::uniform_real_distribution<double> D(-1, 1);
    // Even seeds: the receiver's normal U × V points away from the source (+z); odd
    // seeds: U and V swapped, so positive heights move the texels towards the source.
    Patch rec{{-0.5, -0.5, 2}, {2, 0, 0.2 * D(rng)}, {0.1 * D(rng), 2, 0}};
    if (seed % 2) std::swap(rec.u, rec.v);
    const auto heights = heights_for(W, H, 0.45, seed % 4 >= 2, seed);
    // Triangles around the lifted receiver (t ∈ [0.7, 1.1] of the way), a horizontal
    // triangle in the receiver's plane (heights of both signs decide), and one whose
    // vertex is a lifted texel point (every sample hidden there: the segments end on it).
    geom::Mesh m = shaft_triangles(rng, kSrc, rec, 12, 0.3, 0.7, 1.1);
    VisibilityOptions o;
    o.receiver_heights = heights;
    const vis::PairPoints pts(kSrc, {}, rec, W, H, o);
    const Vec3d r = pts.texel(5, 4);
    const std::vector<std::array<Vec3d, 3>> more{
        {rec.at(0.3, 0.3), rec.at(0.9, 0.35), rec.at(0.5, 0.95)},
        {r, geom::add(r, {0.3, 0.05, -0.4}), geom::add(r, {-0.1, 0.3, -0.5})},
        {geom::add(pts.texel(9, 7), {0, 0, -1e-9}), geom::add(pts.texel(9, 7), {0.2, 0, -0.3}),
         geom::add(pts.texel(9, 7), {0, 0.2, -0.3})},
    };
    for (const auto& t : more) {
      const auto b = uint32_t(m.positions.size());
      m.positions.insert(m.positions.end(), t.begin(), t.end());
      m.triangles.push_back({b, b + 1, b + 2});
    }
    const auto smp = samples(seed % 2 ? vis::SamplePattern::kJitter : vis::SamplePattern::kGrid, 49, seed);
    const auto ref = bitmask_brute_force::hidden_map(m, kSrc, smp, rec, W, H, o);
    EXPECT_TRUE(ref.texel(5, 4)[0] == ~uint64_t(0) >> 15) << "the triangle through the lifted texel (5, 4) hides all";
    EXPECT_GT(bitmask_brute_force::count_differences(ref, bitmask_brute_force::hidden_map(m, kSrc, smp, rec, W, H)), 0u)
        << "the heights must change the answer";
    o.band_rows = 5;
    expect_exact(m, kSrc, smp, rec, W, H, o, "seed " + std::to_string(300 + seed));
  }
}

TEST(BitmaskHeightField, HeightsThroughTheSourcePlane) {
  // Receiver at z = 1, heights in [−2.5, 0.5]: texels on, just behind and
  // far behind the source plane z = 0, where the segments point the other way.
  const Patch rec{{-0.25, -0.25, 1}, {1.5, 0, 0}, {0, 1.5, 0}};
  const int W = 10, H = 10;
  std::vector<double> heights = heights_for(W, H, 1.5, false, 77);
  for (double& h : heights) h -= 1;
  heights[0] = -1;   // on the source plane, outside the source
  heights[44] = -1;  // on the source plane, on the source
  heights[45] = -1 - 1e-12;
  heights[55] = -1 + 1e-12;
  std::mt19937_64 rng(78);
  geom::Mesh m = shaft_triangles(rng, kSrc, rec, 10, 0.3, 0.1, 0.9);
  const geom::Mesh below = shaft_triangles(rng, kSrc, rec, 6, 0.3, -1.2, -0.2);  // behind the source
  for (const auto& t : below.triangles) {
    const auto b = uint32_t(m.positions.size());
    for (int k = 0; k < 3; ++k) m.positions.push_back(below.positions[t[size_t(k)]]);
    m.triangles.push_back({b, b + 1, b + 2});
  }
  const auto smp = samples(vis::SamplePattern::kGrid, 36, 1);
  for (bool dec : {false, true}) {
    VisibilityOptions o;
    o.receiver_heights = heights;
    o.decorrelate = dec;
    o.decorrelation_seed = 4;
    expect_exact(m, kSrc, smp, rec, W, H, o, dec ? "decorrelated" : "fixed");
    EXPECT_GT(hidden_count(bitmask_brute_force::hidden_map(m, kSrc, smp, rec, W, H, o)), 100u);
  }
}

TEST(BitmaskHeightField, DecorrelatedHeightFieldMatchesBruteForce) {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    std::mt19937_64 rng(500 + seed);
    const auto heights = heights_for(12, 9, 0.3, seed % 2 == 1, seed);
    const geom::Mesh m = shaft_triangles(rng, kSrc, kRec, 16, 0.2, 0.2, 1.05);
    VisibilityOptions o;
    o.receiver_heights = heights;
    o.decorrelate = true;
    o.decorrelation_seed = seed;
    expect_exact(m, kSrc, samples(vis::SamplePattern::kPoisson, 40, seed), kRec, 12, 9, o,
                 "seed " + std::to_string(500 + seed));
  }
}

TEST(BitmaskHeightField, ZeroHeightsEqualThePlanarResult) {
  std::mt19937_64 rng(61);
  const geom::Mesh m = shaft_triangles(rng, kSrc, kRec, 30, 0.2);
  const auto smp = samples(vis::SamplePattern::kJitter, 100, 2);
  const std::vector<double> zeros(size_t(20) * 17, 0.0), negative_zeros(size_t(20) * 17, -0.0);
  for (auto method : {vis::BitmaskMethod::kExact, vis::BitmaskMethod::kHough})
    for (bool dec : {false, true}) {
      SCOPED_TRACE(std::string(method == vis::BitmaskMethod::kExact ? "exact" : "hough") +
                   (dec ? " decorrelated" : ""));
      VisibilityOptions o;
      o.method = method;
      o.decorrelate = dec;
      const auto planar = compute(m, kSrc, smp, kRec, 20, 17, o);
      EXPECT_GT(hidden_count(planar), 0u);
      for (const auto* z : {&zeros, &negative_zeros}) {
        o.receiver_heights = *z;
        EXPECT_TRUE(same_bits(compute(m, kSrc, smp, kRec, 20, 17, o), planar, nullptr, "zero heights", "planar"));
      }
    }
}

// ------------------------------------------------------------ both orientations

TEST(BitmaskOrientation, SwappingSourceAndReceiverTransposesTheMap) {
  // Grid sample (a, b) of an n × n grid is the point at ((a+½)/n, (b+½)/n),
  // the same double point as texel (a, b) of an n × n receiver: swapping the
  // patches swaps the ends of every segment, and closed segments are symmetric.
  for (uint64_t seed = 0; seed < 8; ++seed) {
    const int n = seed % 4 == 3 ? 11 : 4 + 2 * int(seed % 4);  // 16 … 121 samples (two words)
    SCOPED_TRACE("seed " + std::to_string(900 + seed) + ", n " + std::to_string(n));
    std::mt19937_64 rng(900 + seed);
    std::uniform_real_distribution<double> D(-1, 1);
    const Patch a{{D(rng) * 0.2, D(rng) * 0.2, 0.1 * D(rng)},
                  {0.7, 0.1 * D(rng), 0.1 * D(rng)},
                  {0.1 * D(rng), 0.6, 0.1 * D(rng)}};
    const Patch b{
        {-0.8, -0.7, 1.5 + 0.2 * D(rng)}, {2.1, 0.2 * D(rng), 0.3 * D(rng)}, {0.2 * D(rng), 1.9, 0.2 * D(rng)}};
    geom::Mesh m = shaft_triangles(rng, a, b, 16, 0.25, 0.05, 0.95);
    if (seed % 4 == 2) {  // a triangle through a texel point and one through a sample point
      const auto g = samples(vis::SamplePattern::kGrid, n * n, 1);
      const Vec3d s = a.at(g[5][0], g[5][1]), r = b.at((2 + 0.5) / n, (1 + 0.5) / n);
      for (const Vec3d& p : {s, r}) {
        const auto base = uint32_t(m.positions.size());
        m.positions.insert(m.positions.end(), {p, geom::add(p, {0.3, 0.1, 0.2}), geom::add(p, {-0.1, 0.25, 0.3})});
        m.triangles.push_back({base, base + 1, base + 2});
      }
    }
    const auto g = samples(vis::SamplePattern::kGrid, n * n, 1);
    const auto fwd = compute(m, a, g, b, n, n, {});
    const auto back = compute(m, b, g, a, n, n, {});
    EXPECT_GT(hidden_count(fwd), 0u);
    EXPECT_EQ(hidden_count(fwd), hidden_count(back));
    int shown = 0;
    for (int ty = 0; ty < n; ++ty)
      for (int tx = 0; tx < n; ++tx)
        for (int sy = 0; sy < n; ++sy)
          for (int sx = 0; sx < n; ++sx) {
            const bool f = fwd.hidden(tx, ty, sy * n + sx), r = back.hidden(sx, sy, ty * n + tx);
            if (f != r && shown++ < 8)
              ADD_FAILURE() << "texel (" << tx << ", " << ty << ") sample (" << sx << ", " << sy << "): forward " << f
                            << ", swapped " << r;
          }
    EXPECT_EQ(shown, 0);
    if (seed == 0) {
      const vis::PairPoints pts(a, g, b, n, n, {});
      EXPECT_TRUE(same_bits(fwd, bitmask_brute_force::hidden_map(m, pts, g.size(), n, n), &pts));
    }
  }
}

}  // namespace

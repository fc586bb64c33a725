// The AVX2 form of the stepped Hough rows (libvis/src/bitmask_hough_avx2.cpp)
// gives the scalar kernel's bits and counts on real meshes (spot,
// bunny-closed) and on generated scenes with grazing, degenerate and
// slab-crossing triangles, tilted and parallel patches, with and without
// decorrelation, for 1 and 2 threads; and both kernels stay within the Hough
// method's mismatch rate of the brute-force exact answer.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>
#include <string>
#include <vector>

#include "bitmask_brute_force.h"
#include "geom/io.h"
#include "test_meshes.h"
#include "vis/bitmask.h"
#include "vis/hough_fragments.h"
#include "visibility_scenes.h"

namespace {

using geom::Vec3d;
using vis::Patch;

struct Scene {
  std::string name;
  geom::Mesh mesh;
  Patch src, rec;
  std::vector<vis::SourceSample> samples;
  int w, h;
  bool closed = false;       ///< closed outward casters: back-face culling and one-sided hulls are valid
  bool brute_force = true;   ///< small enough for the brute-force reference
  bool all_variants = true;  ///< else only the default options (one-sided hull with culling)
  bool clipped = false;      ///< has fragments off the slab path (triangles crossing the slab's planes)
};

void add_triangle(geom::Mesh& m, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const auto base = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {a, b, c});
  m.triangles.push_back({base, base + 1, base + 2});
}

// Against kSrc (z = 0) and kRec (z = 2, texel centres at x, y = −0.5 + (i + ½)·2/W):
// triangles whose plane holds a column of texel centres (orientation 0 there,
// and its sign flips along the row), nearly edge-on ones, slivers, collinear
// and repeated vertices, edges along the rows, triangles crossing the source
// or the receiver plane (clipped fragments), and random ones.
geom::Mesh grazing_mesh(int w) {
  geom::Mesh m;
  const double xc = -0.5 + (6 + 0.5) * 2.0 / w;                     // a texel column's centre, exact for w = 16
  add_triangle(m, {xc, 0.1, 0.6}, {xc, 0.9, 0.8}, {xc, 0.4, 1.4});  // holds the column
  add_triangle(m, {0.55, 0.1, 0.7}, {0.55 + 1e-9, 0.8, 0.9}, {0.55 - 1e-9, 0.3, 1.5});  // nearly edge-on
  add_triangle(m, {0.1, 0.2, 1.0}, {0.9, 0.25, 1.0}, {0.5, 0.2 + 1e-7, 1.0});           // sliver
  add_triangle(m, {0.1, 0.1, 0.5}, {0.5, 0.5, 1.0}, {0.9, 0.9, 1.5});                   // collinear
  add_triangle(m, {0.3, 0.6, 1.1}, {0.3, 0.6, 1.1}, {0.7, 0.2, 1.2});                   // repeated vertex
  add_triangle(m, {0.2, 0.7, 1.2}, {0.8, 0.7, 1.2}, {0.5, 0.95, 0.9});                  // edge along the rows
  add_triangle(m, {0.2, 0.2, -0.3}, {0.8, 0.4, 0.6}, {0.4, 0.8, 0.5});                  // crosses the source plane
  add_triangle(m, {0.1, 0.5, 1.5}, {0.7, 0.1, 2.4}, {0.6, 0.9, 1.8});                   // crosses the receiver plane
  add_triangle(m, {0.2, 0.1, 1e-12}, {0.9, 0.3, 0.4}, {0.5, 0.6, 0.8});                 // a vertex at the source
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  for (int t = 0; t < 24; ++t) {
    const Vec3d c{U(rng), U(rng), 0.2 + 1.6 * U(rng)};
    add_triangle(m, c, {c[0] + 0.3 * (U(rng) - 0.5), c[1] + 0.3 * (U(rng) - 0.5), c[2] + 0.2 * (U(rng) - 0.5)},
                 {c[0] + 0.3 * (U(rng) - 0.5), c[1] + 0.3 * (U(rng) - 0.5), c[2] + 0.2 * (U(rng) - 0.5)});
  }
  return m;
}

std::vector<Scene> scenes() {
  std::vector<Scene> s;
  auto spot = geom::read_mesh(std::string(VISCELL_SHARED_DATA) + "/cad/spot.obj");
  EXPECT_TRUE(spot) << spot.status().to_string();
  if (spot) {  // the bench's placement (bench/visibility_scenes.h); odd sizes leave partial groups of four
    const Patch src{{-0.65, -0.55, 2}, {1.3, 0, 0}, {0, 1.1, 0}}, rec{{-1.5, -1.5, -1.5}, {3, 0, 0}, {0, 3, 0}};
    s.push_back({"spot", *spot, src, rec, visibility_scenes::grid(256), 29, 23, true, false});
    s.push_back({"spot, small", *spot, src, rec, visibility_scenes::grid(64), 19, 15, true, true});
  }
  auto bunny = geom::read_mesh(std::string(VISCELL_SHARED_DATA) + "/scans/bunny-closed.off");
  EXPECT_TRUE(bunny) << bunny.status().to_string();
  if (bunny)  // the bench's placement, its default options only (75k triangles)
    s.push_back({"bunny-closed",
                 *bunny,
                 {{-0.5, -0.5, 1.4}, {1, 0, 0}, {0, 1, 0}},
                 {{-1.2, -1.2, -0.4}, {2.4, 0, 0}, {0, 2.4, 0}},
                 visibility_scenes::grid(1024),
                 41,
                 31,
                 true,
                 false,
                 false});
  s.push_back({"grazing", grazing_mesh(16), visibility_scenes::kSrc, visibility_scenes::kRec,
               *vis::make_source_samples(vis::SamplePattern::kPoisson, 200, 5), 16, 13, false, true, true, true});
  for (int it = 0; it < 3; ++it) {
    auto [src, rec, m] = visibility_scenes::random_tilted_scene(300 + it, it == 2, 40);
    s.push_back({"tilted " + std::to_string(it), m, src, rec,
                 *vis::make_source_samples(vis::SamplePattern::kJitter, 144, uint64_t(it)), 23, 17, false, true, true,
                 true});
  }
  return s;
}

struct Result {
  vis::HiddenMap map;
  vis::VisibilityStats stats;
};
Result run(const Scene& t, const vis::VisibilityOptions& o, vis::HoughKernel kernel, int threads) {
  vis::set_hough_kernel(kernel);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
  Result r;
  auto m = vis::compute_hidden_samples(t.mesh, t.src, t.samples, t.rec, t.w, t.h, o, &r.stats);
  vis::set_hough_kernel(vis::HoughKernel::kAuto);
  EXPECT_TRUE(m) << m.status().to_string();
  if (m) r.map = std::move(*m);
  return r;
}

std::vector<std::pair<std::string, vis::VisibilityOptions>> variants(const Scene& t) {
  std::vector<std::pair<std::string, vis::VisibilityOptions>> v;
  if (!t.all_variants) {
    vis::VisibilityOptions o;
    o.method = vis::BitmaskMethod::kHough;
    o.backface_culling = true, o.bound = vis::RegionBound::kHullOneSided;
    o.hough_theta = o.hough_r = 256;
    return {{"one-sided + culling", o}};
  }
  for (int table : {256, 16}) {  // 16²: wide θ texels, guesses near their boundaries walk
    vis::VisibilityOptions o;
    o.method = vis::BitmaskMethod::kHough;
    o.hough_theta = o.hough_r = table;
    o.bound = vis::RegionBound::kHull;
    v.push_back({"hull T=" + std::to_string(table), o});
    if (t.closed) {
      o.backface_culling = true, o.bound = vis::RegionBound::kHullOneSided;
      v.push_back({"one-sided + culling T=" + std::to_string(table), o});
    }
  }
  vis::VisibilityOptions d = v.front().second;
  d.decorrelate = true, d.decorrelation_seed = 3;
  v.push_back({"decorrelated", d});
  vis::VisibilityOptions e = v.front().second;
  e.early_out = false, e.band_rows = 3;
  v.push_back({"no early-out, 3-row bands", e});
  return v;
}

TEST(HoughAvx2, SameBitsAndCountsAsTheScalarKernel) {
  if (!vis::hough_avx2_available()) GTEST_SKIP() << "this CPU has no AVX2: only the scalar kernel runs";
  for (const Scene& t : scenes())
    for (const auto& [name, o] : variants(t)) {
      SCOPED_TRACE(t.name + ", " + name);
      const Result scalar = run(t, o, vis::HoughKernel::kScalar, 1);
      for (int threads : {1, 2}) {
        const Result simd = run(t, o, vis::HoughKernel::kAuto, threads);
        EXPECT_EQ(bitmask_brute_force::count_differences(simd.map, scalar.map), 0u) << threads << " threads";
        EXPECT_EQ(simd.stats.fragments, scalar.stats.fragments);
        EXPECT_EQ(simd.stats.slab_fragments, scalar.stats.slab_fragments);
        EXPECT_EQ(simd.stats.early_out_fragments, scalar.stats.early_out_fragments);
      }
      EXPECT_GT(scalar.stats.hidden_bits, 0u);
      EXPECT_GT(scalar.stats.slab_fragments, 0u);
      if (t.clipped) {
        EXPECT_LT(scalar.stats.slab_fragments, scalar.stats.fragments);
      }
    }
}

TEST(HoughAvx2, BothKernelsStayNearTheExactAnswer) {
  for (const Scene& t : scenes()) {
    if (!t.brute_force) continue;
    SCOPED_TRACE(t.name);
    const vis::HiddenMap exact = bitmask_brute_force::hidden_map(t.mesh, t.src, t.samples, t.rec, t.w, t.h);
    vis::VisibilityOptions o;
    o.method = vis::BitmaskMethod::kHough;
    o.hough_theta = o.hough_r = 256;
    o.bound = vis::RegionBound::kHull;
    const double bits = double(t.w) * t.h * double(t.samples.size());
    for (auto kernel : {vis::HoughKernel::kScalar, vis::HoughKernel::kAuto}) {
      const Result r = run(t, o, kernel, 2);
      // 256² table: about k/T with k <= 1.4 on the bench scenes (docs/ACCURACY.md); triangles
      // crossing the slab's planes measure up to 2.3/T (hough_fragments_test.cpp).
      EXPECT_LT(bitmask_brute_force::count_differences(r.map, exact) / bits, 3.0 / 256)
          << (kernel == vis::HoughKernel::kScalar ? "scalar" : "auto");
      EXPECT_GT(r.stats.hidden_bits, 0u);
    }
  }
}

}  // namespace

// Issue 7's stiff and extreme cases of the bitmask visibility sampling,
// exact method, bit for bit against the brute force over every (sample,
// texel, triangle): triangles touching, crossing or lying in the source and
// receiver planes, edges and vertices through sample and texel points,
// backprojections larger than the source or degenerate to a segment, one
// sample, a 1e-9 source, a source as large as the scene, 1e5 offsets,
// triangles nearly parallel to the shaft or grazing the patches. Each scene
// runs with every combination of shaft culling, region bound and early-out
// (and several band heights; back-face culling and the one-sided hull on
// closed casters): all must give the same bits. Each is also run
// with decorrelation and with a height-field receiver.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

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
using visibility_scenes::grid;
using visibility_scenes::kRec;  // texel centres −0.5 + (x + ½)·2/W: dyadic, so the midpoints below are exact
using visibility_scenes::kSrc;
using Tris = std::vector<std::array<Vec3d, 3>>;

const char* bound_name(vis::RegionBound b) {
  return b == vis::RegionBound::kAabb ? "aabb" : b == vis::RegionBound::kHull ? "hull" : "one-sided hull";
}

enum class Mode { kPlain, kDecorrelated, kHeights };
const char* mode_name(Mode m) {
  return m == Mode::kPlain ? "plain" : m == Mode::kDecorrelated ? "decorrelated" : "height field";
}

struct Scene {
  geom::Mesh mesh;
  Patch source, receiver;
  std::vector<SourceSample> samples;
  int width = 8, height = 8;
  bool closed = false;             // closed outward casters with both patches outside: back-face culling is valid
  double height_amplitude = 0.05;  // of the random heights in Mode::kHeights
};

// Every option combination against the brute force; returns the brute-force
// map (to check that the scene is not vacuous).
vis::HiddenMap expect_all_variants(const Scene& sc, Mode mode, const std::string& what) {
  SCOPED_TRACE(what + ", " + mode_name(mode));
  std::vector<double> heights;
  VisibilityOptions base;
  if (mode == Mode::kDecorrelated) {
    base.decorrelate = true;
    base.decorrelation_seed = 17;
  }
  if (mode == Mode::kHeights) {
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> U(-sc.height_amplitude, sc.height_amplitude);
    heights.resize(size_t(sc.width) * size_t(sc.height));
    for (double& h : heights) h = U(rng);
    heights[heights.size() / 2] = 0;
    base.receiver_heights = heights;
  }
  const vis::PairPoints pts(sc.source, sc.samples, sc.receiver, sc.width, sc.height, base);
  const vis::HiddenMap ref = bitmask_brute_force::hidden_map(sc.mesh, pts, sc.samples.size(), sc.width, sc.height);
  int variant = 0;
  for (bool shaft : {true, false})
    for (auto bound : {vis::RegionBound::kAabb, vis::RegionBound::kHull, vis::RegionBound::kHullOneSided})
      for (bool early : {true, false})
        for (int backface = 0; backface < (sc.closed ? 2 : 1); ++backface) {
          if (bound == vis::RegionBound::kHullOneSided && backface == 0) continue;  // valid with back-face culling only
          VisibilityOptions o = base;
          o.shaft_culling = shaft, o.bound = bound, o.early_out = early, o.backface_culling = backface == 1;
          o.band_rows = 1 + 3 * (variant++ % 3);
          auto h = vis::compute_hidden_samples(sc.mesh, sc.source, sc.samples, sc.receiver, sc.width, sc.height, o);
          EXPECT_TRUE(h) << h.status().message();
          if (!h) continue;
          EXPECT_TRUE(same_bits(*h, ref, &pts))
              << "shaft " << shaft << ", bound " << bound_name(bound) << ", early_out " << early << ", backface "
              << backface << ", band_rows " << o.band_rows;
        }
  return ref;
}

// All three modes; the plain map must hide something and not everything.
void expect_scene(const Scene& sc, const std::string& what) {
  for (Mode mode : {Mode::kPlain, Mode::kDecorrelated, Mode::kHeights}) {
    const vis::HiddenMap ref = expect_all_variants(sc, mode, what);
    if (mode == Mode::kPlain) {
      EXPECT_GT(hidden_count(ref), 0u) << what;
      EXPECT_LT(hidden_count(ref), size_t(sc.width) * size_t(sc.height) * sc.samples.size()) << what;
    }
  }
}

// p + t·(q − p): exact for dyadic inputs and t.
using geom::lerp;

TEST(VisibilityStiff, TrianglesOnTouchingAndCrossingThePlanes) {
  Scene sc;
  sc.source = kSrc, sc.receiver = kRec, sc.samples = grid(16), sc.width = sc.height = 16;
  sc.mesh = triangle_soup(Tris{
      {{{0, 0, 0}, {0.75, 0, 0}, {0, 0.75, 0}}},              // in the source plane; samples on its edge x + y = 0.75
      {{{1.2, 0, 0}, {2, 0, 0}, {1.2, 1, 0}}},                // in the source plane, beside the source: hides nothing
      {{{0.3, 0.875, 0}, {0.9, 0.875, 0}, {0.6, 1.2, 0.5}}},  // an edge in the source plane through three samples
      {{{0.375, 0.375, -0.5}, {0.9, 0.2, 0.4}, {0.6, 0.9, 0.3}}},  // crossing the source plane
      {{{0.0625, 0.0625, 2}, {1, 0, 2}, {0, 1, 2}}},               // in the receiver plane, a vertex on a texel centre
      {{{0.2, 0.2, 1.5}, {0.9, 0.3, 2.5}, {0.4, 0.9, 2.2}}},       // crossing the receiver plane
      {{{0.5625, 0.5625, 2}, {0.8, 0.5, 1.5}, {0.6, 0.9, 1.6}}},   // touching a texel centre from below
      {{{0.2, 0.2, -1}, {0.8, 0.3, -0.1}, {0.5, 0.9, -0.5}}},      // behind the source
      {{{0.2, 0.2, 2.1}, {0.8, 0.3, 3}, {0.5, 0.9, 2.5}}},         // beyond the receiver
      {{{0.3, -0.2, -1}, {0.7, 1.2, 3}, {-0.6, 0.4, 1}}},          // through both planes
      // Just between the planes (one denormal above the source, one ulp below the receiver),
      // and one denormal below the source: the edge of any "strictly between" fast path.
      {{{0.3, 0.3, std::numeric_limits<double>::denorm_min()}, {0.9, 0.35, 0.5}, {0.4, 0.8, std::nextafter(2.0, 0.0)}}},
      {{{0.1, 0.6, -std::numeric_limits<double>::denorm_min()}, {0.7, 0.6, 1e-300}, {0.4, 0.95, 1.0}}},
      // Just beyond the receiver (the segments' lines meet them, the segments do not):
      // one ulp, 1e-12 and 1e-7 relative above it, each over part of the receiver.
      {{{-0.5, -0.5, std::nextafter(2.0, 3.0)},
        {0.3, -0.5, std::nextafter(2.0, 3.0)},
        {-0.5, 0.3, std::nextafter(2.0, 3.0)}}},
      {{{1.5, -0.5, 2 * (1 + 1e-12)}, {1.5, 0.3, 2 * (1 + 1e-12)}, {0.7, -0.5, 2 * (1 + 1e-12)}}},
      {{{1.5, 1.5, 2 * (1 + 1e-7)}, {0.7, 1.5, 2 * (1 + 1e-7)}, {1.5, 0.7, 2 * (1 + 1e-7)}}},
  });
  const vis::HiddenMap ref = expect_all_variants(sc, Mode::kPlain, "planes");
  // What the closed convention implies, checked on the brute force itself.
  const int on_edge = 1 * 4 + 1;  // sample (0.375, 0.375) on the edge x + y = 0.75 of the first triangle
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) EXPECT_TRUE(ref.hidden(x, y, on_edge)) << x << "," << y;
  EXPECT_EQ(ref.texel(8, 8)[0], 0xFFFFu);  // texel (0.5625, 0.5625, 2) is a vertex of a triangle
  expect_all_variants(sc, Mode::kDecorrelated, "planes");
  expect_all_variants(sc, Mode::kHeights, "planes");
}

TEST(VisibilityStiff, EdgesAndVerticesThroughSamplePoints) {
  // Samples at every (i/L, j/L), L = 8 and 32 (the source's corners, sides
  // and the boundaries of any power-of-two cells of samples, up to 32 × 32);
  // triangles whose vertices are points a dyadic fraction of the way from a
  // sample to a texel centre, so that from that texel their backprojection
  // has its vertices exactly on samples, and edges through the samples in
  // between. Then the same with vertices moved by one ulp (edges just off).
  for (int L : {8, 32}) {
    Scene sc;
    sc.source = kSrc, sc.receiver = kRec, sc.width = sc.height = 8;
    for (int j = 0; j <= L; ++j)
      for (int i = 0; i <= L; ++i) sc.samples.push_back({double(i) / L, double(j) / L});  // 81 or 1089
    auto index = [L](double u, double v) { return int(v * L) * (L + 1) + int(u * L); };
    auto texel = [&](int x, int y) { return sc.receiver.at((x + 0.5) / 8, (y + 0.5) / 8); };
    auto sample = [&](double u, double v) { return sc.source.at(u, v); };
    const Tris exact_tris{
        {{lerp(sample(0, 0), texel(3, 4), 0.5), lerp(sample(1, 0.5), texel(3, 4), 0.5),
          lerp(sample(0.25, 1), texel(3, 4), 0.5)}},
        {{lerp(sample(0.5, 0), texel(5, 2), 0.25), lerp(sample(0.5, 1), texel(5, 2), 0.25),
          lerp(sample(1, 0.25), texel(5, 2), 0.25)}},  // an edge on the cell boundary u = 0.5
        {{lerp(sample(0.125, 0.125), texel(1, 6), 0.75), lerp(sample(0.875, 0.125), texel(1, 6), 0.75),
          lerp(sample(0.875, 0.875), texel(1, 6), 0.75)}},  // close to the receiver: a small triangle
        {{lerp(sample(-0.5, 0.25), texel(6, 6), 0.5), lerp(sample(1.5, 0.25), texel(6, 6), 0.5),
          lerp(sample(0.5, 2), texel(6, 6),
               0.5)}},  // backprojection larger than the source; an edge on the row v = 0.25
    };
    sc.mesh = triangle_soup(exact_tris);
    const std::string what = "exact edges, L = " + std::to_string(L);
    const vis::HiddenMap ref = expect_all_variants(sc, Mode::kPlain, what);
    EXPECT_TRUE(ref.hidden(3, 4, index(0, 0)));                   // a vertex sample
    EXPECT_TRUE(ref.hidden(3, 4, index(1, 0.5)));                 // a vertex sample
    EXPECT_TRUE(ref.hidden(5, 2, index(0.5, 0.625)));             // on the edge u = 0.5
    EXPECT_TRUE(ref.hidden(6, 6, index(0, 0.25)));                // on the edge v = 0.25
    EXPECT_TRUE(ref.hidden(1, 6, index(0.5, 0.125)));             // on the edge v = 0.125 of the small triangle
    EXPECT_FALSE(ref.hidden(1, 6, index(0.5, 0.125 - 1.0 / L)));  // just outside it
    expect_all_variants(sc, Mode::kDecorrelated, what);
    expect_all_variants(sc, Mode::kHeights, what);
    // One ulp off: each triangle's first vertex moved by one ulp in x, the second in z.
    Tris nudged = exact_tris;
    for (auto& t : nudged) {
      t[0][0] = std::nextafter(t[0][0], 10.0);
      t[1][2] = std::nextafter(t[1][2], -10.0);
    }
    sc.mesh = triangle_soup(nudged);
    expect_scene(sc, "edges one ulp off, L = " + std::to_string(L));
  }
}

TEST(VisibilityStiff, TrianglesAtTheSlabBoundaries) {
  // A tilted receiver (texel heights above the source plane from 1 to 3):
  // triangles reaching within a relative 1e-5 … 1e-9 of the source plane or
  // of the texels' heights, so that any "well inside the slab" fast path
  // takes some texels of a triangle and leaves others to the general test.
  Scene sc;
  sc.source = kSrc;
  sc.receiver = {{-0.5, -0.5, 1}, {2, 0, 0}, {0, 2, 2}};
  sc.width = sc.height = 12;
  sc.samples = *vis::make_source_samples(vis::SamplePattern::kJitter, 256, 4);
  Tris tris;
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> D(-1, 1);
  for (double rel : {1e-5, 1e-6, 1e-7, 1e-9}) {
    // Near the source plane: one vertex at height rel.
    tris.push_back({Vec3d{0.5 + 0.3 * D(rng), 0.5 + 0.3 * D(rng), rel}, Vec3d{0.9, 0.2, 0.5}, Vec3d{0.2, 0.8, 0.6}});
    // Near the texels: a vertex a fraction rel below texel (x, y)'s point (height 1 + 2 (y + ½)/12).
    const int x = int(12 * (D(rng) + 1) / 2) % 12, y = int(12 * (D(rng) + 1) / 2) % 12;
    const Vec3d r = sc.receiver.at((x + 0.5) / 12, (y + 0.5) / 12);
    tris.push_back(
        {Vec3d{r[0], r[1], r[2] * (1 - rel)}, geom::add(r, {0.4, 0.1, -0.6}), geom::add(r, {-0.1, 0.4, -0.7})});
    tris.push_back({Vec3d{r[0] + 0.05, r[1], r[2] * (1 + rel)}, geom::add(r, {0.3, -0.2, -0.5}),
                    geom::add(r, {-0.2, -0.3, -0.6})});
  }
  // Horizontal triangles just above a texel point's height, around it: on the
  // receiver's far side there (the segments end before them, their lines do
  // not), on its near side further up the tilted receiver (not culled).
  const std::array<int, 3> rows{3, 6, 9};
  for (int k = 0; k < 3; ++k) {
    const Vec3d r = sc.receiver.at((2 + 4 * k + 0.5) / 12, (rows[size_t(k)] + 0.5) / 12);
    const double z = k == 0 ? std::nextafter(r[2], 10.0) : r[2] * (1 + (k == 1 ? 1e-10 : 1e-7));
    tris.push_back({Vec3d{r[0] - 0.3, r[1] - 0.2, z}, Vec3d{r[0] + 0.3, r[1] - 0.2, z}, Vec3d{r[0], r[1] + 0.4, z}});
  }
  // Triangles passing just under a texel point and reaching a relative 1e-7
  // above its height: seen from it, their backprojection is unbounded (not the
  // triangle of the projected vertices) and covers samples far out.
  for (int k = 0; k < 6; ++k) {
    const Vec3d r = sc.receiver.at((1 + 2 * k + 0.5) / 12, (2 + k + 0.5) / 12);
    const Vec3d top{r[0] + 0.05 * D(rng), r[1] + 0.05 * D(rng), r[2] * (1 + 1e-7)};
    tris.push_back({top, geom::add(r, {0.4 * D(rng), 0.4 * D(rng), -0.2 + 0.1 * D(rng)}),
                    geom::add(r, {0.4 * D(rng), 0.4 * D(rng), -0.3 + 0.1 * D(rng)})});
  }
  sc.mesh = triangle_soup(tris);
  sc.height_amplitude = 1e-6;  // the heights move the texels across the triangles' vertices
  const vis::HiddenMap ref = expect_all_variants(sc, Mode::kPlain, "slab boundaries");
  for (int k = 0; k < 3; ++k) EXPECT_EQ(ref.texel(2 + 4 * k, rows[size_t(k)])[0] & 1, 0u) << k;
  expect_all_variants(sc, Mode::kDecorrelated, "slab boundaries");
  expect_all_variants(sc, Mode::kHeights, "slab boundaries");
}

TEST(VisibilityStiff, BackprojectionsLargerThanTheSourceOrDegenerate) {
  Scene sc;
  sc.source = kSrc;
  sc.receiver = {{0, 0, 2}, {1, 0, 0}, {0, 1, 0}};  // texel x centres 0.125, 0.375, …: the grid samples' x
  sc.width = 4, sc.height = 8, sc.samples = grid(16);
  const Vec3d r = sc.receiver.at(0.625, 2.5 / 8);  // texel (2, 2)
  const double d = r[1] - 0.375;
  sc.mesh = triangle_soup(Tris{
      {{{-3, -3, 0.05}, {4, -3, 0.05}, {0.5, 4, 0.06}}},   // covers the whole source from everywhere
      {{{-3, -3, 0.02}, {4, -3, 0.02}, {-3, 0.4, 0.03}}},  // near the source, an edge across it
      // In the plane x = 0.375: through the samples and texels with x = 0.375 (segments in its plane).
      {{{0.375, -1, 0.5}, {0.375, 2, 0.5}, {0.375, 0.5, 1.7}}},
      // In the plane through texel (2, 2) and the sample row v = 0.375: from that texel the
      // backprojection is the segment v = 0.375.
      {{{-0.5, 0.375 + 0.25 * d, 0.5}, {1.5, 0.375 + 0.5 * d, 1}, {0.3, 0.375 + 0.75 * d, 1.5}}},
  });
  EXPECT_EQ(hidden_count(expect_all_variants(sc, Mode::kPlain, "covered")), size_t(4 * 8 * 16));  // early-out's case
  // Without the covering triangle.
  sc.mesh.triangles.erase(sc.mesh.triangles.begin());
  const vis::HiddenMap ref = expect_all_variants(sc, Mode::kPlain, "large and degenerate");
  // Closed triangles: the in-plane segments and the degenerate backprojection hide their samples.
  EXPECT_TRUE(ref.hidden(1, 3, 1 * 4 + 1));  // sample (0.375, 0.375), texel (0.375, 0.4375): in x = 0.375
  for (int a = 0; a < 4; ++a) EXPECT_TRUE(ref.hidden(2, 2, 1 * 4 + a)) << a;  // row v = 0.375 from texel (2, 2)
  EXPECT_LT(hidden_count(ref), size_t(4 * 8 * 16));
  expect_all_variants(sc, Mode::kDecorrelated, "large and degenerate");
  expect_all_variants(sc, Mode::kHeights, "large and degenerate");
}

TEST(VisibilityStiff, TinySourceAndOneSample) {
  // A source of edge 1e-9 around C: triangles with an edge through the midpoint
  // of C and a texel centre split the source seen from that texel.
  Scene sc;
  sc.source = {{0.3, 0.4, 0}, {1e-9, 0, 0}, {0, 1e-9, 0}};
  sc.receiver = kRec, sc.width = sc.height = 10;
  const Vec3d c = sc.source.at(0.5, 0.5);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> D(-1, 1);
  Tris tris;
  for (int k = 0; k < 8; ++k) {
    const Vec3d r = sc.receiver.at((k + 0.5) / 10, (9 - k + 0.5) / 10);
    const Vec3d m = lerp(c, r, 0.3 + 0.05 * k);
    const Vec3d e{D(rng), D(rng), 0.1 * D(rng)};
    tris.push_back({geom::sub(m, geom::scale(e, 0.2)), geom::add(m, geom::scale(e, 0.2)),
                    geom::add(m, {0.1 * D(rng), 0.1 * D(rng), 0.05})});
  }
  tris.push_back(
      {c, geom::add(c, {0.2, 0.1, 0.5}), geom::add(c, {-0.1, 0.2, 0.4})});  // a vertex at the source's centre
  sc.mesh = triangle_soup(tris);
  for (int pattern = 0; pattern < 3; ++pattern) {
    sc.samples = pattern == 0   ? grid(16)
                 : pattern == 1 ? *vis::make_source_samples(vis::SamplePattern::kPoisson, 30, 8)
                                : std::vector<SourceSample>{{0.5, 0.5}};
    const std::string what = pattern == 2 ? "one sample, tiny source" : "tiny source";
    const vis::HiddenMap ref = expect_all_variants(sc, Mode::kPlain, what);
    // The split texels hide some samples but not all (the source is really sampled).
    if (pattern < 2) {
      int partial = 0;
      for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 10; ++x) {
          int hidden = 0;
          for (size_t i = 0; i < sc.samples.size(); ++i) hidden += ref.hidden(x, y, int(i));
          partial += hidden > 0 && hidden < int(sc.samples.size());
        }
      EXPECT_GT(partial, 2) << what;
    }
    expect_all_variants(sc, Mode::kDecorrelated, what);
    expect_all_variants(sc, Mode::kHeights, what);
  }
  // One sample on an ordinary source, decorrelated by up to h = 0.5: anywhere on it.
  sc.source = kSrc;
  std::mt19937_64 rng2(6);
  Tris random_tris;
  for (int k = 0; k < 12; ++k) {
    const Vec3d m{D(rng2), D(rng2), 1 + 0.8 * D(rng2)};
    random_tris.push_back({geom::add(m, {0.3 * D(rng2), 0.3 * D(rng2), 0.1 * D(rng2)}),
                           geom::add(m, {0.3 * D(rng2), 0.3 * D(rng2), 0.1 * D(rng2)}),
                           geom::add(m, {0.3 * D(rng2), 0.3 * D(rng2), 0.1 * D(rng2)})});
  }
  sc.mesh = triangle_soup(random_tris);
  sc.samples = {{0.5, 0.5}};
  expect_scene(sc, "one sample");
}

TEST(VisibilityStiff, SourceAsLargeAsTheScene) {
  Scene sc;
  sc.source = {{-5, -5, 0}, {10, 0, 0}, {0, 10, 0}};
  sc.receiver = {{-1, -1, 2}, {2, 0, 0}, {0, 2, 0}};
  sc.width = sc.height = 12;
  sc.samples = *vis::make_source_samples(vis::SamplePattern::kPoisson, 64, 3);
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> D(-1, 1), Z(0.05, 1.95);
  Tris tris;
  for (int k = 0; k < 14; ++k) {
    const double reach = k < 10 ? 1 : 8;  // four reach far beyond the receiver, over the source's rim
    const Vec3d m{reach * D(rng), reach * D(rng), Z(rng)};
    std::array<Vec3d, 3> t;
    for (auto& v : t) v = geom::add(m, {0.4 * D(rng), 0.4 * D(rng), 0.04 * D(rng)});
    tris.push_back(t);
  }
  sc.mesh = triangle_soup(tris);
  sc.height_amplitude = 0.3;
  expect_scene(sc, "large source");
  // A closed box between them, with back-face culling among the variants.
  sc.mesh = test_meshes::box({-0.6, -0.3, 0.4}, {0.9, 0.7, 1.1});
  sc.closed = true;
  sc.height_amplitude = 0.3;
  expect_scene(sc, "large source, closed box");
}

TEST(VisibilityStiff, FarFromTheOrigin) {
  // Tilted patches and triangles at (1e5, −1e5, 1e5): every coordinate has
  // ~1e-11 of absolute rounding.
  const Vec3d off{1e5, -1e5, 1e5};
  for (uint64_t seed = 0; seed < 6; ++seed) {
    std::mt19937_64 rng(40 + seed);
    std::uniform_real_distribution<double> D(-1, 1);
    Scene sc;
    sc.source = {geom::add(off, {0.1 * D(rng), 0.1 * D(rng), 0}),
                 {1.1, 0.1 * D(rng), 0.2 * D(rng)},
                 {0.1 * D(rng), 0.9, 0.2 * D(rng)}};
    sc.receiver = {geom::add(off, {-0.8, -0.8, 1.7 + 0.1 * D(rng)}),
                   {2.4, 0.2 * D(rng), 0.3 * D(rng)},
                   {0.1 * D(rng), 2.3, 0.3 * D(rng)}};
    sc.width = 11, sc.height = 9;
    sc.samples =
        *vis::make_source_samples(seed % 2 ? vis::SamplePattern::kGrid : vis::SamplePattern::kJitter, 36, seed);
    Tris tris;
    for (int k = 0; k < 12; ++k) {
      const Vec3d s = sc.source.at((D(rng) + 1) / 2, (D(rng) + 1) / 2);
      const Vec3d r = sc.receiver.at((D(rng) + 1) / 2, (D(rng) + 1) / 2);
      const Vec3d m = k < 2 ? s : k < 4 ? r : lerp(s, r, 0.1 + 0.07 * k);  // two on each patch's plane
      std::array<Vec3d, 3> t;
      for (auto& v : t) v = geom::add(m, {0.3 * D(rng), 0.3 * D(rng), 0.3 * D(rng)});
      if (k < 4) t[0] = m;  // a vertex exactly on a source or receiver point
      tris.push_back(t);
    }
    // Vertices exactly at texel points, the triangles towards the source: those
    // texels hide every sample and lie on the boundary of the influence region.
    for (int k = 0; k < 4; ++k) {
      const int x = 2 * k + 1, y = (3 * k + 2) % 9;
      const Vec3d r = sc.receiver.at((x + 0.5) / 11, (y + 0.5) / 9);
      const Vec3d to_source = geom::sub(sc.source.at(0.5, 0.5), r);
      tris.push_back({r, geom::add(r, geom::add(geom::scale(to_source, 0.3), {0.2 * D(rng), 0.2 * D(rng), 0})),
                      geom::add(r, geom::add(geom::scale(to_source, 0.2), {0.2 * D(rng), 0.2 * D(rng), 0}))});
    }
    sc.mesh = triangle_soup(tris);
    expect_scene(sc, "1e5 offset, seed " + std::to_string(40 + seed));
    const vis::HiddenMap ref = bitmask_brute_force::hidden_map(sc.mesh, sc.source, sc.samples, sc.receiver, 11, 9);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(ref.texel(2 * k + 1, (3 * k + 2) % 9)[0], (uint64_t(1) << 36) - 1) << k;
  }
}

TEST(VisibilityStiff, NearlyParallelToTheShaftAndGrazing) {
  // Grid 5 × 5: samples at x ∈ {0.1, 0.3, 0.5, …}; texel centres (x + ½)/9 include 0.5.
  Scene sc;
  sc.source = kSrc;
  sc.receiver = {{0, 0, 2}, {1, 0, 0}, {0, 1, 0}};
  sc.width = 9, sc.height = 7;
  sc.samples = grid(25);
  const double up = std::nextafter(0.5, 1.0);
  const Vec3d s = sc.source.at(0.3, 0.5), r = sc.receiver.at(6.5 / 9, 3.5 / 7);
  sc.mesh = triangle_soup(Tris{
      {{{0.5, -1, 0.3}, {up, 2, 0.6}, {0.5, 0.5, 1.8}}},                   // within one ulp of the plane x = 0.5
      {{{0.5 + 1e-12, -1, 0.2}, {0.5 - 1e-12, 2, 0.4}, {0.5, 0.3, 1.9}}},  // tilted 1e-12 about it
      {{{0, 0, 2 - 1e-12}, {1, 0, 2 + 1e-12}, {0, 1, 2}}},                 // grazing the receiver plane
      {{{0.2, 0.2, 1e-13}, {0.9, 0.1, 1e-13}, {0.4, 0.9, -1e-13}}},        // grazing the source plane
      {{lerp(s, r, 0.25), lerp(s, r, 0.75), geom::add(lerp(s, r, 0.5), {0.1, 0.2, 0})}},  // an edge on a segment
      {{{0.1, 0.1, 1}, {0.9, 0.9, 1}, {0.5, std::nextafter(0.5, 1.0), 1}}},               // a needle along x = y
  });
  expect_scene(sc, "parallel and grazing");
}

TEST(VisibilityStiff, ReceiverCrossingTheSourcePlane) {
  // The receiver rises from z = −1 to 3; texel row 2 lies in the source plane
  // (z = −1 + 4·0.25 = 0) along the source's side v = 0, and one sample is
  // the texel point (0.25, 0, 0) of texel (2, 2) (a segment of length zero).
  Scene sc;
  sc.source = kSrc;
  sc.receiver = {{-0.25, -0.5, -1}, {2, 0, 0}, {0, 2, 4}};
  sc.width = sc.height = 10;
  sc.samples = grid(16);
  sc.samples.push_back({0.25, 0});
  sc.mesh = triangle_soup(Tris{
      {{{0.1, -0.3, -0.2}, {0.9, -0.2, 0.3}, {0.5, 0.4, 0.1}}},  // across the source plane at its side v = 0
      {{{0.2, 0.2, 0.5}, {0.8, 0.3, 0.6}, {0.5, 0.9, 0.7}}},     // above the source
      {{{0.2, -0.4, -0.3},
        {0.8, -0.3, -0.3},
        {0.5, -0.2, -0.6}}},                                 // behind the source plane, under the receiver's low part
      {{{0.25, 0, 0}, {0.3, -0.1, 0.1}, {0.1, -0.1, 0.2}}},  // a vertex on the zero-length segment's point
  });
  const vis::HiddenMap ref = expect_all_variants(sc, Mode::kPlain, "crossing receiver");
  EXPECT_EQ(sc.receiver.at(2.5 / 10, 2.5 / 10), sc.source.at(0.25, 0));
  EXPECT_TRUE(ref.hidden(2, 2, 16));  // the point (0.25, 0, 0) is a vertex: the zero-length segment meets it
  expect_all_variants(sc, Mode::kDecorrelated, "crossing receiver");
  expect_all_variants(sc, Mode::kHeights, "crossing receiver");
}

TEST(VisibilityStiff, SpotFarFromOriginDecorrelatedOnAHeightField) {
  // A real closed mesh (5,856 triangles) at x = 1e5 between the patches, with
  // decorrelation and a smooth height field together, back-face culling on.
  auto mesh = visibility_scenes::far_spot();
  ASSERT_TRUE(mesh) << mesh.status().message();
  const Patch &src = visibility_scenes::kFarSpotSrc, &rec = visibility_scenes::kFarSpotRec;
  const int W = 14, H = 12;
  std::vector<double> heights(size_t(W) * H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) heights[size_t(y) * W + size_t(x)] = 0.4 * std::sin(0.8 * x) * std::cos(0.6 * y);
  const auto smp = *vis::make_source_samples(vis::SamplePattern::kPoisson, 40, 7);
  VisibilityOptions o;
  o.decorrelate = true;
  o.decorrelation_seed = 99;
  o.receiver_heights = heights;
  const vis::PairPoints pts(src, smp, rec, W, H, o);
  const vis::HiddenMap ref = bitmask_brute_force::hidden_map(*mesh, pts, smp.size(), W, H);
  EXPECT_GT(hidden_count(ref), size_t(W * H) * smp.size() / 20);
  for (bool backface : {false, true})
    for (auto bound : {vis::RegionBound::kAabb, vis::RegionBound::kHull, vis::RegionBound::kHullOneSided}) {
      if (bound == vis::RegionBound::kHullOneSided && !backface) continue;  // valid with back-face culling only
      o.backface_culling = backface, o.bound = bound;
      auto h = vis::compute_hidden_samples(*mesh, src, smp, rec, W, H, o);
      ASSERT_TRUE(h) << h.status().message();
      EXPECT_TRUE(same_bits(*h, ref, &pts)) << "backface " << backface << ", bound " << bound_name(bound);
    }
}

}  // namespace

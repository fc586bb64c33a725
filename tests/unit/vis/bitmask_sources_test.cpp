// Shaped and coloured sources (bitmask_sources.h) and unblocked rays
// (bitmask_rays.h), each against an independent reference: kept samples and
// colour groups read off the pictures by hand, shadows of a half-plane
// occluder computed by hand, rays re-checked by brute force with CGAL's
// exact segment-triangle predicate.
#include "vis/bitmask_sources.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <random>
#include <sstream>

#include "geom/predicates.h"
#include "test_files.h"
#include "vis/bitmask.h"
#include "vis/bitmask_rays.h"
#include "vis/image_io.h"
#include "visibility_scenes.h"

namespace {

using geom::Vec3d;
using testing_files::process_dir;
using vis::Patch;
using vis::SourceSample;
using visibility_scenes::grid;
using visibility_scenes::kSrc;

const Patch kRec{{0, 0, 2}, {1, 0, 0}, {0, 1, 0}};  // right above the source (not visibility_scenes::kRec)

// Two triangles covering x ∈ [-10, 0.4], y ∈ [-10, 10] at z = 1: the segment
// (sx, ·, 0) → (rx, ·, 2) crosses z = 1 at x = (sx + rx)/2, hidden iff ≤ 0.4.
geom::Mesh half_plane() {
  geom::Mesh m;
  m.positions = {{-10, -10, 1}, {0.4, -10, 1}, {0.4, 10, 1}, {-10, 10, 1}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(SourceMask, KeepsTheSamplesOverPositivePixelsByHand) {
  // 4 × 2 grey PNG; row 0 is v ∈ [0, ½): pixels (0, 0), (2, 1) and (3, 1) are lit.
  vis::PngImage img;
  img.width = 4, img.height = 2, img.channels = 1;
  img.pixels = {1, 0, 0, 0, /* row 1 */ 0, 0, 0.5f, 1};
  ASSERT_TRUE(vis::write_png(process_dir().file("mask.png"), img));
  auto mask = vis::read_source_mask(process_dir().file("mask.png"));
  ASSERT_TRUE(mask) << mask.status().message();
  // Grid 4 × 4 at u, v ∈ {1/8, 3/8, 5/8, 7/8}: column floor(4u), row floor(2v).
  auto kept = vis::samples_inside_mask(grid(16), *mask);
  ASSERT_TRUE(kept);
  const std::vector<SourceSample> expected{{0.125, 0.125}, {0.125, 0.375}, {0.625, 0.625},
                                           {0.875, 0.625}, {0.625, 0.875}, {0.875, 0.875}};
  EXPECT_EQ(*kept, expected);
  // The borders: u = 1 and v = 1 fall in the last column / row, u = v = 0 in the first.
  EXPECT_EQ(*mask->at({1.0, 1.0}), 1.0f);
  EXPECT_EQ(*mask->at({0.0, 0.0}), 1.0f);
  EXPECT_EQ(*mask->at({0.25, 0.0}), 0.0f);    // column 1
  EXPECT_EQ(*mask->at({0.2499, 0.5}), 0.0f);  // row 1, column 0
}

TEST(SourceMask, AnyPngChannelAndTheExrChannelRule) {
  // RGBA: only the alpha of pixel 1 is > 0, only the green of pixel 2.
  vis::PngImage img;
  img.width = 3, img.height = 1, img.channels = 4;
  img.pixels = {0, 0, 0, 0, 0, 0, 0, 1, 0, 1, 0, 0};
  ASSERT_TRUE(vis::write_png(process_dir().file("rgba.png"), img));
  auto m = vis::read_source_mask(process_dir().file("rgba.png"));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->pixels, (std::vector<float>{0, 1, 1}));
  // EXR with R, G, B, A: the mask is A.
  vis::Image e;
  e.width = 2, e.height = 1;
  e.add_channel("R", vis::PixelType::kFloat).f = {1, 1};
  e.add_channel("G", vis::PixelType::kFloat).f = {1, 1};
  e.add_channel("B", vis::PixelType::kFloat).f = {1, 1};
  e.add_channel("A", vis::PixelType::kHalf).f = {0, 0.5f};
  ASSERT_TRUE(vis::write_exr(process_dir().file("rgba.exr"), e));
  auto me = vis::read_source_mask(process_dir().file("rgba.exr"));
  ASSERT_TRUE(me) << me.status().message();
  EXPECT_EQ(me->pixels, (std::vector<float>{0, 0.5f}));
  // R and G only: no rule applies.
  vis::Image rg;
  rg.width = 1, rg.height = 1;
  rg.add_channel("R", vis::PixelType::kFloat).f = {1};
  rg.add_channel("G", vis::PixelType::kFloat).f = {1};
  ASSERT_TRUE(vis::write_exr(process_dir().file("rg.exr"), rg));
  auto bad = vis::read_source_mask(process_dir().file("rg.exr"));
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.status().error(), geom::Error::kBadInput);
  EXPECT_NE(bad.status().to_string().find("rg.exr"), std::string::npos) << bad.status().to_string();
}

TEST(SourceMask, EmptyMissingAndNonFiniteAreErrorsNamingTheFile) {
  vis::PngImage img;
  img.width = 2, img.height = 2, img.channels = 1;
  img.pixels = {0, 0, 0, 1};  // only pixel (1, 1): u, v ≥ ½
  ASSERT_TRUE(vis::write_png(process_dir().file("corner.png"), img));
  auto mask = vis::read_source_mask(process_dir().file("corner.png"));
  ASSERT_TRUE(mask);
  // One sample at (0.25, 0.25): outside.
  const std::vector<SourceSample> one{{0.25, 0.25}};
  auto none = vis::samples_inside_mask(one, *mask);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.status().error(), geom::Error::kBadInput);
  EXPECT_NE(none.status().to_string().find("corner.png"), std::string::npos);
  auto missing = vis::read_source_mask(process_dir().file("nope.png"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.status().to_string().find("nope.png"), std::string::npos);
  EXPECT_EQ(vis::read_source_mask(process_dir().file("mask.txt")).status().error(), geom::Error::kInvalidArgument);
  vis::Image e;
  e.width = 2, e.height = 1;
  e.add_channel("Y", vis::PixelType::kFloat).f = {1, std::nanf("")};
  ASSERT_TRUE(vis::write_exr(process_dir().file("nan.exr"), e));
  auto nan = vis::read_source_mask(process_dir().file("nan.exr"));
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.status().to_string().find("pixel (1, 0)"), std::string::npos) << nan.status().to_string();
}

// The 2 × 2 texture of the coloured tests: (0, 0) red, (1, 0) blue, (0, 1) white, (1, 1) red.
vis::Image four_colours() {
  vis::Image e;
  e.width = 2, e.height = 2;
  e.add_channel("R", vis::PixelType::kFloat).f = {1, 0, 1, 1};
  e.add_channel("G", vis::PixelType::kFloat).f = {0, 0, 1, 0};
  e.add_channel("B", vis::PixelType::kFloat).f = {0, 1, 1, 0};
  return e;
}

TEST(SourceTexture, GroupsByColourInFirstSampleOrder) {
  ASSERT_TRUE(vis::write_exr(process_dir().file("four.exr"), four_colours()));
  auto tex = vis::read_source_texture(process_dir().file("four.exr"));
  ASSERT_TRUE(tex) << tex.status().message();
  const auto s = grid(16);  // index b·4 + a; quadrant (floor(a/2), floor(b/2))
  const vis::ColorGroups g = vis::group_samples_by_color(s, *tex);
  ASSERT_EQ(g.groups.size(), 3u);
  // Sample 0 is red, sample 2 the first blue, sample 8 the first white.
  EXPECT_EQ(g.groups[0].color, (std::array<float, 3>{1, 0, 0}));
  EXPECT_EQ(g.groups[1].color, (std::array<float, 3>{0, 0, 1}));
  EXPECT_EQ(g.groups[2].color, (std::array<float, 3>{1, 1, 1}));
  // By hand: red = quadrants (0,0) and (1,1); blue = (1,0); white = (0,1).
  uint64_t red = 0, blue = 0, white = 0;
  for (int b = 0; b < 4; ++b)
    for (int a = 0; a < 4; ++a) {
      const uint64_t bit = uint64_t(1) << (b * 4 + a);
      ((a < 2) == (b < 2) ? red : (a >= 2 ? blue : white)) |= bit;
    }
  EXPECT_EQ(g.groups[0].members, std::vector<uint64_t>{red});
  EXPECT_EQ(g.groups[1].members, std::vector<uint64_t>{blue});
  EXPECT_EQ(g.groups[2].members, std::vector<uint64_t>{white});
  EXPECT_EQ(g.groups[0].count, 8u);
  EXPECT_EQ(g.groups[1].count + g.groups[2].count, 8u);
  // PNG grey + alpha: alpha ignored, grey copied to R, G, B.
  vis::PngImage ga;
  ga.width = 1, ga.height = 1, ga.channels = 2, ga.pixels = {1, 0};
  ASSERT_TRUE(vis::write_png(process_dir().file("ga.png"), ga));
  auto t2 = vis::read_source_texture(process_dir().file("ga.png"));
  ASSERT_TRUE(t2);
  EXPECT_EQ(t2->pixels, (std::vector<float>{1, 1, 1}));
  // A negative colour is bad input naming the file.
  vis::Image neg = four_colours();
  neg.find("G")->f[3] = -1;
  ASSERT_TRUE(vis::write_exr(process_dir().file("neg.exr"), neg));
  auto t3 = vis::read_source_texture(process_dir().file("neg.exr"));
  ASSERT_FALSE(t3);
  EXPECT_NE(t3.status().to_string().find("neg.exr"), std::string::npos);
}

TEST(SourceTexture, ColoredShadowOfAHalfPlaneByHand) {
  ASSERT_TRUE(vis::write_exr(process_dir().file("four.exr"), four_colours()));
  auto tex = vis::read_source_texture(process_dir().file("four.exr"));
  ASSERT_TRUE(tex);
  const auto s = grid(16);
  const vis::ColorGroups g = vis::group_samples_by_color(s, *tex);
  auto map = vis::compute_hidden_samples(half_plane(), kSrc, s, kRec, 2, 1);
  ASSERT_TRUE(map) << map.status().message();
  // Texel 0 (rx = ¼) hides exactly the samples with sx ≤ 0.55: a ∈ {0, 1} (the
  // red (0,0) and white (0,1) quadrants); texel 1 (rx = ¾) hides none.
  uint64_t left = 0;
  for (int b = 0; b < 4; ++b) left |= uint64_t(3) << (4 * b);
  EXPECT_EQ(map->texel(0, 0)[0], left);
  EXPECT_EQ(map->texel(1, 0)[0], 0u);
  const std::vector<float> rgb = vis::colored_shadow(*map, g);
  ASSERT_EQ(rgb.size(), 6u);
  // Texel 0 sees red (1,1) ×4 and blue ×4: (4/16, 0, 4/16).
  EXPECT_EQ(rgb[0], 0.25f);
  EXPECT_EQ(rgb[1], 0.0f);
  EXPECT_EQ(rgb[2], 0.25f);
  // Texel 1 sees all: red 8 + white 4 in R, white 4 in G, blue 4 + white 4 in B.
  EXPECT_EQ(rgb[3], 0.75f);
  EXPECT_EQ(rgb[4], 0.25f);
  EXPECT_EQ(rgb[5], 0.5f);
  // One white group is the grey shadow.
  vis::SourcePicture white;
  white.width = 1, white.height = 1, white.channels = 3, white.pixels = {1, 1, 1};
  const std::vector<float> w = vis::colored_shadow(*map, vis::group_samples_by_color(s, white));
  const std::vector<float> grey = vis::shadow_from_hidden(*map);
  for (size_t t = 0; t < grey.size(); ++t)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(w[t * 3 + size_t(k)], grey[t]);
}

// A few random triangles between the patches, plus a zero-area one.
geom::Mesh random_triangles(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> xy(-0.2, 1.2), z(0.5, 1.5);
  geom::Mesh m;
  for (uint32_t t = 0; t < 6; ++t) {
    for (int k = 0; k < 3; ++k) m.positions.push_back({xy(rng), xy(rng), z(rng)});
    m.triangles.push_back({3 * t, 3 * t + 1, 3 * t + 2});
  }
  m.positions.insert(m.positions.end(), {{0.1, 0.1, 1}, {0.5, 0.5, 1}, {0.9, 0.9, 1}});
  m.triangles.push_back({18, 19, 20});
  return m;
}

bool blocked_by_brute_force(const geom::Mesh& m, const Vec3d& s, const Vec3d& r) {
  for (const auto& t : m.triangles)
    if (geom::segment_meets_triangle(s, r, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]])) {
      const Vec3d &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
      const Vec3d e1{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const Vec3d n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      if (n[0] != 0 || n[1] != 0 || n[2] != 0) return true;  // zero-area triangles are ignored (bitmask.h)
    }
  return false;
}

struct PairRef {
  int x, y;
  uint32_t sample;
  bool operator==(const PairRef&) const = default;
};

// A minimal reader of encode_rays_ply's ASCII output: vertices and edges.
struct PlyRays {
  std::vector<Vec3d> vertices;
  std::vector<std::array<long, 5>> edges;
};
bool parse_ply(const std::string& text, PlyRays& out) {
  std::istringstream in(text);
  std::string line, word;
  size_t nv = 0, ne = 0;
  if (!std::getline(in, line) || line != "ply") return false;
  if (!std::getline(in, line) || line != "format ascii 1.0") return false;
  while (std::getline(in, line) && line != "end_header") {
    std::istringstream l(line);
    l >> word;
    if (word == "element") {
      std::string what;
      size_t n;
      l >> what >> n;
      (what == "vertex" ? nv : ne) = n;
    }
  }
  for (size_t i = 0; i < nv; ++i) {
    if (!std::getline(in, line)) return false;
    Vec3d p;
    char* end = line.data();
    for (int k = 0; k < 3; ++k) p[k] = std::strtod(end, &end);  // strtod: exact round trip of %.17g
    out.vertices.push_back(p);
  }
  for (size_t i = 0; i < ne; ++i) {
    std::array<long, 5> e;
    for (long& v : e) in >> v;
    if (!in) return false;
    out.edges.push_back(e);
  }
  return true;
}

TEST(UnblockedRays, EveryRayUnblockedAndAllOfThemByBruteForce) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(seed);
    const geom::Mesh m = random_triangles(seed);
    const auto s = *vis::make_source_samples(vis::SamplePattern::kPoisson, 70, seed);  // two words, partial tail
    const int W = 6, H = 5;
    const vis::VisibilityOptions o;
    auto map = vis::compute_hidden_samples(m, kSrc, s, kRec, W, H, o);
    ASSERT_TRUE(map) << map.status().message();
    // The reference: every unblocked pair, in (texel row-major, sample) order, by brute force.
    std::vector<PairRef> ref;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        for (uint32_t i = 0; i < s.size(); ++i)
          if (!blocked_by_brute_force(m, kSrc.at(s[i][0], s[i][1]), kRec.at((x + 0.5) / W, (y + 0.5) / H)))
            ref.push_back({x, y, i});
    ASSERT_GT(ref.size(), 0u);
    ASSERT_LT(ref.size(), size_t(W * H) * s.size());
    const vis::PairPoints points(kSrc, s, kRec, W, H, o);
    const vis::UnblockedRays all = vis::select_unblocked_rays(*map, points, 1u << 30);
    EXPECT_EQ(all.total, ref.size());
    uint64_t visible_bits = 0;
    for (size_t t = 0; t < size_t(W * H); ++t)
      visible_bits += uint64_t(70 - std::popcount(map->bits[2 * t]) - std::popcount(map->bits[2 * t + 1]));
    EXPECT_EQ(all.total, visible_bits);
    ASSERT_EQ(all.rays.size(), ref.size());
    for (size_t k = 0; k < ref.size(); ++k) {
      const vis::UnblockedRay& r = all.rays[k];
      EXPECT_EQ((PairRef{r.x, r.y, r.sample}), ref[k]);
      EXPECT_EQ(r.sample_end, kSrc.at(s[r.sample][0], s[r.sample][1]));
      EXPECT_EQ(r.texel_end, kRec.at((r.x + 0.5) / W, (r.y + 0.5) / H));
    }
    // A cap: the ranks ⌈k·T/K⌉ of the reference order.
    const uint64_t K = 37, T = ref.size();
    const vis::UnblockedRays some = vis::select_unblocked_rays(*map, points, K);
    EXPECT_EQ(some.total, T);
    ASSERT_EQ(some.rays.size(), K);
    for (uint64_t k = 0; k < K; ++k) {
      const PairRef& want = ref[(k * T + K - 1) / K];
      EXPECT_EQ((PairRef{some.rays[k].x, some.rays[k].y, some.rays[k].sample}), want);
    }
    // The PLY reads back to the same segments, each unblocked by brute force.
    PlyRays ply;
    ASSERT_TRUE(parse_ply(vis::encode_rays_ply(some.rays), ply));
    ASSERT_EQ(ply.vertices.size(), 2 * K);
    ASSERT_EQ(ply.edges.size(), K);
    for (uint64_t k = 0; k < K; ++k) {
      const auto& e = ply.edges[k];
      EXPECT_EQ(e[0], long(2 * k));
      EXPECT_EQ(e[1], long(2 * k + 1));
      EXPECT_EQ(ply.vertices[2 * k], some.rays[k].sample_end);
      EXPECT_EQ(ply.vertices[2 * k + 1], some.rays[k].texel_end);
      EXPECT_EQ((PairRef{int(e[2]), int(e[3]), uint32_t(e[4])}), ref[(k * T + K - 1) / K]);
      EXPECT_FALSE(blocked_by_brute_force(m, ply.vertices[2 * k], ply.vertices[2 * k + 1]));
    }
  }
}

TEST(UnblockedRays, HeightFieldAndDecorrelatedEndsByBruteForce) {
  const geom::Mesh m = random_triangles(7);
  const auto s = grid(16);
  const int W = 5, H = 4;
  std::vector<double> heights(size_t(W * H));
  for (size_t k = 0; k < heights.size(); ++k) heights[k] = 0.05 * double(k % 7) - 0.1;
  vis::VisibilityOptions o;
  o.receiver_heights = heights;
  o.decorrelate = true;
  o.decorrelation_seed = 11;
  auto map = vis::compute_hidden_samples(m, kSrc, s, kRec, W, H, o);
  ASSERT_TRUE(map) << map.status().message();
  const vis::PairPoints points(kSrc, s, kRec, W, H, o);
  const vis::UnblockedRays all = vis::select_unblocked_rays(*map, points, 1u << 30);
  uint64_t ref_total = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      // The receiver's normal is +z exactly: the lifted texel is (rx, ry, 2 + h).
      const Vec3d flat = kRec.at((x + 0.5) / W, (y + 0.5) / H);
      const Vec3d R{flat[0], flat[1], flat[2] + heights[size_t(y * W + x)]};
      EXPECT_EQ(points.texel(x, y), R);
      const auto d = points.offset(x, y);
      EXPECT_LE(std::fabs(d[0]), 0.125);
      EXPECT_LE(std::fabs(d[1]), 0.125);
      for (size_t i = 0; i < s.size(); ++i)
        ref_total += !blocked_by_brute_force(m, kSrc.at(s[i][0] + d[0], s[i][1] + d[1]), R);
    }
  EXPECT_EQ(all.total, ref_total);
  for (const vis::UnblockedRay& r : all.rays) EXPECT_FALSE(blocked_by_brute_force(m, r.sample_end, r.texel_end));
}

}  // namespace

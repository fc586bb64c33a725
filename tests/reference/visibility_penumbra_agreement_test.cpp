// The bitmask visibility sampling (vis/bitmask.h) and the penumbra regions
// (geom/penumbra.h) share one convention: closed segments from the light
// (the source patch, as a rect light) to the receiver plane, closed
// triangles. Per triangle (a one-triangle mesh, so the regions correspond):
//  - every texel with a hidden sample lies in geom's influence region
//    (region_contains), and a triangle without a region hides nothing;
//  - every texel whose centre lies in geom's umbra has all samples hidden.
// The receiver patch is fitted around each region (1.6 × its bounding box)
// so that texels sample its boundary densely. Both the bitmask map and the
// brute force over the same pairs are checked, so that a failure says which
// side leaves the convention. Triangles of cad/spot.obj and generated ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "bitmask_brute_force.h"
#include "geom/io.h"
#include "geom/lights.h"
#include "geom/penumbra.h"
#include "test_meshes.h"
#include "test_paths.h"
#include "vis/bitmask.h"

namespace {

using geom::Vec2d;
using geom::Vec3d;
using vis::Patch;

struct Tally {
  int triangles = 0, bounded = 0, unbounded = 0, empty = 0, with_umbra = 0;
  size_t hidden_texels = 0, umbra_texels = 0, outside_texels = 0;
};

// Grid samples plus the light's corners and side midpoints: the corners'
// projections are the region's vertices, so their hidden texels lie on its boundary.
std::vector<vis::SourceSample> light_samples() {
  auto s = *vis::make_source_samples(vis::SamplePattern::kGrid, 49, 1);
  for (double u : {0.0, 0.5, 1.0})
    for (double v : {0.0, 0.5, 1.0})
      if (u != 0.5 || v != 0.5) s.push_back({u, v});
  return s;
}

// One triangle: geom's region for the light, then the bitmask map (exact
// method) and the brute force on a receiver patch fitted around it.
void check_triangle(const std::array<Vec3d, 3>& tri, const Patch& source, const geom::ReceiverPlane& plane,
                    const std::vector<vis::SourceSample>& samples, const std::string& what, Tally& tally) {
  SCOPED_TRACE(what);
  const geom::Mesh mesh = bitmask_brute_force::triangle_soup({tri});
  const geom::Light light = geom::rect_light(source.corner, source.u, source.v);
  geom::PenumbraOptions po;
  po.umbra = true;
  auto regions = geom::compute_penumbra(mesh, light, plane, po);
  ASSERT_TRUE(regions) << regions.status().message();
  const geom::PlaneFrame& f = regions->frame;
  ++tally.triangles;
  const geom::PenumbraRegion* region = regions->regions.empty() ? nullptr : &regions->regions[0];
  // The receiver patch: around the region, or a fixed square around the triangle's foot when
  // the region is empty or unbounded.
  Vec2d lo, hi;
  if (region && !region->unbounded) {
    lo = hi = region->polygon2[0];
    for (const Vec2d& p : region->polygon2)
      for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    const double grow = 0.3 * std::max({hi[0] - lo[0], hi[1] - lo[1], 1e-3});
    for (int k = 0; k < 2; ++k) lo[k] -= grow, hi[k] += grow;
    ++tally.bounded;
  } else {
    const Vec2d c = f.to_2d(tri[0]);
    lo = {c[0] - 2, c[1] - 2}, hi = {c[0] + 2, c[1] + 2};
    ++(region ? tally.unbounded : tally.empty);
  }
  const Patch rec{f.to_3d(lo), geom::scale(f.u, hi[0] - lo[0]), geom::scale(f.v, hi[1] - lo[1])};
  const int W = 40, H = 40;
  auto ours = vis::compute_hidden_samples(mesh, source, samples, rec, W, H);
  ASSERT_TRUE(ours) << ours.status().message();
  const vis::HiddenMap brute = bitmask_brute_force::hidden_map(mesh, source, samples, rec, W, H);
  const uint64_t all = samples.size() == 64 ? ~uint64_t(0) : (uint64_t(1) << samples.size()) - 1;
  ASSERT_LE(samples.size(), 64u);
  int reported = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const Vec2d p = f.to_2d(rec.at((x + 0.5) / W, (y + 0.5) / H));
      const bool in_region = region && geom::region_contains(*region, p);
      const bool in_umbra = region && geom::umbra_contains(*region, p);
      const uint64_t b = brute.texel(x, y)[0], o = ours->texel(x, y)[0];
      tally.hidden_texels += b != 0;
      tally.umbra_texels += in_umbra;
      tally.outside_texels += !in_region;
      auto report = [&](const char* which, const char* problem, uint64_t bits) {
        if (reported++ < 6)
          ADD_FAILURE() << which << ": texel (" << x << ", " << y << ") at frame (" << p[0] << ", " << p[1] << ") "
                        << problem << ", hidden mask 0x" << std::hex << bits << std::dec << "; triangle "
                        << bitmask_brute_force::point_text(tri[0]) << " " << bitmask_brute_force::point_text(tri[1])
                        << " " << bitmask_brute_force::point_text(tri[2]);
      };
      if (b && !in_region) report("brute force", "hides samples outside geom's region", b);
      if (o && !in_region) report("bitmask", "hides samples outside geom's region", o);
      if (in_umbra && b != all) report("brute force", "in geom's umbra but not all samples hidden", b);
      if (in_umbra && o != all) report("bitmask", "in geom's umbra but not all samples hidden", o);
    }
  EXPECT_EQ(reported, 0);
  tally.with_umbra += region && !region->umbra2.empty();
}

void report_tally(const Tally& t, size_t min_hidden, size_t min_umbra) {
  testing::Test::RecordProperty("triangles", t.triangles);
  testing::Test::RecordProperty("hidden_texels", int(t.hidden_texels));
  testing::Test::RecordProperty("umbra_texels", int(t.umbra_texels));
  testing::Test::RecordProperty(
      "bounded_unbounded_empty",
      std::to_string(t.bounded) + " " + std::to_string(t.unbounded) + " " + std::to_string(t.empty));
  // Not vacuous: texels in penumbrae, in umbrae and outside the regions.
  EXPECT_GE(t.hidden_texels, min_hidden);
  EXPECT_GE(t.umbra_texels, min_umbra);
  EXPECT_GT(t.outside_texels, size_t(t.triangles) * 100);
  EXPECT_GT(t.bounded, t.triangles / 2);
}

TEST(VisibilityPenumbraAgreement, SpotTriangles) {
  auto spot = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(spot) << spot.status().message();
  // Spot (z ∈ [−0.67, 1.05]) scaled 2× between a light at z = 3 and the floor z = −2.
  for (auto& p : spot->positions) p = geom::scale(p, 2);
  const geom::ReceiverPlane floor{{0, 0, -2}, {0, 0, 1}};
  const auto samples = light_samples();
  Tally tally;
  for (int light = 0; light < 2; ++light) {
    // A 1.3 × 1.1 light, then a small tilted one (umbrae exist for triangles near the floor).
    const Patch source = light == 0 ? Patch{{-0.65, -0.55, 3}, {1.3, 0, 0}, {0, 1.1, 0}}
                                    : Patch{{0.2, -0.1, 3}, {0.012, 0, 0.002}, {0.002, 0.01, -0.003}};
    for (size_t t = 0; t < spot->triangles.size(); t += spot->triangles.size() / 12) {
      const geom::Tri& tr = spot->triangles[t];
      check_triangle({spot->positions[tr[0]], spot->positions[tr[1]], spot->positions[tr[2]]}, source, floor, samples,
                     "spot triangle " + std::to_string(t) + ", light " + std::to_string(light), tally);
    }
  }
  report_tally(tally, 2000, 300);  // measured: 4456 and 1196
}

TEST(VisibilityPenumbraAgreement, GeneratedTriangles) {
  // A tilted receiver plane and a tilted light; triangles: random between
  // them, large ones near the receiver (umbrae), crossing the receiver plane
  // (only the part on the light's side counts), and near the light plane
  // (unbounded regions in geom, skipped for containment).
  const geom::ReceiverPlane plane{{0.1, -0.2, -1}, {0.15, -0.1, 1}};
  const Patch source{{-0.4, -0.3, 2}, {0.8, 0.05, 0.1}, {-0.05, 0.6, -0.05}};
  const auto samples = light_samples();
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> D(-1, 1), U(0, 1);
  Tally tally;
  for (int k = 0; k < 24; ++k) {
    const Vec3d s = source.at(U(rng), U(rng));
    const double fx = 1.5 * D(rng), fy = 1.5 * D(rng);
    const Vec3d floor_point{fx, fy, -1 - 0.15 * (fx - 0.1) + 0.1 * (fy + 0.2)};  // on the receiver plane
    double t0 = 0.1, t1 = 0.9, size = 0.3;
    if (k % 4 == 1) t0 = 0.8, t1 = 0.95, size = 0.8;  // near the receiver, large: umbrae
    if (k % 4 == 2) t0 = 0.9, t1 = 1.0, size = 0.6;   // often crossing the receiver plane
    if (k % 8 == 3) t0 = 0.0, t1 = 0.05, size = 0.1;  // at the light: unbounded
    const Vec3d c = geom::lerp(s, floor_point, t0 + (t1 - t0) * U(rng));
    std::array<Vec3d, 3> tri;
    for (auto& v : tri) v = geom::add(c, {size * D(rng), size * D(rng), 0.5 * size * D(rng)});
    check_triangle(tri, source, plane, samples, "generated triangle " + std::to_string(k), tally);
  }
  // A light facing a receiver with the opposite normal (geom flips its frame).
  const geom::ReceiverPlane flipped{{0, 0, -1}, {0, 0, -1}};
  const Patch flat{{-0.4, -0.3, 2}, {0.8, 0, 0}, {0, 0.6, 0}};
  for (int k = 0; k < 6; ++k) {
    const Vec3d c{0.6 * D(rng), 0.6 * D(rng), -0.6 + 0.4 * U(rng)};
    std::array<Vec3d, 3> tri;
    for (auto& v : tri) v = geom::add(c, {0.6 * D(rng), 0.6 * D(rng), 0.2 * D(rng)});
    check_triangle(tri, flat, flipped, samples, "flipped receiver, triangle " + std::to_string(k), tally);
  }
  report_tally(tally, 4000, 200);  // measured: 8851 and 503
}

}  // namespace

// The unstepped Hough fragments (vis::HoughFragments, the GLSL reference's
// arithmetic): the whole map equals compute_hidden_samples with
// stepped_rows = false bit for bit, and both it and the stepped kernel stay
// within the Hough method's mismatch rate of the brute-force exact answer.
#include "vis/hough_fragments.h"

#include <gtest/gtest.h>

#include <random>

#include "bitmask_brute_force.h"
#include "test_meshes.h"
#include "visibility_scenes.h"

namespace {

using geom::Vec3d;
using vis::Patch;
using visibility_scenes::grid;
using visibility_scenes::kRec;
using visibility_scenes::kSrc;

struct Case {
  std::string name;
  geom::Mesh mesh;
  Patch src, rec;
  std::vector<vis::SourceSample> samples;
  int w, h;
};

std::vector<Case> cases() {
  std::vector<Case> c;
  c.push_back({"box", test_meshes::box_between({0.2, 0.3, 0.8}, {0.7, 0.6, 1.3}), kSrc, kRec, grid(64), 24, 20});
  const geom::Mesh planes = visibility_scenes::planes_mesh();
  c.push_back({"planes", planes, kSrc, kRec, *vis::make_source_samples(vis::SamplePattern::kPoisson, 100, 3), 17, 9});
  for (int it = 0; it < 4; ++it) {
    auto [src, rec, m] = visibility_scenes::random_tilted_scene(200 + it, it % 2, 16);
    c.push_back({"random " + std::to_string(it), m, src, rec,
                 *vis::make_source_samples(vis::SamplePattern::kJitter, 144, uint64_t(it)), 16, 12});
  }
  return c;
}

TEST(HoughFragments, EqualUnsteppedKernelAndStayNearExact) {
  for (const Case& t : cases()) {
    SCOPED_TRACE(t.name);
    const vis::HiddenMap exact = bitmask_brute_force::hidden_map(t.mesh, t.src, t.samples, t.rec, t.w, t.h);
    for (auto bound : {vis::RegionBound::kAabb, vis::RegionBound::kHull}) {
      vis::VisibilityOptions o;
      o.method = vis::BitmaskMethod::kHough;
      o.bound = bound;
      o.hough_theta = o.hough_r = 256;
      auto stepped = vis::compute_hidden_samples(t.mesh, t.src, t.samples, t.rec, t.w, t.h, o);
      o.stepped_rows = false;
      auto unstepped = vis::compute_hidden_samples(t.mesh, t.src, t.samples, t.rec, t.w, t.h, o);
      auto frags = vis::HoughFragments::create(t.mesh, t.src, t.samples, t.rec, t.w, t.h, o);
      ASSERT_TRUE(stepped && unstepped && frags);
      const vis::HiddenMap f = (*frags)->compute();
      EXPECT_EQ(f.bits, unstepped->bits);
      const double bits = double(t.w) * t.h * double(t.samples.size());
      const double r_unstepped = bitmask_brute_force::count_differences(*unstepped, exact) / bits;
      const double r_stepped = bitmask_brute_force::count_differences(*stepped, exact) / bits;
      // 256² table: about k/T with k <= 1.4 on the bench scenes (docs/ACCURACY.md); these few
      // triangles crossing the slab's planes measure up to 2.3/T.
      EXPECT_LT(r_unstepped, 3.0 / 256) << vis::to_string(bound);
      EXPECT_LT(r_stepped, 3.0 / 256) << vis::to_string(bound);
      EXPECT_LT(bitmask_brute_force::count_differences(*stepped, *unstepped) / bits, 1e-3);
    }
  }
}

TEST(HoughFragments, FragmentLinesAreTheTableTexelsOfTheirLines) {
  const Case t = cases()[2];
  vis::VisibilityOptions o;
  o.method = vis::BitmaskMethod::kHough;
  auto frags = vis::HoughFragments::create(t.mesh, t.src, t.samples, t.rec, t.w, t.h, o);
  ASSERT_TRUE(frags);
  const vis::HoughFragments& F = **frags;
  ASSERT_GT(F.size(), 0u);
  size_t seen = 0;
  for (size_t k = 0; k < F.size(); ++k)
    for (int y = 0; y < t.h; ++y)
      for (int x = 0; x < t.w; ++x) {
        if (!F.covers(k, x, y)) continue;
        const auto f = F.fragment(k, x, y);
        for (int i = 0; i < f.lines; ++i) {
          const auto& l = f.line[size_t(i)];
          EXPECT_EQ(l.theta, F.table().theta_bin(l.nx, l.ny));
          EXPECT_EQ(l.r, F.table().r_bin(l.nx, l.ny, l.c));
          ++seen;
        }
      }
  EXPECT_GT(seen, 100u);
  EXPECT_FALSE(vis::HoughFragments::create(t.mesh, t.src, t.samples, t.rec, t.w, t.h, vis::VisibilityOptions{}));
}

}  // namespace

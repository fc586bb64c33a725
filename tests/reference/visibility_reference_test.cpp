// Bitmask visibility (exact method) against Embree segment occlusion through
// the same functions as `viscell check visibility`
// (check::check_hidden_samples_with_embree): every (sample, texel) pair
// compared, every disagreement classified by brute force with exact
// predicates; zero "ours wrong" on generated stiff scenes and on a real
// closed mesh.
#include <gtest/gtest.h>

#include <cmath>

#include "bitmask_brute_force.h"
#include "check/visibility_check.h"
#include "test_meshes.h"
#include "vis/bitmask.h"
#include "visibility_scenes.h"

namespace {

using geom::Vec3d;
using vis::Patch;

// Our exact map (its set bits in ours_hidden), then the same comparison
// `viscell check visibility` makes.
struct Compared : check::VisibilityCheckCounts {
  uint64_t ours_hidden = 0;
};
Compared compare(const geom::Mesh& m, const Patch& src, const std::vector<vis::SourceSample>& smp, const Patch& rec,
                 int W, int H, const vis::VisibilityOptions& o = {}) {
  auto ours = vis::compute_hidden_samples(m, src, smp, rec, W, H, o);
  EXPECT_TRUE(ours) << ours.status().message();
  if (!ours) return {};
  auto c = check::check_hidden_samples_with_embree(m, *ours, vis::PairPoints(src, smp, rec, W, H, o));
  EXPECT_TRUE(c) << c.status().message();
  if (!c) return {};
  Compared out{*c};
  out.ours_hidden = bitmask_brute_force::hidden_count(*ours);
  return out;
}

using test_meshes::box_between;
using visibility_scenes::grid;
using visibility_scenes::kRec;
using visibility_scenes::kSrc;

TEST(VisibilityReference, GeneratedStiffScenes) {
  // A box whose faces lie on planes through sample and texel coordinates
  // (edges through sample positions), a triangle crossing the source plane,
  // a one-sample source.
  geom::Mesh m = box_between({0.25, 0.25, 0.5}, {0.75, 0.625, 1.0});
  const size_t base = m.positions.size();
  m.positions.insert(m.positions.end(), {{0.1, 0.6, -0.4}, {0.9, 0.7, 0.6}, {0.4, 0.95, 0.3}});
  m.triangles.push_back({uint32_t(base), uint32_t(base + 1), uint32_t(base + 2)});
  for (const auto& smp : {grid(16), grid(64), std::vector<vis::SourceSample>{{0.5, 0.5}}}) {
    const Compared c = compare(m, kSrc, smp, kRec, 32, 32);
    SCOPED_TRACE(smp.size());
    EXPECT_EQ(c.ours_wrong, 0u);
    EXPECT_GT(c.ours_hidden, 0u);
    EXPECT_LE(c.disagreements, c.pairs / 100);  // Embree misses only at edges and vertices
    EXPECT_EQ(c.embree_wrong_elsewhere, 0u);
    EXPECT_EQ(c.embree_wrong_at_edge_or_vertex + c.tie, c.disagreements);
    RecordProperty("disagreements_" + std::to_string(smp.size()), int(c.disagreements));
  }
  // Back-face culling on the closed box alone gives the same answers.
  const geom::Mesh b = box_between({0.25, 0.25, 0.5}, {0.75, 0.625, 1.0});
  vis::VisibilityOptions o;
  o.backface_culling = true;
  o.bound = vis::RegionBound::kHull;
  EXPECT_EQ(compare(b, kSrc, grid(64), kRec, 32, 32, o).ours_wrong, 0u);
}

TEST(VisibilityReference, SpotBetweenPatchesFarFromOrigin) {
  auto mesh = visibility_scenes::far_spot();  // stiff: far from the origin
  ASSERT_TRUE(mesh) << mesh.status().message();
  const Patch &src = visibility_scenes::kFarSpotSrc, &rec = visibility_scenes::kFarSpotRec;
  vis::VisibilityOptions o;
  o.backface_culling = true;  // spot is closed and consistently oriented
  o.bound = vis::RegionBound::kHull;
  const Compared c =
      compare(*mesh, src, *vis::make_source_samples(vis::SamplePattern::kPoisson, 64, 7), rec, 24, 24, o);
  EXPECT_EQ(c.ours_wrong, 0u);
  EXPECT_GT(c.ours_hidden, c.pairs / 20);
  EXPECT_EQ(c.embree_wrong_elsewhere, 0u);
}

}  // namespace

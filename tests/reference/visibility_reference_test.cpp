// Bitmask visibility (exact method) against Embree segment occlusion
// (rtcOccluded16, robust scene): every (sample, texel) pair compared, every
// disagreement classified by brute force with CGAL's exact predicates; zero
// "ours wrong" on generated stiff scenes and on a real closed mesh.
#include <gtest/gtest.h>

#include <cmath>

#include "embree_reference.h"
#include "geom/io.h"
#include "test_paths.h"
#include "vis/bitmask.h"

namespace {

using geom::Vec3d;
using vis::Patch;

struct Counts {
  uint64_t pairs = 0, ours = 0, embree = 0, disagree = 0, edge = 0, tie = 0, elsewhere = 0, wrong = 0;
};

Counts compare(const geom::Mesh& m, const Patch& src, const std::vector<vis::SourceSample>& smp, const Patch& rec,
               int W, int H, const vis::VisibilityOptions& o = {}) {
  Counts c;
  auto ours = vis::compute_hidden_samples(m, src, smp, rec, W, H, o);
  EXPECT_TRUE(ours) << ours.status().message();
  if (!ours) return c;
  vis::EmbreeOptions eo;
  eo.recenter = true;
  auto ref = vis::EmbreeReference::build(m, eo);
  EXPECT_TRUE(ref);
  if (!ref) return c;
  std::vector<vis::Segment> segs;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (const auto& s : smp) segs.push_back({src.at(s[0], s[1]), rec.at((x + 0.5) / W, (y + 0.5) / H)});
  auto occ = ref->occluded_segments(segs);
  EXPECT_TRUE(occ);
  const geom::Box3 bb = geom::bounding_box(m);
  const double tol = 1e-5 * std::max({bb.max[0] - bb.min[0], bb.max[1] - bb.min[1], bb.max[2] - bb.min[2], 1.0});
  size_t k = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (size_t i = 0; i < smp.size(); ++i, ++k) {
        const bool o1 = ours->hidden(x, y, int(i)), e = (*occ)[k] != 0;
        ++c.pairs, c.ours += o1, c.embree += e;
        if (o1 == e) continue;
        ++c.disagree;
        switch (vis::classify_pair(m, segs[k].a, segs[k].b, o1, tol)) {
          case vis::PairClass::kReferenceWrongAtEdge: ++c.edge; break;
          case vis::PairClass::kTie: ++c.tie; break;
          case vis::PairClass::kReferenceWrongElsewhere: ++c.elsewhere; break;
          case vis::PairClass::kOursWrong: ++c.wrong; break;
        }
      }
  return c;
}

std::vector<vis::SourceSample> grid(int n) { return *vis::make_source_samples(vis::SamplePattern::kGrid, n, 1); }

geom::Mesh box(Vec3d lo, Vec3d hi) {
  geom::Mesh m;
  for (int i = 0; i < 8; ++i) m.positions.push_back({i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]});
  const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& q : f) {
    m.triangles.push_back({uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2])});
    m.triangles.push_back({uint32_t(q[0]), uint32_t(q[2]), uint32_t(q[3])});
  }
  return m;
}

const Patch kSrc{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
const Patch kRec{{-0.5, -0.5, 2}, {2, 0, 0}, {0, 2, 0}};

TEST(VisibilityReference, GeneratedStiffScenes) {
  // A box whose faces lie on planes through sample and texel coordinates
  // (edges through sample positions), a triangle crossing the source plane,
  // a one-sample source.
  geom::Mesh m = box({0.25, 0.25, 0.5}, {0.75, 0.625, 1.0});
  const size_t base = m.positions.size();
  m.positions.insert(m.positions.end(), {{0.1, 0.6, -0.4}, {0.9, 0.7, 0.6}, {0.4, 0.95, 0.3}});
  m.triangles.push_back({uint32_t(base), uint32_t(base + 1), uint32_t(base + 2)});
  for (const auto& smp : {grid(16), grid(64), std::vector<vis::SourceSample>{{0.5, 0.5}}}) {
    const Counts c = compare(m, kSrc, smp, kRec, 32, 32);
    SCOPED_TRACE(smp.size());
    EXPECT_EQ(c.wrong, 0u);
    EXPECT_GT(c.ours, 0u);
    EXPECT_LE(c.disagree, c.pairs / 100);  // Embree misses only at edges and vertices
    EXPECT_EQ(c.elsewhere, 0u);
    EXPECT_EQ(c.edge + c.tie, c.disagree);
    RecordProperty("disagreements_" + std::to_string(smp.size()), int(c.disagree));
  }
  // Back-face culling on the closed box alone gives the same answers.
  const geom::Mesh b = box({0.25, 0.25, 0.5}, {0.75, 0.625, 1.0});
  vis::VisibilityOptions o;
  o.backface_culling = true;
  o.bound = vis::RegionBound::kHull;
  EXPECT_EQ(compare(b, kSrc, grid(64), kRec, 32, 32, o).wrong, 0u);
}

TEST(VisibilityReference, SpotBetweenPatchesFarFromOrigin) {
  auto mesh = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(mesh) << mesh.status().message();
  // Moved to 1e5 (stiff: far from the origin); spot spans z ∈ [-0.67, 1.05].
  for (auto& p : mesh->positions) p[0] += 1e5;
  const Patch src{{1e5 - 0.65, -0.55, 2}, {1.3, 0, 0}, {0, 1.1, 0}};
  const Patch rec{{1e5 - 1.5, -1.5, -1.5}, {3, 0, 0}, {0, 3, 0}};
  vis::VisibilityOptions o;
  o.backface_culling = true;  // spot is closed and consistently oriented
  o.bound = vis::RegionBound::kHull;
  const Counts c = compare(*mesh, src, *vis::make_source_samples(vis::SamplePattern::kPoisson, 64, 7), rec, 24, 24, o);
  EXPECT_EQ(c.wrong, 0u);
  EXPECT_GT(c.ours, c.pairs / 20);
  EXPECT_EQ(c.elsewhere, 0u);
}

}  // namespace

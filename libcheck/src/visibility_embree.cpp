// The Embree side of `check visibility`: every (sample, texel) segment of a
// hidden-samples map, one texel row per batch of rtcOccluded16, and each
// disagreement classified exactly (visibility_classify.cpp).
// Based on: thesis ch. 12 §3 (a sample is hidden iff its segment meets a triangle).
#include <algorithm>
#include <cmath>

#include "check/embree_reference.h"
#include "check/visibility_check.h"
#include "geom/stopwatch.h"

namespace check {

double default_pair_tolerance(const geom::Mesh& mesh, const vis::PairPoints& points) {
  double scale = 0;
  for (const vis::Patch* q : {&points.source(), &points.receiver()})
    for (int k = 0; k < 3; ++k)
      scale = std::max({scale, std::fabs(q->corner[k]) * 1e-3, std::fabs(q->u[k]), std::fabs(q->v[k])});
  scale = std::max({scale, std::fabs(points.min_height()), std::fabs(points.max_height())});
  if (mesh.num_vertices()) {
    const geom::Box3 bb = geom::bounding_box(mesh);
    for (int k = 0; k < 3; ++k) scale = std::max(scale, bb.max[k] - bb.min[k]);
  }
  return 1e-5 * scale;
}

geom::Result<VisibilityCheckCounts> check_hidden_samples_with_embree(const geom::Mesh& mesh, const vis::HiddenMap& ours,
                                                                     const vis::PairPoints& points,
                                                                     const VisibilityCheckOptions& options) {
  const int W = points.width(), H = points.height();
  const size_t N = points.num_samples();
  if (ours.width != W || ours.height != H || size_t(ours.num_samples) != N)
    return geom::Status(geom::Error::kInvalidArgument, "the hidden-samples map does not match the pairs' size");
  VisibilityCheckCounts c;
  c.tolerance = options.tolerance > 0 ? options.tolerance : default_pair_tolerance(mesh, points);
  c.pairs = uint64_t(W) * uint64_t(H) * N;
  geom::Stopwatch clock;
  auto ref = EmbreeReference::build_recentered(mesh);
  if (!ref) return ref.status();
  c.ms_build = clock.lap_ms();
  std::vector<Segment> segs(size_t(W) * N);
  for (int y = 0; y < H; ++y) {  // one row of texels per batch
    for (int x = 0; x < W; ++x) {
      const geom::Vec3d R = points.texel(x, y);
      for (size_t i = 0; i < N; ++i) segs[size_t(x) * N + i] = {points.sample(i, x, y), R};
    }
    auto occ = ref->occluded_segments(segs);
    if (!occ) return occ.status();
    for (int x = 0; x < W; ++x)
      for (size_t i = 0; i < N; ++i) {
        const bool e = (*occ)[size_t(x) * N + i] != 0, o = ours.hidden(x, y, int(i));
        c.embree_hidden += e;
        if (e == o) continue;
        ++c.disagreements;
        const Segment& seg = segs[size_t(x) * N + i];
        switch (classify_pair(mesh, seg.a, seg.b, o, c.tolerance)) {
          case PairClass::kReferenceWrongAtEdge: ++c.embree_wrong_at_edge_or_vertex; break;
          case PairClass::kTie: ++c.tie; break;
          case PairClass::kReferenceWrongElsewhere: ++c.embree_wrong_elsewhere; break;
          case PairClass::kOursWrong:
            ++c.ours_wrong;
            if (int(c.ours_wrong_examples.size()) < options.max_examples)
              c.ours_wrong_examples.push_back({x, y, uint32_t(i), o, e});
            break;
        }
      }
  }
  c.ms_compare = clock.ms();
  return c;
}

uint64_t estimate_visibility_check_bytes(int width, size_t samples, size_t triangles) {
  return uint64_t(width) * samples * 60 + uint64_t(triangles) * 200;
}

}  // namespace check

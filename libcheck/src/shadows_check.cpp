// The Embree reference of the soft-shadow masks: one filtered any-hit ray per
// (view sample, light sample), and the exact brute-force classification of
// every pair where it differs from ours.
// Based on: thesis ch. 13 §2.3 (closed casters: light-back-facing triangles
// only), §3.2 (a light sample is hidden iff its segment meets a triangle).
#include "check/shadows_check.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <bit>
#include <cmath>

#include "geom/predicates.h"
#include "geom/stopwatch.h"
#include "geom/vec.h"

namespace check {
namespace {

using geom::Vec3d;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_3 kp(const Vec3d& p) { return {p[0], p[1], p[2]}; }

const Vec3d& vtx(const geom::Mesh& m, size_t t, int k) { return m.positions[m.triangles[t][size_t(k)]]; }

// Rule (a), written out here on purpose (the reference does not call the library's).
bool behind_own_plane(const geom::Mesh& mesh, const vis::ViewSamples& views, size_t pixel, const Vec3d& s) {
  const uint32_t t = views.triangle[pixel];
  const int se = geom::orient3d(vtx(mesh, t, 0), vtx(mesh, t, 1), vtx(mesh, t, 2), views.eye);
  const int ss = geom::orient3d(vtx(mesh, t, 0), vtx(mesh, t, 1), vtx(mesh, t, 2), s);
  return se != 0 && ss == -se;
}

// Whether triangle t takes part in rule (b) for the pair (pixel, s).
bool counts(const geom::Mesh& mesh, const vis::ViewSamples& views, size_t pixel, size_t t, const Vec3d& s,
            bool culling) {
  if (t == views.triangle[pixel]) return false;
  const Vec3d &a = vtx(mesh, t, 0), &b = vtx(mesh, t, 1), &c = vtx(mesh, t, 2);
  if (geom::collinear(a, b, c)) return false;
  return !culling || geom::orient3d(a, b, c, s) < 0;
}

}  // namespace

geom::Result<vis::HiddenMap> embree_shadow_map(const EmbreeReference& ref, const geom::Mesh& mesh,
                                               const vis::ViewSamples& views, std::span<const Vec3d> samples,
                                               bool culling) {
  const size_t W = size_t(views.width), H = size_t(views.height), N = samples.size();
  if (views.triangle.size() != W * H || views.point.size() != W * H || N == 0)
    return geom::Status(geom::Error::kInvalidArgument, "embree_shadow_map: inconsistent view or light samples");
  vis::HiddenMap map;
  map.width = int(W), map.height = int(H), map.words = int((N + 63) / 64), map.num_samples = int(N);
  map.bits.assign(W * H * size_t(map.words), 0);
  std::vector<Segment> segs;
  std::vector<size_t> seg_pixel, seg_sample;
  std::vector<uint8_t> degenerate(mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    degenerate[t] = geom::collinear(vtx(mesh, t, 0), vtx(mesh, t, 1), vtx(mesh, t, 2));
  for (size_t y = 0; y < H; ++y) {
    segs.clear(), seg_pixel.clear(), seg_sample.clear();
    for (size_t x = 0; x < W; ++x) {
      const size_t pix = y * W + x;
      if (views.triangle[pix] == vis::kNoHit) continue;
      uint64_t* mk = map.texel(int(x), int(y));
      for (size_t i = 0; i < N; ++i) {
        if (behind_own_plane(mesh, views, pix, samples[i])) {
          mk[i / 64] |= uint64_t(1) << (i % 64);
          continue;
        }
        segs.push_back({samples[i], views.point[pix]});
        seg_pixel.push_back(pix);
        seg_sample.push_back(i);
      }
    }
    auto keep = [&](size_t k, uint32_t t) {
      const size_t pix = seg_pixel[k];
      if (t == views.triangle[pix] || degenerate[t]) return false;
      if (!culling) return true;
      return geom::orient3d(vtx(mesh, t, 0), vtx(mesh, t, 1), vtx(mesh, t, 2), samples[seg_sample[k]]) < 0;
    };
    auto hit = ref.occluded_segments_if(segs, keep);
    if (!hit) return hit.status();
    for (size_t k = 0; k < segs.size(); ++k)
      if ((*hit)[k]) {
        const size_t pix = seg_pixel[k], i = seg_sample[k];
        map.bits[pix * size_t(map.words) + i / 64] |= uint64_t(1) << (i % 64);
      }
  }
  return map;
}

bool exact_shadow_pair(const geom::Mesh& mesh, const vis::ViewSamples& views, size_t pixel, const Vec3d& s,
                       bool culling) {
  if (views.triangle[pixel] == vis::kNoHit) return false;
  if (behind_own_plane(mesh, views, pixel, s)) return true;
  const Vec3d& p = views.point[pixel];
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    if (counts(mesh, views, pixel, t, s, culling) &&
        geom::segment_meets_triangle(s, p, vtx(mesh, t, 0), vtx(mesh, t, 1), vtx(mesh, t, 2)))
      return true;
  return false;
}

ShadowPairClass classify_shadow_pair(const geom::Mesh& mesh, const vis::ViewSamples& views, size_t pixel,
                                     const Vec3d& s, bool ours, bool culling, double tolerance) {
  const bool exact = exact_shadow_pair(mesh, views, pixel, s, culling);
  if (exact != ours) return ShadowPairClass::kOursWrong;
  const Vec3d& p = views.point[pixel];
  const uint32_t own = views.triangle[pixel];
  if (geom::orient3d(vtx(mesh, own, 0), vtx(mesh, own, 1), vtx(mesh, own, 2), s) == 0) return ShadowPairClass::kTie;
  double near2 = INFINITY;
  const K::Segment_3 seg(kp(s), kp(p));
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!counts(mesh, views, pixel, t, s, culling)) continue;
    const Vec3d &a = vtx(mesh, t, 0), &b = vtx(mesh, t, 1), &c = vtx(mesh, t, 2);
    if (geom::segment_meets_triangle(s, p, a, b, c) &&
        (geom::orient3d(a, b, c, s) == 0 || geom::orient3d(a, b, c, p) == 0 || geom::orient3d(s, p, a, b) == 0 ||
         geom::orient3d(s, p, b, c) == 0 || geom::orient3d(s, p, c, a) == 0))
      return ShadowPairClass::kTie;
    for (int e = 0; e < 3; ++e) {
      const Vec3d& u = e == 0 ? a : e == 1 ? b : c;
      const Vec3d& v = e == 0 ? b : e == 1 ? c : a;
      near2 = std::min(near2, CGAL::to_double(CGAL::squared_distance(seg, K::Segment_3(kp(u), kp(v)))));
    }
  }
  // The view sample's own triangle's edges: p within tolerance of one is at an edge shared with a neighbour.
  for (int e = 0; e < 3; ++e) {
    const Vec3d& u = vtx(mesh, own, e);
    const Vec3d& v = vtx(mesh, own, (e + 1) % 3);
    near2 = std::min(near2, CGAL::to_double(CGAL::squared_distance(seg, K::Segment_3(kp(u), kp(v)))));
  }
  return near2 <= tolerance * tolerance ? ShadowPairClass::kEmbreeWrongAtEdge : ShadowPairClass::kEmbreeWrongElsewhere;
}

double default_shadow_tolerance(const geom::Mesh& mesh, std::span<const Vec3d> samples) {
  double scale = 0;
  if (!mesh.positions.empty()) {
    const geom::Box3 b = geom::bounding_box(mesh);
    for (int k = 0; k < 3; ++k)
      scale = std::max({scale, b.max[k] - b.min[k], 1e-3 * std::fabs(b.max[k]), 1e-3 * std::fabs(b.min[k])});
  }
  for (const Vec3d& s : samples)
    for (int k = 0; k < 3; ++k) scale = std::max(scale, 1e-3 * std::fabs(s[k]));
  return 1e-5 * scale;
}

uint64_t estimate_shadow_check_bytes(int width, int height, size_t samples, size_t triangles) {
  return uint64_t(width) * uint64_t(height) * ((samples + 63) / 64) * 8 + uint64_t(width) * samples * 64 +
         uint64_t(triangles) * 150;
}

geom::Result<ShadowCheckCounts> check_shadows_with_embree(const geom::Mesh& mesh, const vis::ViewSamples& views,
                                                          std::span<const Vec3d> samples, const vis::HiddenMap& ours,
                                                          const ShadowCheckOptions& options) {
  if (ours.width != views.width || ours.height != views.height || ours.num_samples != int(samples.size()))
    return geom::Status(geom::Error::kInvalidArgument, "the masks do not match the view or light samples");
  ShadowCheckCounts c;
  c.tolerance = options.tolerance > 0 ? options.tolerance : default_shadow_tolerance(mesh, samples);
  geom::Stopwatch clock;
  auto ref = EmbreeReference::build_recentered(mesh);
  if (!ref) return ref.status();
  c.ms_build = clock.ms();
  clock = geom::Stopwatch();
  auto theirs = embree_shadow_map(*ref, mesh, views, samples, options.backface_culling);
  if (!theirs) return theirs.status();
  c.ms_rays = clock.ms();
  clock = geom::Stopwatch();
  const size_t W = size_t(views.width), N = samples.size();
  for (size_t pix = 0; pix < views.triangle.size(); ++pix) {
    if (views.triangle[pix] == vis::kNoHit) continue;
    ++c.view_samples;
    c.pairs += N;
    const uint64_t* a = ours.bits.data() + pix * size_t(ours.words);
    const uint64_t* b = theirs->bits.data() + pix * size_t(ours.words);
    bool differs = false;
    for (int w = 0; w < ours.words; ++w) {
      c.ours_hidden += uint64_t(std::popcount(a[w]));
      c.embree_hidden += uint64_t(std::popcount(b[w]));
      for (uint64_t d = a[w] ^ b[w]; d; d &= d - 1) {
        differs = true;
        const size_t i = size_t(w) * 64 + size_t(std::countr_zero(d));
        const bool o = (a[w] >> (i % 64)) & 1;
        ++c.disagreements;
        switch (classify_shadow_pair(mesh, views, pix, samples[i], o, options.backface_culling, c.tolerance)) {
          case ShadowPairClass::kEmbreeWrongAtEdge: ++c.embree_wrong_at_edge_or_vertex; break;
          case ShadowPairClass::kTie: ++c.tie; break;
          case ShadowPairClass::kEmbreeWrongElsewhere: ++c.embree_wrong_elsewhere; break;
          case ShadowPairClass::kOursWrong:
            ++c.ours_wrong;
            if (int(c.ours_wrong_examples.size()) < options.max_examples)
              c.ours_wrong_examples.push_back({int(pix % W), int(pix / W), uint32_t(i), o, !o});
            break;
        }
      }
    }
    c.pixels_differing += differs;
  }
  c.ms_classify = clock.ms();
  return c;
}

}  // namespace check

// Per-pixel decorrelation of the light samples: P translated copies of the
// (u, v) pattern, each pixel given one of them by a hash of (seed, x, y);
// the shadows of each copy computed on its pixels and merged.
// Based on: thesis ch. 13 §3.2 ("decorrelating source samples ... can be done
// on a per-pixel basis to achieve jittering at almost no cost"), ch. 12
// §3.6.2 (the translated pattern).
#include <algorithm>
#include <cmath>

#include "vis/soft_shadows.h"

namespace vis {
namespace {

uint64_t mix(uint64_t z) {  // splitmix64's finalizer
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
double unit(uint64_t k) { return double(k >> 11) * 0x1.0p-53; }  // [0, 1)

}  // namespace

std::vector<uint32_t> decorrelation_pattern_of_pixels(int width, int height, int patterns, uint64_t seed) {
  std::vector<uint32_t> of(size_t(width) * size_t(height), 0);
  if (patterns <= 1) return of;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      of[size_t(y) * size_t(width) + size_t(x)] =
          uint32_t(mix(seed ^ mix((uint64_t(uint32_t(y)) << 32) | uint32_t(x))) % uint64_t(patterns));
  return of;
}

std::vector<std::array<double, 2>> decorrelation_offsets(int patterns, size_t num_samples, uint64_t seed) {
  std::vector<std::array<double, 2>> d(size_t(std::max(patterns, 1)), {0.0, 0.0});
  if (num_samples == 0) return d;
  const double h = 0.5 / std::sqrt(double(num_samples));
  for (size_t k = 1; k < d.size(); ++k) {
    const uint64_t a = mix(seed ^ mix(0x5eed0000ULL + k)), b = mix(a);
    d[k] = {(2 * unit(a) - 1) * h, (2 * unit(b) - 1) * h};
  }
  return d;
}

std::vector<SourceSample> translated_pattern(std::span<const SourceSample> uv, const std::array<double, 2>& d) {
  std::vector<SourceSample> out(uv.begin(), uv.end());
  for (SourceSample& s : out)
    for (int k = 0; k < 2; ++k) {
      double t = s[size_t(k)] + d[size_t(k)];
      if (t < 0) t += 1;
      if (t >= 1) t -= 1;
      s[size_t(k)] = t;
    }
  return out;
}

ViewSamples views_of_pattern(const ViewSamples& views, std::span<const uint32_t> pattern_of_pixel, uint32_t k) {
  ViewSamples v = views;
  for (size_t i = 0; i < v.triangle.size(); ++i)
    if (pattern_of_pixel[i] != k) v.triangle[i] = kNoHit;
  return v;
}

geom::Result<HiddenMap> compute_shadows_decorrelated(const geom::Mesh& mesh, const ViewSamples& views,
                                                     const ShadowLight& light,
                                                     std::span<const std::vector<geom::Vec3d>> patterns,
                                                     std::span<const uint32_t> pattern_of_pixel,
                                                     const ShadowOptions& options, ShadowStats* stats) {
  if (patterns.empty() || pattern_of_pixel.size() != views.triangle.size())
    return geom::Status(geom::Error::kInvalidArgument, "decorrelation: no pattern, or not one per pixel");
  for (uint32_t k : pattern_of_pixel)
    if (k >= patterns.size()) return geom::Status(geom::Error::kInvalidArgument, "decorrelation: pattern index");
  for (const auto& p : patterns)
    if (p.size() != patterns[0].size())
      return geom::Status(geom::Error::kInvalidArgument, "decorrelation: patterns of different sizes");
  HiddenMap out;
  ShadowStats sum;
  for (uint32_t k = 0; k < patterns.size(); ++k) {
    ShadowStats st;
    auto m = compute_shadows(mesh, views_of_pattern(views, pattern_of_pixel, k), light, patterns[k], options, &st);
    if (!m) return m.status();
    if (k == 0) {
      out = std::move(*m);
      sum = st;
      continue;
    }
    for (size_t i = 0; i < views.triangle.size(); ++i)
      if (pattern_of_pixel[i] == k)
        std::copy_n(m->bits.data() + i * size_t(m->words), size_t(m->words), out.bits.data() + i * size_t(out.words));
    // Counters add up over the patterns (the triangle counts are per pattern pass).
    sum.culled_backface += st.culled_backface, sum.culled_empty_region += st.culled_empty_region;
    sum.culled_no_list += st.culled_no_list, sum.box_dropped_regions += st.box_dropped_regions;
    sum.unbounded_regions += st.unbounded_regions, sum.processed_triangles += st.processed_triangles;
    sum.view_samples += st.view_samples, sum.light_backfacing_samples += st.light_backfacing_samples;
    sum.listed_samples += st.listed_samples, sum.near_samples += st.near_samples;
    sum.nonempty_lists += st.nonempty_lists, sum.max_list = std::max(sum.max_list, st.max_list);
    sum.region_texels += st.region_texels, sum.empty_lists_skipped += st.empty_lists_skipped;
    sum.fragments += st.fragments, sum.early_outs += st.early_outs, sum.umbra_fragments += st.umbra_fragments;
    sum.lit_fragments += st.lit_fragments, sum.sample_tests += st.sample_tests;
    sum.exact_fallbacks += st.exact_fallbacks, sum.hidden_bits += st.hidden_bits;
    sum.side_ball_masks += st.side_ball_masks, sum.silhouette_edges += st.silhouette_edges;
    sum.edges_total += st.edges_total, sum.silhouette_region_texels += st.silhouette_region_texels;
    sum.penumbra_samples += st.penumbra_samples, sum.uniform_samples += st.uniform_samples;
    sum.uniform_hidden += st.uniform_hidden, sum.hard_fragments += st.hard_fragments;
    sum.cluster_broadcasts += st.cluster_broadcasts;
    sum.lut_lookups += st.lut_lookups;
    sum.ms_regions += st.ms_regions, sum.ms_lists += st.ms_lists, sum.ms_shadows += st.ms_shadows;
    sum.ms_lut += st.ms_lut, sum.ms_silhouettes += st.ms_silhouettes, sum.ms_uniform += st.ms_uniform;
  }
  if (stats) *stats = sum;
  return out;
}

}  // namespace vis

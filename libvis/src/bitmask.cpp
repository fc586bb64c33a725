// Bitmask visibility sampling, the per-triangle pipeline: culling, influence
// region, per-texel samples inside the backprojection (exact orientation
// predicates or the Hough lookup), OR-accumulation; shadow by popcount.
// Based on: thesis ch. 12 §3.1-3.5 (eqs. 12.1-12.5), §3.7 (back faces).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

#include "bitmask_internal.h"

namespace vis {
namespace {

using geom::Vec3d;
using namespace detail;
void set_bit(uint64_t* m, size_t i) { m[i >> 6] |= uint64_t(1) << (i & 63); }

}  // namespace

namespace {

geom::Status validate(const geom::Mesh& mesh, const Patch& source, std::span<const SourceSample> samples,
                      const Patch& receiver, int width, int height, const VisibilityOptions& options) {
  using geom::Error;
  using geom::Status;
  const size_t N = samples.size();
  if (N < 1 || N > (size_t(1) << 20)) return Status(Error::kInvalidArgument, "1 to 2^20 source samples are needed");
  for (const SourceSample& s : samples)
    if (!(s[0] >= 0 && s[0] <= 1 && s[1] >= 0 && s[1] <= 1))
      return Status(Error::kInvalidArgument, "source samples must lie in [0, 1]^2");
  if (width < 1 || height < 1 || width > (1 << 15) || height > (1 << 15))
    return Status(Error::kInvalidArgument, "receiver resolution must be in [1, 32768]");
  for (const Patch* p : {&source, &receiver}) {
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p->corner[k]) || !std::isfinite(p->u[k]) || !std::isfinite(p->v[k]))
        return Status(Error::kInvalidArgument, "patch coordinates must be finite");
    const Vec3d n = cross(p->u, p->v);
    if (!(dot(n, n) > 0)) return Status(Error::kInvalidArgument, "a patch's edge vectors are parallel or zero");
  }
  if (options.method == BitmaskMethod::kHough &&
      (options.hough_theta < 4 || options.hough_r < 4 || options.hough_theta > 8192 || options.hough_r > 8192))
    return Status(Error::kInvalidArgument, "the Hough table resolution must be in [4, 8192] along theta and r");
  if (!(options.decorrelation_range >= 0 && options.decorrelation_range <= 0.5))
    return Status(Error::kInvalidArgument, "the decorrelation range must be in [0, 0.5]");
  if (options.bound == RegionBound::kHullOneSided && !options.backface_culling)
    return Status(Error::kInvalidArgument,
                  "the one-sided influence region needs back-face culling (closed, outward-oriented casters)");
  if (!options.receiver_heights.empty()) {
    if (options.receiver_heights.size() != size_t(width) * size_t(height))
      return Status(Error::kInvalidArgument, "the receiver height field must have width x height values");
    for (double h : options.receiver_heights)
      if (!std::isfinite(h)) return Status(Error::kInvalidArgument, "receiver heights must be finite");
  }
  for (const geom::Vec3d& p : mesh.positions)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return Status(Error::kInvalidArgument, "mesh positions must be finite");
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (size_t(t[k]) >= mesh.positions.size()) return Status(Error::kInvalidArgument, "triangle index out of range");
  return Status::ok();
}

// The sample cells of the exact method: G × G over [0, 1]², about 4 samples each.
void build_cells(detail::Context& c) {
  c.G = std::clamp(int(std::lround(std::sqrt(double(c.N)) / 2)), 1, 32);
  const int G = c.G;
  std::vector<std::vector<size_t>> members(static_cast<size_t>(G) * G);
  for (size_t i = 0; i < c.N; ++i) {
    const int cu = std::min(G - 1, int(c.samples[i][0] * G)), cv = std::min(G - 1, int(c.samples[i][1] * G));
    members[size_t(cv) * G + cu].push_back(i);
  }
  c.cells.assign(members.size(), {});
  for (size_t k = 0; k < members.size(); ++k) {
    detail::SampleCell& cell = c.cells[k];
    cell.first = uint32_t(c.cell_words.size());
    for (size_t i : members[k]) {  // sorted by index: one entry per word
      cell.ulo = std::min(cell.ulo, c.samples[i][0]), cell.uhi = std::max(cell.uhi, c.samples[i][0]);
      cell.vlo = std::min(cell.vlo, c.samples[i][1]), cell.vhi = std::max(cell.vhi, c.samples[i][1]);
      const uint32_t w = uint32_t(i >> 6);
      if (c.cell_words.size() == cell.first || c.cell_words.back() != w) {
        c.cell_words.push_back(w);
        c.cell_bits.push_back(0);
      }
      c.cell_bits.back() |= uint64_t(1) << (i & 63);
    }
    cell.count = uint32_t(c.cell_words.size() - cell.first);
    cell.sfirst = uint32_t(c.cell_index.size());
    cell.scount = uint32_t(members[k].size());
    for (size_t i : members[k]) {
      c.cell_u.push_back(c.samples[i][0]), c.cell_v.push_back(c.samples[i][1]);
      c.cell_index.push_back(uint32_t(i));
    }
  }
}

}  // namespace

std::vector<float> shadow_from_hidden(const HiddenMap& map) {
  std::vector<float> out(static_cast<size_t>(map.width) * map.height);
  for (size_t t = 0; t < out.size(); ++t) {
    int c = 0;
    for (int w = 0; w < map.words; ++w) c += std::popcount(map.bits[t * map.words + w]);
    out[t] = float(double(map.num_samples - c) / map.num_samples);
  }
  return out;
}

namespace detail {

geom::Status prepare(const geom::Mesh& mesh, const Patch& source, std::span<const SourceSample> samples,
                     const Patch& receiver, int width, int height, const VisibilityOptions& options, Prepared& out) {
  if (geom::Status s = validate(mesh, source, samples, receiver, width, height, options); !s) return s;
  out.options = options;
  out.points = std::make_unique<PairPoints>(source, samples, receiver, width, height, out.options);
  const PairPoints& points = *out.points;
  const size_t N = samples.size();
  VisibilityStats& st = out.st;
  st.triangles = mesh.num_triangles();

  Context& c = out.c;
  c.options = &out.options;
  c.points = &points;
  c.source = source;
  c.samples = samples;
  c.N = N;
  c.words = int((N + 63) / 64);
  c.decorrelate = options.decorrelate;
  c.full.assign(size_t(c.words), ~uint64_t(0));
  if (N % 64) c.full.back() = (uint64_t(1) << (N % 64)) - 1;
  c.S.resize(N);
  c.smin = {1e300, 1e300, 1e300}, c.smax = {-1e300, -1e300, -1e300};
  // Every effective sample lies within h·(|U| + |V|) of its undisplaced point (plus rounding).
  const double h = points.max_offset();
  for (size_t i = 0; i < N; ++i) {
    c.S[i] = source.at(samples[i][0], samples[i][1]);
    for (int k = 0; k < 3; ++k) {
      const double d = h * (std::fabs(source.u[k]) + std::fabs(source.v[k])) * (1 + 1e-12);
      c.smin[k] = std::min(c.smin[k], c.S[i][k] - d), c.smax[k] = std::max(c.smax[k], c.S[i][k] + d);
    }
  }
  c.ns = cross(source.u, source.v);
  c.nss = dot(c.ns, c.ns);
  {
    const Vec3d w = cross(c.ns, source.u);  // v(P) = ((U × (P − C))·ns)/|ns|² = (P − C)·(ns × U)/|ns|²
    c.wv = {w[0] / c.nss, w[1] / c.nss, w[2] / c.nss};
  }
  c.side = dot(c.ns, sub(receiver.at(0.5, 0.5), source.corner)) < 0 ? -1 : 1;
  // Culling and regions see the source grown by the decorrelation offset, on
  // which every effective sample lies.
  out.grown = h == 0 ? source
                     : Patch{source.at(-h, -h),
                             {source.u[0] * (1 + 2 * h), source.u[1] * (1 + 2 * h), source.u[2] * (1 + 2 * h)},
                             {source.v[0] * (1 + 2 * h), source.v[1] * (1 + 2 * h), source.v[2] * (1 + 2 * h)}};
  const Patch& grown = out.grown;
  c.scale = std::max(patch_scale(grown, receiver, points), 1e-300);
  c.slab_margin = 1e-9 * c.scale * std::sqrt(c.nss);

  // Per-triangle setup (sequential: cheap next to the fragments).
  const Shaft shaft = make_shaft(grown, receiver, points);
  for (size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
    const auto& t = mesh.triangles[ti];
    Job j;
    j.v = {mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]};
    if (geom::collinear(j.v[0], j.v[1], j.v[2])) {
      ++st.culled_degenerate;
      continue;
    }
    if (options.shaft_culling && outside_shaft(shaft, j.v)) {
      ++st.culled_shaft;
      continue;
    }
    if (options.backface_culling && front_facing_for_source(grown, j.v, 1e-9 * c.scale)) {
      ++st.culled_backface;
      continue;
    }
    j.region =
        influence_region(grown, receiver, width, height, points, j.v, options.bound == RegionBound::kHullOneSided);
    if (j.region.empty) {
      ++st.culled_shaft;  // the region misses the receiver: outside the shaft too
      continue;
    }
    if (j.region.unbounded) ++st.unbounded_regions;
    j.plane.set(j.v[0], j.v[1], j.v[2]);
    for (int k = 0; k < 3; ++k) j.hv[size_t(k)] = c.height(j.v[size_t(k)]);
    j.hv_min = std::min({j.hv[0], j.hv[1], j.hv[2]}), j.hv_max = std::max({j.hv[0], j.hv[1], j.hv[2]});
    if (options.method == BitmaskMethod::kExact && !c.decorrelate) {
      const double bnd = j.plane.bound(c.cmax_from(j.v[0]));
      int side = 2;
      for (size_t i = 0; i < N && side != 0; ++i) {
        const double d = j.plane.value(c.S[i]);
        const int s = d > bnd ? 1 : d < -bnd ? -1 : 0;
        side = side == 2 ? s : side == s ? s : 0;
      }
      j.uniform_side = side;
      if (side == 0) {  // mixed or uncertain: exact side per sample
        j.pos.assign(size_t(c.words), 0), j.neg.assign(size_t(c.words), 0), j.zero.assign(size_t(c.words), 0);
        for (size_t i = 0; i < N; ++i) {
          const int s = j.plane.sign(c.S[i], bnd, out.setup_fallbacks);
          set_bit((s > 0 ? j.pos : s < 0 ? j.neg : j.zero).data(), i);
        }
      }
    }
    out.jobs.push_back(std::move(j));
    out.job_triangle.push_back(uint32_t(ti));
  }
  st.processed_triangles = out.jobs.size();

  if (options.method == BitmaskMethod::kHough) {
    out.table = std::make_unique<HoughTable>(samples, options.hough_theta, options.hough_r);
    c.table = out.table.get();
    c.band_wlo.fill(c.words), c.band_whi.fill(-1);
    for (size_t i = 0; i < N; ++i) {
      const int b = std::min(Context::kBands - 1, int(samples[i][1] * Context::kBands));
      c.band_wlo[size_t(b)] = std::min(c.band_wlo[size_t(b)], int(i >> 6));
      c.band_whi[size_t(b)] = std::max(c.band_whi[size_t(b)], int(i >> 6));
    }
    for (Job& j : out.jobs)
      for (int k = 0; k < 3; ++k) j.qv[size_t(k)] = dot(sub(j.v[size_t(k)], source.corner), c.wv);
  } else {
    build_cells(c);
  }
  return geom::Status::ok();
}

}  // namespace detail

geom::Result<HiddenMap> compute_hidden_samples(const geom::Mesh& mesh, const Patch& source,
                                               std::span<const SourceSample> samples, const Patch& receiver, int width,
                                               int height, const VisibilityOptions& options,
                                               VisibilityStats* stats_out) {
  detail::Prepared prep;
  if (geom::Status s = detail::prepare(mesh, source, samples, receiver, width, height, options, prep); !s) return s;
  const detail::Context& c = prep.c;
  VisibilityStats st = prep.st;
  HiddenMap map;
  map.width = width, map.height = height, map.num_samples = int(c.N), map.words = c.words;
  map.bits.assign(size_t(width) * height * map.words, 0);

  const int band = std::max(1, options.band_rows);
  const int nbands = (height + band - 1) / band;
  std::vector<detail::BandStats> bstats(static_cast<size_t>(nbands));
  auto run_band = [&](int bi) {
    detail::BandStats& bs = bstats[size_t(bi)];
    const int y0 = bi * band, y1 = std::min(height, y0 + band);
    for (const detail::Job& j : prep.jobs) {
      if (j.region.ymax < y0 + 0.5 - 1 || j.region.ymin > y1 - 0.5 + 1) continue;
      for (int y = y0; y < y1; ++y) {
        int xa, xb;
        detail::region_row(j.region, options.bound, y, width, xa, xb);
        if (xa > xb) continue;
        bs.region_texels += uint64_t(xb - xa + 1);
        if (options.method == BitmaskMethod::kExact) detail::exact_row(c, j, y, xa, xb, map, bs);
        else detail::hough_row(c, j, y, xa, xb, map, bs);
      }
    }
  };
  // Groups of bands in parallel; between groups, progress and cancellation from this thread.
  const int group = 16;
  for (int g0 = 0; g0 < nbands; g0 += group) {
    if (options.progress) {
      if (options.progress->cancelled()) return geom::Status(geom::Error::kCancelled, "visibility cancelled");
      options.progress->report(double(g0) / nbands, "visibility");
    }
    tbb::parallel_for(g0, std::min(nbands, g0 + group), run_band);
  }
  if (options.progress) options.progress->report(1.0, "visibility");
  st.exact_fallbacks = prep.setup_fallbacks;
  for (const detail::BandStats& b : bstats) {
    st.region_texels += b.region_texels;
    st.early_out_fragments += b.early_out_fragments;
    st.fragments += b.fragments;
    st.exact_fallbacks += b.exact_fallbacks;
    st.backprojection_misses += b.backprojection_misses;
    st.slab_fragments += b.fast_fragments;
  }
  for (uint64_t w : map.bits) st.hidden_bits += uint64_t(std::popcount(w));
  // No bit beyond the last sample: the padding of each texel's last word stays clear.
  if (c.N % 64 != 0)
    for (size_t t = 0; t < size_t(width) * size_t(height); ++t)
      VISCELL_CHECK_EQ(map.bits[t * size_t(map.words) + size_t(map.words - 1)] >> (c.N % 64), uint64_t(0));
  if (stats_out) *stats_out = st;
  return map;
}

uint64_t estimate_visibility_bytes(int width, int height, size_t samples, const VisibilityOptions& options) {
  const uint64_t words = (samples + 63) / 64, texels = uint64_t(width) * uint64_t(height);
  const uint64_t table = options.method == BitmaskMethod::kHough
                             ? uint64_t(options.hough_theta) * uint64_t(options.hough_r) * words * 8
                             : 0;
  return texels * words * 8 * 2 + samples * 64 + table;
}

}  // namespace vis

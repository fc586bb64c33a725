// The gpu rules of the slicemap voxelization: each triangle's snapped
// fixed-point fragments and conservative fragments (vis/raster.h), local
// slicing's depth range per column, and the gpu pass over a tile.
// Based on: thesis ch. 7 §3.2, §3.3, §3.5 (rasterization in the grid, local
// slicing, conservative voxelization); the llvmpipe rules share the pass.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "slicemap_internal.h"

namespace vis::detail::slicemap {
namespace {

// Cell containing t (surface): floor(t), t = N -> N-1; outside [0, N] -> -1.
inline int64_t surface_cell(double t, int n) {
  if (!(t >= 0.0) || !(t <= double(n))) return -1;
  const int64_t k = int64_t(std::floor(t));
  return k >= n ? n - 1 : k;
}

// Calls fn(x, y, t) for each gpu fragment of triangle t in the tile (the
// llvmpipe rules: its coverage and its binary32 plane).
template <class Fn>
inline void gpu_fragments(const Job& job, const Tile& tile, uint32_t t, Fn&& fn) {
  TriangleSetup s;
  if (job.opt.rules == RasterRules::kLlvmpipe) {
    LlvmpipePlane p;
    if (setup_triangle_llvmpipe(tri_grid(job, t), s, p) != SetupResult::kOk) return;
    for_each_covered_pixel(s, tile.x0, tile.x1, tile.y0, tile.y1,
                           [&](int x, int y) { fn(x, y, job.slice32(p.at(x, y))); });
    return;
  }
  if (setup_triangle(tri_grid(job, t), s) != SetupResult::kOk) return;
  for_each_covered_pixel(s, tile.x0, tile.x1, tile.y0, tile.y1,
                         [&](int x, int y) { fn(x, y, job.slice(depth_at_pixel(s, x, y))); });
}

template <class Fn>
inline void gpu_conservative(const Job& job, const Tile& tile, uint32_t t, Fn&& fn) {
  if (!job.persp) {
    conservative_rasterize(tri_grid(job, t), tile.x0, tile.x1, tile.y0, tile.y1, fn);
    return;
  }
  // The slice coordinate decreases with q = 1/depth: the interval flips.
  conservative_rasterize(tri_grid(job, t), tile.x0, tile.x1, tile.y0, tile.y1,
                         [&](int x, int y, double lo, double hi) { fn(x, y, job.slice(hi), job.slice(lo)); });
}

// Local slicing: near / far per column from the fragments the mode produces,
// stored in `out`; lnear and lscale map a depth to the column's slices.
void local_depths(const Job& job, const Tile& tile, const uint32_t* ids, size_t count, Slicemap& out,
                  std::vector<double>& lnear, std::vector<double>& lscale) {
  const VoxelMode mode = job.opt.mode;
  const int n = job.N;
  const bool cons = is_conservative(mode);
  const size_t ncols = size_t(tile.tw) * (tile.y1 - tile.y0 + 1);
  std::vector<double> lfar;
  lnear.assign(ncols, std::numeric_limits<double>::infinity());
  lfar.assign(ncols, -std::numeric_limits<double>::infinity());
  auto widen = [&](int x, int y, double lo, double hi) {
    const size_t c = tile.local(x, y);
    lnear[c] = std::min(lnear[c], lo);
    lfar[c] = std::max(lfar[c], hi);
  };
  for (size_t q = 0; q < count; ++q) {
    if (mode != VoxelMode::kConservativeSurface)
      gpu_fragments(job, tile, ids[q], [&](int x, int y, double t) {
        if (std::isfinite(t)) widen(x, y, t, t);
      });
    if (cons)
      gpu_conservative(job, tile, ids[q], [&](int x, int y, double lo, double hi) {
        if (std::isfinite(lo) && std::isfinite(hi)) widen(x, y, lo, hi);
      });
  }
  lscale.assign(ncols, 0.0);
  for (int y = tile.y0; y <= tile.y1; ++y)
    for (int x = tile.x0; x <= tile.x1; ++x) {
      const size_t c = tile.local(x, y);
      if (!(lnear[c] <= lfar[c])) continue;
      const size_t g = size_t(y) * job.W + x;
      out.near_depth()[g] = lnear[c];
      out.far_depth()[g] = lfar[c];
      // llvmpipe rules: the binary32 arithmetic of libvis/gl's local pass (near, far and t are binary32 there).
      if (job.opt.rules == RasterRules::kLlvmpipe)
        lscale[c] = lfar[c] > lnear[c] ? double(float(n) / (float(lfar[c]) - float(lnear[c]))) : 0.0;
      else lscale[c] = lfar[c] > lnear[c] ? double(n) / (lfar[c] - lnear[c]) : 0.0;
    }
}

}  // namespace

void rasterize_gpu(const Job& job, Tile& tile, const uint32_t* ids, size_t count, Slicemap& out, TileCounts& tc) {
  const VoxelMode mode = job.opt.mode;
  const int n = job.N;
  const bool local = job.opt.slicing == Slicing::kLocal;
  const bool cons = is_conservative(mode);
  const bool solid = needs_solid(mode);
  const bool cons_separate = separate_conservative(mode);
  std::vector<double> lnear, lscale;
  if (local) local_depths(job, tile, ids, count, out, lnear, lscale);
  const bool binary32 = job.opt.rules == RasterRules::kLlvmpipe;
  auto to_local = [&](int x, int y, double t) {
    const size_t c = tile.local(x, y);
    if (binary32) return double((float(t) - float(lnear[c])) * float(lscale[c]));
    return (t - lnear[c]) * lscale[c];
  };

  for_each_triangle(job, ids, count, [&](uint32_t id) {
    if (mode == VoxelMode::kSurface || solid)
      gpu_fragments(job, tile, id, [&](int x, int y, double t) {
        ++tc.fragments;
        tile.touched[tile.local(x, y)] = 1;
        if (local) t = to_local(x, y, t);
        uint64_t* col = tile.col(x, y);
        if (solid) {
          const int64_t m = prefix_count(t, n);
          if (m >= 0) toggle_prefix(col, m);
        } else {
          const int64_t k = surface_cell(t, n);
          if (k >= 0) set_bit(col, k);
        }
      });
    if (cons)
      gpu_conservative(job, tile, id, [&](int x, int y, double lo, double hi) {
        if (local) lo = to_local(x, y, lo), hi = to_local(x, y, hi);
        add_conservative(job, tile, tc, cons_separate, x, y, lo, hi);
      });
  });
}

}  // namespace vis::detail::slicemap

// Exact conservative rasterization for the slicemap voxelization: the pixels
// whose closed square meets the closed triangle (exact, zero area included)
// with a widened double depth interval each, and its pass over a tile.
// Based on: thesis ch. 7 §3.5 (conservative voxelization), decided exactly.
#include <algorithm>
#include <cmath>

#include "slicemap_internal.h"

namespace vis::detail::slicemap {
namespace {

// Exact conservative coverage: closed pixel square meets the closed triangle.
template <class Fn>
inline void exact_conservative(const Job& job, const Tile& tile, uint32_t t, Fn&& fn) {
  const ExactTri e = exact_tri(job, t);
  double umin = e.p[0][0], umax = umin, vmin = e.p[0][1], vmax = vmin, zmin = e.g[0][2], zmax = zmin;
  double gumin = e.g[0][0], gumax = gumin, gvmin = e.g[0][1], gvmax = gvmin;
  for (int i = 0; i < 3; ++i) {
    umin = std::min(umin, e.p[i][0]), umax = std::max(umax, e.p[i][0]);
    vmin = std::min(vmin, e.p[i][1]), vmax = std::max(vmax, e.p[i][1]);
    gumin = std::min(gumin, e.g[i][0]), gumax = std::max(gumax, e.g[i][0]);
    gvmin = std::min(gvmin, e.g[i][1]), gvmax = std::max(gvmax, e.g[i][1]);
    zmin = std::min(zmin, e.g[i][2]), zmax = std::max(zmax, e.g[i][2]);
  }
  const auto [x0, x1, y0, y1] = pixel_window(tile, gumin, gumax, gvmin, gvmax, 2);
  if (x0 > x1 || y0 > y1) return;
  const ApproxPlane pl = approx_plane(e.g);
  const ExactAxis& au = job.ax[0];
  const ExactAxis& av = job.ax[1];
  // Zero area: the segment between the farthest pair (or a point).
  int sa = 0, sb = 1;
  if (e.orientation == 0) {
    double best = -1;
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j) {
        const double d = std::fabs(e.p[j][0] - e.p[i][0]) + std::fabs(e.p[j][1] - e.p[i][1]);
        if (d > best) best = d, sa = i, sb = j;
      }
  }
  const bool point = e.orientation == 0 && e.p[sa][0] == e.p[sb][0] && e.p[sa][1] == e.p[sb][1];
  for (int64_t y = y0; y <= y1; ++y)
    for (int64_t x = x0; x <= x1; ++x) {
      // Closed boxes overlap.
      if (compare_at(umax, au, 2 * x) < 0 || compare_at(umin, au, 2 * x + 2) > 0 || compare_at(vmax, av, 2 * y) < 0 ||
          compare_at(vmin, av, 2 * y + 2) > 0)
        continue;
      bool in = true;
      if (e.orientation != 0) {
        for (int i = 0; i < 3 && in; ++i) {
          const Vec3d& a = e.p[i];
          const Vec3d& b = e.p[(i + 1) % 3];
          const int64_t hx = 2 * x + ((b[1] < a[1]) ? 2 : 0);  // gradient a > 0 -> right corner
          const int64_t hy = 2 * y + ((b[0] > a[0]) ? 2 : 0);  // gradient b > 0 -> lower corner
          in = orient2d_at({a[0], a[1]}, {b[0], b[1]}, au, hx, av, hy) >= 0;
        }
      } else if (!point) {
        int lo = 1, hi = -1;
        for (int k = 0; k < 4; ++k) {
          const int s = orient2d_at({e.p[sa][0], e.p[sa][1]}, {e.p[sb][0], e.p[sb][1]}, au, 2 * x + 2 * (k & 1), av,
                                    2 * y + 2 * (k >> 1));
          lo = std::min(lo, s);
          hi = std::max(hi, s);
        }
        in = lo <= 0 && hi >= 0;
      }
      if (!in) continue;
      double lo = zmin, hi = zmax;
      if (pl.ok) {
        const double fx = double(x), fy = double(y);
        const double z[4] = {pl.at(fx, fy), pl.at(fx + 1, fy), pl.at(fx, fy + 1), pl.at(fx + 1, fy + 1)};
        lo = std::max(zmin, std::min({z[0], z[1], z[2], z[3]}));
        hi = std::min(zmax, std::max({z[0], z[1], z[2], z[3]}));
        if (lo > hi) std::swap(lo, hi);
      }
      lo -= 1e-9 * (1 + std::fabs(lo));
      hi += 1e-9 * (1 + std::fabs(hi));
      fn(int(x), int(y), lo, hi);
    }
}

}  // namespace

void rasterize_exact_conservative(const Job& job, Tile& tile, const uint32_t* ids, size_t count, TileCounts& tc) {
  const bool separate = separate_conservative(job.opt.mode);
  for_each_triangle(job, ids, count, [&](uint32_t id) {
    exact_conservative(job, tile, id, [&](int x, int y, double lo, double hi) {
      add_conservative(job, tile, tc, separate, x, y, lo, hi);
    });
  });
}

}  // namespace vis::detail::slicemap

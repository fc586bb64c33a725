// Per-point queries on a slicemap: inside, the first crossing along a
// segment (grid walk with back-integration to the voxel boundary), and the
// filled cells between a point and the light (transmittance).
// Based on: thesis ch. 8 §1 (s mod 2^i and the logarithmic bit count),
// §5 (particle collision, back-integration); Amanatides & Woo 1987 (the walk).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

#include "slicemap_internal.h"
#include "vis/slicemap_ops.h"

namespace vis {

using detail::slicemap::popcount64;

namespace {

bool cell_set(const Slicemap& s, const std::array<int, 3>& ijk) {
  const std::array<int, 3>& r = s.grid().res;
  for (int a = 0; a < 3; ++a)
    if (ijk[a] < 0 || ijk[a] >= r[a]) return false;
  return s.voxel(ijk[0], ijk[1], ijk[2]);
}

}  // namespace

namespace {
// A perspective grid's slice coordinate of the eye plane (c_z = 0): points at or behind it are not in any column.
bool behind_eye(const GridSpec& g, const geom::Vec3d& q) {
  return g.perspective && q[2] <= -g.near * (double(g.res[2]) / (g.far - g.near));
}
}  // namespace

bool inside(const Slicemap& s, const geom::Vec3d& p) {
  const GridSpec& g = s.grid();
  const geom::Vec3d q = g.to_grid_space(p);  // (u, v, slice)
  if (behind_eye(g, q)) return false;
  const int u = int(std::floor(q[0])), v = int(std::floor(q[1]));
  if (!(q[0] >= 0 && q[1] >= 0 && u < s.width() && v < s.height())) return false;
  double t = q[2];
  if (s.slicing() == Slicing::kLocal) {
    const size_t c = size_t(v) * s.width() + u;
    const double n = s.near_depth()[c], f = s.far_depth()[c];
    if (!(n == n)) return false;
    t = f > n ? (t - n) * (s.depth() / (f - n)) : (t == n ? 0.0 : -1.0);
  }
  if (!(t >= 0 && t < s.depth())) return false;
  return s.cell(u, v, int(std::floor(t)));
}

geom::Result<SegmentCrossing> first_crossing(const Slicemap& s, const geom::Vec3d& a, const geom::Vec3d& b) {
  const GridSpec& g = s.grid();
  if (g.perspective || s.slicing() != Slicing::kUniform)
    return geom::Status(geom::Error::kUnsupported, "segment queries need an orthographic grid with uniform slicing");
  // World index space: x_a = (p_a − min_a) / h_a, voxel i spans [i, i + 1).
  geom::Vec3d A, B, d;
  for (int k = 0; k < 3; ++k) {
    const double h = g.cell_size(k);
    A[k] = (a[k] - g.min[k]) / h;
    B[k] = (b[k] - g.min[k]) / h;
    d[k] = B[k] - A[k];
  }
  SegmentCrossing out;
  // The part of the segment inside the grid box, t in [t0, t1].
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0) {
      if (A[k] < 0 || A[k] >= g.res[k]) t0 = 2;  // parallel and outside
      continue;
    }
    double lo = (0 - A[k]) / d[k], hi = (g.res[k] - A[k]) / d[k];
    if (lo > hi) std::swap(lo, hi);
    t0 = std::max(t0, lo);
    t1 = std::min(t1, hi);
  }
  std::array<int, 3> cur;
  for (int k = 0; k < 3; ++k) cur[k] = int(std::floor(A[k]));
  out.start_inside = cell_set(s, cur);
  auto finish = [&](double t, const std::array<int, 3>& voxel) {
    out.hit = true;
    out.t = t;
    out.voxel = voxel;
    for (int k = 0; k < 3; ++k) out.point[k] = a[k] + t * (b[k] - a[k]);
    return out;
  };
  if (t0 > t1) return out;  // the segment misses the grid: nothing to cross (a outside, so empty)
  double t = t0;
  if (t0 > 0) {  // a outside the grid: enter at t0, in the voxel there (clamped onto the entry face)
    for (int k = 0; k < 3; ++k) cur[k] = std::clamp(int(std::floor(A[k] + t0 * d[k])), 0, g.res[k] - 1);
    if (cell_set(s, cur)) return finish(t0, cur);
  }
  int step[3];
  double tmax[3], tdelta[3];
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 0) {
      step[k] = 1;
      tmax[k] = (cur[k] + 1 - A[k]) / d[k];
      tdelta[k] = 1 / d[k];
    } else if (d[k] < 0) {
      step[k] = -1;
      tmax[k] = (cur[k] - A[k]) / d[k];
      tdelta[k] = -1 / d[k];
    } else {
      step[k] = 0;
      tmax[k] = tdelta[k] = std::numeric_limits<double>::infinity();
    }
  }
  for (;;) {
    const int k = tmax[0] <= tmax[1] && tmax[0] <= tmax[2] ? 0 : (tmax[1] <= tmax[2] ? 1 : 2);
    t = tmax[k];
    if (t > 1) return out;
    cur[k] += step[k];
    tmax[k] += tdelta[k];
    if (cur[k] < 0 || cur[k] >= g.res[k]) {  // leaving the grid: into empty space
      if (out.start_inside) return finish(t, cur);
      return out;
    }
    if (cell_set(s, cur) != out.start_inside) return finish(t, cur);
  }
}

namespace {
int filled_cells_before_q(const Slicemap& s, const geom::Vec3d& q) {
  const GridSpec& g = s.grid();
  if (behind_eye(g, q)) return 0;
  const int u = int(std::floor(q[0])), v = int(std::floor(q[1]));
  if (!(q[0] >= 0 && q[1] >= 0 && u < s.width() && v < s.height())) return 0;
  const int N = s.depth();
  double t = q[2];
  if (s.slicing() == Slicing::kLocal) {
    const size_t c = size_t(v) * s.width() + u;
    const double n = s.near_depth()[c], f = s.far_depth()[c];
    if (!(n == n) || t <= n) return 0;  // empty column, or the point before every fragment: fully lit
    t = f > n ? (t - n) * (N / (f - n)) : double(N);
  }
  if (!(t > 0)) return 0;
  const int cell = t >= N ? N : int(std::floor(t));  // the point's cell; all cells past the far end
  // s mod 2^cell: the bits below the point's cell, counted by the log-time popcount.
  const uint64_t* col = s.column(u, v);
  int count = 0;
  for (int w = 0; w < cell / 64; ++w) count += int(popcount64(col[w]));
  if (cell & 63) count += int(popcount64(col[cell / 64] & ((uint64_t(1) << (cell & 63)) - 1)));
  return count;
}
}  // namespace

int filled_cells_before(const Slicemap& s, const geom::Vec3d& p) {
  return filled_cells_before_q(s, s.grid().to_grid_space(p));
}

std::vector<int> filled_cells_before(const Slicemap& s, const std::vector<geom::Vec3d>& points) {
  const GridSpec& g = s.grid();
  const PerspectiveFrame f = g.perspective ? g.frame() : PerspectiveFrame{};
  std::vector<int> out(points.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) out[i] = filled_cells_before_q(s, g.to_grid_space(points[i], f));
  });
  return out;
}

}  // namespace vis

#pragma once
// Naive references for vis/slicemap_ops.h: one voxel at a time through
// Slicemap::voxel, with the definitions written out (sums of 8 voxels,
// every voxel of a kernel, the first voxel box a segment enters).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "vis/slicemap.h"

namespace brute {

inline bool voxel_or_empty(const vis::Slicemap& s, int i, int j, int k) {
  const auto& r = s.grid().res;
  if (i < 0 || j < 0 || k < 0 || i >= r[0] || j >= r[1] || k >= r[2]) return false;
  return s.voxel(i, j, k);
}

/// d(i, j, k) = Σ v(2i + l, 2j + m, 2k + n), C order, shape ceil(res / 2).
inline std::vector<uint8_t> density(const vis::Slicemap& s) {
  const auto& r = s.grid().res;
  const int a = (r[0] + 1) / 2, b = (r[1] + 1) / 2, c = (r[2] + 1) / 2;
  std::vector<uint8_t> out(static_cast<size_t>(a) * b * c);
  for (int i = 0; i < a; ++i)
    for (int j = 0; j < b; ++j)
      for (int k = 0; k < c; ++k) {
        int sum = 0;
        for (int l = 0; l < 2; ++l)
          for (int m = 0; m < 2; ++m)
            for (int n = 0; n < 2; ++n) sum += voxel_or_empty(s, 2 * i + l, 2 * j + m, 2 * k + n);
        out[(size_t(i) * b + j) * c + k] = uint8_t(sum);
      }
  return out;
}

/// Σ of the voxels of each block of side 2^levels, C order, shape ceil(res / 2^levels).
inline std::vector<uint32_t> box_sum(const vis::Slicemap& s, int levels) {
  const auto& r = s.grid().res;
  const int side = 1 << levels;
  std::array<int, 3> h;
  for (int a = 0; a < 3; ++a) h[a] = (r[a] + side - 1) / side;
  std::vector<uint32_t> out(static_cast<size_t>(h[0]) * h[1] * h[2], 0);
  for (int i = 0; i < r[0]; ++i)
    for (int j = 0; j < r[1]; ++j)
      for (int k = 0; k < r[2]; ++k)
        if (s.voxel(i, j, k)) ++out[(size_t(i / side) * h[1] + j / side) * h[2] + k / side];
  return out;
}

/// Erosion: every voxel within ±r set; dilation: any (outside empty). C order 0/1.
inline std::vector<uint8_t> morphology(const vis::Slicemap& s, bool erode, std::array<int, 3> rad) {
  const auto& r = s.grid().res;
  std::vector<uint8_t> out(static_cast<size_t>(r[0]) * r[1] * r[2]);
  for (int i = 0; i < r[0]; ++i)
    for (int j = 0; j < r[1]; ++j)
      for (int k = 0; k < r[2]; ++k) {
        bool all = true, any = false;
        for (int a = i - rad[0]; a <= i + rad[0]; ++a)
          for (int b = j - rad[1]; b <= j + rad[1]; ++b)
            for (int c = k - rad[2]; c <= k + rad[2]; ++c) {
              const bool v = voxel_or_empty(s, a, b, c);
              all = all && v;
              any = any || v;
            }
        out[(size_t(i) * r[1] + j) * r[2] + k] = erode ? all : any;
      }
  return out;
}

/// The first t in [0, 1] at which segment a→b enters a voxel (or, when a is
/// in a set voxel, leaves the set voxels, including leaving the grid) of the
/// other state than a's: the least entry parameter over all voxel boxes the
/// segment meets. Orthographic grids. Returns +inf when there is none.
inline double first_crossing_t(const vis::Slicemap& s, const geom::Vec3d& a, const geom::Vec3d& b) {
  const vis::GridSpec& g = s.grid();
  geom::Vec3d A, d;
  for (int k = 0; k < 3; ++k) {
    const double h = g.cell_size(k);
    A[k] = (a[k] - g.min[k]) / h;
    d[k] = (b[k] - g.min[k]) / h - A[k];
  }
  auto entry = [&](std::array<double, 3> lo, std::array<double, 3> hi, double* t_exit) {
    double t0 = 0, t1 = 1;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0) {
        if (A[k] < lo[k] || A[k] >= hi[k]) return std::numeric_limits<double>::infinity();
        continue;
      }
      double u = (lo[k] - A[k]) / d[k], v = (hi[k] - A[k]) / d[k];
      if (u > v) std::swap(u, v);
      t0 = std::max(t0, u);
      t1 = std::min(t1, v);
    }
    if (t_exit) *t_exit = t1;
    return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
  };
  const int ai = int(std::floor(A[0])), aj = int(std::floor(A[1])), ak = int(std::floor(A[2]));
  const bool start = voxel_or_empty(s, ai, aj, ak);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < g.res[0]; ++i)
    for (int j = 0; j < g.res[1]; ++j)
      for (int k = 0; k < g.res[2]; ++k) {
        if (s.voxel(i, j, k) == start) continue;
        best = std::min(best, entry({double(i), double(j), double(k)}, {i + 1.0, j + 1.0, k + 1.0}, nullptr));
      }
  if (start) {  // leaving the grid box
    double t_exit = 0;
    if (entry({0, 0, 0}, {double(g.res[0]), double(g.res[1]), double(g.res[2])}, &t_exit) <= 1 && t_exit < 1)
      best = std::min(best, t_exit);
  }
  return best;
}

/// A slicemap with each voxel set with probability `p` (bits past the depth stay 0).
inline vis::Slicemap random_slicemap(const vis::GridSpec& g, double p, uint32_t seed) {
  vis::Slicemap s(g, vis::Slicing::kUniform);
  std::mt19937 rng(seed);
  std::bernoulli_distribution bit(p);
  for (int v = 0; v < s.height(); ++v)
    for (int u = 0; u < s.width(); ++u)
      for (int c = 0; c < s.depth(); ++c)
        if (bit(rng)) s.column(u, v)[c >> 6] |= uint64_t(1) << (c & 63);
  return s;
}

}  // namespace brute

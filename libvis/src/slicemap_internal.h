#pragma once
// Internals shared by the slicemap voxelization files: the job and tile
// records, the column bit helpers the fragment sinks use, the exact rules'
// triangle setup, and the per-tile rasterization passes of each rule set.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "geom/predicates.h"
#include "vis/exact_grid.h"
#include "vis/perspective_camera.h"
#include "vis/slicemap.h"

// One level below vis::detail: bitmask_internal.h already defines a vis::detail::Job.
namespace vis::detail::slicemap {

using geom::Vec3d;

// Portable popcount (the build targets baseline x86-64, where std::popcount
// becomes a libgcc call).
inline uint64_t popcount64(uint64_t x) {
  x = x - ((x >> 1) & 0x5555555555555555ull);
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return (x * 0x0101010101010101ull) >> 56;
}

inline bool is_conservative(VoxelMode m) { return m != VoxelMode::kSurface && m != VoxelMode::kSolid; }
inline bool needs_solid(VoxelMode m) {
  return m == VoxelMode::kSolid || m == VoxelMode::kConservativeSolid || m == VoxelMode::kInterior;
}
// The modes whose conservative bits go to Tile::cons, merged with the solid bits at the end.
inline bool separate_conservative(VoxelMode m) {
  return m == VoxelMode::kConservativeSolid || m == VoxelMode::kInterior;
}

// Toggles bit m-1 (m = number of centres at or before the crossing).
inline void toggle_prefix(uint64_t* col, int64_t m) {
  if (m > 0) col[(m - 1) >> 6] ^= uint64_t(1) << ((m - 1) & 63);
}

inline void set_bit(uint64_t* col, int64_t s) { col[s >> 6] |= uint64_t(1) << (s & 63); }

// Sets bits lo..hi (inclusive).
inline void set_range(uint64_t* col, int64_t lo, int64_t hi) {
  for (int64_t w = lo >> 6; w <= hi >> 6; ++w) {
    const int64_t a = std::max(lo, w * 64) - w * 64, b = std::min(hi, w * 64 + 63) - w * 64;
    const uint64_t mask = (b == 63 ? ~uint64_t(0) : ((uint64_t(1) << (b + 1)) - 1)) & ~((uint64_t(1) << a) - 1);
    col[w] |= mask;
  }
}

// m = #{k in [0, N) : k + 0.5 <= t} = clamp(floor(t + 0.5), 0, N); NaN -> -1 (skip).
inline int64_t prefix_count(double t, int n) {
  const double f = std::floor(t + 0.5);
  if (!(f == f)) return -1;
  if (f <= 0) return 0;
  if (f >= double(n)) return n;
  return int64_t(f);
}

// Conservative cell range of [lo, hi]; false when outside the column.
inline bool cell_range(double lo, double hi, int n, int64_t& a, int64_t& b) {
  if (!(hi >= 0.0) || !(lo <= double(n))) return false;
  a = lo <= 0 ? 0 : std::min<int64_t>(int64_t(std::floor(lo)), n - 1);
  b = hi >= double(n) ? n - 1 : std::min<int64_t>(int64_t(std::floor(hi)), n - 1);
  return a <= b;
}

// Everything a tile task reads.
struct Job {
  const GridSpec* grid = nullptr;
  VoxelizeOptions opt;
  int W = 0, H = 0, N = 0, words = 0, T = 0, tiles_x = 0, tiles_y = 0;
  const geom::Mesh* mesh = nullptr;
  std::vector<Vec3d> g;  // grid-space (u, v, w) per vertex; perspective: (px, py, q), NaN behind the clip plane
  std::vector<Vec3d> p;  // world (u, v, w) per vertex (exact rules)
  ExactAxis ax[3];
  // Perspective grids.
  bool persp = false;
  PerspectiveCamera cam;
  ExactCamera ecam;
  std::vector<Vec3d> c;                            // camera coordinates per vertex
  uint32_t nt = 0;                                 // mesh triangles; ids >= nt are clipped pieces (gpu rules)
  std::vector<std::array<Vec3d, 3>> extra;         // clipped pieces, projected
  std::vector<uint32_t> clipped;                   // sorted ids of the triangles crossing the clip plane
  std::vector<std::array<double, 4>> clipped_box;  // their projected pixel bounds (exact rules)
  // Slice coordinate of a fragment's depth attribute.
  double slice(double d) const { return persp ? cam.slice_of(d) : d; }
  // The same from a binary32 attribute in binary32, as libvis/gl's shader
  // computes it (llvmpipe rules): (1/q − near) · N/(far − near).
  double slice32(float a) const { return persp ? cam.slice_of_binary32(a) : a; }
};

// Per-tile counters, summed at the end (integers: order-independent).
struct TileCounts {
  uint64_t fragments = 0, cons_fragments = 0, fallbacks = 0, occupied = 0, set = 0;
};

// A tile of columns. Fragments go to a cache-resident scratch copy of the
// tile's columns, written out once at the end: the slicemap's pages are only
// written (never read first), and only for tiles with fragments.
struct Tile {
  int x0, y0, x1, y1, tw;  // inclusive pixel rectangle, width
  uint64_t* bits;          // the slicemap's words
  int W, words;
  std::vector<uint8_t> touched;
  std::vector<uint64_t> scratch;  // the tile's columns, (y - y0) * tw + (x - x0)
  std::vector<uint64_t> cons;     // conservative bits of the tile's columns (conservative-solid, interior)
  uint64_t* col(int x, int y) { return scratch.data() + local(x, y) * words; }
  size_t local(int x, int y) const { return size_t(y - y0) * tw + (x - x0); }
};

inline std::array<Vec3d, 3> tri_grid(const Job& job, uint32_t t) {
  if (t >= job.nt) return job.extra[t - job.nt];
  const auto& tri = job.mesh->triangles[t];
  return {job.g[tri[0]], job.g[tri[1]], job.g[tri[2]]};
}

// Calls fn(id) for the tile's triangles in order. They are scattered in the
// mesh: fetch ahead. (The prefetches stay in the loop that does the work: GCC
// 12 deletes the calls of a helper that only prefetches, finding it pure.)
template <class Fn>
inline void for_each_triangle(const Job& job, const uint32_t* ids, size_t count, Fn&& fn) {
  for (size_t q = 0; q < count; ++q) {
    if (q + 8 < count && ids[q + 8] < job.nt) __builtin_prefetch(&job.mesh->triangles[ids[q + 8]]);
    if (q + 4 < count && ids[q + 4] < job.nt) {
      const auto& ahead = job.mesh->triangles[ids[q + 4]];
      for (uint32_t vi : ahead) __builtin_prefetch(&job.g[vi]);
    }
    fn(ids[q]);
  }
}

// The sink of a conservative fragment: the cells of [lo, hi] (slice units of
// the column) in the tile's column or, kept apart, in its conservative bits.
inline void add_conservative(const Job& job, Tile& tile, TileCounts& tc, bool separate, int x, int y, double lo,
                             double hi) {
  ++tc.cons_fragments;
  const size_t c = tile.local(x, y);
  tile.touched[c] = 1;
  int64_t a, b;
  if (!cell_range(lo, hi, job.N, a, b)) return;
  set_range(separate ? tile.cons.data() + c * job.words : tile.col(x, y), a, b);
}

// --- exact rules: shared by the fragments and the conservative coverage -----

// The tile's pixels near a grid-space box [umin, umax] × [vmin, vmax]:
// `before` pixels of slack below, one above (the exact tests decide), the box
// first clamped to ±4·kMaxViewportSide (no integer overflow).
struct PixelWindow {
  int64_t x0, x1, y0, y1;
};
inline PixelWindow pixel_window(const Tile& tile, double umin, double umax, double vmin, double vmax, int before) {
  const double lim = double(kMaxViewportSide) * 4;
  return {std::max<int64_t>(tile.x0, int64_t(std::floor(std::max(umin, -lim))) - before),
          std::min<int64_t>(tile.x1, int64_t(std::ceil(std::min(umax, lim))) + 1),
          std::max<int64_t>(tile.y0, int64_t(std::floor(std::max(vmin, -lim))) - before),
          std::min<int64_t>(tile.y1, int64_t(std::ceil(std::min(vmax, lim))) + 1)};
}

struct ExactTri {
  std::array<Vec3d, 3> p;  // world (u, v, w), positive orientation in (u, v)
  std::array<Vec3d, 3> g;  // grid space, same order
  std::array<bool, 3> top_left;
  int orientation;  // exact sign in the input order
};

inline ExactTri exact_tri(const Job& job, uint32_t t) {
  const auto& tri = job.mesh->triangles[t];
  ExactTri e;
  for (int i = 0; i < 3; ++i) {
    e.p[i] = job.p[tri[i]];
    e.g[i] = job.g[tri[i]];
  }
  e.orientation = geom::orient2d({e.p[0][0], e.p[0][1]}, {e.p[1][0], e.p[1][1]}, {e.p[2][0], e.p[2][1]});
  if (e.orientation < 0) {
    std::swap(e.p[1], e.p[2]);
    std::swap(e.g[1], e.g[2]);
  }
  for (int i = 0; i < 3; ++i) {
    const Vec3d& a = e.p[i];
    const Vec3d& b = e.p[(i + 1) % 3];
    // Inward gradient (−(vb − va), ub − ua): top-left iff vb < va, or vb == va and ub > ua.
    e.top_left[i] = b[1] < a[1] || (b[1] == a[1] && b[0] > a[0]);
  }
  return e;
}

// Approximate depth plane in grid space (first guesses only).
struct ApproxPlane {
  double x0, y0, z0, gx, gy;
  bool ok;
  double at(double x, double y) const { return z0 + gx * (x - x0) + gy * (y - y0); }
};
inline ApproxPlane approx_plane(const std::array<Vec3d, 3>& g) {
  const double dx1 = g[1][0] - g[0][0], dy1 = g[1][1] - g[0][1], dz1 = g[1][2] - g[0][2];
  const double dx2 = g[2][0] - g[0][0], dy2 = g[2][1] - g[0][1], dz2 = g[2][2] - g[0][2];
  const double D = dx1 * dy2 - dx2 * dy1;
  ApproxPlane p{g[0][0], g[0][1], g[0][2], 0, 0, D != 0 && std::isfinite(D)};
  if (p.ok) {
    p.gx = (dz1 * dy2 - dz2 * dy1) / D;
    p.gy = (dx1 * dz2 - dx2 * dz1) / D;
    if (!std::isfinite(p.gx) || !std::isfinite(p.gy)) p.ok = false;
  }
  return p;
}

// --- the per-tile passes: each rasterizes the tile's triangles `ids` into
// its scratch columns (marking them touched), with its kernels inlined ----

// gpu rules, every mode; local slicing first sets out's near / far depths.
void rasterize_gpu(const Job& job, Tile& tile, const uint32_t* ids, size_t count, Slicemap& out, TileCounts& tc);
// exact rules, the fragments of surface and the solid modes.
void rasterize_exact(const Job& job, Tile& tile, const uint32_t* ids, size_t count, TileCounts& tc);
// exact rules, the conservative fragments (orthographic grids).
void rasterize_exact_conservative(const Job& job, Tile& tile, const uint32_t* ids, size_t count, TileCounts& tc);

// One tile: the passes, the solid fill, the conservative merge, the write-out.
void run_tile(const Job& job, Tile& tile, const uint32_t* ids, size_t count, Slicemap& out, TileCounts& tc);

}  // namespace vis::detail::slicemap

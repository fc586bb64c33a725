// Slicemap voxelization: binning into tiles, per-tile rasterization with the
// gpu or exact rules, prefix-XOR solid filling, conservative modes, local slicing.
// Based on: thesis ch. 7 §3.1–3.6 (grid encoding, uniform vs local slicing,
// solid voxelization by XOR, conservative voxelization, grid resolution).
#include "vis/slicemap.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <optional>

#include <sys/mman.h>
#include <tbb/enumerable_thread_specific.h>

#include "geom/predicates.h"
#include "vis/exact_grid.h"
#include "vis/perspective_camera.h"

namespace vis {
namespace {
// Portable popcount (the build targets baseline x86-64, where std::popcount
// becomes a libgcc call).
inline uint64_t popcount64(uint64_t x) {
  x = x - ((x >> 1) & 0x5555555555555555ull);
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return (x * 0x0101010101010101ull) >> 56;
}
}  // namespace

void detail::BitsDeleter::operator()(uint64_t* p) const {
  if (length > 0) munmap(base, length);
  else std::free(p);
}

Slicemap::Slicemap(const GridSpec& grid, Slicing slicing)
    : grid_(grid), slicing_(slicing), width_(grid.width()), height_(grid.height()), depth_(grid.depth()) {
  words_ = (depth_ + 63) / 64;
  // Fresh anonymous pages read as zero, so columns never written cost
  // nothing; large grids ask for 2 MiB pages (fewer faults when written).
  const size_t bytes = size_t(std::max<uint64_t>(word_count(), 1)) * sizeof(uint64_t);
  constexpr size_t kHuge = size_t(2) << 20;
  if (bytes >= 2 * kHuge) {
    const size_t len = bytes + kHuge;
    void* base = mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (base == MAP_FAILED) throw std::bad_alloc();
    const uintptr_t aligned = (reinterpret_cast<uintptr_t>(base) + kHuge - 1) & ~uintptr_t(kHuge - 1);
    madvise(reinterpret_cast<void*>(aligned), bytes, MADV_HUGEPAGE);
    bits_ = std::unique_ptr<uint64_t[], detail::BitsDeleter>(reinterpret_cast<uint64_t*>(aligned), detail::BitsDeleter{base, len});
  } else {
    bits_.reset(static_cast<uint64_t*>(std::calloc(bytes / sizeof(uint64_t), sizeof(uint64_t))));
    if (!bits_) throw std::bad_alloc();
  }
  if (slicing == Slicing::kLocal) {
    near_.assign(uint64_t(width_) * height_, std::numeric_limits<double>::quiet_NaN());
    far_.assign(uint64_t(width_) * height_, std::numeric_limits<double>::quiet_NaN());
  }
}

bool Slicemap::voxel(int i, int j, int k) const {
  auto im = grid_.to_image(i, j, k);
  return cell(im[0], im[1], im[2]);
}

uint64_t Slicemap::count_set() const {
  const uint64_t n = word_count();
  const uint64_t* b = bits_.get();
  return tbb::parallel_reduce(
      tbb::blocked_range<uint64_t>(0, n, 1 << 16), uint64_t(0),
      [&](const tbb::blocked_range<uint64_t>& r, uint64_t acc) {
        for (uint64_t i = r.begin(); i < r.end(); ++i) acc += popcount64(b[i]);
        return acc;
      },
      [](uint64_t a, uint64_t b2) { return a + b2; });
}

std::vector<uint8_t> Slicemap::to_dense() const {
  const std::array<int, 3> res = grid_.res;
  std::vector<uint8_t> out(static_cast<size_t>(res[0]) * res[1] * res[2]);
  tbb::parallel_for(0, res[0], [&](int i) {
    for (int j = 0; j < res[1]; ++j)
      for (int k = 0; k < res[2]; ++k) out[(size_t(i) * res[1] + j) * res[2] + k] = voxel(i, j, k) ? 1 : 0;
  });
  return out;
}

std::vector<std::vector<uint32_t>> Slicemap::gpu_channels(bool skip_32nd_bit) const {
  const int per = skip_32nd_bit ? 31 : 32;
  const int nch = (depth_ + per - 1) / per;
  const size_t npix = size_t(width_) * height_;
  std::vector<std::vector<uint32_t>> ch(nch, std::vector<uint32_t>(npix, 0));
  tbb::parallel_for(size_t(0), npix, [&](size_t p) {
    const uint64_t* col = bits_.get() + p * words_;
    if (!skip_32nd_bit) {
      for (int c = 0; c < nch; ++c) ch[c][p] = uint32_t(col[c >> 1] >> (32 * (c & 1)));
      return;
    }
    for (int s = 0; s < depth_; ++s)
      if ((col[s >> 6] >> (s & 63)) & 1) ch[s / 31][p] |= uint32_t(1) << (s % 31);
  });
  return ch;
}

namespace {

using geom::Vec2d;
using geom::Vec3d;

bool is_conservative(VoxelMode m) { return m != VoxelMode::kSurface && m != VoxelMode::kSolid; }
bool exact_rules_of(const VoxelizeOptions& o) { return o.rules == RasterRules::kExact; }
bool needs_solid(VoxelMode m) {
  return m == VoxelMode::kSolid || m == VoxelMode::kConservativeSolid || m == VoxelMode::kInterior;
}

int auto_tile_size(int words) {
  int t = 256;
  while (t > 8 && uint64_t(t) * t * words * 8 > (256u << 10)) t /= 2;
  return t;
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

// In place: bit s becomes the XOR of bits s..end of the column.
inline void suffix_xor(uint64_t* col, int words) {
  uint64_t carry = 0;
  for (int w = words - 1; w >= 0; --w) {
    uint64_t x = col[w];
    if (x == 0) {  // most words hold no toggle: the suffix parity passes through
      col[w] = carry;
      continue;
    }
    x ^= x >> 1;
    x ^= x >> 2;
    x ^= x >> 4;
    x ^= x >> 8;
    x ^= x >> 16;
    x ^= x >> 32;
    x ^= carry;
    col[w] = x;
    carry = (x & 1) ? ~uint64_t(0) : 0;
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

// Cell containing t (surface): floor(t), t = N -> N-1; outside [0, N] -> -1.
inline int64_t surface_cell(double t, int n) {
  if (!(t >= 0.0) || !(t <= double(n))) return -1;
  const int64_t k = int64_t(std::floor(t));
  return k >= n ? n - 1 : k;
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
  std::vector<Vec3d> c;                     // camera coordinates per vertex
  uint32_t nt = 0;                          // mesh triangles; ids >= nt are clipped pieces (gpu rules)
  std::vector<std::array<Vec3d, 3>> extra;  // clipped pieces, projected
  std::vector<uint32_t> clipped;            // sorted ids of the triangles crossing the clip plane
  std::vector<std::array<double, 4>> clipped_box;  // their projected pixel bounds (exact rules)
  // Slice coordinate of a fragment's depth attribute.
  double slice(double d) const { return persp ? cam.slice_of(d) : d; }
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

// --- gpu rules ---------------------------------------------------------------

inline std::array<Vec3d, 3> tri_grid(const Job& job, uint32_t t) {
  if (t >= job.nt) return job.extra[t - job.nt];
  const auto& tri = job.mesh->triangles[t];
  return {job.g[tri[0]], job.g[tri[1]], job.g[tri[2]]};
}

// Calls fn(x, y, t) for each gpu fragment of triangle t in the tile.
template <class Fn>
inline void gpu_fragments(const Job& job, const Tile& tile, uint32_t t, Fn&& fn) {
  TriangleSetup s;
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

// --- exact rules -------------------------------------------------------------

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

// Exact sign of edge i's function at the centre of pixel (x, y), with a
// rigorous double filter on the grid-space coordinates first.
inline int exact_edge_sign(const Job& job, const ExactTri& e, int i, int x, int y, double cmag, uint64_t& fallbacks) {
  const Vec3d& a = e.g[i];
  const Vec3d& b = e.g[(i + 1) % 3];
  const double xc = double(x) + 0.5, yc = double(y) + 0.5;
  const double du = b[0] - a[0], dv = b[1] - a[1], qx = xc - a[0], qy = yc - a[1];
  const double t1 = du * qy, t2 = dv * qx;
  const double E = t1 - t2;
  // Grid coordinates carry a relative error below 4e-16 of cmag; the bound
  // below is over a thousand times the first-order error of E.
  const double margin = 1e-12 * (cmag + 1.0) * (std::fabs(du) + std::fabs(dv) + std::fabs(qx) + std::fabs(qy) + 1.0) +
                        1e-14 * (std::fabs(t1) + std::fabs(t2));
  if (E > margin) return 1;
  if (E < -margin) return -1;
  ++fallbacks;
  const Vec3d& pa = e.p[i];
  const Vec3d& pb = e.p[(i + 1) % 3];
  return orient2d_at({pa[0], pa[1]}, {pb[0], pb[1]}, job.ax[0], 2 * int64_t(x) + 1, job.ax[1],
                             2 * int64_t(y) + 1);
}

inline double cmag_of(const ExactTri& e) {
  double c = 0;
  for (const auto& q : e.g) c = std::max({c, std::fabs(q[0]), std::fabs(q[1])});
  return c;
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

// Exact "w(h) <= crossing depth at the centre of (x, y)" (positive orientation).
inline bool exact_at_or_before(const Job& job, const ExactTri& e, int x, int y, int64_t h) {
  return orient3d_at(e.p[0], e.p[1], e.p[2], job.ax[0], 2 * int64_t(x) + 1, job.ax[1], 2 * int64_t(y) + 1,
                             job.ax[2], h) <= 0;
}

// Calls fn(x, y, m_or_cell) for each exact fragment: for solid, m = number of
// centres at or before the crossing; for surface, the cell (or skips).
template <class Fn>
inline void exact_fragments(const Job& job, const Tile& tile, uint32_t t, bool surface, uint64_t& fallbacks,
                            Fn&& fn) {
  const ExactTri e = exact_tri(job, t);
  if (e.orientation == 0) return;
  double umin = e.g[0][0], umax = umin, vmin = e.g[0][1], vmax = vmin;
  for (const auto& q : e.g) {
    umin = std::min(umin, q[0]), umax = std::max(umax, q[0]);
    vmin = std::min(vmin, q[1]), vmax = std::max(vmax, q[1]);
  }
  // One pixel of slack around the approximate box: the exact tests decide.
  const double lim = double(kMaxViewportSide) * 4;
  const int64_t x0 = std::max<int64_t>(tile.x0, int64_t(std::floor(std::max(umin, -lim))) - 1);
  const int64_t x1 = std::min<int64_t>(tile.x1, int64_t(std::ceil(std::min(umax, lim))) + 1);
  const int64_t y0 = std::max<int64_t>(tile.y0, int64_t(std::floor(std::max(vmin, -lim))) - 1);
  const int64_t y1 = std::min<int64_t>(tile.y1, int64_t(std::ceil(std::min(vmax, lim))) + 1);
  if (x0 > x1 || y0 > y1) return;
  const double cmag = cmag_of(e);
  const ApproxPlane pl = approx_plane(e.g);
  const int n = job.N;
  for (int64_t y = y0; y <= y1; ++y)
    for (int64_t x = x0; x <= x1; ++x) {
      bool in = true;
      for (int i = 0; i < 3 && in; ++i) {
        const int s = exact_edge_sign(job, e, i, int(x), int(y), cmag, fallbacks);
        in = s > 0 || (s == 0 && e.top_left[i]);
      }
      if (!in) continue;
      const double tz = pl.ok ? pl.at(double(x) + 0.5, double(y) + 0.5) : 0.5 * n;
      if (!surface) {
        int64_t m = prefix_count(tz, n);
        if (m < 0) m = n / 2;
        while (m > 0 && !exact_at_or_before(job, e, int(x), int(y), 2 * (m - 1) + 1)) --m;
        while (m < n && exact_at_or_before(job, e, int(x), int(y), 2 * m + 1)) ++m;
        fn(int(x), int(y), m);
      } else {
        int64_t k = std::isfinite(tz) ? std::clamp<int64_t>(int64_t(std::floor(std::clamp(tz, -1.0, double(n)))), 0,
                                                            n - 1)
                                      : 0;
        while (k > 0 && !exact_at_or_before(job, e, int(x), int(y), 2 * k)) --k;
        while (k < n - 1 && exact_at_or_before(job, e, int(x), int(y), 2 * (k + 1))) ++k;
        if (!exact_at_or_before(job, e, int(x), int(y), 2 * k)) continue;  // before the near plane
        if (k == n - 1) {
          // Beyond the far plane unless the crossing is at or before it.
          const int s = orient3d_at(e.p[0], e.p[1], e.p[2], job.ax[0], 2 * x + 1, job.ax[1], 2 * y + 1,
                                            job.ax[2], 2 * int64_t(n));
          if (s < 0) continue;
        }
        fn(int(x), int(y), k);
      }
    }
}

// Perspective exact rules: the forward ray of pixel (x, y) crosses the
// triangle iff, with det[A, B, C] > 0 in camera coordinates, every edge
// function (A_i × A_i+1) · Q is positive, a zero being decided by the
// perturbation Q + ε e_x + ε² e_y (the top-left rule of the projection); the
// centre of depth d is at or before the crossing iff n · (d Q − A) <= 0.
template <class Fn>
inline void exact_fragments_persp(const Job& job, const Tile& tile, uint32_t t, bool surface, uint64_t& fallbacks,
                                  Fn&& fn) {
  const auto& tri = job.mesh->triangles[t];
  std::array<Vec3d, 3> P{job.p[tri[0]], job.p[tri[1]], job.p[tri[2]]};
  std::array<Vec3d, 3> A{job.c[tri[0]], job.c[tri[1]], job.c[tri[2]]};
  const int o = persp_orient(job.ecam, P[0], P[1], P[2]);
  if (o == 0) return;
  if (o < 0) std::swap(P[1], P[2]), std::swap(A[1], A[2]);
  double bx0, bx1, by0, by1;
  const auto it = std::lower_bound(job.clipped.begin(), job.clipped.end(), t);
  if (it != job.clipped.end() && *it == t) {
    const auto& b = job.clipped_box[size_t(it - job.clipped.begin())];
    bx0 = b[0], bx1 = b[1], by0 = b[2], by1 = b[3];
  } else {
    const Vec3d &g0 = job.g[tri[0]], &g1 = job.g[tri[1]], &g2 = job.g[tri[2]];
    bx0 = std::min({g0[0], g1[0], g2[0]}), bx1 = std::max({g0[0], g1[0], g2[0]});
    by0 = std::min({g0[1], g1[1], g2[1]}), by1 = std::max({g0[1], g1[1], g2[1]});
  }
  const double lim = double(kMaxViewportSide) * 4;
  const int64_t x0 = std::max<int64_t>(tile.x0, int64_t(std::floor(std::max(bx0, -lim))) - 1);
  const int64_t x1 = std::min<int64_t>(tile.x1, int64_t(std::ceil(std::min(bx1, lim))) + 1);
  const int64_t y0 = std::max<int64_t>(tile.y0, int64_t(std::floor(std::max(by0, -lim))) - 1);
  const int64_t y1 = std::min<int64_t>(tile.y1, int64_t(std::ceil(std::min(by1, lim))) + 1);
  if (x0 > x1 || y0 > y1) return;
  // Edge normals and error margins of the double filter (camera coordinates
  // carry a relative error of a few ulps of |p - eye|; the margin is far above it).
  Vec3d nrm[3];
  double L[3], tie[3][2];
  for (int i = 0; i < 3; ++i) L[i] = std::max({std::fabs(A[i][0]), std::fabs(A[i][1]), std::fabs(A[i][2])});
  for (int i = 0; i < 3; ++i) {
    const Vec3d& a = A[i];
    const Vec3d& b = A[(i + 1) % 3];
    nrm[i] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    tie[i][0] = tie[i][1] = 2;  // not computed yet
  }
  const Vec3d e1{A[1][0] - A[0][0], A[1][1] - A[0][1], A[1][2] - A[0][2]};
  const Vec3d e2{A[2][0] - A[0][0], A[2][1] - A[0][1], A[2][2] - A[0][2]};
  const Vec3d n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const double nA = n[0] * A[0][0] + n[1] * A[0][1] + n[2] * A[0][2];
  const int N = job.N;
  for (int64_t y = y0; y <= y1; ++y)
    for (int64_t x = x0; x <= x1; ++x) {
      const Vec3d Q = job.cam.ray(int(x), int(y));
      const double qm = std::fabs(Q[0]) + std::fabs(Q[1]) + 1;
      bool in = true;
      for (int i = 0; i < 3 && in; ++i) {
        const double E = nrm[i][0] * Q[0] + nrm[i][1] * Q[1] + nrm[i][2] * Q[2];
        const double margin = 1e-12 * L[i] * L[(i + 1) % 3] * qm;
        int sg = E > margin ? 1 : E < -margin ? -1 : 0;
        if (sg == 0) {
          ++fallbacks;
          sg = persp_edge(job.ecam, P[i], P[(i + 1) % 3], 2 * x + 1, 2 * y + 1);
          for (int k = 0; k < 2 && sg == 0; ++k) {
            if (tie[i][k] == 2) tie[i][k] = persp_edge_dir(job.ecam, P[i], P[(i + 1) % 3], k);
            sg = int(tie[i][k]);
          }
        }
        in = sg > 0;
      }
      if (!in) continue;
      const double nQ = n[0] * Q[0] + n[1] * Q[1] + n[2] * Q[2];
      const double tz = nQ != 0 ? job.cam.slice_of(1.0 / (nA / nQ)) : 0.5 * N;
      auto before = [&](int64_t h) {
        return persp_depth(job.ecam, P[0], P[1], P[2], 2 * x + 1, 2 * y + 1, h) <= 0;
      };
      if (!surface) {
        int64_t m = prefix_count(tz, N);
        if (m < 0) m = N / 2;
        while (m > 0 && !before(2 * (m - 1) + 1)) --m;
        while (m < N && before(2 * m + 1)) ++m;
        fn(int(x), int(y), m);
      } else {
        int64_t k = std::isfinite(tz) ? std::clamp<int64_t>(int64_t(std::floor(std::clamp(tz, -1.0, double(N)))), 0,
                                                            N - 1)
                                      : 0;
        while (k > 0 && !before(2 * k)) --k;
        while (k < N - 1 && before(2 * (k + 1))) ++k;
        if (!before(2 * k)) continue;  // before the near plane
        if (k == N - 1 && persp_depth(job.ecam, P[0], P[1], P[2], 2 * x + 1, 2 * y + 1, 2 * int64_t(N)) < 0)
          continue;  // beyond the far plane
        fn(int(x), int(y), k);
      }
    }
}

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
  const double lim = double(kMaxViewportSide) * 4;
  const int64_t x0 = std::max<int64_t>(tile.x0, int64_t(std::floor(std::max(gumin, -lim))) - 2);
  const int64_t x1 = std::min<int64_t>(tile.x1, int64_t(std::ceil(std::min(gumax, lim))) + 1);
  const int64_t y0 = std::max<int64_t>(tile.y0, int64_t(std::floor(std::max(gvmin, -lim))) - 2);
  const int64_t y1 = std::min<int64_t>(tile.y1, int64_t(std::ceil(std::min(gvmax, lim))) + 1);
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
      if (compare_at(umax, au, 2 * x) < 0 || compare_at(umin, au, 2 * x + 2) > 0 ||
          compare_at(vmax, av, 2 * y) < 0 || compare_at(vmin, av, 2 * y + 2) > 0)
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
          const int s = orient2d_at({e.p[sa][0], e.p[sa][1]}, {e.p[sb][0], e.p[sb][1]}, au,
                                            2 * x + 2 * (k & 1), av, 2 * y + 2 * (k >> 1));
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

// --- one tile ----------------------------------------------------------------

void run_tile(const Job& job, Tile& tile, const uint32_t* ids, size_t count, Slicemap& out, TileCounts& tc) {
  const VoxelMode mode = job.opt.mode;
  const int n = job.N;
  const bool exact = job.opt.rules == RasterRules::kExact;
  const bool local = job.opt.slicing == Slicing::kLocal;
  const bool cons = is_conservative(mode);
  const bool solid = needs_solid(mode);
  const bool cons_separate = mode == VoxelMode::kConservativeSolid || mode == VoxelMode::kInterior;
  const size_t ncols = size_t(tile.tw) * (tile.y1 - tile.y0 + 1);
  const uint64_t occupied_before = tc.occupied;
  tile.touched.assign(ncols, 0);
  // The scratch columns are all zero between tiles (each tile clears what it
  // dirtied), so only a larger tile pays a full clear.
  if (tile.scratch.size() < ncols * job.words) tile.scratch.assign(ncols * job.words, 0);
  if (cons_separate && tile.cons.size() < ncols * job.words) tile.cons.assign(ncols * job.words, 0);

  // Local slicing: near / far per column from the fragments the mode produces.
  std::vector<double> lnear, lscale;
  if (local) {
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
        lscale[c] = lfar[c] > lnear[c] ? double(n) / (lfar[c] - lnear[c]) : 0.0;
      }
  }
  auto to_local = [&](int x, int y, double t) {
    const size_t c = tile.local(x, y);
    return (t - lnear[c]) * lscale[c];
  };

  for (size_t q = 0; q < count; ++q) {
    const uint32_t id = ids[q];
    // Triangles of a tile are scattered in the mesh: fetch ahead.
    if (q + 8 < count && ids[q + 8] < job.nt) __builtin_prefetch(&job.mesh->triangles[ids[q + 8]]);
    if (q + 4 < count && ids[q + 4] < job.nt) {
      const auto& ahead = job.mesh->triangles[ids[q + 4]];
      for (uint32_t vi : ahead) __builtin_prefetch(&job.g[vi]);
    }
    if (mode == VoxelMode::kSurface || solid) {
      if (!exact) {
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
      } else {
        auto sink = [&](int x, int y, int64_t v) {
          ++tc.fragments;
          tile.touched[tile.local(x, y)] = 1;
          uint64_t* col = tile.col(x, y);
          if (solid) toggle_prefix(col, v);
          else set_bit(col, v);
        };
        if (job.persp) exact_fragments_persp(job, tile, id, !solid, tc.fallbacks, sink);
        else exact_fragments(job, tile, id, !solid, tc.fallbacks, sink);
      }
    }
    if (cons) {
      auto sink = [&](int x, int y, double lo, double hi) {
        ++tc.cons_fragments;
        const size_t c = tile.local(x, y);
        tile.touched[c] = 1;
        if (local) lo = to_local(x, y, lo), hi = to_local(x, y, hi);
        int64_t a, b;
        if (!cell_range(lo, hi, n, a, b)) return;
        set_range(cons_separate ? tile.cons.data() + c * job.words : tile.col(x, y), a, b);
      };
      if (!exact) gpu_conservative(job, tile, id, sink);
      else exact_conservative(job, tile, id, sink);
    }
  }

  for (int y = tile.y0; y <= tile.y1; ++y)
    for (int x = tile.x0; x <= tile.x1; ++x) {
      const size_t c = tile.local(x, y);
      if (!tile.touched[c]) continue;
      ++tc.occupied;
      uint64_t* col = tile.col(x, y);
      if (solid) suffix_xor(col, job.words);
      if (cons_separate) {
        const uint64_t* cb = tile.cons.data() + c * job.words;
        if (mode == VoxelMode::kConservativeSolid)
          for (int w = 0; w < job.words; ++w) col[w] |= cb[w];
        else
          for (int w = 0; w < job.words; ++w) col[w] &= ~cb[w];
      }
      for (int w = 0; w < job.words; ++w) tc.set += popcount64(col[w]);
    }
  if (tc.occupied == occupied_before) return;
  // Write out the touched columns (runs of them per row) and clear them in the scratch.
  const size_t wb = size_t(job.words) * sizeof(uint64_t);
  for (int y = tile.y0; y <= tile.y1; ++y)
    for (int x = tile.x0; x <= tile.x1;) {
      if (!tile.touched[tile.local(x, y)]) {
        ++x;
        continue;
      }
      int e = x;
      while (e <= tile.x1 && tile.touched[tile.local(e, y)]) ++e;
      std::memcpy(tile.bits + (uint64_t(y) * job.W + x) * job.words, tile.col(x, y), size_t(e - x) * wb);
      std::memset(tile.col(x, y), 0, size_t(e - x) * wb);
      if (cons_separate) std::memset(tile.cons.data() + tile.local(x, y) * job.words, 0, size_t(e - x) * wb);
      x = e;
    }
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

uint64_t estimate_voxelize_bytes(const GridSpec& grid, const VoxelizeOptions& options, size_t vertices,
                                 size_t triangles) {
  const uint64_t cols = uint64_t(grid.width()) * uint64_t(grid.height());
  const uint64_t words = (uint64_t(grid.depth()) + 63) / 64;
  uint64_t b = cols * words * 8;                                           // the bits
  b += uint64_t(vertices) * 24 * (options.rules == RasterRules::kExact ? 2 : 1);  // grid-space vertices
  if (grid.perspective) b += uint64_t(vertices) * 24;                             // camera coordinates
  b += uint64_t(triangles) * 16;  // (tile, triangle) pairs and ids, a few tiles per triangle
  if (options.slicing == Slicing::kLocal) b += cols * 16;
  const int T = options.tile_size > 0 ? options.tile_size : auto_tile_size(int(words));
  const uint64_t tiles = ((grid.width() + T - 1) / T) * uint64_t((grid.height() + T - 1) / T);
  b += tiles * 16;
  b += uint64_t(4) * T * T * (words * 8 + 1 + 32);  // per-thread tile scratch (a few threads)
  return b;
}

geom::Result<Slicemap> voxelize(const geom::Mesh& mesh, const GridSpec& grid, const VoxelizeOptions& options,
                                VoxelizeStats* stats_out) {
  VISCELL_RETURN_IF_ERROR(validate_grid(grid));
  if (options.slicing == Slicing::kLocal && options.rules == RasterRules::kExact)
    return geom::Status(geom::Error::kInvalidArgument, "local slicing is implemented for the gpu rules only");
  if (grid.perspective && options.rules == RasterRules::kExact && is_conservative(options.mode))
    return geom::Status(geom::Error::kUnsupported,
                        "the conservative modes with exact rules are implemented for orthographic grids only "
                        "(use --rules gpu for a perspective grid)");
  if (options.tile_size < 0 || options.tile_size > kMaxViewportSide)
    return geom::Status(geom::Error::kInvalidArgument, "tile size out of range");
  for (const auto& t : mesh.triangles)
    for (uint32_t i : t)
      if (i >= mesh.positions.size())
        return geom::Status(geom::Error::kInvalidArgument, "triangle index out of range");
  VoxelizeStats st;
  st.triangles = mesh.triangles.size();
  st.estimated_bytes = estimate_voxelize_bytes(grid, options, mesh.positions.size(), mesh.triangles.size());
  if (options.max_memory > 0 && st.estimated_bytes > options.max_memory)
    return geom::Status(geom::Error::kResourceLimit,
                        "voxelization needs an estimated " + std::to_string(st.estimated_bytes >> 20) +
                            " MiB, over the limit of " + std::to_string(options.max_memory >> 20) + " MiB");

  auto t0 = std::chrono::steady_clock::now();
  Job job;
  job.grid = &grid;
  job.opt = options;
  job.mesh = &mesh;
  job.W = grid.width();
  job.H = grid.height();
  job.N = grid.depth();
  job.words = (job.N + 63) / 64;
  job.T = options.tile_size > 0 ? options.tile_size : auto_tile_size(job.words);
  job.tiles_x = (job.W + job.T - 1) / job.T;
  job.tiles_y = (job.H + job.T - 1) / job.T;
  const int axes[3] = {grid.u_axis(), grid.v_axis(), grid.axis};
  for (int c = 0; c < 3; ++c) job.ax[c] = ExactAxis{grid.min[axes[c]], grid.max[axes[c]], grid.res[axes[c]]};
  const size_t nv = mesh.positions.size();
  job.g.resize(nv);
  if (options.rules == RasterRules::kExact) job.p.resize(nv);
  job.nt = uint32_t(mesh.triangles.size());
  job.persp = grid.perspective;
  if (job.persp) {
    job.cam = PerspectiveCamera(grid);
    job.ecam = job.cam.exact();
    job.c.resize(nv);
    job.ax[2] = job.ecam.d;
  }
  bool range_ok = true;
  const double qnan = std::numeric_limits<double>::quiet_NaN();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      if (job.persp) {
        job.c[i] = job.cam.f.to_camera(mesh.positions[i]);
        if (!std::isfinite(job.c[i][0]) || !std::isfinite(job.c[i][1]) || !std::isfinite(job.c[i][2])) range_ok = false;
        job.g[i] = job.c[i][2] >= job.cam.clip_z ? job.cam.project(job.c[i]) : Vec3d{qnan, qnan, qnan};
        if (!job.p.empty()) job.p[i] = mesh.positions[i];
        if (job.c[i][2] >= job.cam.clip_z)
          for (int c = 0; c < 2; ++c)
            if (!(std::fabs(job.g[i][c]) <= kMaxPixelCoordinate)) range_ok = false;
        continue;
      }
      job.g[i] = grid.to_grid_space(mesh.positions[i]);
      if (!job.p.empty())
        for (int c = 0; c < 3; ++c) job.p[i][c] = mesh.positions[i][axes[c]];
      for (int c = 0; c < 3; ++c)
        if (!(std::fabs(job.g[i][c]) <= kMaxPixelCoordinate)) range_ok = false;
    }
  });
  if (!range_ok)
    return geom::Status(geom::Error::kInvalidArgument,
                        "a vertex lies more than 2^52 cells from the grid (or is not finite)");
  if (job.persp) {
    // Triangles crossing the clip plane at the eye: the gpu rules rasterize
    // their clipped pieces (ids nt, nt+1, ...), the exact rules bin them by
    // the pieces' bounds. Few triangles: a sequential pass keeps ids stable.
    for (uint32_t t = 0; t < job.nt; ++t) {
      const auto& tri = mesh.triangles[t];
      if (job.c[tri[0]][2] >= job.cam.clip_z && job.c[tri[1]][2] >= job.cam.clip_z &&
          job.c[tri[2]][2] >= job.cam.clip_z)
        continue;
      std::array<std::array<Vec3d, 3>, 2> pieces;
      const int np = clip_and_project(job.cam, {job.c[tri[0]], job.c[tri[1]], job.c[tri[2]]}, pieces);
      job.clipped.push_back(t);
      std::array<double, 4> box{1e300, -1e300, 1e300, -1e300};
      for (int k = 0; k < np; ++k) {
        for (const Vec3d& q : pieces[k]) {
          if (!(std::fabs(q[0]) <= kMaxPixelCoordinate) || !(std::fabs(q[1]) <= kMaxPixelCoordinate))
            return geom::Status(geom::Error::kInvalidArgument,
                                "triangle " + std::to_string(t) +
                                    " projects more than 2^52 pixels from the image after clipping at the eye "
                                    "(near plane too small for this mesh)");
          box[0] = std::min(box[0], q[0]), box[1] = std::max(box[1], q[0]);
          box[2] = std::min(box[2], q[1]), box[3] = std::max(box[3], q[1]);
        }
        if (!exact_rules_of(options)) job.extra.push_back(pieces[k]);
      }
      job.clipped_box.push_back(box);
    }
  }
  st.ms_transform = ms_since(t0);

  // Binning: the pixel range of each triangle, then a counting sort by tile.
  t0 = std::chrono::steady_clock::now();
  const size_t nt = mesh.triangles.size() + job.extra.size();
  const bool cons = is_conservative(options.mode);
  const bool exact = options.rules == RasterRules::kExact;
  const int64_t ntiles = int64_t(job.tiles_x) * job.tiles_y;
  std::vector<std::atomic<uint64_t>> tile_count(ntiles);
  for (auto& c : tile_count) c.store(0, std::memory_order_relaxed);
  // Each chunk of triangles lists its (tile, triangle) pairs; the shared
  // counters see one atomic add per run of pairs with the same tile (little
  // contention even when a few tiles receive millions of triangles).
  constexpr size_t kChunk = 8192;
  const size_t nchunks = (nt + kChunk - 1) / kChunk;
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> pairs(nchunks);
  std::vector<uint64_t> chunk_rasterized(nchunks, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nchunks, 1), [&](const tbb::blocked_range<size_t>& cr) {
    for (size_t chunk = cr.begin(); chunk < cr.end(); ++chunk) {
      auto& pv = pairs[chunk];
      const size_t tb = chunk * kChunk, te = std::min(nt, tb + kChunk);
      for (size_t t = tb; t < te; ++t) {
        const std::array<Vec3d, 3> tv = tri_grid(job, uint32_t(t));
        const Vec3d& a = tv[0];
        const Vec3d& b = tv[1];
        const Vec3d& c = tv[2];
        int64_t x0, x1, y0, y1;
        if (job.persp && t < job.nt && !job.clipped.empty() &&
            std::binary_search(job.clipped.begin(), job.clipped.end(), uint32_t(t))) {
          if (!exact) continue;  // its clipped pieces are binned instead
          const auto& bx = job.clipped_box[size_t(
              std::lower_bound(job.clipped.begin(), job.clipped.end(), uint32_t(t)) - job.clipped.begin())];
          if (!(bx[0] <= bx[1])) continue;  // entirely behind the clip plane
          x0 = int64_t(std::floor(bx[0])) - 2;
          x1 = int64_t(std::ceil(bx[1])) + 1;
          y0 = int64_t(std::floor(bx[2])) - 2;
          y1 = int64_t(std::ceil(bx[3])) + 1;
        } else if (!exact) {
          const int64_t X[3] = {snap_to_fixed(a[0]), snap_to_fixed(b[0]), snap_to_fixed(c[0])};
          const int64_t Y[3] = {snap_to_fixed(a[1]), snap_to_fixed(b[1]), snap_to_fixed(c[1])};
          const int64_t xmin = std::min({X[0], X[1], X[2]}), xmax = std::max({X[0], X[1], X[2]});
          const int64_t ymin = std::min({Y[0], Y[1], Y[2]}), ymax = std::max({Y[0], Y[1], Y[2]});
          if (cons) {
            x0 = detail::ceil_div(xmin, kSubPixelScale) - 1;
            x1 = detail::floor_div(xmax, kSubPixelScale);
            y0 = detail::ceil_div(ymin, kSubPixelScale) - 1;
            y1 = detail::floor_div(ymax, kSubPixelScale);
          } else {
            const Int128 area = Int128(X[1] - X[0]) * (Y[2] - Y[0]) - Int128(Y[1] - Y[0]) * (X[2] - X[0]);
            x0 = detail::ceil_div(xmin - kSubPixelScale / 2, kSubPixelScale);
            x1 = detail::floor_div(xmax - kSubPixelScale / 2, kSubPixelScale);
            y0 = detail::ceil_div(ymin - kSubPixelScale / 2, kSubPixelScale);
            y1 = detail::floor_div(ymax - kSubPixelScale / 2, kSubPixelScale);
            if (area == 0) x1 = x0 - 1;
          }
        } else {
          x0 = int64_t(std::floor(std::min({a[0], b[0], c[0]}))) - 2;
          x1 = int64_t(std::ceil(std::max({a[0], b[0], c[0]}))) + 1;
          y0 = int64_t(std::floor(std::min({a[1], b[1], c[1]}))) - 2;
          y1 = int64_t(std::ceil(std::max({a[1], b[1], c[1]}))) + 1;
        }
        x0 = std::max<int64_t>(x0, 0);
        y0 = std::max<int64_t>(y0, 0);
        x1 = std::min<int64_t>(x1, job.W - 1);
        y1 = std::min<int64_t>(y1, job.H - 1);
        if (x0 > x1 || y0 > y1) continue;
        ++chunk_rasterized[chunk];
        for (int64_t ty = y0 / job.T; ty <= y1 / job.T; ++ty)
          for (int64_t tx = x0 / job.T; tx <= x1 / job.T; ++tx)
            pv.push_back({uint32_t(ty * job.tiles_x + tx), uint32_t(t)});
      }
      // Runs of one tile (consecutive triangles are usually neighbours) cost one atomic add.
      for (size_t i = 0; i < pv.size();) {
        size_t j = i;
        while (j < pv.size() && pv[j].first == pv[i].first) ++j;
        tile_count[pv[i].first].fetch_add(j - i, std::memory_order_relaxed);
        i = j;
      }
    }
  });
  std::vector<uint64_t> offset(ntiles + 1, 0);
  for (int64_t i = 0; i < ntiles; ++i) offset[i + 1] = offset[i] + tile_count[i].load(std::memory_order_relaxed);
  std::vector<uint32_t> ids(offset[ntiles]);
  std::vector<std::atomic<uint64_t>> cursor(ntiles);
  for (int64_t i = 0; i < ntiles; ++i) cursor[i].store(offset[i], std::memory_order_relaxed);
  // The order of ids inside a tile may depend on scheduling; the bits do not
  // (OR / XOR accumulate, min / max for local depths, counters are sums).
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nchunks, 1), [&](const tbb::blocked_range<size_t>& cr) {
    for (size_t chunk = cr.begin(); chunk < cr.end(); ++chunk) {
      auto& pv = pairs[chunk];
      for (size_t i = 0; i < pv.size();) {
        size_t j = i;
        while (j < pv.size() && pv[j].first == pv[i].first) ++j;
        uint64_t at = cursor[pv[i].first].fetch_add(j - i, std::memory_order_relaxed);
        for (size_t k = i; k < j; ++k) ids[at++] = pv[k].second;
        i = j;
      }
      std::vector<std::pair<uint32_t, uint32_t>>().swap(pv);
    }
  });
  for (uint64_t r : chunk_rasterized) st.triangles_rasterized += r;
  st.tiles = uint64_t(ntiles);
  st.ms_bin = ms_since(t0);

  t0 = std::chrono::steady_clock::now();
  std::optional<Slicemap> out_storage;
  try {
    out_storage.emplace(grid, options.slicing);
  } catch (const std::bad_alloc&) {
    return geom::Status(geom::Error::kResourceLimit, "out of memory allocating the slicemap (" +
                                                         std::to_string(st.estimated_bytes >> 20) + " MiB estimated)");
  }
  Slicemap& out = *out_storage;
  std::vector<TileCounts> counts(ntiles);
  tbb::enumerable_thread_specific<Tile> tiles;
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, ntiles, 1), [&](const tbb::blocked_range<int64_t>& r) {
    Tile& tile = tiles.local();
    for (int64_t ti = r.begin(); ti < r.end(); ++ti) {
      const size_t cnt = offset[ti + 1] - offset[ti];
      if (cnt == 0) continue;
      const int tx = int(ti % job.tiles_x), ty = int(ti / job.tiles_x);
      tile.x0 = tx * job.T;
      tile.y0 = ty * job.T;
      tile.x1 = std::min(job.W, tile.x0 + job.T) - 1;
      tile.y1 = std::min(job.H, tile.y0 + job.T) - 1;
      tile.tw = tile.x1 - tile.x0 + 1;
      tile.bits = out.data();
      tile.W = job.W;
      tile.words = job.words;
      run_tile(job, tile, ids.data() + offset[ti], cnt, out, counts[ti]);
    }
  });
  st.ms_raster = ms_since(t0);
  for (int64_t i = 0; i < ntiles; ++i) {
    st.fragments += counts[i].fragments;
    st.conservative_fragments += counts[i].cons_fragments;
    st.exact_fallbacks += counts[i].fallbacks;
    st.occupied_columns += counts[i].occupied;
    st.set_voxels += counts[i].set;
    st.tiles_touched += offset[i + 1] > offset[i] ? 1 : 0;
  }
  if (stats_out) *stats_out = st;
  return std::move(out);
}

}  // namespace vis

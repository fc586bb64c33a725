// The density map of a slicemap by bit-parallel sums, its dyadic repetition
// and the normals from its gradient.
// Based on: thesis ch. 7 §4.2 (z-density, ESum / OSum with guard bits, the
// reordering sidebox), §4.3 (normals by the symmetric 6-neighbour kernel).
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <atomic>
#include <cmath>

#include "slicemap_internal.h"
#include "vis/slicemap_ops.h"

namespace vis {

using detail::slicemap::popcount64;

namespace {

constexpr uint64_t kEvenBits = 0x5555555555555555ull;   // I_0101…: cells 0, 2, 4, … of a column word
constexpr uint64_t kEvenPairs = 0x3333333333333333ull;  // the 2-bit fields of pairs 0, 2, 4, … with 2 guard bits

// The 8 nibbles of x (bits 0..31) to the low nibbles of the 8 bytes: the
// "shift groups at the same time" reordering of the sidebox.
inline uint64_t spread_nibbles(uint64_t x) {
  x &= 0xffffffffull;
  x = (x | (x << 16)) & 0x0000ffff0000ffffull;
  x = (x | (x << 8)) & 0x00ff00ff00ff00ffull;
  x = (x | (x << 4)) & 0x0f0f0f0f0f0f0f0full;
  return x;
}

// The z-density: the sum of cells 2p and 2p+1 in bits 2p, 2p+1 (in place).
inline uint64_t z_density(uint64_t c) { return (c & kEvenBits) + ((c >> 1) & kEvenBits); }

// One coarse word pair from fine word w of n ≤ 4 columns: z-density, ESum /
// OSum, then the reordering into pairs 32w … 32w+15 and 32w+16 … 32w+31.
[[gnu::always_inline]] inline void density_words(const uint64_t* const* cols, int n, int w, uint64_t& lo,
                                                 uint64_t& hi) {
  uint64_t even = 0, odd = 0;  // ESum: pairs 0, 2, 4, …; OSum: pairs 1, 3, 5, … (4 bits each)
  for (int c = 0; c < n; ++c) {
    const uint64_t z = z_density(cols[c][w]);
    even += z & kEvenPairs;
    odd += (z >> 2) & kEvenPairs;
  }
  lo = spread_nibbles(even) | (spread_nibbles(odd) << 4);
  hi = spread_nibbles(even >> 32) | (spread_nibbles(odd >> 32) << 4);
}

// One coarse column from its n ≤ 4 fine columns. The common case (four
// columns, whole word pairs) runs branch-free, so that the AVX2 build of it
// does four words at once (bench/slicemap_ops measures both builds).
[[gnu::always_inline]] inline void density_column(const uint64_t* const* cols, int n, int fine_words, uint64_t* out,
                                                  int out_words) {
  int w = 0;
  if (n == 4) {
    const uint64_t *a = cols[0], *b = cols[1], *c = cols[2], *d = cols[3];
    for (; 2 * w + 1 < out_words; ++w) {
      const uint64_t za = z_density(a[w]), zb = z_density(b[w]), zc = z_density(c[w]), zd = z_density(d[w]);
      const uint64_t even = (za & kEvenPairs) + (zb & kEvenPairs) + (zc & kEvenPairs) + (zd & kEvenPairs);
      const uint64_t odd =
          ((za >> 2) & kEvenPairs) + ((zb >> 2) & kEvenPairs) + ((zc >> 2) & kEvenPairs) + ((zd >> 2) & kEvenPairs);
      out[2 * w] = spread_nibbles(even) | (spread_nibbles(odd) << 4);
      out[2 * w + 1] = spread_nibbles(even >> 32) | (spread_nibbles(odd >> 32) << 4);
    }
  }
  for (; w < fine_words; ++w) {
    uint64_t lo, hi;
    density_words(cols, n, w, lo, hi);
    if (2 * w < out_words) out[2 * w] = lo;
    if (2 * w + 1 < out_words) out[2 * w + 1] = hi;
  }
}

// One row of coarse columns (v2), in the instruction set the caller chose.
[[gnu::always_inline]] inline void density_row(const Slicemap& s, DensityMap& d, int v2) {
  const int W = s.width(), H = s.height();
  const uint64_t* cols[4];
  for (int u2 = 0; u2 < d.width(); ++u2) {
    int n = 0;  // the up to four fine columns of this cell (outside the grid: none)
    for (int dv = 0; dv < 2; ++dv)
      for (int du = 0; du < 2; ++du)
        if (2 * u2 + du < W && 2 * v2 + dv < H) cols[n++] = s.column(2 * u2 + du, 2 * v2 + dv);
    density_column(cols, n, s.words_per_column(), d.column(u2, v2), d.words_per_column());
  }
}
__attribute__((target("avx2"))) void density_row_avx2(const Slicemap& s, DensityMap& d, int v2) {
  density_row(s, d, v2);
}
void density_row_baseline(const Slicemap& s, DensityMap& d, int v2) { density_row(s, d, v2); }

std::atomic<int> g_density_isa{-1};  // -1: not chosen yet, 0: baseline x86-64, 1: AVX2

bool density_avx2() {
  int isa = g_density_isa.load(std::memory_order_relaxed);
  if (isa < 0) {
    isa = __builtin_cpu_supports("avx2") ? 1 : 0;
    g_density_isa.store(isa, std::memory_order_relaxed);
  }
  return isa == 1;
}

}  // namespace

bool detail::use_avx2_density(bool on) {
  if (on && !__builtin_cpu_supports("avx2")) return false;
  g_density_isa.store(on ? 1 : 0, std::memory_order_relaxed);
  return true;
}

DensityMap::DensityMap(const GridSpec& fine, int width, int height, int depth)
    : fine_(fine), width_(width), height_(height), depth_(depth), words_((depth + 15) / 16) {
  word_count_ = uint64_t(width_) * height_ * words_;
  nibbles_ = detail::allocate_zeroed_words(word_count_);
}

std::array<int, 3> DensityMap::res() const {
  std::array<int, 3> r{};
  r[fine_.u_axis()] = width_;
  r[fine_.v_axis()] = height_;
  r[fine_.axis] = depth_;
  return r;
}

int DensityMap::voxel(int i, int j, int k) const {
  const auto im = fine_.to_image(i, j, k);  // a permutation of the indices: the same at any resolution
  return at(im[0], im[1], im[2]);
}

uint64_t DensityMap::sum() const {
  // Σ of nibbles = Σ over bit b of popcount(bit b of each nibble) · 2^b.
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, word_count_, 1 << 15), uint64_t(0),
      [&](const tbb::blocked_range<size_t>& r, uint64_t acc) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
          const uint64_t x = nibbles_[i];
          for (int b = 0; b < 4; ++b) acc += popcount64(x & (0x1111111111111111ull << b)) << b;
        }
        return acc;
      },
      [](uint64_t a, uint64_t b) { return a + b; });
}

std::vector<uint8_t> DensityMap::to_dense() const {
  const std::array<int, 3> r = res();
  std::vector<uint8_t> out(static_cast<size_t>(r[0]) * r[1] * r[2]);
  tbb::parallel_for(0, r[0], [&](int i) {
    for (int j = 0; j < r[1]; ++j)
      for (int k = 0; k < r[2]; ++k) out[(size_t(i) * r[1] + j) * r[2] + k] = uint8_t(voxel(i, j, k));
  });
  return out;
}

geom::Result<DensityMap> density_map(const Slicemap& s) {
  if (s.slicing() != Slicing::kUniform)
    return geom::Status(geom::Error::kUnsupported,
                        "the density map needs uniform slicing (local slicing's cells differ per column)");
  DensityMap d(s.grid(), (s.width() + 1) / 2, (s.height() + 1) / 2, (s.depth() + 1) / 2);
  const bool avx2 = density_avx2();
  tbb::parallel_for(0, d.height(), [&](int v2) {
    if (avx2) density_row_avx2(s, d, v2);
    else density_row_baseline(s, d, v2);
  });
  return d;
}

geom::Result<BoxDensity> box_density(const Slicemap& s, int levels) {
  if (levels < 1 || levels > 5)
    return geom::Status(geom::Error::kInvalidArgument,
                        "box density: levels must be in 1..5 (kernel 2 to 32), got " + std::to_string(levels));
  auto d = density_map(s);
  if (!d) return d.status();
  BoxDensity b;
  b.res = d->res();
  {
    const std::vector<uint8_t> dense = d->to_dense();
    b.values.assign(dense.begin(), dense.end());
  }
  for (int level = 1; level < levels; ++level) {
    const std::array<int, 3> r = b.res, h{(r[0] + 1) / 2, (r[1] + 1) / 2, (r[2] + 1) / 2};
    std::vector<uint16_t> next(static_cast<size_t>(h[0]) * h[1] * h[2], 0);
    tbb::parallel_for(0, h[0], [&](int i) {
      for (int j = 0; j < h[1]; ++j)
        for (int k = 0; k < h[2]; ++k) {
          uint32_t sum = 0;
          for (int a = 2 * i; a < std::min(2 * i + 2, r[0]); ++a)
            for (int c = 2 * j; c < std::min(2 * j + 2, r[1]); ++c)
              for (int e = 2 * k; e < std::min(2 * k + 2, r[2]); ++e)
                sum += b.values[(size_t(a) * r[1] + c) * r[2] + e];
          next[(size_t(i) * h[1] + j) * h[2] + k] = uint16_t(sum);
        }
    });
    b.res = h;
    b.values = std::move(next);
  }
  return b;
}

std::array<int, 3> density_gradient(const DensityMap& d, int i, int j, int k) {
  const std::array<int, 3> r = d.res();
  const int idx[3] = {i, j, k};
  std::array<int, 3> g{};
  for (int a = 0; a < 3; ++a) {
    int lo[3] = {i, j, k}, hi[3] = {i, j, k};
    lo[a] = idx[a] - 1;
    hi[a] = idx[a] + 1;
    const int dl = lo[a] >= 0 ? d.voxel(lo[0], lo[1], lo[2]) : 0;
    const int dh = hi[a] < r[a] ? d.voxel(hi[0], hi[1], hi[2]) : 0;
    g[a] = dh - dl;
  }
  return g;
}

geom::Vec3d density_normal(const DensityMap& d, int i, int j, int k) {
  const std::array<int, 3> g = density_gradient(d, i, j, k);
  if (g[0] == 0 && g[1] == 0 && g[2] == 0) return {0, 0, 0};
  geom::Vec3d n;
  // Perspective grids: index space (pixel sizes and slice thickness are not one unit).
  const GridSpec& f = d.fine_grid();
  for (int a = 0; a < 3; ++a) n[a] = -double(g[a]) / (f.perspective ? 1.0 : f.cell_size(a));
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  return {n[0] / len, n[1] / len, n[2] / len};
}

std::vector<float> density_normals(const DensityMap& d) {
  const std::array<int, 3> r = d.res();
  std::vector<float> out(static_cast<size_t>(r[0]) * r[1] * r[2] * 3);
  tbb::parallel_for(0, r[0], [&](int i) {
    for (int j = 0; j < r[1]; ++j)
      for (int k = 0; k < r[2]; ++k) {
        const geom::Vec3d n = density_normal(d, i, j, k);
        float* o = &out[((size_t(i) * r[1] + j) * r[2] + k) * 3];
        for (int a = 0; a < 3; ++a) o[a] = float(n[a]);
      }
  });
  return out;
}

}  // namespace vis

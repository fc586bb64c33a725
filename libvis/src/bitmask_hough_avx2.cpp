// The stepped Hough row (hough_row on a planar receiver) four texels at a
// time in AVX2 registers, and the choice between it and the scalar kernel.
// Each lane does the scalar kernel's operations in its order: the edge
// functions stepped as L0 + s·dL, the vertices' v-range, the signs, c/|n|
// with one IEEE sqrt and one IEEE divide per edge (correctly rounded, so
// the same bits in a lane as in a scalar register), min/max with the
// operand order of std::min/std::max, truncation to int; no FMA (the
// build has -ffp-contract=off and no fma intrinsic is used). θ's texel: a
// vector atan guess, kept where its two boundary directions bracket the
// direction as theta_bin decides it, else theta_bin's walk from it (its
// answer does not depend on where the walk starts). Clipped fragments and
// the ORs stay scalar.
#include <immintrin.h>

#include <atomic>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <vector>

#include "bitmask_hough_row.h"
#include "vis/hough_fragments.h"

namespace vis {

namespace {
HoughKernel kernel_from_environment() {
  const char* e = std::getenv("VISCELL_HOUGH_KERNEL");
  return e && std::strcmp(e, "scalar") == 0 ? HoughKernel::kScalar : HoughKernel::kAuto;
}
std::atomic<int>& kernel_state() {
  static std::atomic<int> k{int(kernel_from_environment())};
  return k;
}
}  // namespace

void set_hough_kernel(HoughKernel kernel) { kernel_state().store(int(kernel), std::memory_order_relaxed); }
HoughKernel hough_kernel() { return HoughKernel(kernel_state().load(std::memory_order_relaxed)); }
bool hough_avx2_available() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

namespace detail {

bool hough_avx2_enabled() { return hough_avx2_available() && hough_kernel() == HoughKernel::kAuto; }

namespace {

#define VIS_AVX2 __attribute__((target("avx2")))
using V = __m256d;

// a + s·d per lane (the scalar kernel's L0 + s·dL).
VIS_AVX2 inline V step(double a, double d, V s) {
  return _mm256_add_pd(_mm256_set1_pd(a), _mm256_mul_pd(s, _mm256_set1_pd(d)));
}
VIS_AVX2 inline unsigned mask_of(V m) { return unsigned(_mm256_movemask_pd(m)); }

// The table's θ boundary directions B_i (i in [0, T]) as (x, y) pairs, so
// that B_i and B_i+1 are one 32-byte load; copied once per thread and table.
struct Boundaries {
  const HoughTable* table = nullptr;
  int T = -1;
  std::vector<double> xy;
};
const Boundaries& boundaries(const HoughTable& tab) {
  thread_local Boundaries b;
  if (b.table != &tab || b.T != tab.theta_res()) {
    b.table = &tab, b.T = tab.theta_res();
    b.xy.resize(2 * (size_t(b.T) + 1));
    for (int i = 0; i <= b.T; ++i) b.xy[2 * size_t(i)] = tab.boundary_x(i), b.xy[2 * size_t(i) + 1] = tab.boundary_y(i);
  }
  return b;
}

// The words of v-bands [b0, b1] (Context::band_wlo/whi's min and max over
// them) as a sparse table: lo[k][b] over bands [b, b + 2^k), so that any
// range is two overlapping entries; rebuilt per thread when the bands change.
struct BandRanges {
  std::array<int, Context::kBands> wlo{}, whi{};
  bool built = false;
  int lo[7][Context::kBands], hi[7][Context::kBands];
};
const BandRanges& band_ranges(const Context& c) {
  thread_local BandRanges r;
  if (!r.built || r.wlo != c.band_wlo || r.whi != c.band_whi) {
    r.wlo = c.band_wlo, r.whi = c.band_whi, r.built = true;
    for (int b = 0; b < Context::kBands; ++b) r.lo[0][b] = r.wlo[size_t(b)], r.hi[0][b] = r.whi[size_t(b)];
    for (int k = 1; k < 7; ++k)
      for (int b = 0; b + (1 << k) <= Context::kBands; ++b) {
        r.lo[k][b] = std::min(r.lo[k - 1][b], r.lo[k - 1][b + (1 << (k - 1))]);
        r.hi[k][b] = std::max(r.hi[k - 1][b], r.hi[k - 1][b + (1 << (k - 1))]);
      }
  }
  return r;
}

// A θ texel near that of direction (nx, ny): atan2 by an odd least-squares
// polynomial (degree 11, within 5e-6 rad), scaled to [0, T − 1]. Only
// where the check of its boundaries starts, so its error does not matter.
VIS_AVX2 inline __m128i theta_guess(V nx, V ny, int T, V per_radian) {
  const V sign = _mm256_set1_pd(-0.0);
  const V ax = _mm256_andnot_pd(sign, nx), ay = _mm256_andnot_pd(sign, ny);
  const V mx = _mm256_max_pd(ax, ay), mn = _mm256_min_pd(ax, ay);
  const V t = _mm256_div_pd(mn, mx);  // in [0, 1]
  const V t2 = _mm256_mul_pd(t, t);
  static constexpr double kC[] = {-0.012299740014949267, 0.054082715295417916, -0.11769516695129117,
                                  0.1940198570541762,    -0.3326944166278559,  0.999980065638873};
  V p = _mm256_set1_pd(kC[0]);
  for (int i = 1; i < 6; ++i) p = _mm256_add_pd(_mm256_mul_pd(p, t2), _mm256_set1_pd(kC[i]));
  V a = _mm256_mul_pd(p, t);
  a = _mm256_blendv_pd(a, _mm256_sub_pd(_mm256_set1_pd(geom::kPi / 2), a), _mm256_cmp_pd(ay, ax, _CMP_GT_OQ));
  a = _mm256_blendv_pd(a, _mm256_sub_pd(_mm256_set1_pd(geom::kPi), a),
                       _mm256_cmp_pd(nx, _mm256_setzero_pd(), _CMP_LT_OQ));
  a = _mm256_or_pd(a, _mm256_and_pd(ny, sign));  // copysign(a, ny), a ≥ 0
  const V f = _mm256_mul_pd(_mm256_add_pd(a, _mm256_set1_pd(geom::kPi)), per_radian);
  const __m128i i = _mm256_cvttpd_epi32(f);  // NaN (inactive lanes): INT_MIN, clamped
  return _mm_min_epi32(_mm_max_epi32(i, _mm_setzero_si128()), _mm_set1_epi32(T - 1));
}

}  // namespace

VIS_AVX2 void hough_row_avx2(const Context& c, const Job& j, int y, int xa, int xb, const RowSteps& rs, HiddenMap& map,
                             BandStats& st) {
  const HoughTable& tab = *c.table;
  const int rres = tab.r_res();
  const EdgeLines& L0 = rs.L0;
  const EdgeLines& dL = rs.dL;
  const V zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const V sign = _mm256_set1_pd(-0.0);
  const V lane = _mm256_set_pd(3, 2, 1, 0);
  // r_bin's factors: (c/|n| + √2/2)·(R/√2), clamped to [0, R − 1].
  const V half_diag = _mm256_set1_pd(std::numbers::sqrt2 / 2);
  const V rscale = _mm256_set1_pd(rres / std::numbers::sqrt2);
  const V rmax = _mm256_set1_pd(double(rres - 1));
  const V per_radian = _mm256_set1_pd(tab.theta_res() / (2 * geom::kPi));  // θ texels per radian
  const V bands = _mm256_set1_pd(double(Context::kBands)), band_max = _mm256_set1_pd(double(Context::kBands - 1));
  const Boundaries& bd = boundaries(tab);
  const BandRanges& br = band_ranges(c);
  const bool row_in_slab = rs.t_row && c.in_slab(j, L0.hr);
  // A ring of groups of four lookups: a group is ORed kGroups − 1 groups
  // after its table words were prefetched.
  constexpr int kGroups = 4;
  Lookup ring[kGroups][4];
  int ring_n[kGroups] = {}, cur = 0;
  for (int x0 = xa; x0 <= xb; x0 += 4) {
    const int n = std::min(4, xb - x0 + 1);
    uint64_t* out[4] = {nullptr, nullptr, nullptr, nullptr};
    unsigned take = 0;
    for (int l = 0; l < n; ++l) {
      out[l] = map.texel(x0 + l, y);
      if (take_fragment(c, out[l], st)) take |= 1u << l;
    }
    if (!take) continue;
    const V s = _mm256_add_pd(_mm256_set1_pd(double(x0 - xa)), lane);
    const V orient = step(L0.orient, dL.orient, s), hr = step(L0.hr, dL.hr, s), qr = step(L0.qr, dL.qr, s);
    alignas(32) double hr_l[4], orient_l[4];
    _mm256_store_pd(hr_l, hr), _mm256_store_pd(orient_l, orient);
    // Slab lanes (hough_slab's path); the others are clipped fragments, done here in scalar code.
    // With h_R constant along the row (t_row), so is in_slab.
    unsigned slab = 0;
    if (rs.t_row) {
      if (row_in_slab) slab = take & mask_of(_mm256_cmp_pd(orient, zero, _CMP_NEQ_UQ));  // orient != 0
    } else {
      for (unsigned m = take; m; m &= m - 1) {
        const int l = std::countr_zero(m);
        if (c.in_slab(j, hr_l[l]) && orient_l[l] != 0) slab |= 1u << l;
      }
    }
    for (unsigned m = take & ~slab; m; m &= m - 1)
      general_fragment(c, j, x0 + std::countr_zero(m), y, out[std::countr_zero(m)]);
    st.fast_fragments += uint64_t(std::popcount(slab));
    if (!slab) continue;
    V off0 = zero, off1 = zero;
    if (c.decorrelate) {
      alignas(32) double o0[4] = {0, 0, 0, 0}, o1[4] = {0, 0, 0, 0};
      for (int l = 0; l < n; ++l) {
        const std::array<double, 2> o = c.offset(x0 + l, y);
        o0[l] = o[0], o1[l] = o[1];
      }
      off0 = _mm256_load_pd(o0), off1 = _mm256_load_pd(o1);
    }
    // The v-range of the vertices' projections, widened above their rounding.
    V v0 = _mm256_set1_pd(1e300), v1 = _mm256_set1_pd(-1e300);
    for (int k = 0; k < 3; ++k) {
      const V t =
          rs.t_row ? _mm256_set1_pd(rs.t[k]) : _mm256_div_pd(hr, _mm256_sub_pd(hr, _mm256_set1_pd(j.hv[size_t(k)])));
      const V v = _mm256_add_pd(qr, _mm256_mul_pd(t, _mm256_sub_pd(_mm256_set1_pd(j.qv[size_t(k)]), qr)));
      v0 = _mm256_min_pd(v, v0), v1 = _mm256_max_pd(v, v1);  // std::min(v0, v), std::max(v1, v)
    }
    const V mg =
        _mm256_mul_pd(_mm256_set1_pd(1e-6),
                      _mm256_add_pd(one, _mm256_max_pd(_mm256_andnot_pd(sign, v1), _mm256_andnot_pd(sign, v0))));
    v0 = _mm256_sub_pd(v0, _mm256_add_pd(mg, off1));
    v1 = _mm256_add_pd(v1, _mm256_sub_pd(mg, off1));
    slab &= ~mask_of(_mm256_or_pd(_mm256_cmp_pd(v1, zero, _CMP_LT_OQ), _mm256_cmp_pd(v0, one, _CMP_GT_OQ)));
    if (!slab) continue;
    // std::clamp(v·kBands, 0, kBands − 1), truncated.
    alignas(16) int b0[4], b1[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(b0),
                    _mm256_cvttpd_epi32(_mm256_min_pd(band_max, _mm256_max_pd(zero, _mm256_mul_pd(v0, bands)))));
    _mm_store_si128(reinterpret_cast<__m128i*>(b1),
                    _mm256_cvttpd_epi32(_mm256_min_pd(band_max, _mm256_max_pd(zero, _mm256_mul_pd(v1, bands)))));
    int w0[4], w1[4];
    for (unsigned m = slab; m; m &= m - 1) {
      const int l = std::countr_zero(m);
      int lo = c.words, hi = -1;
      if (b0[l] >= 0 && b0[l] <= b1[l]) {  // clamped to [0, kBands − 1] unless v is NaN
        const int level = 31 - std::countl_zero(unsigned(b1[l] - b0[l] + 1)), last = b1[l] - (1 << level) + 1;
        lo = std::min(br.lo[level][b0[l]], br.lo[level][last]), hi = std::max(br.hi[level][b0[l]], br.hi[level][last]);
      } else {
        for (int b = b0[l]; b <= b1[l]; ++b)
          lo = std::min(lo, c.band_wlo[size_t(b)]), hi = std::max(hi, c.band_whi[size_t(b)]);
      }
      w0[l] = lo, w1[l] = hi;
      if (lo > hi) slab &= ~(1u << l);
    }
    if (!slab) continue;
    const V sigma = _mm256_blendv_pd(_mm256_set1_pd(-1.0), one, _mm256_cmp_pd(orient, zero, _CMP_GT_OQ));
    const V hu = _mm256_add_pd(_mm256_set1_pd(0.5), off0), hv = _mm256_add_pd(_mm256_set1_pd(0.5), off1);
    alignas(16) int theta[3][4], r[3][4];
    unsigned flat_k[3] = {0, 0, 0};  // lanes whose edge k constrains nothing
    for (int k = 0; k < 3; ++k) {
      // Inside: a·u + b·v + g ≥ 0 at u = p_x + ½ + du, v = p_y + ½ + dv.
      const V a = _mm256_mul_pd(sigma, step(L0.a[k], dL.a[k], s));
      const V b = _mm256_mul_pd(sigma, step(L0.b[k], dL.b[k], s));
      const V g = _mm256_mul_pd(sigma, step(L0.g[k], dL.g[k], s));
      unsigned active = slab;
      if (const unsigned flat =
              slab & mask_of(_mm256_and_pd(_mm256_cmp_pd(a, zero, _CMP_EQ_OQ), _mm256_cmp_pd(b, zero, _CMP_EQ_OQ)))) {
        // An edge that constrains nothing, or a fragment outside it.
        alignas(32) double g_l[4];
        _mm256_store_pd(g_l, g);
        for (unsigned m = flat; m; m &= m - 1) {
          const int l = std::countr_zero(m);
          if (g_l[l] < 0) slab &= ~(1u << l);
        }
        active &= ~flat;
        flat_k[k] = flat;
      }
      const V cc = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a, hu), _mm256_mul_pd(b, hv)), g);
      const V nx = _mm256_xor_pd(a, sign), ny = _mm256_xor_pd(b, sign);
      const V len = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(nx, nx), _mm256_mul_pd(ny, ny)));
      const V f = _mm256_mul_pd(_mm256_add_pd(_mm256_div_pd(cc, len), half_diag), rscale);
      const __m128i rk = _mm256_cvttpd_epi32(_mm256_min_pd(rmax, _mm256_max_pd(zero, f)));
      // θ: the guess's texel where its boundaries bracket the direction
      // (B_i × n ≥ 0 > B_i+1 × n, as theta_bin decides it), else theta_bin's walk from it.
      const __m128i guess = theta_guess(nx, ny, tab.theta_res(), per_radian);
      _mm_store_si128(reinterpret_cast<__m128i*>(theta[k]), guess);
      // Lane l's (B_i, B_i+1) = (x, y, x', y'), transposed to four vectors.
      const double* xy = bd.xy.data();
      const V p0 = _mm256_loadu_pd(xy + 2 * theta[k][0]), p1 = _mm256_loadu_pd(xy + 2 * theta[k][1]);
      const V p2 = _mm256_loadu_pd(xy + 2 * theta[k][2]), p3 = _mm256_loadu_pd(xy + 2 * theta[k][3]);
      const V t0 = _mm256_unpacklo_pd(p0, p1), t1 = _mm256_unpackhi_pd(p0, p1);
      const V t2 = _mm256_unpacklo_pd(p2, p3), t3 = _mm256_unpackhi_pd(p2, p3);
      const V bx0 = _mm256_permute2f128_pd(t0, t2, 0x20), bx1 = _mm256_permute2f128_pd(t0, t2, 0x31);
      const V by0 = _mm256_permute2f128_pd(t1, t3, 0x20), by1 = _mm256_permute2f128_pd(t1, t3, 0x31);
      const V lo = _mm256_sub_pd(_mm256_mul_pd(bx0, ny), _mm256_mul_pd(by0, nx));
      const V up = _mm256_sub_pd(_mm256_mul_pd(bx1, ny), _mm256_mul_pd(by1, nx));
      const unsigned walk =
          active & mask_of(_mm256_or_pd(_mm256_cmp_pd(lo, zero, _CMP_LT_OQ), _mm256_cmp_pd(up, zero, _CMP_GE_OQ)));
      _mm_store_si128(reinterpret_cast<__m128i*>(r[k]), rk);
      if (walk) {
        alignas(32) double nx_l[4], ny_l[4];
        _mm256_store_pd(nx_l, nx), _mm256_store_pd(ny_l, ny);
        for (unsigned m = walk; m; m &= m - 1) {
          const int l = std::countr_zero(m);
          theta[k][l] = tab.theta_bin(nx_l[l], ny_l[l], theta[k][l]);
        }
      }
      for (unsigned m = flat_k[k]; m; m &= m - 1) theta[k][std::countr_zero(m)] = 0, r[k][std::countr_zero(m)] = 0;
    }
    // Queue this group's lookups with their words prefetched; OR the previous group's.
    Lookup* q = ring[cur];
    int nq = 0;
    for (unsigned m = slab; m; m &= m - 1) {
      const int l = std::countr_zero(m);
      Lookup& e = q[nq++];
      e.out = out[l], e.w0 = w0[l], e.w1 = w1[l];
      for (int k = 0; k < 3; ++k)
        e.at[k] = size_t(theta[k][l]) * size_t(rres) + size_t(r[k][l]),
        e.free[k] = flat_k[k] >> l & 1 ? ~uint64_t(0) : 0;
      for (int w = e.w0; w <= e.w1; ++w)
        for (int k = 0; k < 3; ++k) __builtin_prefetch(tab.word_plane(w) + e.at[k]);
    }
    ring_n[cur] = nq;
    cur = cur + 1 == kGroups ? 0 : cur + 1;
    for (int i = 0; i < ring_n[cur]; ++i) finish(c, ring[cur][i]);
    ring_n[cur] = 0;
  }
  for (int g = 0; g < kGroups; ++g)
    for (int i = 0; i < ring_n[g]; ++i) finish(c, ring[g][i]);
}

}  // namespace detail
}  // namespace vis

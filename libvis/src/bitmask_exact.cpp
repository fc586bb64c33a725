// The exact method of the bitmask visibility sampling, per fragment: which
// samples S_i have [S_i, R] meeting the triangle, decided exactly.
//  - Slab fragments (the triangle well inside the slab between the source
//    plane and R): the segment meets the triangle iff its line does, i.e.
//    iff the three orientations orient(R, V_k, V_k+1, S) agree with the
//    triangle's orientation seen from R. Their zero sets are the
//    backprojected edges, affine in the sample's (u, v): whole sample cells
//    are accepted or rejected from the values at their corners with an error
//    bound, and only the samples of cells that straddle an edge are tested
//    one by one (filtered predicate, CGAL where undecided).
//  - Other fragments (the triangle touches or crosses a plane, R lies in the
//    triangle's plane): the general closed segment–triangle test per sample.
// Based on: thesis ch. 12 §3.3-3.4 (backprojection, samples inside it).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string_view>

#include "bitmask_internal.h"

namespace vis::detail {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// VISCELL_EXACT_SETUP=scalar: one fragment's setup at a time (to compare the two paths).
[[maybe_unused]] bool scalar_exact_setup() {
  const char* v = std::getenv("VISCELL_EXACT_SETUP");
  return v && std::string_view(v) == "scalar";
}

#if defined(__x86_64__) || defined(__i386__)
/// Whether the AVX2 paths run: the CPU has AVX2 and VISCELL_EXACT_SETUP is not "scalar".
bool use_avx2() {
  static const bool on = __builtin_cpu_supports("avx2") && !scalar_exact_setup();
  return on;
}
#endif

/// What exact_slab needs of the source patch alone, computed once per row instead of per fragment.
struct SlabConstants {
  Vec3d wu, wv;  ///< (V × ns) / |ns|², (ns × U) / |ns|²: the (u, v) of a point d = X − C are d·wu, d·wv
  double k[3];   ///< 4.5 (|C_q| + |U_q| + |V_q|) + 4.5 (|U_q| + |V_q|): the patch's part of the bound t
  double edge;   ///< the shorter patch edge
  explicit SlabConstants(const Context& c) {
    const Patch& P = c.source;
    const Vec3d a = cross(P.v, c.ns), b = cross(c.ns, P.u);
    for (int q = 0; q < 3; ++q) {
      wu[size_t(q)] = a[size_t(q)] / c.nss, wv[size_t(q)] = b[size_t(q)] / c.nss;
      k[q] = 4.5 * (std::fabs(P.corner[size_t(q)]) + std::fabs(P.u[size_t(q)]) + std::fabs(P.v[size_t(q)])) +
             4.5 * (std::fabs(P.u[size_t(q)]) + std::fabs(P.v[size_t(q)]));
    }
    edge = std::sqrt(std::min(dot(P.u, P.u), dot(P.v, P.v)));
  }
};

bool segment_in_plane_meets(const Job& j, const Vec3d& s, const Vec3d& r) {
  return geom::segment_meets_triangle(s, r, j.v[0], j.v[1], j.v[2]);
}

/// The planes through R and the triangle's edges, and their filter bounds
/// over the samples.
[[gnu::always_inline]] inline void edge_planes(const Context& c, const Job& j, const Vec3d& R, FilteredPlane (&e)[3],
                                               double (&eb)[3]) {
  const std::array<double, 3> cm = c.cmax_from(R);
  for (int k = 0; k < 3; ++k) {
    e[k].set(R, j.v[size_t(k)], j.v[size_t((k + 1) % 3)]);
    eb[k] = e[k].bound(cm);
  }
}

/// What a slab fragment needs before its cells: the planes through R and the triangle's edges
/// with their filter bounds over the samples, the triangle's orientation σ seen from R (0: R in
/// its plane, not a slab fragment), the edge functions g_k(u, v) = σ·ñ_k·(C + uU + vV − R)
/// (inside where all ≥ 0) with E_k bounding |g̃_k − σ·orient_k| at any effective sample (see
/// the derivation in docs/ACCURACY.md: rounding of ñ (eb), of the sample point, of a, b, c, of
/// g̃), and the (u, v) box of the three projected vertices before its margin.
struct SlabSetup {
  FilteredPlane e[3];
  double eb[3];
  int sigma = 0;
  double a[3], b[3], g0[3], E[3];
  double u0, u1, v0, v1, tmax;
};

/// The setup of one fragment, in the operation order slab_setup4 repeats lane by lane.
[[gnu::always_inline]] inline void slab_setup(const Context& c, const SlabConstants& K, const Job& j, const Vec3d& R,
                                              SlabSetup& s, BandStats& st) {
  edge_planes(c, j, R, s.e, s.eb);
  const Vec3d& V2 = j.v[2];
  s.sigma = s.e[0].sign(V2, s.e[0].bound({std::fabs(V2[0] - R[0]), std::fabs(V2[1] - R[1]), std::fabs(V2[2] - R[2])}),
                        st.exact_fallbacks);
  if (s.sigma == 0) return;
  const Patch& P = c.source;
  const Vec3d CR = sub(P.corner, R);
  for (int k = 0; k < 3; ++k) {
    const Vec3d& n = s.e[k].n;
    s.a[k] = s.sigma * dot(n, P.u), s.b[k] = s.sigma * dot(n, P.v), s.g0[k] = s.sigma * dot(n, CR);
    double t = 0;
    for (int q = 0; q < 3; ++q) t += std::fabs(n[q]) * (K.k[q] + 4 * std::fabs(CR[q]));
    s.E[k] =
        2 * (s.eb[k] + kEps * t + 3 * kEps * (1.5 * std::fabs(s.a[k]) + 1.5 * std::fabs(s.b[k]) + std::fabs(s.g0[k])));
  }
  // The backprojection's (u, v) bounding box from the projected vertices ((d × V)·ns / |ns|² and
  // (U × d)·ns / |ns|² as triple products: equal up to rounding, far below the margin).
  const double hr = c.height(R);
  s.u0 = 1e300, s.u1 = -1e300, s.v0 = 1e300, s.v1 = -1e300, s.tmax = 0;
  for (int k = 0; k < 3; ++k) {
    const Vec3d& X = j.v[size_t(k)];
    const double t = hr / (hr - j.hv[size_t(k)]);
    s.tmax = std::max(s.tmax, t);
    const Vec3d d = sub({R[0] + t * (X[0] - R[0]), R[1] + t * (X[1] - R[1]), R[2] + t * (X[2] - R[2])}, P.corner);
    const double pu = dot(d, K.wu), pv = dot(d, K.wv);
    s.u0 = std::min(s.u0, pu), s.u1 = std::max(s.u1, pu), s.v0 = std::min(s.v0, pv), s.v1 = std::max(s.v1, pv);
  }
}

// Four fragments' setups at once in AVX2 registers (GCC vector types; chosen at run time, else
// slab_setup per fragment): each lane does the scalar operations of slab_setup in the same order
// (IEEE +, −, ×, ÷ elementwise, no contraction), so every value and decision is the scalar one's.
// Lanes past `n` repeat lane 0 and are not stored.
#if defined(__x86_64__) || defined(__i386__)
#define VISCELL_EXACT_AVX2 1
using v4d = double __attribute__((vector_size(32)));
using v4u = uint64_t __attribute__((vector_size(32)));
#define VISCELL_AVX2 __attribute__((target("avx2"))) [[gnu::always_inline]] inline
VISCELL_AVX2 v4d vabs(v4d x) { return (v4d)((v4u)x & ~(uint64_t(1) << 63)); }
VISCELL_AVX2 v4d vmax(v4d a, v4d b) { return a < b ? b : a; }  // std::max(a, b)
VISCELL_AVX2 v4d vmin(v4d a, v4d b) { return b < a ? b : a; }  // std::min(a, b)
#undef VISCELL_AVX2

__attribute__((target("avx2"))) void slab_setup4(const Context& c, const SlabConstants& K, const Job& j, const Vec3d* R,
                                                 int n, SlabSetup* s, BandStats& st) {
  v4d r[3];
  for (int q = 0; q < 3; ++q)
    for (int l = 0; l < 4; ++l) r[q][l] = R[l < n ? l : 0][size_t(q)];
  v4d cm[3];
  for (int q = 0; q < 3; ++q) cm[q] = vmax(vabs(c.smin[size_t(q)] - r[q]), vabs(c.smax[size_t(q)] - r[q]));
  v4d nk[3][3], perm[3][3], eb[3];
  for (int k = 0; k < 3; ++k) {
    const Vec3d& A = j.v[size_t(k)];
    const Vec3d& B = j.v[size_t((k + 1) % 3)];
    const v4d ax = A[0] - r[0], ay = A[1] - r[1], az = A[2] - r[2];
    const v4d bx = B[0] - r[0], by = B[1] - r[1], bz = B[2] - r[2];
    nk[k][0] = ay * bz - az * by, nk[k][1] = az * bx - ax * bz, nk[k][2] = ax * by - ay * bx;
    perm[k][0] = vabs(ay * bz) + vabs(az * by), perm[k][1] = vabs(az * bx) + vabs(ax * bz),
    perm[k][2] = vabs(ax * by) + vabs(ay * bx);
    eb[k] = kOrientErr * (perm[k][0] * cm[0] + perm[k][1] * cm[1] + perm[k][2] * cm[2]);
  }
  const Vec3d& V2 = j.v[2];
  const v4d d0 = V2[0] - r[0], d1 = V2[1] - r[1], d2 = V2[2] - r[2];
  const v4d val = nk[0][0] * d0 + nk[0][1] * d1 + nk[0][2] * d2;
  const v4d bnd = kOrientErr * (perm[0][0] * vabs(d0) + perm[0][1] * vabs(d1) + perm[0][2] * vabs(d2));
  v4d sg;
  for (int l = 0; l < 4; ++l) {
    SlabSetup& o = s[l < n ? l : 0];
    const bool real = l < n;
    for (int k = 0; k < 3; ++k) {
      FilteredPlane& e = o.e[k];
      e.p = R[l < n ? l : 0], e.q = j.v[size_t(k)], e.r = j.v[size_t((k + 1) % 3)];
      e.n = {nk[k][0][l], nk[k][1][l], nk[k][2][l]};
      e.perm = {perm[k][0][l], perm[k][1][l], perm[k][2][l]};
      if (real) o.eb[k] = eb[k][l];
    }
    int sigma;
    if (val[l] > bnd[l]) sigma = 1;
    else if (val[l] < -bnd[l]) sigma = -1;
    else if (real) ++st.exact_fallbacks, sigma = o.e[0].exact_sign(V2);
    else sigma = s[0].sigma;
    if (real) o.sigma = sigma;
    sg[l] = sigma;
  }
  const Patch& P = c.source;
  const v4d cr[3] = {P.corner[0] - r[0], P.corner[1] - r[1], P.corner[2] - r[2]};
  v4d a[3], b[3], g0[3], E[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = sg * ((nk[k][0] * P.u[0] + nk[k][1] * P.u[1]) + nk[k][2] * P.u[2]);
    b[k] = sg * ((nk[k][0] * P.v[0] + nk[k][1] * P.v[1]) + nk[k][2] * P.v[2]);
    g0[k] = sg * ((nk[k][0] * cr[0] + nk[k][1] * cr[1]) + nk[k][2] * cr[2]);
    v4d t = {0, 0, 0, 0};
    for (int q = 0; q < 3; ++q) t += vabs(nk[k][q]) * (K.k[q] + 4 * vabs(cr[q]));
    E[k] = 2 * (eb[k] + kEps * t + 3 * kEps * (1.5 * vabs(a[k]) + 1.5 * vabs(b[k]) + vabs(g0[k])));
  }
  const v4d hr =
      c.side * ((c.ns[0] * (r[0] - P.corner[0]) + c.ns[1] * (r[1] - P.corner[1])) + c.ns[2] * (r[2] - P.corner[2]));
  v4d u0 = {1e300, 1e300, 1e300, 1e300}, u1 = -u0, v0 = u0, v1 = -u0, tmax = {0, 0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const Vec3d& X = j.v[size_t(k)];
    const v4d t = hr / (hr - j.hv[size_t(k)]);
    tmax = vmax(tmax, t);
    const v4d dx = (r[0] + t * (X[0] - r[0])) - P.corner[0], dy = (r[1] + t * (X[1] - r[1])) - P.corner[1],
              dz = (r[2] + t * (X[2] - r[2])) - P.corner[2];
    const v4d pu = (dx * K.wu[0] + dy * K.wu[1]) + dz * K.wu[2], pv = (dx * K.wv[0] + dy * K.wv[1]) + dz * K.wv[2];
    u0 = vmin(u0, pu), u1 = vmax(u1, pu), v0 = vmin(v0, pv), v1 = vmax(v1, pv);
  }
  for (int l = 0; l < n; ++l) {
    SlabSetup& o = s[l];
    for (int k = 0; k < 3; ++k) o.a[k] = a[k][l], o.b[k] = b[k][l], o.g0[k] = g0[k][l], o.E[k] = E[k][l];
    o.u0 = u0[l], o.u1 = u1[l], o.v0 = v0[l], o.v1 = v1[l], o.tmax = tmax[l];
  }
}

// Four samples of a straddling cell (su, sv: their undisplaced (u, v)): per lane the scalar loop's
// edge values and comparisons, in bits 0–3 "inside all three edges by more than E", in bits 4–7
// "outside one by more than E".
__attribute__((target("avx2"))) unsigned straddle4(const double* su, const double* sv, const std::array<double, 2>& off,
                                                   const SlabSetup& s) {
  v4d u, v;
  std::memcpy(&u, su, sizeof u);
  std::memcpy(&v, sv, sizeof v);
  u += off[0], v += off[1];
  using v4l = int64_t __attribute__((vector_size(32)));
  v4l in = {-1, -1, -1, -1}, out = {0, 0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const v4d g = s.a[k] * u + s.b[k] * v + s.g0[k];
    in &= g > s.E[k];
    out |= g < -s.E[k];
  }
  unsigned m = 0;
  for (int l = 0; l < 4; ++l) m |= (in[l] ? 1u : 0u) << l | (out[l] ? 1u : 0u) << (4 + l);
  return m;
}
#endif  // x86

/// A slab fragment's samples from its setup (σ ≠ 0).
void slab_cells(const Context& c, const SlabConstants& K, const SlabSetup& s, const std::array<double, 2>& off,
                uint64_t* out, BandStats& st) {
  const double* a = s.a;
  const double* b = s.b;
  const double* g0 = s.g0;
  const double* E = s.E;
  const int sigma = s.sigma;
  auto g = [&](int k, double u, double v) { return a[k] * u + b[k] * v + g0[k]; };
  const Patch& P = c.source;
  // The box widened above the projections' rounding; then the cells it may touch (one more on
  // each side).
  double u0 = s.u0, u1 = s.u1, v0 = s.v0, v1 = s.v1;
  const double mg = 1e-6 * (1 + std::max({std::fabs(u0), std::fabs(u1), std::fabs(v0), std::fabs(v1)})) +
                    1e-10 * s.tmax * c.scale / K.edge;
  u0 -= mg + off[0], u1 += mg - off[0], v0 -= mg + off[1], v1 += mg - off[1];  // in undisplaced (u, v)
  if (u1 < 0 || v1 < 0 || u0 > 1 || v0 > 1) {
    ++st.backprojection_misses;
    return;
  }
  // A sample with u in [u0, u1] has its cell int(u·G) in [floor(u0·G), floor(u1·G)]:
  // u0 lies 1e-6 below the true minimum, far more than int(u·G)'s rounding.
  const int G = c.G;
  auto cell_of = [G](double x) { return std::clamp(int(std::floor(x * G)), 0, G - 1); };
  const int cu0 = cell_of(u0), cu1 = cell_of(u1), cv0 = cell_of(v0), cv1 = cell_of(v1);

  for (int cv = cv0; cv <= cv1; ++cv)
    for (int cu = cu0; cu <= cu1; ++cu) {
      const SampleCell& cell = c.cells[size_t(cv) * G + cu];
      if (cell.count == 0) continue;
      // Effective (u, v) of the cell's samples: fl(u + du) is monotone in u.
      const double ul = cell.ulo + off[0], uh = cell.uhi + off[0], vl = cell.vlo + off[1], vh = cell.vhi + off[1];
      bool outside = false;
      int straddle = 0;  // edges the cell straddles (bit k)
      for (int k = 0; k < 3 && !outside; ++k) {
        const double gmin = g(k, a[k] >= 0 ? ul : uh, b[k] >= 0 ? vl : vh);
        const double gmax = g(k, a[k] >= 0 ? uh : ul, b[k] >= 0 ? vh : vl);
        if (gmax < -E[k]) outside = true;
        else if (!(gmin > E[k])) straddle |= 1 << k;
      }
      if (outside) continue;
      if (straddle == 0) {  // every sample of the cell is inside
        const uint32_t* cw = c.cell_words.data() + cell.first;
        const uint64_t* cb = c.cell_bits.data() + cell.first;
        for (uint32_t q = 0; q < cell.count; ++q) out[cw[q]] |= cb[q];
        continue;
      }
      // Straddling cell: every sample's three edge values, without branches; the
      // few within E_k of an edge are decided by the exact predicate.
      const double* su = c.cell_u.data() + cell.sfirst;
      const double* sv = c.cell_v.data() + cell.sfirst;
      const uint32_t* si = c.cell_index.data() + cell.sfirst;
      uint32_t q = 0;
#ifdef VISCELL_EXACT_AVX2
      if (use_avx2())
        for (; q + 4 <= cell.scount; q += 4) {
          const unsigned m = straddle4(su + q, sv + q, off, s);
          for (uint32_t l = 0; l < 4; ++l) {
            const uint32_t i = si[q + l];
            out[i >> 6] |= uint64_t(m >> l & 1) << (i & 63);
            if ((m >> l | m >> (4 + l)) & 1) continue;
            const Vec3d S = c.decorrelate ? P.at(su[q + l] + off[0], sv[q + l] + off[1]) : c.S[i];
            bool hit = true;
            for (int k = 0; k < 3 && hit; ++k) hit = sigma * s.e[k].sign(S, s.eb[k], st.exact_fallbacks) >= 0;
            out[i >> 6] |= uint64_t(hit) << (i & 63);
          }
        }
#endif
      for (; q < cell.scount; ++q) {
        const double u = su[q] + off[0], v = sv[q] + off[1];
        const double g0v = g(0, u, v), g1v = g(1, u, v), g2v = g(2, u, v);
        const bool in = (g0v > E[0]) & (g1v > E[1]) & (g2v > E[2]);
        const bool out_sure = (g0v < -E[0]) | (g1v < -E[1]) | (g2v < -E[2]);
        const uint32_t i = si[q];
        out[i >> 6] |= uint64_t(in) << (i & 63);
        if (in | out_sure) continue;
        const Vec3d S = c.decorrelate ? P.at(u, v) : c.S[i];
        bool hit = true;
        for (int k = 0; k < 3 && hit; ++k) hit = sigma * s.e[k].sign(S, s.eb[k], st.exact_fallbacks) >= 0;
        out[i >> 6] |= uint64_t(hit) << (i & 63);
      }
    }
}

/// Any fragment: the closed segment–triangle test per sample.
void exact_general(const Context& c, const Job& j, const Vec3d& R, const std::array<double, 2>& off, uint64_t* out,
                   BandStats& st) {
  const int s2 = j.plane.sign(
      R, j.plane.bound({std::fabs(R[0] - j.v[0][0]), std::fabs(R[1] - j.v[0][1]), std::fabs(R[2] - j.v[0][2])}),
      st.exact_fallbacks);
  FilteredPlane e[3];
  double eb[3];
  edge_planes(c, j, R, e, eb);
  const double side_bound = j.plane.bound(c.cmax_from(j.v[0]));
  for (int w = 0; w < c.words; ++w) {
    // Candidates: samples not strictly on R's side of the triangle's plane (when known).
    uint64_t cand = c.full[size_t(w)] & ~out[w];
    if (!c.decorrelate) {
      if (j.uniform_side != 0) cand = (s2 != 0 && s2 == j.uniform_side) ? 0 : cand;
      else if (s2 > 0) cand &= j.neg[size_t(w)] | j.zero[size_t(w)];
      else if (s2 < 0) cand &= j.pos[size_t(w)] | j.zero[size_t(w)];
    }
    while (cand) {
      const int bit = std::countr_zero(cand);
      cand &= cand - 1;
      const size_t i = size_t(w) * 64 + size_t(bit);
      const Vec3d S = c.decorrelate ? c.source.at(c.samples[i][0] + off[0], c.samples[i][1] + off[1]) : c.S[i];
      int ss;
      if (!c.decorrelate)
        ss = j.uniform_side != 0              ? j.uniform_side
             : (j.zero[size_t(w)] >> bit & 1) ? 0
             : (j.pos[size_t(w)] >> bit & 1)  ? 1
                                              : -1;
      else ss = j.plane.sign(S, side_bound, st.exact_fallbacks);
      if (ss != 0 && ss == s2) continue;  // both strictly on one side
      bool hit;
      if (ss == 0 && s2 == 0) {
        hit = segment_in_plane_meets(j, S, R);  // the segment lies in the triangle's plane
      } else {
        int sg[3];
        for (int k = 0; k < 3; ++k) sg[k] = e[k].sign(S, eb[k], st.exact_fallbacks);
        hit = (sg[0] >= 0 && sg[1] >= 0 && sg[2] >= 0) || (sg[0] <= 0 && sg[1] <= 0 && sg[2] <= 0);
      }
      if (hit) out[w] |= uint64_t(1) << bit;
    }
  }
}

}  // namespace

void exact_row(const Context& c, const Job& j, int y, int xa, int xb, HiddenMap& map, BandStats& st) {
  const SlabConstants K(c);
  // Slab fragments are set up four at a time; each texel's mask is its own, so the order in which
  // they are finished does not matter.
  int lane_x[4];
  Vec3d lane_R[4];
  std::array<double, 2> lane_off[4];
  SlabSetup setups[4];
  int n = 0;
#ifdef VISCELL_EXACT_AVX2
  const bool avx2 = use_avx2();
#else
  constexpr bool avx2 = false;
#endif
  const int batch = avx2 ? 4 : 1;
  auto flush = [&] {
    if (n == 0) return;
#ifdef VISCELL_EXACT_AVX2
    if (n > 1) slab_setup4(c, K, j, lane_R, n, setups, st);
    else
#endif
      slab_setup(c, K, j, lane_R[0], setups[0], st);
    for (int l = 0; l < n; ++l) {
      uint64_t* out = map.texel(lane_x[l], y);
      if (setups[l].sigma != 0) {
        slab_cells(c, K, setups[l], lane_off[l], out, st);
        ++st.fast_fragments;
      } else {
        exact_general(c, j, lane_R[l], lane_off[l], out, st);  // R in the triangle's plane
      }
    }
    n = 0;
  };
  for (int x = xa; x <= xb; ++x) {
    uint64_t* out = map.texel(x, y);
    if (!take_fragment(c, out, st)) continue;
    const Vec3d R = c.points->texel(x, y);
    const std::array<double, 2> off = c.offset(x, y);
    if (c.in_slab(j, c.height(R))) {
      lane_x[n] = x, lane_R[n] = R, lane_off[n] = off;
      if (++n == batch) flush();
      continue;
    }
    exact_general(c, j, R, off, out, st);
  }
  flush();
}

}  // namespace vis::detail

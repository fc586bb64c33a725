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
#include <limits>

#include "bitmask_internal.h"

namespace vis::detail {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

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

/// Slab fragment; false when R lies in the triangle's plane (not decided here).
bool exact_slab(const Context& c, const SlabConstants& K, const Job& j, const Vec3d& R,
                const std::array<double, 2>& off, uint64_t* out, BandStats& st) {
  FilteredPlane e[3];
  double eb[3];
  edge_planes(c, j, R, e, eb);
  const Vec3d& V2 = j.v[2];
  const int sigma = e[0].sign(
      V2, e[0].bound({std::fabs(V2[0] - R[0]), std::fabs(V2[1] - R[1]), std::fabs(V2[2] - R[2])}), st.exact_fallbacks);
  if (sigma == 0) return false;

  // The edge functions g_k(u, v) = σ·ñ_k·(C + uU + vV − R), inside where all ≥ 0,
  // and E_k bounding |g̃_k − σ·orient_k| at any effective sample (see the derivation
  // in docs/ACCURACY.md: rounding of ñ (eb), of the sample point, of a, b, c, of g̃).
  const Patch& P = c.source;
  const Vec3d CR = sub(P.corner, R);
  double a[3], b[3], g0[3], E[3];
  for (int k = 0; k < 3; ++k) {
    const Vec3d& n = e[k].n;
    a[k] = sigma * dot(n, P.u), b[k] = sigma * dot(n, P.v), g0[k] = sigma * dot(n, CR);
    double t = 0;
    for (int q = 0; q < 3; ++q) t += std::fabs(n[q]) * (K.k[q] + 4 * std::fabs(CR[q]));
    E[k] = 2 * (eb[k] + kEps * t + 3 * kEps * (1.5 * std::fabs(a[k]) + 1.5 * std::fabs(b[k]) + std::fabs(g0[k])));
  }
  auto g = [&](int k, double u, double v) { return a[k] * u + b[k] * v + g0[k]; };

  // The backprojection's (u, v) bounding box from the projected vertices, widened
  // above their rounding; then the cells it may touch (one more on each side).
  const double hr = c.height(R);
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300, tmax = 0;
  for (int k = 0; k < 3; ++k) {
    const Vec3d& X = j.v[size_t(k)];
    const double t = hr / (hr - j.hv[size_t(k)]);
    tmax = std::max(tmax, t);
    const Vec3d d = sub({R[0] + t * (X[0] - R[0]), R[1] + t * (X[1] - R[1]), R[2] + t * (X[2] - R[2])}, P.corner);
    // (d × V)·ns / |ns|² and (U × d)·ns / |ns|², as triple products: equal up to rounding, far
    // below the margin mg.
    const double pu = dot(d, K.wu), pv = dot(d, K.wv);
    u0 = std::min(u0, pu), u1 = std::max(u1, pu), v0 = std::min(v0, pv), v1 = std::max(v1, pv);
  }
  const double mg = 1e-6 * (1 + std::max({std::fabs(u0), std::fabs(u1), std::fabs(v0), std::fabs(v1)})) +
                    1e-10 * tmax * c.scale / K.edge;
  u0 -= mg + off[0], u1 += mg - off[0], v0 -= mg + off[1], v1 += mg - off[1];  // in undisplaced (u, v)
  if (u1 < 0 || v1 < 0 || u0 > 1 || v0 > 1) {
    ++st.backprojection_misses;
    return true;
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
      for (uint32_t q = 0; q < cell.scount; ++q) {
        const double u = su[q] + off[0], v = sv[q] + off[1];
        const double g0v = g(0, u, v), g1v = g(1, u, v), g2v = g(2, u, v);
        const bool in = (g0v > E[0]) & (g1v > E[1]) & (g2v > E[2]);
        const bool out_sure = (g0v < -E[0]) | (g1v < -E[1]) | (g2v < -E[2]);
        const uint32_t i = si[q];
        out[i >> 6] |= uint64_t(in) << (i & 63);
        if (in | out_sure) continue;
        const Vec3d S = c.decorrelate ? P.at(u, v) : c.S[i];
        bool hit = true;
        for (int k = 0; k < 3 && hit; ++k) hit = sigma * e[k].sign(S, eb[k], st.exact_fallbacks) >= 0;
        out[i >> 6] |= uint64_t(hit) << (i & 63);
      }
    }
  return true;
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
  for (int x = xa; x <= xb; ++x) {
    uint64_t* out = map.texel(x, y);
    if (!take_fragment(c, out, st)) continue;
    const Vec3d R = c.points->texel(x, y);
    const std::array<double, 2> off = c.offset(x, y);
    if (c.in_slab(j, c.height(R)) && exact_slab(c, K, j, R, off, out, st)) {
      ++st.fast_fragments;
      continue;
    }
    exact_general(c, j, R, off, out, st);
  }
}

}  // namespace vis::detail

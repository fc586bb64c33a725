// The exact rules of the slicemap voxelization, orthographic and perspective:
// coverage (top-left tie break) and each crossing-versus-cell comparison
// decided with exact predicates behind double filters, and the exact pass
// over a tile for surface and the solid modes.
// Based on: thesis ch. 7 §3.2, §3.4 (rasterization in the grid, solid
// voxelization), with the exact cell centres of SPEC.md.
#include <algorithm>
#include <cmath>

#include "geom/vec.h"
#include "slicemap_internal.h"

namespace vis::detail::slicemap {
namespace {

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
  return orient2d_at({pa[0], pa[1]}, {pb[0], pb[1]}, job.ax[0], 2 * int64_t(x) + 1, job.ax[1], 2 * int64_t(y) + 1);
}

inline double cmag_of(const ExactTri& e) {
  double c = 0;
  for (const auto& q : e.g) c = std::max({c, std::fabs(q[0]), std::fabs(q[1])});
  return c;
}

// Exact "w(h) <= crossing depth at the centre of (x, y)" (positive orientation).
inline bool exact_at_or_before(const Job& job, const ExactTri& e, int x, int y, int64_t h) {
  return orient3d_at(e.p[0], e.p[1], e.p[2], job.ax[0], 2 * int64_t(x) + 1, job.ax[1], 2 * int64_t(y) + 1, job.ax[2],
                     h) <= 0;
}

// Calls fn(x, y, m_or_cell) for each exact fragment: for solid, m = number of
// centres at or before the crossing; for surface, the cell (or skips).
template <class Fn>
inline void exact_fragments(const Job& job, const Tile& tile, uint32_t t, bool surface, uint64_t& fallbacks, Fn&& fn) {
  const ExactTri e = exact_tri(job, t);
  if (e.orientation == 0) return;
  double umin = e.g[0][0], umax = umin, vmin = e.g[0][1], vmax = vmin;
  for (const auto& q : e.g) {
    umin = std::min(umin, q[0]), umax = std::max(umax, q[0]);
    vmin = std::min(vmin, q[1]), vmax = std::max(vmax, q[1]);
  }
  const auto [x0, x1, y0, y1] = pixel_window(tile, umin, umax, vmin, vmax, 1);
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
        int64_t k =
            std::isfinite(tz) ? std::clamp<int64_t>(int64_t(std::floor(std::clamp(tz, -1.0, double(n)))), 0, n - 1) : 0;
        while (k > 0 && !exact_at_or_before(job, e, int(x), int(y), 2 * k)) --k;
        while (k < n - 1 && exact_at_or_before(job, e, int(x), int(y), 2 * (k + 1))) ++k;
        if (!exact_at_or_before(job, e, int(x), int(y), 2 * k)) continue;  // before the near plane
        if (k == n - 1) {
          // Beyond the far plane unless the crossing is at or before it.
          const int s = orient3d_at(e.p[0], e.p[1], e.p[2], job.ax[0], 2 * x + 1, job.ax[1], 2 * y + 1, job.ax[2],
                                    2 * int64_t(n));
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
  const auto [x0, x1, y0, y1] = pixel_window(tile, bx0, bx1, by0, by1, 1);
  if (x0 > x1 || y0 > y1) return;
  // Edge normals and error margins of the double filter (camera coordinates
  // carry a relative error of a few ulps of |p - eye|; the margin is far above it).
  Vec3d nrm[3];
  double L[3], tie[3][2];
  for (int i = 0; i < 3; ++i) L[i] = std::max({std::fabs(A[i][0]), std::fabs(A[i][1]), std::fabs(A[i][2])});
  for (int i = 0; i < 3; ++i) {
    nrm[i] = geom::cross(A[i], A[(i + 1) % 3]);
    tie[i][0] = tie[i][1] = 2;  // not computed yet
  }
  const Vec3d n = geom::cross(geom::sub(A[1], A[0]), geom::sub(A[2], A[0]));
  const double nA = geom::dot(n, A[0]);
  const int N = job.N;
  for (int64_t y = y0; y <= y1; ++y)
    for (int64_t x = x0; x <= x1; ++x) {
      const Vec3d Q = job.cam.ray(int(x), int(y));
      const double qm = std::fabs(Q[0]) + std::fabs(Q[1]) + 1;
      bool in = true;
      for (int i = 0; i < 3 && in; ++i) {
        const double E = geom::dot(nrm[i], Q);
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
      const double nQ = geom::dot(n, Q);
      const double tz = nQ != 0 ? job.cam.slice_of(1.0 / (nA / nQ)) : 0.5 * N;
      auto before = [&](int64_t h) { return persp_depth(job.ecam, P[0], P[1], P[2], 2 * x + 1, 2 * y + 1, h) <= 0; };
      if (!surface) {
        int64_t m = prefix_count(tz, N);
        if (m < 0) m = N / 2;
        while (m > 0 && !before(2 * (m - 1) + 1)) --m;
        while (m < N && before(2 * m + 1)) ++m;
        fn(int(x), int(y), m);
      } else {
        int64_t k =
            std::isfinite(tz) ? std::clamp<int64_t>(int64_t(std::floor(std::clamp(tz, -1.0, double(N)))), 0, N - 1) : 0;
        while (k > 0 && !before(2 * k)) --k;
        while (k < N - 1 && before(2 * (k + 1))) ++k;
        if (!before(2 * k)) continue;  // before the near plane
        if (k == N - 1 && persp_depth(job.ecam, P[0], P[1], P[2], 2 * x + 1, 2 * y + 1, 2 * int64_t(N)) < 0)
          continue;  // beyond the far plane
        fn(int(x), int(y), k);
      }
    }
}

}  // namespace

void rasterize_exact(const Job& job, Tile& tile, const uint32_t* ids, size_t count, TileCounts& tc) {
  const bool solid = needs_solid(job.opt.mode);
  auto sink = [&](int x, int y, int64_t v) {
    ++tc.fragments;
    tile.touched[tile.local(x, y)] = 1;
    uint64_t* col = tile.col(x, y);
    if (solid) toggle_prefix(col, v);
    else set_bit(col, v);
  };
  for_each_triangle(job, ids, count, [&](uint32_t id) {
    if (job.persp) exact_fragments_persp(job, tile, id, !solid, tc.fallbacks, sink);
    else exact_fragments(job, tile, id, !solid, tc.fallbacks, sink);
  });
}

}  // namespace vis::detail::slicemap

#pragma once
/// Exact predicates at grid samples, for the `exact` raster rules and for
/// the checks that classify disagreements: signs of orientation determinants
/// whose query point is a grid sample given exactly as a rational (a cell
/// centre or corner), on double input coordinates. Interval arithmetic
/// first, exact rationals (CGAL) when the interval contains 0; CGAL stays
/// inside exact_grid.cpp. Orientation of three double points is
/// geom::orient2d (geom/predicates.h).

#include <cstdint>

#include "geom/mesh.h"

namespace vis {

/// One grid axis: the coordinate of half-index h is lo + h · (hi − lo) / (2n)
/// exactly (h = 2i + 1: centre of cell i; h = 2i: its lower boundary).
struct ExactAxis {
  double lo = 0, hi = 1;
  int64_t n = 1;
};

/// Sign of (b − a) × (q − a) with q = (u(hu), v(hv)), exactly.
int orient2d_at(const geom::Vec2d& a, const geom::Vec2d& b, const ExactAxis& u, int64_t hu, const ExactAxis& v,
                int64_t hv);

/// Sign of ((p1 − p0) × (p2 − p0)) · (q − p0) with q = (u(hu), v(hv), w(hw)), exactly.
int orient3d_at(const geom::Vec3d& p0, const geom::Vec3d& p1, const geom::Vec3d& p2, const ExactAxis& u, int64_t hu,
                const ExactAxis& v, int64_t hv, const ExactAxis& w, int64_t hw);

/// Sign of x − ax(h), exactly.
int compare_at(double x, const ExactAxis& ax, int64_t h);

/// A perspective camera for exact predicates: camera coordinates c(p) =
/// (row[0]·(p−eye), row[1]·(p−eye), row[2]·(p−eye)) exactly (rationals of the
/// doubles); the ray of half-indices (hx, hy) has the direction Q = (x(hx),
/// y(hy), 1) and the depth of half-index hd is d(hd).
struct ExactCamera {
  geom::Vec3d eye{0, 0, 0};
  geom::Vec3d row[3];
  ExactAxis x, y, d;
};

/// Sign of det[A, B, C] = A · (B × C) of the camera coordinates, exactly.
int persp_orient(const ExactCamera& cam, const geom::Vec3d& a, const geom::Vec3d& b, const geom::Vec3d& c);

/// Sign of (A × B) · Q(hx, hy), exactly.
int persp_edge(const ExactCamera& cam, const geom::Vec3d& a, const geom::Vec3d& b, int64_t hx, int64_t hy);

/// Sign of component `comp` (0 or 1) of A × B, exactly (the top-left tie break).
int persp_edge_dir(const ExactCamera& cam, const geom::Vec3d& a, const geom::Vec3d& b, int comp);

/// Sign of n · (d(hd) · Q(hx, hy) − A), n = (B − A) × (C − A), exactly.
int persp_depth(const ExactCamera& cam, const geom::Vec3d& a, const geom::Vec3d& b, const geom::Vec3d& c, int64_t hx,
                int64_t hy, int64_t hd);

/// The double nearest (about) to ax(h), for first guesses only.
inline double approx_at(const ExactAxis& ax, int64_t h) {
  return ax.lo + double(h) * ((ax.hi - ax.lo) / double(2 * ax.n));
}

}  // namespace vis

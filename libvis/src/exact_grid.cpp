// Exact orientation predicates at rational grid samples (CGAL interval
// filter, then CGAL::Exact_rational). Used by the `exact` raster rules.
// Based on: thesis ch. 7 §3 (the rasterizer's sampling rules, decided exactly), SPEC.md `--rules exact`.
#include "vis/exact_grid.h"

#include <CGAL/Exact_rational.h>
#include <CGAL/Interval_nt.h>

namespace vis {
namespace {

using IA = CGAL::Interval_nt<false>;
using Q = CGAL::Exact_rational;

template <class NT>
NT at(const ExactAxis& ax, int64_t h) {
  return NT(ax.lo) + NT(double(h)) * (NT(ax.hi) - NT(ax.lo)) / NT(double(2 * ax.n));
}

template <class NT>
NT det2(const NT& ax, const NT& ay, const NT& bx, const NT& by, const NT& cx, const NT& cy) {
  return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

template <class NT>
NT det3(const geom::Vec3d& p0, const geom::Vec3d& p1, const geom::Vec3d& p2, const NT& qx, const NT& qy, const NT& qz) {
  const NT ax = NT(p1[0]) - NT(p0[0]), ay = NT(p1[1]) - NT(p0[1]), az = NT(p1[2]) - NT(p0[2]);
  const NT bx = NT(p2[0]) - NT(p0[0]), by = NT(p2[1]) - NT(p0[1]), bz = NT(p2[2]) - NT(p0[2]);
  const NT cx = qx - NT(p0[0]), cy = qy - NT(p0[1]), cz = qz - NT(p0[2]);
  const NT nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
  return nx * cx + ny * cy + nz * cz;
}

int sign_of(const Q& q) { return CGAL::sign(q) == CGAL::POSITIVE ? 1 : CGAL::sign(q) == CGAL::NEGATIVE ? -1 : 0; }

// Sign of an interval, or 2 when it contains 0.
int sign_of(const IA& i) {
  if (i.inf() > 0) return 1;
  if (i.sup() < 0) return -1;
  if (i.inf() == 0 && i.sup() == 0) return 0;
  return 2;
}

}  // namespace

int orient2d_at(const geom::Vec2d& a, const geom::Vec2d& b, const ExactAxis& u, int64_t hu, const ExactAxis& v,
                int64_t hv) {
  {
    CGAL::Protect_FPU_rounding<true> guard;
    int s = sign_of(det2(IA(a[0]), IA(a[1]), IA(b[0]), IA(b[1]), at<IA>(u, hu), at<IA>(v, hv)));
    if (s != 2) return s;
  }
  return sign_of(det2(Q(a[0]), Q(a[1]), Q(b[0]), Q(b[1]), at<Q>(u, hu), at<Q>(v, hv)));
}

int orient3d_at(const geom::Vec3d& p0, const geom::Vec3d& p1, const geom::Vec3d& p2, const ExactAxis& u, int64_t hu,
                const ExactAxis& v, int64_t hv, const ExactAxis& w, int64_t hw) {
  {
    CGAL::Protect_FPU_rounding<true> guard;
    int s = sign_of(det3<IA>(p0, p1, p2, at<IA>(u, hu), at<IA>(v, hv), at<IA>(w, hw)));
    if (s != 2) return s;
  }
  return sign_of(det3<Q>(p0, p1, p2, at<Q>(u, hu), at<Q>(v, hv), at<Q>(w, hw)));
}

int compare_at(double x, const ExactAxis& ax, int64_t h) {
  {
    CGAL::Protect_FPU_rounding<true> guard;
    int s = sign_of(IA(x) - at<IA>(ax, h));
    if (s != 2) return s;
  }
  return sign_of(Q(x) - at<Q>(ax, h));
}

namespace {

template <class NT>
struct V3 {
  NT x, y, z;
};
template <class NT>
V3<NT> cam_of(const ExactCamera& c, const geom::Vec3d& p) {
  const NT a = NT(p[0]) - NT(c.eye[0]), b = NT(p[1]) - NT(c.eye[1]), d = NT(p[2]) - NT(c.eye[2]);
  auto row = [&](int i) -> NT { return NT(c.row[i][0]) * a + NT(c.row[i][1]) * b + NT(c.row[i][2]) * d; };
  return {row(0), row(1), row(2)};
}
template <class NT>
V3<NT> cross3(const V3<NT>& a, const V3<NT>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class NT>
NT dot3(const V3<NT>& a, const V3<NT>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class NT>
NT orient_nt(const ExactCamera& c, const geom::Vec3d& a, const geom::Vec3d& b, const geom::Vec3d& d) {
  return dot3(cam_of<NT>(c, a), cross3(cam_of<NT>(c, b), cam_of<NT>(c, d)));
}
template <class NT>
NT edge_nt(const ExactCamera& c, const geom::Vec3d& a, const geom::Vec3d& b, int64_t hx, int64_t hy) {
  const V3<NT> q{at<NT>(c.x, hx), at<NT>(c.y, hy), NT(1)};
  return dot3(cross3(cam_of<NT>(c, a), cam_of<NT>(c, b)), q);
}
template <class NT>
NT edge_dir_nt(const ExactCamera& c, const geom::Vec3d& a, const geom::Vec3d& b, int comp) {
  const V3<NT> n = cross3(cam_of<NT>(c, a), cam_of<NT>(c, b));
  return comp == 0 ? n.x : n.y;
}
template <class NT>
NT depth_nt(const ExactCamera& c, const geom::Vec3d& a, const geom::Vec3d& b, const geom::Vec3d& d, int64_t hx,
            int64_t hy, int64_t hd) {
  const V3<NT> A = cam_of<NT>(c, a), B = cam_of<NT>(c, b), C = cam_of<NT>(c, d);
  const V3<NT> n = cross3(V3<NT>{B.x - A.x, B.y - A.y, B.z - A.z}, V3<NT>{C.x - A.x, C.y - A.y, C.z - A.z});
  const NT dd = at<NT>(c.d, hd);
  const V3<NT> X{dd * at<NT>(c.x, hx) - A.x, dd * at<NT>(c.y, hy) - A.y, dd - A.z};
  return dot3(n, X);
}

}  // namespace

int persp_orient(const ExactCamera& cam, const geom::Vec3d& a, const geom::Vec3d& b, const geom::Vec3d& c) {
  {
    CGAL::Protect_FPU_rounding<true> guard;
    int s = sign_of(orient_nt<IA>(cam, a, b, c));
    if (s != 2) return s;
  }
  return sign_of(orient_nt<Q>(cam, a, b, c));
}

int persp_edge(const ExactCamera& cam, const geom::Vec3d& a, const geom::Vec3d& b, int64_t hx, int64_t hy) {
  {
    CGAL::Protect_FPU_rounding<true> guard;
    int s = sign_of(edge_nt<IA>(cam, a, b, hx, hy));
    if (s != 2) return s;
  }
  return sign_of(edge_nt<Q>(cam, a, b, hx, hy));
}

int persp_edge_dir(const ExactCamera& cam, const geom::Vec3d& a, const geom::Vec3d& b, int comp) {
  {
    CGAL::Protect_FPU_rounding<true> guard;
    int s = sign_of(edge_dir_nt<IA>(cam, a, b, comp));
    if (s != 2) return s;
  }
  return sign_of(edge_dir_nt<Q>(cam, a, b, comp));
}

int persp_depth(const ExactCamera& cam, const geom::Vec3d& a, const geom::Vec3d& b, const geom::Vec3d& c, int64_t hx,
                int64_t hy, int64_t hd) {
  {
    CGAL::Protect_FPU_rounding<true> guard;
    int s = sign_of(depth_nt<IA>(cam, a, b, c, hx, hy, hd));
    if (s != 2) return s;
  }
  return sign_of(depth_nt<Q>(cam, a, b, c, hx, hy, hd));
}

}  // namespace vis

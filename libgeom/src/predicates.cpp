// The exact predicates of geom/predicates.h: a double evaluation with
// Shewchuk's static error bound decides when it can; ties and near ties go to
// CGAL's Epick kernel (interval filter, then exact). The one bridge file of
// libgeom's and libvis's orientation tests.
// Based on: J. R. Shewchuk, Adaptive Precision Floating-Point Arithmetic and
// Fast Robust Geometric Predicates (1997), the ccwerrboundA/o3derrboundA bounds.
#include "geom/predicates.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>
#include <limits>

namespace geom {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

constexpr double kEps = std::numeric_limits<double>::epsilon() / 2;  // 2^-53, Shewchuk's ε
constexpr double kOrient2dBound = (3.0 + 16.0 * kEps) * kEps;
constexpr double kOrient3dBound = (7.0 + 56.0 * kEps) * kEps;
// Below this the products may have underflowed and the relative bound no
// longer holds: such inputs take the exact path.
constexpr double kFilterFloor = 1e-280;

int sign_of(CGAL::Orientation o) { return o == CGAL::POSITIVE ? 1 : o == CGAL::NEGATIVE ? -1 : 0; }

K::Point_2 kp(const Vec2d& p) { return {p[0], p[1]}; }
K::Point_3 kp(const Vec3d& p) { return {p[0], p[1], p[2]}; }

}  // namespace

int orient2d(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  const double l = (b[0] - a[0]) * (c[1] - a[1]), r = (b[1] - a[1]) * (c[0] - a[0]);
  const double det = l - r, sum = std::fabs(l) + std::fabs(r);
  if (sum > kFilterFloor && sum < std::numeric_limits<double>::infinity()) {
    const double bound = kOrient2dBound * sum;
    if (det > bound) return 1;
    if (det < -bound) return -1;
  }
  return sign_of(CGAL::orientation(kp(a), kp(b), kp(c)));
}

int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  const double bx = b[0] - a[0], by = b[1] - a[1], bz = b[2] - a[2];
  const double cx = c[0] - a[0], cy = c[1] - a[1], cz = c[2] - a[2];
  const double dx = d[0] - a[0], dy = d[1] - a[1], dz = d[2] - a[2];
  // det[b − a; c − a; d − a] by the first column.
  const double cydz = cy * dz, czdy = cz * dy, czdx = cz * dx, cxdz = cx * dz, cxdy = cx * dy, cydx = cy * dx;
  const double det = bx * (cydz - czdy) + by * (czdx - cxdz) + bz * (cxdy - cydx);
  const double perm = (std::fabs(cydz) + std::fabs(czdy)) * std::fabs(bx) +
                      (std::fabs(czdx) + std::fabs(cxdz)) * std::fabs(by) +
                      (std::fabs(cxdy) + std::fabs(cydx)) * std::fabs(bz);
  if (perm > kFilterFloor && perm < std::numeric_limits<double>::infinity()) {
    const double bound = kOrient3dBound * perm;
    if (det > bound) return 1;
    if (det < -bound) return -1;
  }
  return sign_of(CGAL::orientation(kp(a), kp(b), kp(c), kp(d)));
}

bool collinear(const Vec2d& a, const Vec2d& b, const Vec2d& c) { return orient2d(a, b, c) == 0; }

bool collinear(const Vec3d& a, const Vec3d& b, const Vec3d& c) { return CGAL::collinear(kp(a), kp(b), kp(c)); }

bool coplanar(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) { return orient3d(a, b, c, d) == 0; }

bool segment_meets_triangle(const Vec3d& s, const Vec3d& r, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const K::Point_3 S = kp(s), R = kp(r), A = kp(a), B = kp(b), C = kp(c);
  const bool seg_degenerate = S == R;
  if (CGAL::collinear(A, B, C)) {
    // The triangle is a segment or a point.
    K::Point_3 lo = A, hi = A;
    for (const K::Point_3& p : {B, C}) {
      if (p < lo) lo = p;
      if (hi < p) hi = p;
    }
    if (seg_degenerate) return lo == hi ? S == lo : K::Segment_3(lo, hi).has_on(S);
    if (lo == hi) return K::Segment_3(S, R).has_on(lo);
    return CGAL::do_intersect(K::Segment_3(S, R), K::Segment_3(lo, hi));
  }
  const K::Triangle_3 T(A, B, C);
  if (seg_degenerate) return T.has_on(S);
  return CGAL::do_intersect(K::Segment_3(S, R), T);
}

}  // namespace geom

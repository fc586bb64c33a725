// The displacement bound of method vd's bound function (see simplify_drift.h and geom/simplify.h).

#include "internal/simplify_drift.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "internal/convex_distance.h"
#include "internal/validity_exact.h"

namespace geom::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Bounds the rounding of a dot or cross product of a few differences relative to the magnitudes
// involved (a few ε = 2.2e-16 each; 1e-14 leaves a factor of 5 and more).
constexpr double kRound = 1e-14;
// Distances enter as lower bounds (as in simplify_certify.cpp).
constexpr double kDistanceShrink = 1 - 1e-12;

double orient2(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

// max over a's corners of the distance along n to b's plane, bounded above; +inf when n is too
// close to b's plane for the rounding to be bounded.
double along_to_plane(const std::array<Vec3d, 3>& a, const std::array<Vec3d, 3>& b, const Vec3d& n) {
  const Vec3d e1 = sub(b[1], b[0]), e2 = sub(b[2], b[0]);
  const Vec3d m = cross(e1, e2);
  const double scale = norm(e1) * norm(e2);  // |m| ≤ scale; the cross's rounding is relative to it
  const double nm = dot(n, m), nm_lo = std::fabs(nm) - kRound * scale;
  if (!(nm_lo > 0)) return kInf;
  double s = 0;
  for (const Vec3d& x : a) {
    const Vec3d d = sub(x, b[0]);
    s = std::max(s, (std::fabs(dot(d, m)) + kRound * norm(d) * scale) / nm_lo);
  }
  return s * (1 + kRound);
}

}  // namespace

double lift_step_bound(const std::array<Vec3d, 3>& o, const std::array<Vec3d, 3>& w, const Vec3d& n) {
  // Over the common part of the two projections, P(x) − x = s(x)·n with s affine (the difference of
  // the two planes' heights along n), so |s| is at most its largest value at the corners of either
  // triangle: o's corners measured to w's plane, or w's corners to o's plane.
  return std::min(along_to_plane(o, w, n), along_to_plane(w, o, n));
}

LiftTri make_lift_tri(const std::array<Vec3d, 3>& p, const std::array<Vec2d, 3>& x, const Vec3d& n) {
  LiftTri t;
  t.p = p, t.x = x;
  const Vec3d e1 = sub(p[1], p[0]), e2 = sub(p[2], p[0]);
  t.m = cross(e1, e2);
  const double scale = norm(e1) * norm(e2);  // |m| ≤ scale; the cross's rounding is relative to it
  t.nm = dot(n, t.m);
  const double nm_lo = std::fabs(t.nm) - kRound * scale;
  t.slope = nm_lo > 0 ? scale / nm_lo : kInf;
  t.area = orient2(x[0], x[1], x[2]);
  t.j0 = t.j1 = {0, 0, 0};
  if (t.area != 0) {
    // J = E·A⁻¹, E the 3D edges from corner 0, A the 2D ones.
    const Vec2d a1 = sub(x[1], x[0]), a2 = sub(x[2], x[0]);
    const double inv = 1 / t.area;
    t.j0 = geom::scale(axpy(geom::scale(e1, a2[1]), -a1[1], e2), inv);
    t.j1 = geom::scale(axpy(geom::scale(e2, a1[0]), -a2[0], e1), inv);
  }
  for (size_t k = 0; k < 2; ++k) {
    t.lo[k] = std::min({x[0][k], x[1][k], x[2][k]});
    t.hi[k] = std::max({x[0][k], x[1][k], x[2][k]});
  }
  return t;
}

void lift_step_range(const LiftTri& o, const LiftTri& w, const Vec3d& n, double margin, double slack, double* lo,
                     double* hi) {
  auto corner_bound = [&] {
    const double b = lift_step_bound(o.p, w.p, n);
    *lo = -b, *hi = b;
  };
  if (!(o.slope < 1e6) || !(std::fabs(o.area) > margin) || !(w.slope < 1e6) || !(w.area > 0)) return corner_bound();
  // The common part: w's projection clipped by o's edges, each moved out by margin (a superset).
  const double sign = o.area > 0 ? 1 : -1;
  Vec2d poly[9], next[9];
  size_t count = 3;
  for (size_t k = 0; k < 3; ++k) poly[k] = w.x[k];
  for (size_t e = 0; e < 3 && count > 0; ++e) {
    const Vec2d &a = o.x[e], &b = o.x[(e + 1) % 3];
    auto side = [&](const Vec2d& x) { return sign * orient2(a, b, x) + margin; };
    size_t nc = 0;
    for (size_t j = 0; j < count; ++j) {
      const Vec2d& P = poly[j];
      const Vec2d& Q = poly[(j + 1) % count];
      const double s0 = side(P), s1 = side(Q);
      if (s0 >= 0) next[nc++] = P;
      if ((s0 > 0 && s1 < 0) || (s0 < 0 && s1 > 0)) {
        const double t = s0 / (s0 - s1);
        next[nc++] = {P[0] + t * (Q[0] - P[0]), P[1] + t * (Q[1] - P[1])};
      }
    }
    count = nc;
    for (size_t j = 0; j < count; ++j) poly[j] = next[j];
  }
  if (count == 0) return corner_bound();  // only touching within the margin
  // At each corner y: the point X(y) of w's plane over y, then s = (X − o0)·m / (n·m), affine in y.
  const double base = dot(sub(w.p[0], o.p[0]), o.m), g0 = dot(w.j0, o.m), g1 = dot(w.j1, o.m);
  double s_lo = kInf, s_hi = -kInf;
  for (size_t j = 0; j < count; ++j) {
    const double s = (base + g0 * (poly[j][0] - w.x[0][0]) + g1 * (poly[j][1] - w.x[0][1])) / o.nm;
    s_lo = std::min(s_lo, s), s_hi = std::max(s_hi, s);
  }
  // The corners' and the barycentrics' rounding move y and X by far less than slack per unit slope.
  const double widen = slack * (1 + o.slope + w.slope) + kRound * std::max(std::fabs(s_lo), std::fabs(s_hi));
  *lo = s_lo - widen, *hi = s_hi + widen;
}

bool may_overlap(const LiftTri& a, const LiftTri& b, double margin, double box_margin) {
  for (size_t k = 0; k < 2; ++k)
    if (a.hi[k] < b.lo[k] - box_margin || b.hi[k] < a.lo[k] - box_margin) return false;
  auto separates = [&](const LiftTri& t, const LiftTri& other) {
    if (!(std::fabs(t.area) > margin)) return false;  // degenerate: its edges decide nothing
    const double sign = t.area > 0 ? 1 : -1;
    for (size_t k = 0; k < 3; ++k) {
      const Vec2d& p = t.x[k];
      const Vec2d& q = t.x[(k + 1) % 3];
      double hi = -kInf;
      for (const Vec2d& x : other.x) hi = std::max(hi, sign * orient2(p, q, x));
      if (hi < -margin) return true;
    }
    return false;
  };
  return !separates(a, b) && !separates(b, a);
}

DriftCertifier::DriftCertifier(const Viewcell3& cell) : cell_(cell) {}

double DriftCertifier::error(const std::array<Vec3d, 3>& t, double r) const {
  // d: a lower bound of the distance from t to every part of the viewcell. Every p within r of a
  // point q of t is then at least d − r from every viewpoint, and seen from one the segment [q, p]
  // spans at most asin(r / (d − r)).
  if (r == 0) return 0;  // untouched: f is the identity there (every touched triangle's bound is > 0)
  double d = kInf;
  for (const Plane& pl : cell_.planes) {
    int side = 0;
    double h_min = kInf;
    for (const Vec3d& x : t) {
      const Vec3d dx = sub(x, pl.point);
      const double h = dot(dx, pl.normal);
      const int s = h > 0 ? 1 : (h < 0 ? -1 : 0);
      if (s == 0 || (side != 0 && s != side)) return kPi;  // across or on the plane
      side = s;
      h_min = std::min(h_min, std::fabs(h) - kRound * (std::fabs(dx[0]) + std::fabs(dx[1]) + std::fabs(dx[2])));
    }
    // A half-space's viewers are on the normal's side (the plane included): there, distance 0.
    if (pl.halfspace && side > 0) return kPi;
    d = std::min(d, h_min);  // |h| is affine on t and keeps its sign: its minimum is at a corner
  }
  const std::vector<Vec3d> tv(t.begin(), t.end());
  const Vec3d tn = newell_normal(tv);
  for (const Vec3d& v : cell_.points) d = std::min(d, point_polygon_distance(v, tv, tn));
  for (const Polygon& poly : cell_.polygons) d = std::min(d, polygon_distance(tv, tn, poly.corners, poly.normal));
  d *= kDistanceShrink;
  const double rr = r * (1 + kRound);
  if (!(d > 2 * rr)) return kPi;
  if (cell_.closed) {
    // Nothing within r of t meets a face (d > 2r): that neighbourhood, connected, lies wholly inside
    // or wholly outside the volume, as its corner t[0] does.
    bool in_box = true;
    for (size_t k = 0; k < 3; ++k) in_box = in_box && t[0][k] >= cell_.lo[k] && t[0][k] <= cell_.hi[k];
    if (in_box && exact_inside_polyhedron(t[0], cell_.closed_polys)) return kPi;
  }
  return std::asin(rr / (d - rr)) * (1 + kRound);
}

}  // namespace geom::detail

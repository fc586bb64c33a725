// Proves pieces of a simplification function within Θ (see simplify.h "The decision").

#include "internal/simplify_certify.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geom/vec.h"
#include "internal/convex_distance.h"
#include "internal/validity_exact.h"
#include "internal/validity_plane.h"

namespace geom::detail {
namespace {

// Relative margin around Θ inside which a plane corner goes to the exact predicate.
constexpr double kPlaneMargin = 1e-7;
// Distances enter asin(δ/d) as lower bounds: shrink them by more than their rounding.
constexpr double kDistanceShrink = 1 - 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();
// The plane distance shortcut decides only below Θ·(1 − this): the corners' closed forms are then
// below Θ·(1 − kPlaneMargin) too, so the tight bound computed later takes the double path alone.
constexpr double kShortcutMargin = 1e-6;

double max_displacement(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q) {
  double r = 0;
  for (size_t i = 0; i < p.size(); ++i) r = std::max(r, norm(sub(q[i], p[i])));
  return r;
}

Vec3d centroid(const std::vector<Vec3d>& p) {
  Vec3d c{0, 0, 0};
  for (const Vec3d& x : p) c = axpy(c, 1.0 / double(p.size()), x);
  return c;
}

}  // namespace

PieceCertifier::PieceCertifier(const Viewcell3& cell, double theta, int max_subdivision)
    : cell_(cell), theta_(theta), max_subdivision_(max_subdivision) {
  size_t n = 0;
  cell_centroid_ = {0, 0, 0};
  for (const auto& poly : cell.polygons)
    for (const Vec3d& v : poly) cell_centroid_ = add(cell_centroid_, v), ++n;
  if (n) cell_centroid_ = axpy({0, 0, 0}, 1.0 / double(n), cell_centroid_);
}

double PieceCertifier::plane_bound(const Plane& pl, const std::vector<Vec3d>& p, const std::vector<Vec3d>& q,
                                   SimplifyStats& st, bool* invalid, bool* loose) const {
  // The homothety argument needs the whole piece strictly on one side.
  int side = 0;
  double d = kInf;
  for (const Vec3d& x : p) {
    const Vec3d dx = sub(x, pl.point);
    const double h = dot(dx, pl.normal);
    const int s = h > 0 ? 1 : (h < 0 ? -1 : 0);
    if (s == 0 || (side != 0 && s != side)) return *invalid = true, kPi;
    side = s;
    // |h| less a bound of its rounding (the dot, the difference, the normal's normalisation).
    d = std::min(d, std::fabs(h) - 1e-14 * (std::fabs(dx[0]) + std::fabs(dx[1]) + std::fabs(dx[2])));
  }
  // A half-space's viewers are on the normal's side: a piece there can have them arbitrarily near.
  if (loose && theta_ > 0 && !(pl.halfspace && side > 0)) {
    // Distance: every viewpoint is at least min |h| from the piece (|h| is affine, so its minimum is
    // at a corner) and no point moves further than its corners do (the map is affine): the angle is
    // at most asin(r/d). Costs no closed form; the same decision as the corners' (they are below it).
    const double r = max_displacement(p, q) * (1 + 1e-14);
    d *= kDistanceShrink;
    if (r < d) {
      const double b = std::asin(r / d);
      if (b <= theta_ * (1 - kShortcutMargin)) return ++st.pieces_distance, *loose = true, b;
    }
  }
  double bound = 0;
  bool exact_valid = false;
  for (size_t i = 0; i < p.size(); ++i) {
    Vec3d v;
    const double e = plane_error(p[i], q[i], pl.point, pl.normal, pl.halfspace, &v);
    if (theta_ > 0 && e > theta_ * (1 - kPlaneMargin) && e < theta_ * (1 + kPlaneMargin) && e < kPi) {
      ++st.corners_exact;
      ExactS3 es;
      es.base = q[i];
      if (!exact_valid_plane3(p[i], es, pl.point, pl.normal, pl.halfspace, theta_)) return *invalid = true, e;
      exact_valid = true;
    } else {
      ++st.corners_double;
      if (theta_ > 0 && e > theta_) return *invalid = true, e;
    }
    bound = std::max(bound, e);
  }
  // Decided exactly within Θ: the bound is Θ (up to the one rounding of Θ, see validity.h).
  if (exact_valid) bound = std::min(bound, theta_);
  return bound;
}

double PieceCertifier::subdivided(const Vec3d p[3], const Vec3d q[3], const Vec3d* point, const Polygon* poly,
                                  int depth, bool* invalid) const {
  double err[3], dp[3], dq[3];
  for (int j = 0; j < 3; ++j) {
    Vec3d v;
    if (point) {
      const Vec3d a = sub(p[j], *point), b = sub(q[j], *point);
      err[j] = (dot(a, a) == 0 || dot(b, b) == 0) ? kPi : std::atan2(norm(cross(a, b)), dot(a, b));
      dp[j] = norm(a) * kDistanceShrink;
      dq[j] = norm(b) * kDistanceShrink;
    } else {
      err[j] = polygon_error(p[j], q[j], poly->corners, &v);
      if (err[j] < kPi) err[j] += kPolygonMargin;
      dp[j] = point_polygon_distance(p[j], poly->corners, poly->normal) * kDistanceShrink;
      dq[j] = point_polygon_distance(q[j], poly->corners, poly->normal) * kDistanceShrink;
    }
    // A corner seen beyond Θ (a lower bound of the true maximum) decides "invalid".
    if (theta_ > 0 && err[j] - (point ? 0 : kPolygonMargin) > theta_) return *invalid = true, err[j];
  }
  double bound = kPi;
  for (int j = 0; j < 3; ++j) {
    double dl = 0, dl_img = 0;
    for (int k = 0; k < 3; ++k) {
      dl = std::max(dl, norm(sub(p[k], p[j])));
      dl_img = std::max(dl_img, norm(sub(q[k], q[j])));
    }
    if (!(dl < dp[j] && dl_img < dq[j])) continue;
    bound = std::min(bound, err[j] + std::asin(dl / dp[j]) + std::asin(dl_img / dq[j]));
  }
  if (theta_ == 0 || bound <= theta_ || depth >= max_subdivision_) return bound;
  const Vec3d pm[3] = {lerp(p[0], p[1], 0.5), lerp(p[1], p[2], 0.5), lerp(p[2], p[0], 0.5)};
  const Vec3d qm[3] = {lerp(q[0], q[1], 0.5), lerp(q[1], q[2], 0.5), lerp(q[2], q[0], 0.5)};
  const Vec3d children_p[4][3] = {
      {p[0], pm[0], pm[2]}, {pm[0], p[1], pm[1]}, {pm[2], pm[1], p[2]}, {pm[0], pm[1], pm[2]}};
  const Vec3d children_q[4][3] = {
      {q[0], qm[0], qm[2]}, {qm[0], q[1], qm[1]}, {qm[2], qm[1], q[2]}, {qm[0], qm[1], qm[2]}};
  double worst = 0;
  for (int c = 0; c < 4; ++c) {
    worst = std::max(worst, subdivided(children_p[c], children_q[c], point, poly, depth + 1, invalid));
    if (worst > theta_) return worst;
  }
  return worst;
}

double PieceCertifier::corner_bound(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q, const Vec3d* point,
                                    SimplifyStats& st, bool* invalid) const {
  // 1. Distance: |image − point| ≤ r everywhere on the piece (convexity), seen from ≥ d.
  const double r = max_displacement(p, q);
  if (theta_ > 0) {
    // First the distance between bounding boxes, a lower bound of d that costs nothing: most pieces
    // are proven by it (the decision is the same; only the bound reported is looser, so not
    // without Θ, where the bound is the answer).
    Vec3d lo = p[0], hi = p[0];
    for (const Vec3d& x : p)
      for (int k = 0; k < 3; ++k)
        lo[size_t(k)] = std::min(lo[size_t(k)], x[size_t(k)]), hi[size_t(k)] = std::max(hi[size_t(k)], x[size_t(k)]);
    const Vec3d& clo = point ? *point : cell_.lo;
    const Vec3d& chi = point ? *point : cell_.hi;
    double g2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double g = std::max({0.0, clo[size_t(k)] - hi[size_t(k)], lo[size_t(k)] - chi[size_t(k)]});
      g2 += g * g;
    }
    const double d_box = std::sqrt(g2) * kDistanceShrink;
    if (r < d_box && std::asin(r / d_box) <= theta_) return ++st.pieces_distance, std::asin(r / d_box);
  }
  const Vec3d np = newell_normal(p);
  double d = kInf;
  if (point) {
    d = point_polygon_distance(*point, p, np);
  } else {
    for (const Polygon& poly : cell_.polygons) d = std::min(d, polygon_distance(p, np, poly.corners, poly.normal));
  }
  d *= kDistanceShrink;
  double best = kPi;
  if (r < d) best = std::asin(r / d);
  if (theta_ > 0 && best <= theta_) return ++st.pieces_distance, best;
  // 2. Polygons: a half-space that holds all of them and not the piece: e ≤ e_halfspace, exact from the corners.
  if (!point && !cell_.polygons.empty()) {
    const Vec3d n0 = sub(centroid(p), cell_centroid_);
    const double l = norm(n0);
    if (l > 0) {
      const Vec3d n = axpy({0, 0, 0}, 1 / l, n0);
      Vec3d support = cell_.polygons[0].corners[0];
      for (const Polygon& poly : cell_.polygons)
        for (const Vec3d& v : poly.corners)
          if (dot(v, n) > dot(support, n)) support = v;
      const double s = dot(support, n);
      bool outside = true;
      for (size_t i = 0; i < p.size() && outside; ++i) outside = dot(p[i], n) > s && dot(q[i], n) > s;
      if (outside) {
        double e = 0;
        for (size_t i = 0; i < p.size(); ++i) {
          Vec3d v;
          e = std::max(e, plane_error(p[i], q[i], support, axpy({0, 0, 0}, -1, n), true, &v));
        }
        // Rounding of the closed form: count the relaxation only with the plane margin to spare.
        best = std::min(best, e * (1 + kPlaneMargin));
        if (theta_ > 0 && best <= theta_) return ++st.pieces_halfspace, best;
      }
    }
  }
  // 3. Corner errors plus asin(δ/d) for the points between them, subdivided (per polygon).
  double worst = 0;
  const size_t parts = point ? 1 : cell_.polygons.size();
  for (size_t part = 0; part < parts; ++part) {
    for (size_t k = 1; k + 1 < p.size(); ++k) {
      const Vec3d tp[3] = {p[0], p[k], p[k + 1]}, tq[3] = {q[0], q[k], q[k + 1]};
      worst = std::max(worst, subdivided(tp, tq, point, point ? nullptr : &cell_.polygons[part],
                                         theta_ > 0 ? 0 : max_subdivision_, invalid));
      if (theta_ > 0 && worst > theta_) break;
    }
    if (theta_ > 0 && worst > theta_) break;
  }
  if (worst < best) {
    best = worst;
    if (theta_ > 0 && best <= theta_) ++st.pieces_subdivided;
  }
  return best;
}

PieceCertifier::Verdict PieceCertifier::certify(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q,
                                                SimplifyStats& st, bool shortcut) const {
  return decide(p, q, st, shortcut);
}

double PieceCertifier::tight_bound(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q, SimplifyStats& st) const {
  return decide(p, q, st, false).bound;
}

PieceCertifier::Verdict PieceCertifier::decide(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q,
                                               SimplifyStats& st, bool shortcut) const {
  Verdict v;
  bool invalid = false;
  auto take = [&](double b) {
    v.bound = std::max(v.bound, b);
    return !(theta_ > 0 && v.bound > theta_);
  };
  bool ok = true;
  if (cell_.closed) {
    // A piece that meets no face lies wholly inside or outside the volume: one corner decides.
    auto inside = [&](const Vec3d& x) {
      for (int k = 0; k < 3; ++k)
        if (x[size_t(k)] < cell_.lo[size_t(k)] || x[size_t(k)] > cell_.hi[size_t(k)]) return false;
      return exact_inside_polyhedron(x, cell_.closed_polys);
    };
    if (inside(p[0]) || inside(q[0])) {
      ok = take(kPi);
      invalid = true;
    }
  }
  for (size_t i = 0; ok && i < cell_.planes.size(); ++i)
    ok = take(plane_bound(cell_.planes[i], p, q, st, &invalid, shortcut ? &v.loose : nullptr));
  for (size_t i = 0; ok && i < cell_.points.size(); ++i) ok = take(corner_bound(p, q, &cell_.points[i], st, &invalid));
  if (ok && !cell_.polygons.empty()) take(corner_bound(p, q, nullptr, st, &invalid));
  v.proven = theta_ > 0 ? v.bound <= theta_ : v.bound < kPi;
  v.invalid = invalid && !v.proven;
  return v;
}

}  // namespace geom::detail

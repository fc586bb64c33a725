// Point validity in 2D: extents, max viewpoints and the error e_V(M,S) of a
// simplification. Based on: thesis ch. 5 §3 (eq. 5.1-5.6, "Max Viewpoints",
// "One Codimensional Viewcells", the V_max classification sidebox).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "geom/file_util.h"
#include "geom/validity.h"
#include "geom/vec.h"
#include "internal/mpfr_eval.h"
#include "internal/validity_exact.h"
#include "internal/validity_forms.h"

namespace geom {
namespace {

using detail::FormExtent;
using detail::LineCircle;
using detail::SegmentFrame;
constexpr double kEps = 0x1p-53;

bool finite2(const Vec2d& v) { return std::isfinite(v[0]) && std::isfinite(v[1]); }

Status check_theta(double theta) {
  if (!(theta > 0 && theta < kPi / 2))
    return Status(Error::kInvalidArgument, "theta must lie in (0, pi/2) radians, got " + std::to_string(theta));
  return Status::ok();
}

Status check_cell(const Viewcell2& cell) {
  if (cell.empty()) return Status(Error::kInvalidArgument, "empty viewcell");
  for (const Vec2d& p : cell.points)
    if (!finite2(p)) return Status(Error::kInvalidArgument, "non-finite viewpoint");
  for (const auto& s : cell.segments)
    if (!finite2(s[0]) || !finite2(s[1])) return Status(Error::kInvalidArgument, "non-finite viewcell segment");
  for (const auto& poly : cell.polygons) {
    if (poly.size() < 3) return Status(Error::kInvalidArgument, "a viewcell polygon needs at least 3 vertices");
    for (const Vec2d& p : poly)
      if (!finite2(p)) return Status(Error::kInvalidArgument, "non-finite viewcell polygon vertex");
  }
  return Status::ok();
}

Result<Vec2d> unit_direction(const Vec2d& dir) {
  const double n = std::hypot(dir[0], dir[1]);
  if (!finite2(dir) || !(n > 0) || !std::isfinite(n))
    return Status(Error::kInvalidArgument, "the direction must be finite and non-zero");
  return Vec2d{dir[0] / n, dir[1] / n};
}

double norm2(const Vec2d& a) { return std::hypot(a[0], a[1]); }

/// A candidate extent with its estimated relative error.
struct Cand {
  FormExtent<double, 2> e;
  double err = 0;  ///< of the value, when bounded; of the decision, when not
  double unb = 0;  ///< worst decision margin of unbounded candidates seen
};

/// Estimated relative error of the double single-viewpoint form: the
/// denominator sθ⟨w,d⟩ + cθ|w×d| cancels near the cone of unbounded
/// viewpoints, and |w×d| carries an absolute error ~ε|w|.
Cand viewpoint_cand(const Vec2d& m, const Vec2d& v, const Vec2d& d, double s, double c) {
  Cand r;
  r.e = detail::viewpoint_extent<double, 2>(m, v, d, s, c);
  const Vec2d w{v[0] - m[0], v[1] - m[1]};
  const double a = w[0] * d[0] + w[1] * d[1];
  const double rho = std::fabs(w[0] * d[1] - w[1] * d[0]);
  const double den = s * a + c * rho;
  const double scale = s * std::fabs(a) + c * (rho + 2 * norm2(w));
  r.err = kEps * (8 + 4 * scale / std::fabs(den));
  if (!r.e.bounded) r.err = den == 0 ? 1 : kEps * 4 * scale / std::fabs(den);  // decision margin
  return r;
}

/// Keeps the smallest bounded candidate; the decision margins of unbounded
/// candidates (a tiny negative denominator could be a huge positive one)
/// add to the estimate.
void take(Cand& best, const Cand& c) {
  if (!c.e.bounded) {
    best.unb = std::max(best.unb, c.err);
    return;
  }
  if (!best.e.bounded || c.e.t < best.e.t) {
    const double unb = std::max(best.unb, c.unb);
    best = c;
    best.unb = unb;
  }
}
double total_err(const Cand& c) { return std::max(c.err, c.unb); }

/// Segment viewcell in double with error estimates (the same building blocks
/// as detail::segment_extent).
Cand segment_cand(const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& d, double s, double c) {
  Cand best;
  take(best, viewpoint_cand(m, a, d, s, c));
  take(best, viewpoint_cand(m, b, d, s, c));
  if (a == b) return best;
  SegmentFrame<double> f = detail::segment_frame<double>(m, a, b, d);
  const double q = norm2({m[0] - a[0], m[1] - a[1]});
  for (int k = -1; k <= 1; k += 2) {
    LineCircle<double> lc = detail::line_circle(f.m1, f.m2, f.d1, f.d2, s, c, k);
    if (!lc.touches || lc.x < 0 || lc.x > f.len) continue;
    Cand cd;
    cd.e.bounded = true;
    cd.e.t = lc.t;
    cd.e.viewpoint = {a[0] + lc.x * f.u[0], a[1] + lc.x * f.u[1]};
    // m2 from a cross product (absolute error ~ε|M−A|), den = |d − e|²/2
    // with |d − e| known to ~2ε.
    cd.err = lc.t == 0 ? 0 : kEps * (10 + 4 * q / f.m2 + 8 / std::sqrt(2 * lc.den));
    take(best, cd);
  }
  return best;
}

Extent2 to_extent(const Cand& c) {
  Extent2 e;
  e.bounded = c.e.bounded;
  e.t = c.e.bounded ? c.e.t : std::numeric_limits<double>::infinity();
  e.max_viewpoint = c.e.viewpoint;
  return e;
}

Extent2 from_mp(const detail::MpExtent2& r) {
  Extent2 e;
  e.bounded = r.bounded;
  e.t = r.bounded ? r.t : std::numeric_limits<double>::infinity();
  e.max_viewpoint = r.viewpoint;
  e.precision_bits = detail::Mp::kBits;
  return e;
}

/// One part's extent: double, or MPFR when the estimate exceeds the bound.
Extent2 segment_extent_auto(const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& dir, const Vec2d& d,
                            double theta, double s, double c, const ValidityOptions& o) {
  Cand cd = segment_cand(m, a, b, d, s, c);
  if (total_err(cd) > o.max_rel_error) return from_mp(detail::mp_segment_extent2(m, a, b, dir, theta));
  return to_extent(cd);
}
Extent2 viewpoint_extent_auto(const Vec2d& m, const Vec2d& v, const Vec2d& dir, const Vec2d& d, double theta, double s,
                              double c, const ValidityOptions& o) {
  Cand cd = viewpoint_cand(m, v, d, s, c);
  if (total_err(cd) > o.max_rel_error) return from_mp(detail::mp_viewpoint_extent2(m, v, dir, theta));
  return to_extent(cd);
}

void take_extent(Extent2& best, const Extent2& e) {
  best.precision_bits = std::max(best.precision_bits, e.precision_bits);
  if (!e.bounded) return;
  if (!best.bounded || e.t < best.t) {
    best.bounded = true;
    best.t = e.t;
    best.max_viewpoint = e.max_viewpoint;
  }
}

// ---- error e_V(M, S)

double angle_at(const Vec2d& m, const Vec2d& s, const Vec2d& v) {
  const Vec2d p{m[0] - v[0], m[1] - v[1]}, q{s[0] - v[0], s[1] - v[1]};
  if ((p[0] == 0 && p[1] == 0) || (q[0] == 0 && q[1] == 0)) return kPi;
  return std::atan2(std::fabs(p[0] * q[1] - p[1] * q[0]), p[0] * q[0] + p[1] * q[1]);
}

void take_error(Error2& best, double angle, const Vec2d& v) {
  if (angle > best.angle) {
    best.angle = angle;
    best.max_viewpoint = v;
  }
}

/// Max of ∠MVS over V ∈ [a, b]: the extremities and the points where a circle
/// through M and S is tangent to the segment's line (Regiomontanus); π when
/// [M, S] crosses the segment.
void segment_error(Error2& best, const Vec2d& m, const Vec2d& s, const Vec2d& a, const Vec2d& b) {
  take_error(best, angle_at(m, s, a), a);
  take_error(best, angle_at(m, s, b), b);
  if (a == b) return;
  const Vec2d e{b[0] - a[0], b[1] - a[1]};
  const double len = norm2(e);
  const Vec2d u{e[0] / len, e[1] / len};
  const Vec2d qm{m[0] - a[0], m[1] - a[1]}, qs{s[0] - a[0], s[1] - a[1]};
  const double m1 = qm[0] * u[0] + qm[1] * u[1], m2s = u[0] * qm[1] - u[1] * qm[0];
  const double s1 = qs[0] * u[0] + qs[1] * u[1], s2s = u[0] * qs[1] - u[1] * qs[0];
  auto at = [&](double x) { return Vec2d{a[0] + x * u[0], a[1] + x * u[1]}; };
  auto consider = [&](double x) {
    if (x >= 0 && x <= len) take_error(best, angle_at(m, s, at(x)), at(x));
  };
  if (m2s == 0 && s2s == 0) {  // all on one line: π where V lies between M and S
    const double lo = std::max(0.0, std::min(m1, s1)), hi = std::min(len, std::max(m1, s1));
    if (lo <= hi) take_error(best, kPi, at(0.5 * (lo + hi)));
    return;
  }
  if ((m2s <= 0 && s2s >= 0) || (m2s >= 0 && s2s <= 0)) {
    const double x = m1 + (s1 - m1) * (m2s / (m2s - s2s));
    if (x >= 0 && x <= len) take_error(best, kPi, at(x));
    return;
  }
  const double mh = std::fabs(m2s), sh = std::fabs(s2s);
  const double A = sh - mh;
  if (A == 0) {
    consider(0.5 * (m1 + s1));
    return;
  }
  // A x² − 2Bx + C = 0, discriminant m2 s2 |MS|², stable root pair.
  const double B = sh * m1 - mh * s1;
  const double C = sh * (m1 * m1 + mh * mh) - mh * (s1 * s1 + sh * sh);
  const double R = std::sqrt(mh * sh) * std::hypot(s1 - m1, sh - mh);
  const double q = B >= 0 ? B + R : B - R;
  if (q != 0) {
    consider(q / A);
    consider(C / q);
  }
}

}  // namespace

Result<Extent2> validity_extent(const Viewcell2& cell, const Vec2d& m, const Vec2d& dir, double theta,
                                const ValidityOptions& options) {
  VISCELL_RETURN_IF_ERROR(check_theta(theta));
  VISCELL_RETURN_IF_ERROR(check_cell(cell));
  if (!finite2(m)) return Status(Error::kInvalidArgument, "non-finite point");
  auto d = unit_direction(dir);
  if (!d) return d.status();
  const double s = std::sin(theta), c = std::cos(theta);
  Extent2 best;
  for (const auto& poly : cell.polygons)
    if (detail::exact_in_polygon2(m, poly)) {
      best.bounded = true;
      best.t = 0;
      best.max_viewpoint = m;
      return best;
    }
  for (const Vec2d& v : cell.points) take_extent(best, viewpoint_extent_auto(m, v, dir, *d, theta, s, c, options));
  for (const auto& seg : cell.segments)
    take_extent(best, segment_extent_auto(m, seg[0], seg[1], dir, *d, theta, s, c, options));
  for (const auto& poly : cell.polygons)
    for (size_t i = 0; i < poly.size(); ++i)
      take_extent(best, segment_extent_auto(m, poly[i], poly[(i + 1) % poly.size()], dir, *d, theta, s, c, options));
  return best;
}

Result<Error2> simplification_error(const Viewcell2& cell, const Vec2d& m, const Vec2d& s) {
  VISCELL_RETURN_IF_ERROR(check_cell(cell));
  if (!finite2(m) || !finite2(s)) return Status(Error::kInvalidArgument, "non-finite point");
  Error2 best;
  if (m == s) return best;
  for (const auto& poly : cell.polygons) {
    if (detail::exact_in_polygon2(m, poly)) {
      best = {kPi, m};
      return best;
    }
    if (detail::exact_in_polygon2(s, poly)) {
      best = {kPi, s};
      return best;
    }
  }
  for (const Vec2d& v : cell.points) take_error(best, angle_at(m, s, v), v);
  for (const auto& seg : cell.segments) segment_error(best, m, s, seg[0], seg[1]);
  for (const auto& poly : cell.polygons)
    for (size_t i = 0; i < poly.size(); ++i) segment_error(best, m, s, poly[i], poly[(i + 1) % poly.size()]);
  return best;
}

Result<bool> is_valid_exact(const Viewcell2& cell, const Vec2d& m, const Vec2d& s, double theta) {
  VISCELL_RETURN_IF_ERROR(check_theta(theta));
  VISCELL_RETURN_IF_ERROR(check_cell(cell));
  if (!finite2(m) || !finite2(s)) return Status(Error::kInvalidArgument, "non-finite point");
  detail::ExactS2 es;
  es.base = s;
  for (const Vec2d& v : cell.points)
    if (!detail::exact_valid_viewpoint2(m, es, v, theta)) return false;
  for (const auto& seg : cell.segments)
    if (!detail::exact_valid_segment2(m, es, seg[0], seg[1], theta)) return false;
  for (const auto& poly : cell.polygons)
    if (!detail::exact_valid_polygon2(m, es, poly, theta)) return false;
  return true;
}

Result<std::array<LineMaxViewpoint, 2>> line_max_viewpoints(const Vec2d& a, const Vec2d& b, const Vec2d& m,
                                                            const Vec2d& dir, double theta) {
  VISCELL_RETURN_IF_ERROR(check_theta(theta));
  if (!finite2(a) || !finite2(b) || !finite2(m) || a == b)
    return Status(Error::kInvalidArgument, "the line needs two distinct finite points");
  auto d = unit_direction(dir);
  if (!d) return d.status();
  const double s = std::sin(theta), c = std::cos(theta);
  SegmentFrame<double> f = detail::segment_frame<double>(m, a, b, *d);
  if (f.m2 == 0) return Status(Error::kInvalidArgument, "the point lies on the line");
  std::array<LineMaxViewpoint, 2> out;
  for (int i = 0; i < 2; ++i) {
    const int k = i == 0 ? 1 : -1;
    LineCircle<double> lc = detail::line_circle(f.m1, f.m2, f.d1, f.d2, s, c, k);
    LineMaxViewpoint& r = out[size_t(i)];
    if (!lc.touches) continue;
    r.t = lc.t;
    r.viewpoint = {a[0] + lc.x * f.u[0], a[1] + lc.x * f.u[1]};
    // The circle's center lies on side k of the line (M, d) (its offset is
    // k·cotΘ·d⊥/2): the tangent point is on the major arc (sees Θ) iff it is
    // on that side too; on the minor arc it sees π − Θ, inside the other disc.
    const double side = f.d1 * (-f.m2) - f.d2 * (lc.x - f.m1);  // d × (V − M) in the frame
    r.kind = (side * k >= 0) ? LineMaxViewpoint::Kind::kContour : LineMaxViewpoint::Kind::kInterior;
  }
  return out;
}

Result<std::vector<RegionSample2>> sample_region(const Viewcell2& cell, const Vec2d& m, double theta, int n,
                                                 const ValidityOptions& options) {
  if (n < 3 || n > 10000000) return Status(Error::kInvalidArgument, "the number of directions must be in [3, 1e7]");
  std::vector<RegionSample2> out;
  out.reserve(size_t(n));
  for (int k = 0; k < n; ++k) {
    if (options.progress && k % 1024 == 0) {
      if (options.progress->cancelled()) return Status(Error::kCancelled, "validity region cancelled");
      options.progress->report(double(k) / n, "validity");
    }
    const double g = 2 * kPi * k / n;
    auto e = validity_extent(cell, m, {std::cos(g), std::sin(g)}, theta, options);
    if (!e) return e.status();
    out.push_back({g, *e});
  }
  return out;
}

}  // namespace geom

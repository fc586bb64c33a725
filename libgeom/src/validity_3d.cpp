// Point validity in 3D: hyperplane viewcells exactly, planar convex polygons
// by a pruned search certified with the exact predicate, polyhedra per face.
// Based on: thesis ch. 5 §3 ("Hyperplane Viewcells", "One Codimensional
// Viewcells" in 3D, the half-moon iso-values of fig. 5.11, eq. 5.3).
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <utility>

#include "geom/validity.h"
#include "geom/vec.h"
#include "internal/mpfr_eval.h"
#include "internal/validity_exact.h"
#include "internal/validity_forms.h"
#include "internal/validity_plane.h"

namespace geom {
using detail::newell;
namespace {

constexpr double kEps = 0x1p-53;
constexpr double kInf = std::numeric_limits<double>::infinity();

Status check_cell(const Viewcell3& cell) {
  if (cell.empty()) return Status(Error::kInvalidArgument, "empty viewcell");
  for (const Vec3d& p : cell.points)
    if (!is_finite(p)) return Status(Error::kInvalidArgument, "non-finite viewpoint");
  for (const auto& pl : cell.planes)
    if (!is_finite(pl.point) || !is_finite(pl.normal) || norm(pl.normal) == 0)
      return Status(Error::kInvalidArgument, "a viewcell plane needs a finite point and a non-zero normal");
  for (const auto& poly : cell.polygons) {
    if (poly.size() < 3) return Status(Error::kInvalidArgument, "a viewcell polygon needs at least 3 vertices");
    for (const Vec3d& p : poly)
      if (!is_finite(p)) return Status(Error::kInvalidArgument, "non-finite viewcell polygon vertex");
  }
  return Status::ok();
}
Status check_theta(double theta) {
  if (!(theta > 0 && theta < kPi / 2)) return Status(Error::kInvalidArgument, "theta must lie in (0, pi/2) radians");
  return Status::ok();
}

bool inside_convex(const std::vector<Vec3d>& p, const Vec3d& n, const Vec3d& x) {
  for (size_t i = 0; i < p.size(); ++i)
    if (dot(cross(sub(p[(i + 1) % p.size()], p[i]), sub(x, p[i])), n) < 0) return false;
  return true;
}

struct Best {
  bool bounded = false;
  double t = kInf;
  Vec3d v{0, 0, 0};
  int bits = 53;
  void take(bool b, double tt, const Vec3d& vv, int bb = 53) {
    bits = std::max(bits, bb);
    if (b && (!bounded || tt < t)) {
      bounded = true;
      t = tt;
      v = vv;
    }
  }
};

/// Single viewpoint, double with MPFR fallback.
void viewpoint_part(Best& best, const Vec3d& m, const Vec3d& v, const Vec3d& dir, const Vec3d& d, double theta,
                    double s, double c, const ValidityOptions& o) {
  auto e = detail::viewpoint_extent<double, 3>(m, v, d, s, c);
  const Vec3d w = sub(v, m);
  const double a = dot(w, d), rho = norm(cross(w, d)), den = s * a + c * rho;
  const double err = kEps * (8 + 4 * (s * std::fabs(a) + c * (rho + 2 * norm(w))) / std::fabs(den));
  if (err > o.max_rel_error) {
    auto r = detail::mp_viewpoint_extent3(m, v, dir, theta);
    best.take(r.bounded, r.t, r.viewpoint, detail::Mp::kBits);
    return;
  }
  best.take(e.bounded, e.t, e.viewpoint);
}

/// Plane: exact closed form (h from a dot product: absolute error ~ε|M−P|).
void plane_part(Best& best, const Vec3d& m, const Viewcell3::Plane& pl, const Vec3d& dir, const Vec3d& d, double theta,
                double s, double c, const ValidityOptions& o) {
  const Vec3d nu = axpy({0, 0, 0}, 1 / norm(pl.normal), pl.normal);
  const double h = dot(sub(m, pl.point), nu);
  if (pl.halfspace && h >= 0) {  // M in the half-space
    best.take(true, 0, m);
    return;
  }
  const double err = h == 0 ? 0 : kEps * (12 + 4 * norm(sub(m, pl.point)) / std::fabs(h));
  if (err > o.max_rel_error) {
    auto r = detail::mp_plane_extent3(m, pl.point, pl.normal, dir, theta);
    best.take(r.bounded, r.t, r.viewpoint, detail::Mp::kBits);
    return;
  }
  auto e = detail::plane_extent<double>(m, pl.point, pl.normal, d, s, c);
  best.take(e.bounded, e.t, e.viewpoint);
}

/// min over λ ∈ [0,1] of f: samples, then golden-section refinement of each
/// sampled local minimum (the thesis: at most three extrema on a line, so at
/// most two basins; the exact certificate catches a missed one).
double search_min(const std::function<double(double)>& f, int samples, double* arg) {
  std::vector<double> y(static_cast<size_t>(samples) + 1);
  for (int i = 0; i <= samples; ++i) y[size_t(i)] = f(double(i) / samples);
  double best = kInf, bx = 0;
  for (int i = 0; i <= samples; ++i) {
    const bool local =
        (i == 0 || y[size_t(i)] <= y[size_t(i - 1)]) && (i == samples || y[size_t(i)] <= y[size_t(i + 1)]);
    if (!local || !std::isfinite(y[size_t(i)])) {
      continue;
    }
    double a = std::max(0.0, double(i - 1) / samples), b = std::min(1.0, double(i + 1) / samples);
    const double g = 0.6180339887498949;
    double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = f(x1), f2 = f(x2);
    for (int it = 0; it < 64 && b - a > 1e-15; ++it) {
      if (f1 < f2) {
        b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = f(x1);
      } else {
        a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = f(x2);
      }
    }
    const double xs[] = {double(i) / samples, x1, x2};
    const double fs[] = {y[size_t(i)], f1, f2};
    for (int k = 0; k < 3; ++k)
      if (fs[k] < best) best = fs[k], bx = xs[k];
  }
  *arg = bx;
  return best;
}

/// Convex polygon, double: the plane's max viewpoint when inside, else the
/// edges (pruned by the distance cut-off t_V ≥ |V − M| sin Θ).
void polygon_part(Best& best, const Vec3d& m, const std::vector<Vec3d>& poly, const Vec3d& d, double s, double c) {
  const Vec3d n = newell(poly);
  if (norm(n) > 0) {
    auto pe = detail::plane_extent<double>(m, poly[0], n, d, s, c);
    if (inside_convex(poly, n, pe.viewpoint)) {
      best.take(true, pe.t, pe.viewpoint);
      return;
    }
  }
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec3d& a = poly[i];
    const Vec3d& b = poly[(i + 1) % poly.size()];
    // Distance cut-off: the closest point of the edge to M.
    const Vec3d e = sub(b, a);
    const double ee = dot(e, e);
    const double l = ee > 0 ? std::clamp(dot(sub(m, a), e) / ee, 0.0, 1.0) : 0.0;
    if (best.bounded && norm(sub(lerp(a, b, l), m)) * s >= best.t) continue;
    auto f = [&](double lam) {
      auto r = detail::viewpoint_extent<double, 3>(m, lerp(a, b, lam), d, s, c);
      return r.bounded ? r.t : kInf;
    };
    double arg = 0;
    const double t = search_min(f, 48, &arg);
    if (std::isfinite(t)) best.take(true, t, lerp(a, b, arg));
  }
}

/// The exact predicate for S = M + t·d over the whole viewcell.
bool exact_valid_along(const Viewcell3& cell, const Vec3d& m, const Vec3d& d, double t, double theta) {
  detail::ExactS3 s;
  s.base = m;
  s.dir = d;
  s.t = t;
  for (const Vec3d& v : cell.points)
    if (!detail::exact_valid_viewpoint3(m, s, v, theta)) return false;
  for (const auto& pl : cell.planes)
    if (!detail::exact_valid_plane3(m, s, pl.point, pl.normal, pl.halfspace, theta)) return false;
  for (const auto& poly : cell.polygons)
    if (!detail::exact_valid_polygon3(m, s, poly, theta)) return false;
  // A closed polyhedron's volume needs no test: M is outside (checked
  // first), so an S inside makes [M, S] cross a face, which fails above.
  return true;
}

/// Turns an estimate into a certified bracket [lo, hi]: S(lo) valid and
/// S(hi) invalid, both decided exactly; bisects exactly when needed.
void certify(Extent3& r, const Viewcell3& cell, const Vec3d& m, const Vec3d& d, double theta, double tol) {
  double lo = r.t * (1 - tol), hi = r.t * (1 + tol);
  if (r.t == 0) {
    lo = 0;
    hi = 0;
    r.t_lower = r.t_upper = 0;
    r.certified = true;  // M on (or in) the viewcell, decided exactly above
    return;
  }
  // Exact bisection of [a, b], valid at a and not at b, to the tolerance.
  auto bisect = [&](double a, double b) {
    for (int it = 0; it < 200 && b - a > tol * b; ++it) {
      const double mid = 0.5 * (a + b);
      if (exact_valid_along(cell, m, d, mid, theta)) a = mid;
      else b = mid;
    }
    lo = a;
    hi = b;
    r.t = 0.5 * (a + b);
  };
  bool lo_ok = exact_valid_along(cell, m, d, lo, theta);
  bool hi_ok = !exact_valid_along(cell, m, d, hi, theta);
  if (!lo_ok) {  // the search missed a lower basin: exact bisection on [0, lo]
    bisect(0, lo);
    hi_ok = true;
  }
  if (!hi_ok) {  // rounding left S(hi) valid: walk up, then bisect
    const double a = hi;
    double b = hi;
    for (int k = 0; k < 60 && exact_valid_along(cell, m, d, b, theta); ++k) b = a + (b - a) * 2 + tol * r.t;
    bisect(a, b);
    hi_ok = !exact_valid_along(cell, m, d, hi, theta);
  }
  r.t_lower = lo;
  r.t_upper = hi;
  r.certified = hi_ok;
}

Result<Vec3d> unit3(const Vec3d& dir) {
  const double n = norm(dir);
  if (!is_finite(dir) || !(n > 0) || !std::isfinite(n))
    return Status(Error::kInvalidArgument, "the direction must be finite and non-zero");
  return Vec3d{dir[0] / n, dir[1] / n, dir[2] / n};
}

// ---- error

double angle_at(const Vec3d& m, const Vec3d& s, const Vec3d& v) {
  const Vec3d p = sub(m, v), q = sub(s, v);
  if (dot(p, p) == 0 || dot(q, q) == 0) return kPi;
  return std::atan2(norm(cross(p, q)), dot(p, q));
}

struct ErrBest {
  double angle = 0;
  Vec3d v{0, 0, 0};
  void take(double a, const Vec3d& vv) {
    if (a > angle) angle = a, v = vv;
  }
};

void segment_error_numeric(ErrBest& best, const Vec3d& m, const Vec3d& s, const Vec3d& a, const Vec3d& b) {
  double arg = 0;
  const double neg = search_min([&](double l) { return -angle_at(m, s, lerp(a, b, l)); }, 64, &arg);
  best.take(-neg, lerp(a, b, arg));
}

/// Does the segment [M, S] meet the convex polygon? (then some viewpoint sees π)
bool segment_hits_polygon(const Vec3d& m, const Vec3d& s, const std::vector<Vec3d>& poly, Vec3d* x) {
  const Vec3d n = newell(poly);
  const double dm = dot(sub(m, poly[0]), n), ds = dot(sub(s, poly[0]), n);
  if ((dm > 0 && ds > 0) || (dm < 0 && ds < 0) || dm == ds) return false;
  *x = lerp(m, s, dm / (dm - ds));
  return inside_convex(poly, n, *x);
}

}  // namespace

Result<Viewcell3> viewcell_from_mesh(const Mesh& mesh) {
  if (mesh.triangles.empty()) return Status(Error::kBadInput, "the viewcell mesh has no triangle");
  Viewcell3 cell;
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const Tri& t : mesh.triangles) {
    for (uint32_t i : t)
      if (i >= mesh.positions.size()) return Status(Error::kBadInput, "triangle index out of range");
    cell.polygons.push_back({mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]});
    for (int k = 0; k < 3; ++k) {
      uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  }
  cell.closed = std::all_of(edges.begin(), edges.end(), [](const auto& e) { return e.second == 2; });
  return cell;
}

Result<Extent3> validity_extent(const Viewcell3& cell, const Vec3d& m, const Vec3d& dir, double theta,
                                const ValidityOptions& options) {
  VISCELL_RETURN_IF_ERROR(check_theta(theta));
  VISCELL_RETURN_IF_ERROR(check_cell(cell));
  if (!is_finite(m)) return Status(Error::kInvalidArgument, "non-finite point");
  auto du = unit3(dir);
  if (!du) return du.status();
  const Vec3d d = *du;
  const double s = std::sin(theta), c = std::cos(theta);
  Extent3 r;
  if (cell.closed && detail::exact_inside_polyhedron(m, cell.polygons)) {
    r.bounded = true;
    r.t = r.t_lower = r.t_upper = 0;
    r.certified = true;
    r.max_viewpoint = m;
    return r;
  }
  Best best;
  for (const Vec3d& v : cell.points) viewpoint_part(best, m, v, dir, d, theta, s, c, options);
  for (const auto& pl : cell.planes) plane_part(best, m, pl, dir, d, theta, s, c, options);
  for (const auto& poly : cell.polygons) polygon_part(best, m, poly, d, s, c);
  r.bounded = best.bounded;
  r.t = best.t;
  r.max_viewpoint = best.v;
  r.precision_bits = best.bits;
  if (!best.bounded) {
    r.t_lower = r.t_upper = kInf;
    if (options.certify) {
      // Unbounded iff every viewpoint is in the cone of unbounded viewpoints:
      // for points and polygons, their vertices (the cone is convex); planes
      // are never unbounded.
      std::vector<Vec3d> pts = cell.points;
      for (const auto& poly : cell.polygons) pts.insert(pts.end(), poly.begin(), poly.end());
      r.certified = cell.planes.empty() && detail::exact_all_in_unbounded_cone(m, d, pts, theta);
    }
    return r;
  }
  r.t_lower = r.t_upper = r.t;
  if (options.certify) certify(r, cell, m, d, theta, std::max(options.rel_tolerance, 4 * kEps));
  return r;
}

Vec3d detail::newell(const std::vector<Vec3d>& p) {
  Vec3d n{0, 0, 0};
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec3d& a = p[i];
    const Vec3d& b = p[(i + 1) % p.size()];
    n[0] += (a[1] - b[1]) * (a[2] + b[2]);
    n[1] += (a[2] - b[2]) * (a[0] + b[0]);
    n[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
  return n;
}

double detail::plane_error(const Vec3d& m, const Vec3d& s, const Vec3d& point, const Vec3d& nu, bool halfspace,
                           Vec3d* viewpoint) {
  const double hm = dot(sub(m, point), nu), hs = dot(sub(s, point), nu);
  if (m == s) {
    *viewpoint = m;
    return 0;
  }
  if ((halfspace && (hm >= 0 || hs >= 0)) || hm * hs <= 0) {
    *viewpoint = (hm == hs) ? m : lerp(m, s, hm / (hm - hs));
    return kPi;
  }
  // The bialy's plane of symmetry contains M, S and the normal: in it, the
  // 2D line viewcell problem (circles through M and S tangent to the line).
  const Vec3d f = axpy(m, -hm, nu);
  Vec3d l = sub(s, m);
  l = axpy(l, -dot(l, nu), nu);
  if (norm(l) == 0) l = cross(nu, std::fabs(nu[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0});
  l = axpy({0, 0, 0}, 1 / norm(l), l);
  const double mh = std::fabs(hm), sh = std::fabs(hs), s1 = dot(sub(s, f), l);
  const double A = sh - mh;
  double xs[2];
  int n = 0;
  if (A == 0) {
    xs[n++] = 0.5 * s1;
  } else {
    const double B = -mh * s1, C = -mh * (s1 * s1 + sh * sh) + sh * mh * mh;
    const double R = std::sqrt(mh * sh) * std::hypot(s1, sh - mh);
    const double q = B >= 0 ? B + R : B - R;
    if (q != 0) xs[n++] = q / A, xs[n++] = C / q;
  }
  double best = 0;
  *viewpoint = f;
  for (int i = 0; i < n; ++i) {
    const Vec3d v = axpy(f, xs[i], l);
    const double a = angle_at(m, s, v);
    if (a > best) best = a, *viewpoint = v;
  }
  return best;
}

double detail::polygon_error(const Vec3d& m, const Vec3d& s, const std::vector<Vec3d>& poly, Vec3d* viewpoint) {
  ErrBest best;
  Vec3d x;
  if (segment_hits_polygon(m, s, poly, &x)) {
    best.take(kPi, x);
    *viewpoint = best.v;
    return best.angle;
  }
  for (size_t i = 0; i < poly.size(); ++i) segment_error_numeric(best, m, s, poly[i], poly[(i + 1) % poly.size()]);
  // Interior maxima lie on the chord cut by the plane through M, S and n.
  const Vec3d n = newell(poly);
  const double nn = dot(n, n);
  if (nn == 0) {
    *viewpoint = best.v;
    return best.angle;
  }
  const Vec3d f = axpy(m, -dot(sub(m, poly[0]), n) / nn, n);
  Vec3d l = sub(s, m);
  l = axpy(l, -dot(l, n) / nn, n);
  if (norm(l) == 0) l = sub(poly[1], poly[0]);
  double lo = -kInf, hi = kInf;
  bool miss = false;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec3d in = cross(n, sub(poly[(i + 1) % poly.size()], poly[i]));
    const double k0 = dot(sub(f, poly[i]), in), k1 = dot(l, in);
    if (k1 == 0) {
      miss = miss || k0 < 0;
      continue;
    }
    const double rr = -k0 / k1;
    if (k1 > 0) lo = std::max(lo, rr);
    else hi = std::min(hi, rr);
  }
  if (!miss && lo < hi) segment_error_numeric(best, m, s, axpy(f, lo, l), axpy(f, hi, l));
  *viewpoint = best.v;
  return best.angle;
}

Result<Error3> simplification_error(const Viewcell3& cell, const Vec3d& m, const Vec3d& s) {
  VISCELL_RETURN_IF_ERROR(check_cell(cell));
  if (!is_finite(m) || !is_finite(s)) return Status(Error::kInvalidArgument, "non-finite point");
  Error3 out;
  if (m == s) return out;
  if (cell.closed) {
    if (detail::exact_inside_polyhedron(m, cell.polygons)) return Error3{kPi, m};
    if (detail::exact_inside_polyhedron(s, cell.polygons)) return Error3{kPi, s};
  }
  ErrBest best;
  for (const Vec3d& v : cell.points) best.take(angle_at(m, s, v), v);
  for (const auto& pl : cell.planes) {
    Vec3d v;
    const double a =
        detail::plane_error(m, s, pl.point, axpy({0, 0, 0}, 1 / norm(pl.normal), pl.normal), pl.halfspace, &v);
    best.take(a, v);
  }
  for (const auto& poly : cell.polygons) {
    Vec3d v;
    const double e = detail::polygon_error(m, s, poly, &v);
    best.take(e, v);
  }
  out.angle = best.angle;
  out.max_viewpoint = best.v;
  return out;
}

Result<bool> is_valid_exact(const Viewcell3& cell, const Vec3d& m, const Vec3d& s, double theta) {
  VISCELL_RETURN_IF_ERROR(check_theta(theta));
  VISCELL_RETURN_IF_ERROR(check_cell(cell));
  if (!is_finite(m) || !is_finite(s)) return Status(Error::kInvalidArgument, "non-finite point");
  if (m == s) return true;
  detail::ExactS3 es;
  es.base = s;
  for (const Vec3d& v : cell.points)
    if (!detail::exact_valid_viewpoint3(m, es, v, theta)) return false;
  for (const auto& pl : cell.planes)
    if (!detail::exact_valid_plane3(m, es, pl.point, pl.normal, pl.halfspace, theta)) return false;
  for (const auto& poly : cell.polygons)
    if (!detail::exact_valid_polygon3(m, es, poly, theta)) return false;
  if (cell.closed &&
      (detail::exact_inside_polyhedron(m, cell.polygons) || detail::exact_inside_polyhedron(s, cell.polygons)))
    return false;
  return true;
}

Result<Mesh> region_mesh(const Viewcell3& cell, const Vec3d& m, double theta, int n_lat, double clip_radius,
                         const ValidityOptions& options) {
  if (n_lat < 2 || n_lat > 4096) return Status(Error::kInvalidArgument, "n_lat must lie in [2, 4096]");
  if (!(clip_radius > 0)) return Status(Error::kInvalidArgument, "the clip radius must be positive");
  ValidityOptions o = options;
  o.certify = false;  // a display mesh
  Mesh mesh;
  const int n_lon = 2 * n_lat;
  auto vertex = [&](double lat, double lon) -> Status {
    const Vec3d d{std::sin(lat) * std::cos(lon), std::sin(lat) * std::sin(lon), std::cos(lat)};
    auto e = validity_extent(cell, m, d, theta, o);
    if (!e) return e.status();
    const double t = e->bounded ? std::min(e->t, clip_radius) : clip_radius;
    mesh.positions.push_back(axpy(m, t, d));
    return Status::ok();
  };
  VISCELL_RETURN_IF_ERROR(vertex(0, 0));
  for (int i = 1; i < n_lat; ++i) {
    if (options.progress) {
      if (options.progress->cancelled()) return Status(Error::kCancelled, "validity region cancelled");
      options.progress->report(double(i) / n_lat, "validity");
    }
    for (int j = 0; j < n_lon; ++j) VISCELL_RETURN_IF_ERROR(vertex(kPi * i / n_lat, 2 * kPi * j / n_lon));
  }
  VISCELL_RETURN_IF_ERROR(vertex(kPi, 0));
  const uint32_t south = uint32_t(mesh.positions.size() - 1);
  auto id = [&](int i, int j) { return uint32_t(1 + (i - 1) * n_lon + (j % n_lon)); };
  for (int j = 0; j < n_lon; ++j) mesh.triangles.push_back({0, id(1, j), id(1, j + 1)});
  for (int i = 1; i + 1 < n_lat; ++i)
    for (int j = 0; j < n_lon; ++j) {
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  for (int j = 0; j < n_lon; ++j) mesh.triangles.push_back({south, id(n_lat - 1, j + 1), id(n_lat - 1, j)});
  return mesh;
}

}  // namespace geom

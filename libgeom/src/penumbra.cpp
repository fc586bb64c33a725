// Penumbra (influence) regions: API, frames, polygon lights and the shared
// polygon machinery. Based on: thesis ch. 12 §3.2 (influence region of a
// rectangular source, eq. 12.3, one-sided cut, bounding quad) and app. A
// (convexity, convex hull of the projections).
#include "geom/penumbra.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "geom/hull.h"
#include "internal/penumbra_exact.h"
#include "internal/penumbra_impl.h"

namespace geom {

Vec2d PlaneFrame::to_2d(const Vec3d& p) const {
  const Vec3d d = sub(p, origin);
  return {dot(d, u), dot(d, v)};
}
Vec3d PlaneFrame::to_3d(const Vec2d& p) const { return add(origin, add(scale(u, p[0]), scale(v, p[1]))); }
double PlaneFrame::height(const Vec3d& p) const { return dot(sub(p, origin), normal); }

PlaneFrame receiver_frame(const ReceiverPlane& plane, bool flip) {
  PlaneFrame f;
  f.origin = plane.point;
  f.normal = normalized(plane.normal);
  if (flip) f.normal = scale(f.normal, -1);
  f.u = any_perpendicular(f.normal);
  f.v = cross(f.normal, f.u);
  return f;
}

Result<PenumbraBoundSpec> parse_penumbra_bound(std::string_view text) {
  const size_t colon = text.find(':');
  auto bound = parse_enum(kPenumbraBoundNames, text.substr(0, colon), "penumbra bound");
  if (!bound) return bound.status();
  if (colon == std::string_view::npos) return PenumbraBoundSpec{*bound, 6};
  const std::string_view k = text.substr(colon + 1);
  if (*bound == PenumbraBound::kKgon && !k.empty() && k.size() <= 6 &&
      k.find_first_not_of("0123456789") == std::string_view::npos) {
    const int kk = std::stoi(std::string(k));
    if (kk >= 3) return PenumbraBoundSpec{PenumbraBound::kKgon, kk};
  }
  return Status(Error::kInvalidArgument,
                "bad penumbra bound '" + std::string(text) + "' (exact, hull, aabb or kgon:K with K >= 3)");
}

std::string to_string(const PenumbraBoundSpec& spec) {
  if (spec.bound == PenumbraBound::kKgon) return "kgon:" + std::to_string(spec.kgon_sides);
  return to_string(spec.bound);
}

namespace detail {

double polygon_area(const std::vector<Vec2d>& p) {
  double a = 0;
  for (size_t i = 0, n = p.size(); i < n && n >= 3; ++i) a += cross(p[i], p[(i + 1) % n]);
  return 0.5 * a;
}

std::vector<Vec2d> clip_halfplane(const std::vector<Vec2d>& poly, const HalfPlane2& h) {
  std::vector<Vec2d> out;
  const size_t n = poly.size();
  if (n == 0) return out;
  auto f = [&](const Vec2d& p) { return h.a * p[0] + h.b * p[1] + h.c; };
  if (n == 1) {
    if (f(poly[0]) <= 0) out.push_back(poly[0]);
    return out;
  }
  const size_t m = n == 2 ? 1 : n;  // a segment is an open chain
  if (f(poly[0]) <= 0) out.push_back(poly[0]);
  for (size_t i = 0; i < m; ++i) {
    const Vec2d& a = poly[i];
    const Vec2d& b = poly[(i + 1) % n];
    const double fa = f(a), fb = f(b);
    if ((fa < 0 && fb > 0) || (fa > 0 && fb < 0)) {
      const double t = fa / (fa - fb);
      out.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])});
    }
    if (fb <= 0 && (i + 1) % n != 0) out.push_back(b);
  }
  return out;
}

std::vector<Vec2d> clip_convex(const std::vector<Vec2d>& poly, const std::vector<Vec2d>& clip) {
  std::vector<Vec2d> out = poly;
  for (size_t i = 0, n = clip.size(); i < n && !out.empty(); ++i) {
    const Vec2d& a = clip[i];
    const Vec2d& b = clip[(i + 1) % n];
    // Inside = left of a->b: cross(b - a, p - a) >= 0  <=>  -(..) <= 0.
    const double ex = b[0] - a[0], ey = b[1] - a[1];
    out = clip_halfplane(out, HalfPlane2{ey, -ex, -(ey * a[0] - ex * a[1])});
  }
  return out;
}

std::vector<Vec2d> bbox_polygon(const std::vector<Vec2d>& pts) {
  if (pts.empty()) return {};
  double x0 = pts[0][0], x1 = x0, y0 = pts[0][1], y1 = y0;
  for (const Vec2d& p : pts) {
    x0 = std::min(x0, p[0]);
    x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]);
    y1 = std::max(y1, p[1]);
  }
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

std::vector<Vec3d> clip_above(const std::array<Vec3d, 3>& tri, const PlaneFrame& f) {
  std::vector<Vec3d> out;
  double h[3];
  for (int i = 0; i < 3; ++i) h[i] = f.height(tri[i]);
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (h[i] >= 0) out.push_back(tri[i]);
    if ((h[i] > 0 && h[j] < 0) || (h[i] < 0 && h[j] > 0)) {
      const double t = h[i] / (h[i] - h[j]);
      out.push_back(add(tri[i], scale(sub(tri[j], tri[i]), t)));
    }
  }
  return out;
}

std::vector<Vec2d> merge_convex_hulls(const std::vector<std::vector<Vec2d>>& polys) {
  auto lex = [](const Vec2d& a, const Vec2d& b) { return a[0] < b[0] || (a[0] == b[0] && a[1] < b[1]); };
  std::vector<Vec2d> all, chain_a, chain_b, merged;
  for (const auto& p : polys) {
    const size_t n = p.size();
    if (n == 0) continue;
    size_t lo = 0, hi = 0;
    for (size_t i = 1; i < n; ++i) {
      if (lex(p[i], p[lo])) lo = i;
      if (lex(p[hi], p[i])) hi = i;
    }
    // The two chains from the lexicographic minimum to the maximum of a
    // convex polygon are each lexicographically monotone.
    chain_a.clear();
    chain_b.clear();
    for (size_t i = lo;; i = (i + 1) % n) {
      chain_a.push_back(p[i]);
      if (i == hi) break;
    }
    for (size_t i = (lo + n - 1) % n; i != hi; i = (i + n - 1) % n) chain_b.push_back(p[i]);
    merged.clear();
    std::merge(chain_a.begin(), chain_a.end(), chain_b.begin(), chain_b.end(), std::back_inserter(merged), lex);
    const size_t mid = all.size();
    all.insert(all.end(), merged.begin(), merged.end());
    std::inplace_merge(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(mid), all.end(), lex);
  }
  // Rounding can leave a constructed "convex" polygon very slightly
  // non-convex, and then a chain not monotone: sort in that rare case.
  if (!std::is_sorted(all.begin(), all.end(), lex)) std::sort(all.begin(), all.end(), lex);
  return convex_hull_sorted(all);
}

std::optional<HalfPlane2> one_sided_cut(const std::array<Vec3d, 3>& tri, const PlaneFrame& f) {
  const Vec3d n = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
  const double nl = norm(n);
  if (!(nl > 0)) return std::nullopt;
  const Vec3d nn = scale(n, 1 / nl);
  // Behind the front face: nn . (X - a) <= 0 for X = origin + x u + y v.
  return HalfPlane2{dot(nn, f.u), dot(nn, f.v), dot(nn, sub(f.origin, tri[0]))};
}

}  // namespace detail

namespace {

using detail::bbox_polygon;
using detail::clip_convex;
using detail::clip_halfplane;
using detail::polygon_area;

// Projection of occluder point p (height hp) through light point l (height
// hl > hp) onto the plane, in frame coordinates: p + (p - l) hp / (hl - hp)
// in (x, y, h) coordinates (the central projection is affine there).
Vec2d project_through(const Vec2d& p2, double hp, const Vec2d& l2, double hl) {
  const double t = hp / (hl - hp);
  return {p2[0] + (p2[0] - l2[0]) * t, p2[1] + (p2[1] - l2[1]) * t};
}

std::vector<Vec2d> ccw(std::vector<Vec2d> p) {
  if (polygon_area(p) < 0) std::reverse(p.begin(), p.end());
  return p;
}

void polygon_region(const std::vector<Vec3d>& occ, const std::array<Vec3d, 3>& tri, const PolygonLight& light,
                    const PlaneFrame& f, const PenumbraOptions& opt, PenumbraRegion& r) {
  std::vector<Vec2d> l2;
  std::vector<double> lh;
  double lmin = std::numeric_limits<double>::infinity();
  for (const Vec3d& l : light.vertices) {
    l2.push_back(f.to_2d(l));
    lh.push_back(f.height(l));
    lmin = std::min(lmin, lh.back());
  }
  double omax = 0;
  for (const Vec3d& p : occ) omax = std::max(omax, f.height(p));
  if (omax >= lmin) {
    r.unbounded = true;
    return;
  }
  std::vector<Vec2d> pts;
  pts.reserve(occ.size() * l2.size());
  std::vector<Vec2d> o2;
  std::vector<double> oh;
  for (const Vec3d& p : occ) {
    o2.push_back(f.to_2d(p));
    oh.push_back(f.height(p));
  }
  for (size_t i = 0; i < occ.size(); ++i)
    for (size_t j = 0; j < l2.size(); ++j) pts.push_back(project_through(o2[i], oh[i], l2[j], lh[j]));
  std::vector<Vec2d> hull = detail::convex_hull_exact(pts);
  if (r.cut) hull = clip_halfplane(hull, *r.cut);
  if (opt.umbra) {
    // Umbra: the intersection of the occluder's projections from every light
    // vertex (the hidden set of a point is convex, so the vertices decide).
    std::vector<Vec2d> u;
    for (size_t j = 0; j < l2.size(); ++j) {
      std::vector<Vec2d> pj;
      for (size_t i = 0; i < occ.size(); ++i) pj.push_back(project_through(o2[i], oh[i], l2[j], lh[j]));
      pj = ccw(pj);
      if (pj.size() < 3 || !(polygon_area(pj) > 0)) {
        u.clear();
        break;
      }
      u = j == 0 ? pj : clip_convex(u, pj);
      if (u.empty()) break;
    }
    if (r.cut && !u.empty()) u = clip_halfplane(u, *r.cut);
    r.umbra2 = u.size() >= 3 ? u : std::vector<Vec2d>{};
    r.umbra_area = polygon_area(r.umbra2);
  }
  r.polygon2 = opt.bound == PenumbraBound::kAabb ? bbox_polygon(hull) : hull;
  r.area = polygon_area(r.polygon2);
}

bool in_convex(const std::vector<Vec2d>& p, const Vec2d& q, double tol) {
  const size_t n = p.size();
  if (n == 0) return false;
  if (n == 1) return norm(sub(q, p[0])) <= tol;
  if (n == 2) {
    const Vec2d d = sub(p[1], p[0]);
    const double l2 = dot(d, d);
    double t = l2 > 0 ? dot(sub(q, p[0]), d) / l2 : 0;
    t = std::clamp(t, 0.0, 1.0);
    return norm(sub(q, add(p[0], scale(d, t)))) <= tol;
  }
  for (size_t i = 0; i < n; ++i) {
    const Vec2d e = sub(p[(i + 1) % n], p[i]);
    if (cross(e, sub(q, p[i])) < -tol * norm(e)) return false;
  }
  return true;
}

double region_scale(const PenumbraRegion& r) {
  double s = 0;
  for (const Vec2d& p : r.polygon2) s = std::max({s, std::abs(p[0]), std::abs(p[1])});
  for (const Ellipse2& e : r.ellipses)
    s = std::max({s, std::abs(e.center[0]) + norm(e.axis1), std::abs(e.center[1]) + norm(e.axis1)});
  return s;
}

}  // namespace

std::optional<PenumbraRegion> penumbra_region(const std::array<Vec3d, 3>& tri, const Light& light,
                                              const PlaneFrame& frame, const PenumbraOptions& options) {
  const std::vector<Vec3d> occ = detail::clip_above(tri, frame);
  if (occ.empty()) return std::nullopt;
  // Empty when the whole (clipped) occluder is at or above the light's top.
  double omin = std::numeric_limits<double>::infinity();
  for (const Vec3d& p : occ) omin = std::min(omin, frame.height(p));
  double ltop = 0;
  if (const auto* pl = std::get_if<PolygonLight>(&light)) {
    ltop = -std::numeric_limits<double>::infinity();
    for (const Vec3d& l : pl->vertices) ltop = std::max(ltop, frame.height(l));
  } else if (const auto* s = std::get_if<SphereLight>(&light)) {
    ltop = frame.height(s->center) + s->radius;
  } else {
    const auto& e = std::get<EllipsoidLight>(light);
    double ext2 = 0;
    for (const Vec3d& a : e.axes) ext2 += dot(a, frame.normal) * dot(a, frame.normal);
    ltop = frame.height(e.center) + std::sqrt(ext2);
  }
  if (omin >= ltop) return std::nullopt;

  PenumbraRegion r;
  if (options.one_sided) r.cut = detail::one_sided_cut(tri, frame);
  if (const auto* pl = std::get_if<PolygonLight>(&light)) {
    polygon_region(occ, tri, *pl, frame, options, r);
  } else {
    detail::sphere_region(occ, tri, light, frame, options, r);
  }
  if (r.unbounded) {
    r.polygon2.clear();
    r.inner.clear();
    r.ellipses.clear();
    r.arcs.clear();
    r.umbra2.clear();
    r.umbra_area = 0;
    r.area = std::numeric_limits<double>::infinity();
    return r;
  }
  if (r.polygon2.empty()) return std::nullopt;  // cut away entirely
  r.polygon.reserve(r.polygon2.size());
  for (const Vec2d& p : r.polygon2) r.polygon.push_back(frame.to_3d(p));
  return r;
}

bool region_contains(const PenumbraRegion& r, const Vec2d& p) {
  if (r.unbounded) return true;
  const double tol = 1e-12 * std::max(region_scale(r), 1e-300);
  if (r.cut && r.cut->a * p[0] + r.cut->b * p[1] + r.cut->c > tol) return false;
  if (r.ellipses.empty()) return in_convex(r.polygon2, p, tol);
  if (in_convex(r.inner, p, tol)) return true;
  for (const Ellipse2& e : r.ellipses) {
    const Vec2d d = sub(p, e.center);
    const double l1 = dot(e.axis1, e.axis1), l2 = dot(e.axis2, e.axis2);
    if (l1 == 0 && l2 == 0) {
      if (norm(d) <= tol) return true;
      continue;
    }
    // Degenerate axes: a segment (or point) ellipse, within tol of it.
    if (l2 == 0 || l1 == 0) {
      const Vec2d a = l1 > 0 ? e.axis1 : e.axis2;
      const double t = std::clamp(dot(d, a) / dot(a, a), -1.0, 1.0);
      if (norm(sub(d, scale(a, t))) <= tol) return true;
      continue;
    }
    const double x = dot(d, e.axis1) / l1, y = dot(d, e.axis2) / l2;
    const double rr = std::sqrt(x * x + y * y);
    // Distance-like tolerance: (rr - 1) times the smaller semi-axis.
    if (rr <= 1 || (rr - 1) * std::sqrt(std::min(l1, l2)) <= tol) return true;
  }
  return false;
}

bool umbra_contains(const PenumbraRegion& r, const Vec2d& p) {
  if (r.umbra2.size() < 3) return false;
  return in_convex(r.umbra2, p, 1e-12 * std::max(region_scale(r), 1e-300));
}

Result<PenumbraRegions> compute_penumbra(const Mesh& mesh, const Light& light, const ReceiverPlane& receiver,
                                         const PenumbraOptions& options) {
  const Progress* progress = options.progress;
  VISCELL_RETURN_IF_ERROR(validate_light(light));
  const double nl = norm(receiver.normal);
  if (!(nl > 0) || !std::isfinite(nl))
    return Status(Error::kInvalidArgument, "receiver normal must be finite and non-zero");
  for (double c : receiver.point)
    if (!std::isfinite(c)) return Status(Error::kInvalidArgument, "receiver point must be finite");
  if (options.bound == PenumbraBound::kKgon && options.kgon_sides < 3)
    return Status(Error::kInvalidArgument, "kgon needs at least 3 sides");
  if (!(options.arc_step > 0 && options.arc_step <= kPi / 2 + 1e-15))
    return Status(Error::kInvalidArgument, "arc_step must be in (0, pi/2]");
  for (const Tri& t : mesh.triangles)
    for (uint32_t i : t)
      if (i >= mesh.positions.size())
        return Status(Error::kBadInput, "triangle index " + std::to_string(i) + " out of range");

  // Which side of the receiver the light is on: lowest and highest heights.
  PlaneFrame f = receiver_frame(receiver);
  double lo = 0, hi = 0;
  if (const auto* pl = std::get_if<PolygonLight>(&light)) {
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (const Vec3d& l : pl->vertices) {
      lo = std::min(lo, f.height(l));
      hi = std::max(hi, f.height(l));
    }
  } else if (const auto* s = std::get_if<SphereLight>(&light)) {
    lo = f.height(s->center) - s->radius;
    hi = f.height(s->center) + s->radius;
  } else {
    const auto& e = std::get<EllipsoidLight>(light);
    double ext2 = 0;
    for (const Vec3d& a : e.axes) ext2 += dot(a, f.normal) * dot(a, f.normal);
    lo = f.height(e.center) - std::sqrt(ext2);
    hi = f.height(e.center) + std::sqrt(ext2);
  }
  bool flipped = false;
  if (hi < 0) {
    flipped = true;
    f = receiver_frame(receiver, true);
  } else if (!(lo > 0)) {
    return Status(Error::kInvalidArgument, "the light touches or crosses the receiver plane");
  }

  PenumbraRegions out;
  out.frame = f;
  out.normal_flipped = flipped;
  const size_t n = mesh.triangles.size();
  std::vector<std::optional<PenumbraRegion>> res(n);
  if (progress) progress->report(0, "penumbra");
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const tbb::blocked_range<size_t>& br) {
    for (size_t i = br.begin(); i < br.end(); ++i) {
      const Tri& t = mesh.triangles[i];
      res[i] = penumbra_region({mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]}, light, f, options);
      if (res[i]) {
        res[i]->triangle = static_cast<uint32_t>(i);
        if (flipped) std::reverse(res[i]->polygon.begin(), res[i]->polygon.end());
      }
    }
  });
  if (progress && progress->cancelled()) return Status(Error::kCancelled, "penumbra cancelled");
  for (size_t i = 0; i < n; ++i) {
    if (!res[i]) {
      ++out.empty_triangles;
      continue;
    }
    if (res[i]->unbounded) ++out.unbounded_regions;
    out.regions.push_back(std::move(*res[i]));
  }
  if (progress) progress->report(1, "penumbra");
  return out;
}

}  // namespace geom

// Triangle culling and influence regions of the bitmask visibility sampling:
// the shaft between the patches, back-face culling for closed casters and the
// projections of a triangle from the source's corners (eq. 12.3).
// Based on: thesis ch. 12 §3.2 (influence region), §3.7 (back-face culling).
#include <algorithm>
#include <cmath>

#include "bitmask_internal.h"
#include "geom/hull.h"

namespace vis::detail {
namespace {

double norm(const Vec3d& a) { return std::sqrt(dot(a, a)); }
std::array<Vec3d, 4> corners(const Patch& p) {
  return {p.corner, sub(p.corner, {-p.u[0], -p.u[1], -p.u[2]}), p.at(1, 1), sub(p.corner, {-p.v[0], -p.v[1], -p.v[2]})};
}
Vec3d lifted(const Vec3d& p, const Vec3d& n, double h) { return {p[0] + h * n[0], p[1] + h * n[1], p[2] + h * n[2]}; }

}  // namespace

double patch_scale(const Patch& source, const Patch& receiver, const PairPoints& points) {
  double s = std::max(std::fabs(points.min_height()), std::fabs(points.max_height()));
  for (const Patch* p : {&source, &receiver})
    for (const Vec3d& c : corners(*p))
      for (int k = 0; k < 3; ++k) s = std::max(s, std::fabs(c[k]));
  for (const Patch* p : {&source, &receiver})
    for (int k = 0; k < 3; ++k) s = std::max({s, std::fabs(p->u[k]), std::fabs(p->v[k])});
  return s;
}

Shaft make_shaft(const Patch& source, const Patch& receiver, const PairPoints& points) {
  Shaft sh;
  std::vector<Vec3d> pts;
  for (const Vec3d& c : corners(source)) pts.push_back(c);
  for (const Vec3d& c : corners(receiver)) {
    pts.push_back(lifted(c, points.receiver_normal(), points.min_height()));
    if (points.max_height() != points.min_height())
      pts.push_back(lifted(c, points.receiver_normal(), points.max_height()));
  }
  const double scale = std::max(patch_scale(source, receiver, points), 1e-300);
  // The sample points are within ~1e-15·scale of the patches: a margin of
  // 1e-9·scale keeps the culling conservative whatever the rounding.
  sh.margin = 1e-9 * scale;
  double ext = 0;
  for (const Vec3d& p : pts)
    for (const Vec3d& q : pts) ext = std::max(ext, norm(sub(p, q)));
  for (size_t a = 0; a < pts.size(); ++a)
    for (size_t b = a + 1; b < pts.size(); ++b)
      for (size_t c = b + 1; c < pts.size(); ++c) {
        Vec3d n = cross(sub(pts[b], pts[a]), sub(pts[c], pts[a]));
        const double len = norm(n);
        if (!(len > 1e-9 * ext * ext)) continue;  // (nearly) collinear triple
        n = {n[0] / len, n[1] / len, n[2] / len};
        const double d = -dot(n, pts[a]);
        int pos = 0, neg = 0;
        for (const Vec3d& p : pts) {
          const double h = dot(n, p) + d;
          if (h > sh.margin) ++pos;
          if (h < -sh.margin) ++neg;
        }
        if (pos > 0 && neg > 0) continue;  // not a facet
        if (pos == 0 && neg == 0) {        // all coplanar: a flat shaft, both sides are facets
          sh.planes.push_back({n, d});
          sh.planes.push_back({{-n[0], -n[1], -n[2]}, -d});
          continue;
        }
        if (pos > 0) n = {-n[0], -n[1], -n[2]};
        sh.planes.push_back({n, pos > 0 ? -d : d});
      }
  return sh;
}

bool outside_shaft(const Shaft& shaft, const std::array<Vec3d, 3>& tri) {
  for (const Plane3& p : shaft.planes) {
    bool out = true;
    for (const Vec3d& v : tri) out = out && dot(p.n, v) + p.d > shaft.margin;
    if (out) return true;
  }
  return false;
}

bool front_facing_for_source(const Patch& source, const std::array<Vec3d, 3>& tri, double margin) {
  const Vec3d n = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
  const double len = norm(n);
  if (!(len > 0)) return false;
  for (const Vec3d& c : corners(source))
    if (!(dot(n, sub(c, tri[0])) > margin * len)) return false;
  return true;
}

namespace {
// The source parallelogram clipped to n·(x − p) ≤ m (Sutherland–Hodgman, one plane).
std::vector<Vec3d> clip_source(const std::array<Vec3d, 4>& quad, const Vec3d& n, const Vec3d& p, double m) {
  std::vector<Vec3d> out;
  for (size_t i = 0; i < 4; ++i) {
    const Vec3d& a = quad[i];
    const Vec3d& b = quad[(i + 1) % 4];
    const double da = dot(n, sub(a, p)) - m, db = dot(n, sub(b, p)) - m;
    if (da <= 0) out.push_back(a);
    if ((da <= 0) != (db <= 0)) {
      const double t = da / (da - db);
      out.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])});
    }
  }
  return out;
}
}  // namespace

Region influence_region(const Patch& source, const Patch& receiver, int width, int height, const PairPoints& points,
                        const std::array<Vec3d, 3>& tri, bool one_sided) {
  Region r;
  const double scale = std::max(patch_scale(source, receiver, points), 1e-300);
  Vec3d n = points.receiver_normal();
  double flip = 1;
  auto h = [&](const Vec3d& x) { return dot(n, sub(x, receiver.corner)); };
  std::vector<Vec3d> sc;
  if (one_sided) {
    // Keep the source points behind the plane, and a margin of 1e-9·scale in front of it.
    const Vec3d nt = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
    const double len = norm(nt);
    sc = clip_source(corners(source), nt, tri[0], 1e-9 * scale * len);
    if (sc.empty()) {
      r.empty = true;
      return r;
    }
  } else {
    const auto q = corners(source);
    sc.assign(q.begin(), q.end());
  }
  if (h(source.at(0.5, 0.5)) < 0) n = {-n[0], -n[1], -n[2]}, flip = -1;
  // The lifted receiver planes, as heights towards the source.
  const double h_lo = std::min(flip * points.min_height(), flip * points.max_height());
  const double h_hi = std::max(flip * points.min_height(), flip * points.max_height());
  double hmin_src = 1e300;
  for (const Vec3d& c : sc) hmin_src = std::min(hmin_src, h(c));
  auto whole = [&] {
    r.unbounded = true;
    r.xmin = 0, r.xmax = width, r.ymin = 0, r.ymax = height;
    r.hull = {{0, 0}, {double(width), 0}, {double(width), double(height)}, {0, double(height)}};
    r.margin = 1;
    return r;
  };
  const double m = 1e-9 * scale;  // above the rounding of any sample or texel point
  // Clip the triangle to h ≥ h_lo - m (segment points lie there, up to rounding).
  std::vector<Vec3d> poly;
  for (int i = 0; i < 3; ++i) {
    const Vec3d& a = tri[size_t(i)];
    const Vec3d& b = tri[size_t((i + 1) % 3)];
    const double ha = h(a) - h_lo + m, hb = h(b) - h_lo + m;
    if (ha >= 0) poly.push_back(a);
    if ((ha >= 0) != (hb >= 0)) {
      const double t = ha / (ha - hb);
      poly.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])});
    }
  }
  if (poly.empty()) {
    r.empty = true;
    return r;
  }
  if (hmin_src <= h_hi + m) return whole();
  // Receiver frame: (s, t) from the dual basis of (U, V) in the plane (the
  // normal component of a point drops out, so lifted points map like their feet).
  const Vec3d nu = cross(receiver.u, receiver.v);
  const double nn = dot(nu, nu);
  std::vector<geom::Vec2d> pts;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const Vec3d& x : poly) {
    const double hx = h(x);
    for (const Vec3d& c : sc) {
      const double hc = h(c);
      // Projective map well conditioned only when the corner is clearly farther from the receiver.
      if (!(hc - hx > 1e-6 * scale)) return whole();
      for (const double hp : {h_lo, h_hi}) {
        const double t = (hc - hp) / (hc - hx);
        const Vec3d p{c[0] + t * (x[0] - c[0]), c[1] + t * (x[1] - c[1]), c[2] + t * (x[2] - c[2])};
        const Vec3d d = sub(p, receiver.corner);
        const double s = dot(cross(d, receiver.v), nu) / nn * width;
        const double tt = dot(cross(receiver.u, d), nu) / nn * height;
        if (!std::isfinite(s) || !std::isfinite(tt)) return whole();
        pts.push_back({s, tt});
        xmin = std::min(xmin, s), xmax = std::max(xmax, s), ymin = std::min(ymin, tt), ymax = std::max(ymax, tt);
        if (h_lo == h_hi) break;
      }
    }
  }
  // Margin: relative rounding of the projections (conditioned above) plus the sample rounding.
  const double span = std::max({xmax - xmin, ymax - ymin, double(width), double(height)});
  r.margin = 1e-6 + 1e-7 * (span + std::max({std::fabs(xmin), std::fabs(xmax), std::fabs(ymin), std::fabs(ymax)}));
  r.xmin = xmin - r.margin, r.xmax = xmax + r.margin, r.ymin = ymin - r.margin, r.ymax = ymax + r.margin;
  if (r.xmax < 0 || r.ymax < 0 || r.xmin > width || r.ymin > height) {
    r.empty = true;
    return r;
  }
  r.hull = geom::convex_hull(std::move(pts));  // counter-clockwise
  return r;
}

void region_row(const Region& r, RegionBound bound, int y, int width, int& x0, int& x1) {
  const double cy = y + 0.5;
  x0 = 0, x1 = -1;
  if (r.empty || cy < r.ymin || cy > r.ymax) return;
  double lo = r.xmin, hi = r.xmax;
  if (bound != RegionBound::kAabb && !r.unbounded && r.hull.size() >= 3) {
    // The hull expanded by the margin: each CCW edge keeps cross(d, p - a) ≥ -margin·|d|.
    const size_t n = r.hull.size();
    for (size_t i = 0; i < n; ++i) {
      const auto& a = r.hull[i];
      const auto& b = r.hull[(i + 1) % n];
      const double dx = b[0] - a[0], dy = b[1] - a[1];
      const double rhs = dx * (cy - a[1]) + r.margin * std::hypot(dx, dy);  // ≥ dy·(x − ax)
      if (dy > 0) hi = std::min(hi, a[0] + rhs / dy);
      else if (dy < 0) lo = std::max(lo, a[0] + rhs / dy);
      else if (rhs < 0) return;
    }
  }
  const double fl = std::ceil(lo - 0.5), fh = std::floor(hi - 0.5);
  if (fh < 0 || fl > width - 1 || fl > fh) return;
  x0 = int(std::max(0.0, fl));
  x1 = int(std::min(double(width - 1), fh));
}

}  // namespace vis::detail

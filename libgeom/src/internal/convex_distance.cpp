// Distances between points, segments and convex planar polygons (internal/convex_distance.h).
#include "internal/convex_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "internal/validity_plane.h"

namespace geom::detail {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

// Unit normal of a convex polygon (zero when degenerate).
Vec3d newell_normal(const std::vector<Vec3d>& p) {
  const Vec3d n = newell(p);
  const double l = norm(n);
  return l > 0 ? Vec3d{n[0] / l, n[1] / l, n[2] / l} : Vec3d{0, 0, 0};
}

double point_segment_distance(const Vec3d& x, const Vec3d& a, const Vec3d& b) {
  const Vec3d ab = sub(b, a);
  const double l2 = dot(ab, ab);
  double t = l2 > 0 ? dot(sub(x, a), ab) / l2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return norm(sub(x, axpy(a, t, ab)));
}

// Closest distance between segments [p0, p1] and [q0, q1] (Ericson, Real-Time Collision Detection 5.1.9).
double segment_segment_distance(const Vec3d& p0, const Vec3d& p1, const Vec3d& q0, const Vec3d& q1) {
  const Vec3d d1 = sub(p1, p0), d2 = sub(q1, q0), r = sub(p0, q0);
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r);
  double s = 0, t = 0;
  if (a == 0 && e == 0) return norm(r);
  if (a == 0) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = dot(d1, r);
    if (e == 0) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = dot(d1, d2), den = a * e - b * b;
      s = den > 0 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) t = 0, s = std::clamp(-c / a, 0.0, 1.0);
      else if (t > 1) t = 1, s = std::clamp((b - c) / a, 0.0, 1.0);
    }
  }
  return norm(sub(axpy(p0, s, d1), axpy(q0, t, d2)));
}

bool inside_convex(const std::vector<Vec3d>& poly, const Vec3d& n, const Vec3d& x) {
  for (size_t i = 0; i < poly.size(); ++i)
    if (dot(cross(sub(poly[(i + 1) % poly.size()], poly[i]), sub(x, poly[i])), n) < 0) return false;
  return true;
}

// Distance from x to the convex polygon (n its unit normal, or 0 for a degenerate one).
double point_polygon_distance(const Vec3d& x, const std::vector<Vec3d>& poly, const Vec3d& n) {
  if (poly.size() == 1) return norm(sub(x, poly[0]));
  if (dot(n, n) > 0) {
    const double h = dot(sub(x, poly[0]), n);
    if (inside_convex(poly, n, axpy(x, -h, n))) return std::fabs(h);
  }
  double d = kInf;
  for (size_t i = 0; i < poly.size(); ++i)
    d = std::min(d, point_segment_distance(x, poly[i], poly[(i + 1) % poly.size()]));
  return d;
}

bool segment_crosses_polygon(const Vec3d& a, const Vec3d& b, const std::vector<Vec3d>& poly, const Vec3d& n) {
  if (dot(n, n) == 0) return false;
  const double ha = dot(sub(a, poly[0]), n), hb = dot(sub(b, poly[0]), n);
  if ((ha > 0 && hb > 0) || (ha < 0 && hb < 0) || ha == hb) return false;
  return inside_convex(poly, n, lerp(a, b, ha / (ha - hb)));
}

// Distance between two convex polygons (0 when they meet).
double polygon_distance(const std::vector<Vec3d>& a, const Vec3d& na, const std::vector<Vec3d>& b, const Vec3d& nb) {
  double d = kInf;
  for (const Vec3d& x : a) d = std::min(d, point_polygon_distance(x, b, nb));
  for (const Vec3d& x : b) d = std::min(d, point_polygon_distance(x, a, na));
  for (size_t i = 0; i < a.size(); ++i) {
    const Vec3d &a0 = a[i], &a1 = a[(i + 1) % a.size()];
    if (segment_crosses_polygon(a0, a1, b, nb)) return 0;
    for (size_t j = 0; j < b.size(); ++j)
      d = std::min(d, segment_segment_distance(a0, a1, b[j], b[(j + 1) % b.size()]));
  }
  for (size_t j = 0; j < b.size(); ++j)
    if (segment_crosses_polygon(b[j], b[(j + 1) % b.size()], a, na)) return 0;
  return d;
}

}  // namespace geom::detail

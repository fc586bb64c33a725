// Light descriptions (geom/lights.h): constructors and validation shared by
// the penumbra, soft-shadow and bitmask components.
#include <cmath>
#include <string>

#include "geom/lights.h"
#include "geom/vec.h"

namespace geom {

PolygonLight rect_light(const Vec3d& corner, const Vec3d& u, const Vec3d& v) {
  return PolygonLight{{corner, add(corner, u), add(add(corner, u), v), add(corner, v)}};
}

PolygonLight disc_light(const Vec3d& center, const Vec3d& normal, double radius, int segments) {
  VISCELL_CHECK_GE(segments, 3);
  const Vec3d n = normalized(normal);
  const Vec3d e1 = any_perpendicular(n);
  const Vec3d e2 = cross(n, e1);
  // Circumscribed: the corners lie at radius / cos(pi / segments).
  const double rc = radius / std::cos(kPi / segments);
  PolygonLight l;
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * kPi * i / segments;
    l.vertices.push_back(add(center, add(scale(e1, rc * std::cos(a)), scale(e2, rc * std::sin(a)))));
  }
  return l;
}

namespace {
bool finite3(const Vec3d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

Status bad(const std::string& m) { return Status(Error::kInvalidArgument, m); }
}  // namespace

Status validate_light(const Light& light) {
  if (const auto* p = std::get_if<PolygonLight>(&light)) {
    const auto& v = p->vertices;
    if (v.size() < 3) return bad("polygon light: needs at least 3 vertices, got " + std::to_string(v.size()));
    for (const Vec3d& q : v)
      if (!finite3(q)) return bad("polygon light: non-finite vertex");
    // Newell normal and extent.
    Vec3d nn{0, 0, 0};
    double ext = 0;
    for (size_t i = 0; i < v.size(); ++i) {
      nn = add(nn, cross(v[i], v[(i + 1) % v.size()]));
      ext = std::max(ext, norm(sub(v[i], v[0])));
    }
    const double nl = norm(nn);
    if (!(nl > 1e-300) || !(nl > 1e-24 * ext * ext)) return bad("polygon light: zero area");
    const Vec3d n = scale(nn, 1 / nl);
    for (const Vec3d& q : v)
      if (std::abs(dot(sub(q, v[0]), n)) > 1e-9 * ext) return bad("polygon light: vertices are not coplanar");
    for (size_t i = 0; i < v.size(); ++i) {
      const Vec3d& a = v[i];
      const Vec3d& b = v[(i + 1) % v.size()];
      const Vec3d& c = v[(i + 2) % v.size()];
      if (dot(cross(sub(b, a), sub(c, b)), n) < -1e-12 * ext * ext) return bad("polygon light: not convex");
    }
    return Status::ok();
  }
  if (const auto* s = std::get_if<SphereLight>(&light)) {
    if (!finite3(s->center) || !std::isfinite(s->radius)) return bad("sphere light: non-finite center or radius");
    if (!(s->radius > 0)) return bad("sphere light: radius must be > 0");
    return Status::ok();
  }
  const auto& e = std::get<EllipsoidLight>(light);
  if (!finite3(e.center) || !finite3(e.axes[0]) || !finite3(e.axes[1]) || !finite3(e.axes[2]))
    return bad("ellipsoid light: non-finite center or axis");
  const double det = dot(e.axes[0], cross(e.axes[1], e.axes[2]));
  const double scl = norm(e.axes[0]) * norm(e.axes[1]) * norm(e.axes[2]);
  if (!(std::abs(det) > 1e-12 * scl) || !(scl > 0)) return bad("ellipsoid light: axes are linearly dependent");
  return Status::ok();
}

const char* light_kind(const Light& light) {
  return std::holds_alternative<PolygonLight>(light)  ? "polygon"
         : std::holds_alternative<SphereLight>(light) ? "sphere"
                                                      : "ellipsoid";
}

}  // namespace geom

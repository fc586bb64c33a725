// Lights of the soft-shadow pipeline: validation, centres, sample points on
// rectangles, discs, spheres and ellipsoids from a (u, v) pattern, and the
// geom::Light their influence regions are computed for.
// Based on: thesis ch. 13 §3 (volumetric sources), §3.2 (light samples
// "can be arbitrarily located"); SPEC.md "Cameras, lights, viewcells".
#include <cmath>

#include "geom/vec.h"
#include "vis/soft_shadows.h"

namespace vis {

const char* to_string(ShadowLightKind kind) {
  switch (kind) {
    case ShadowLightKind::kPoint: return "point";
    case ShadowLightKind::kRect: return "rect";
    case ShadowLightKind::kDisc: return "disc";
    case ShadowLightKind::kSphere: return "sphere";
    case ShadowLightKind::kEllipsoid: return "ellipsoid";
  }
  return "?";
}

geom::Status validate_shadow_light(const ShadowLight& l) {
  auto bad = [](const std::string& m) { return geom::Status(geom::Error::kInvalidArgument, m); };
  if (!geom::is_finite(l.origin)) return bad("the light's position is not finite");
  for (const geom::Vec3d& a : l.axes)
    if (!geom::is_finite(a)) return bad("a light vector is not finite");
  switch (l.kind) {
    case ShadowLightKind::kPoint: return geom::Status::ok();
    case ShadowLightKind::kRect:
      if (!(geom::norm(geom::cross(l.axes[0], l.axes[1])) > 0))
        return bad("the rectangle light's edges are parallel or zero");
      return geom::Status::ok();
    case ShadowLightKind::kDisc:
      if (!(geom::norm(l.axes[0]) > 0)) return bad("the disc light's normal is zero");
      if (!(l.radius > 0) || !std::isfinite(l.radius)) return bad("the disc light's radius must be > 0");
      if (l.disc_segments < 3) return bad("a disc light needs at least 3 polygon sides");
      return geom::Status::ok();
    case ShadowLightKind::kSphere:
      if (!(l.radius > 0) || !std::isfinite(l.radius)) return bad("the sphere light's radius must be > 0");
      return geom::Status::ok();
    case ShadowLightKind::kEllipsoid:
      if (!(std::fabs(geom::dot(geom::cross(l.axes[0], l.axes[1]), l.axes[2])) > 0))
        return bad("the ellipsoid light's axes are linearly dependent");
      return geom::Status::ok();
  }
  return bad("unknown light kind");
}

geom::Vec3d light_center(const ShadowLight& l) {
  if (l.kind == ShadowLightKind::kRect)
    return {(l.origin[0] + 0.5 * l.axes[0][0]) + 0.5 * l.axes[1][0],
            (l.origin[1] + 0.5 * l.axes[0][1]) + 0.5 * l.axes[1][1],
            (l.origin[2] + 0.5 * l.axes[0][2]) + 0.5 * l.axes[1][2]};
  return l.origin;
}

namespace {

// Shirley & Chiu's concentric map of [0, 1]² onto the unit disc.
geom::Vec2d concentric(double u, double v) {
  const double a = 2 * u - 1, b = 2 * v - 1;
  if (a == 0 && b == 0) return {0, 0};
  double r, phi;
  if (std::fabs(a) > std::fabs(b)) {
    r = a;
    phi = (geom::kPi / 4) * (b / a);
  } else {
    r = b;
    phi = geom::kPi / 2 - (geom::kPi / 4) * (a / b);
  }
  return {r * std::cos(phi), r * std::sin(phi)};
}

geom::Vec3d unit_sphere(double u, double v) {
  const double z = 1 - 2 * u, rho = std::sqrt(std::max(0.0, 1 - z * z)), phi = 2 * geom::kPi * v;
  return {rho * std::cos(phi), rho * std::sin(phi), z};
}

}  // namespace

std::vector<geom::Vec3d> light_sample_points(const ShadowLight& l, std::span<const SourceSample> uv) {
  std::vector<geom::Vec3d> out;
  if (l.kind == ShadowLightKind::kPoint) {
    out.push_back(l.origin);
    return out;
  }
  out.reserve(uv.size());
  const geom::Vec3d n = l.kind == ShadowLightKind::kDisc ? geom::normalized(l.axes[0]) : geom::Vec3d{0, 0, 1};
  const geom::Vec3d e1 = geom::any_perpendicular(n), e2 = geom::normalized(geom::cross(n, e1));
  for (const SourceSample& s : uv) {
    switch (l.kind) {
      case ShadowLightKind::kRect: out.push_back(Patch{l.origin, l.axes[0], l.axes[1]}.at(s[0], s[1])); break;
      case ShadowLightKind::kDisc: {
        const geom::Vec2d d = concentric(s[0], s[1]);
        geom::Vec3d p;
        for (int k = 0; k < 3; ++k) p[k] = l.origin[k] + l.radius * (d[0] * e1[k] + d[1] * e2[k]);
        out.push_back(p);
        break;
      }
      case ShadowLightKind::kSphere: out.push_back(geom::axpy(l.origin, l.radius, unit_sphere(s[0], s[1]))); break;
      case ShadowLightKind::kEllipsoid: {
        const geom::Vec3d w = unit_sphere(s[0], s[1]);
        geom::Vec3d p;
        for (int k = 0; k < 3; ++k)
          p[k] = l.origin[k] + (w[0] * l.axes[0][k] + w[1] * l.axes[1][k] + w[2] * l.axes[2][k]);
        out.push_back(p);
        break;
      }
      case ShadowLightKind::kPoint: break;
    }
  }
  return out;
}

std::optional<geom::Light> light_region_shape(const ShadowLight& l) {
  switch (l.kind) {
    case ShadowLightKind::kPoint: return std::nullopt;
    case ShadowLightKind::kRect: return geom::Light(geom::rect_light(l.origin, l.axes[0], l.axes[1]));
    case ShadowLightKind::kDisc: return geom::Light(geom::disc_light(l.origin, l.axes[0], l.radius, l.disc_segments));
    case ShadowLightKind::kSphere: return geom::Light(geom::SphereLight{l.origin, l.radius});
    case ShadowLightKind::kEllipsoid: return geom::Light(geom::EllipsoidLight{l.origin, l.axes});
  }
  return std::nullopt;
}

}  // namespace vis

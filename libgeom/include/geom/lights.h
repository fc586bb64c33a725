#pragma once
/// Light descriptions shared by the penumbra-region, soft-shadow and bitmask
/// components: planar convex polygons (rectangles / parallelograms, discs as
/// polygons), spheres and ellipsoids. Units are the scene's.
///
/// A `Light` is one of the three shapes. Constructors for the SPEC.md command
/// line forms (`--light-rect`, `--light-disc`, `--light-sphere`,
/// `--light-ellipsoid`) are below; `validate_light` checks the invariants
/// every consumer relies on.

#include <variant>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"

namespace geom {

/// A planar convex polygon light (area light). `vertices` are in order
/// (either orientation) and coplanar; at least 3, no three collinear
/// consecutive ones required (repeated or collinear vertices are tolerated).
struct PolygonLight {
  std::vector<Vec3d> vertices;
};

/// A spherical light: the closed ball of `radius` > 0 around `center`.
struct SphereLight {
  Vec3d center{0, 0, 0};
  double radius = 1;
};

/// An ellipsoidal light {center + a0 x + a1 y + a2 z : x²+y²+z² <= 1}:
/// `axes` are the three semi-axis vectors (pairwise orthogonal for a true
/// ellipsoid; any linearly independent triple describes an affine image of
/// the ball, which is also accepted).
struct EllipsoidLight {
  Vec3d center{0, 0, 0};
  std::array<Vec3d, 3> axes{Vec3d{1, 0, 0}, Vec3d{0, 1, 0}, Vec3d{0, 0, 1}};
};

using Light = std::variant<PolygonLight, SphereLight, EllipsoidLight>;

/// The parallelogram corner, corner + u, corner + u + v, corner + v
/// (`--light-rect CX CY CZ UX UY UZ VX VY VZ`).
PolygonLight rect_light(const Vec3d& corner, const Vec3d& u, const Vec3d& v);

/// A disc of `radius` around `center` in the plane of `normal`, as the
/// regular `segments`-gon circumscribed about it (so the polygon contains the
/// disc: every region computed for it is conservative for the true disc).
/// Precondition: segments >= 3.
PolygonLight disc_light(const Vec3d& center, const Vec3d& normal, double radius, int segments = 32);

/// kInvalidArgument (naming the problem) when a coordinate is not finite, a
/// polygon has fewer than 3 vertices, zero area, is not planar (relative
/// tolerance 1e-9 of its extent) or not convex, a radius is not > 0, or the
/// ellipsoid's axes are linearly dependent.
Status validate_light(const Light& light);

/// A short name: "polygon", "sphere" or "ellipsoid".
const char* light_kind(const Light& light);

}  // namespace geom

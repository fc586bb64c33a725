#pragma once
// Shared pieces of penumbra.cpp (API, polygon lights, bounds) and
// penumbra_sphere.cpp (spheres and ellipsoids, the hull of ellipses).

#include <optional>
#include <vector>

#include "geom/penumbra.h"
#include "geom/vec.h"

namespace geom::detail {

/// Signed area of a 2D polygon (positive when counter-clockwise).
double polygon_area(const std::vector<Vec2d>& poly);

/// Keeps the part of convex `poly` with a x + b y + c <= 0 (Sutherland–Hodgman).
std::vector<Vec2d> clip_halfplane(const std::vector<Vec2d>& poly, const HalfPlane2& h);

/// Convex polygon clipped by convex counter-clockwise `clip` (>= 3 vertices).
std::vector<Vec2d> clip_convex(const std::vector<Vec2d>& poly, const std::vector<Vec2d>& clip);

/// The axis-aligned rectangle of `pts`, counter-clockwise from (min, min).
std::vector<Vec2d> bbox_polygon(const std::vector<Vec2d>& pts);

/// Point of h >= 0 of the (3D) triangle, in order (empty when none).
std::vector<Vec3d> clip_above(const std::array<Vec3d, 3>& tri, const PlaneFrame& f);

/// The convex hull of several convex polygons, each given in convex
/// (angular) order, by an O(n) merge into lexicographic order and the
/// monotone chain (exact orientation). Counter-clockwise.
std::vector<Vec2d> merge_convex_hulls(const std::vector<std::vector<Vec2d>>& polys);

/// Everything a sphere (or, after the virtual scaling, an ellipsoid) light
/// gives for one clipped occluder, in the frame of the region.
struct SphereResult {
  bool unbounded = false;
  bool kgon_unbounded = false;
  std::vector<Ellipse2> ellipses;                      // one per occluder vertex
  std::vector<std::array<Vec2d, 2>> bitangent_points;  // tangent points of the edge planes
  std::vector<std::array<uint32_t, 2>> bitangent_vertices;
  std::vector<std::vector<Vec2d>> kgons;  // per vertex, in convex order
  std::vector<Vec2d> umbra;               // counter-clockwise, empty if none
};

/// The region of the clipped occluder `occ` for the sphere light, filled
/// into `region` (with `frame` its frame), for the options' bound.
void sphere_region(const std::vector<Vec3d>& occ, const std::array<Vec3d, 3>& tri, const Light& light,
                   const PlaneFrame& frame, const PenumbraOptions& options, PenumbraRegion& region);

/// The one-sided cut of `tri` in `frame`: the half-plane behind the
/// triangle's plane; nullopt for a degenerate triangle.
std::optional<HalfPlane2> one_sided_cut(const std::array<Vec3d, 3>& tri, const PlaneFrame& frame);

}  // namespace geom::detail

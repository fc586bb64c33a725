#pragma once
// Distances between points, segments and convex planar polygons in double
// precision (the viewcell distances of the simplification proof and of the
// billboard texel rule). Polygons are corner lists; `n` is their unit normal
// (newell_normal), zero for a degenerate one.
#include <vector>

#include "geom/vec.h"

namespace geom::detail {

/// Unit normal of a convex polygon (zero when degenerate).
Vec3d newell_normal(const std::vector<Vec3d>& p);
double point_segment_distance(const Vec3d& x, const Vec3d& a, const Vec3d& b);
/// Closest distance between segments [p0, p1] and [q0, q1] (Ericson, Real-Time Collision Detection 5.1.9).
double segment_segment_distance(const Vec3d& p0, const Vec3d& p1, const Vec3d& q0, const Vec3d& q1);
/// Whether x, a point of the polygon's plane, lies inside the convex polygon (edges included).
bool inside_convex(const std::vector<Vec3d>& poly, const Vec3d& n, const Vec3d& x);
/// Distance from x to the convex polygon (a one-corner polygon is a point).
double point_polygon_distance(const Vec3d& x, const std::vector<Vec3d>& poly, const Vec3d& n);
/// Whether segment [a, b] crosses the convex polygon's plane inside the polygon.
bool segment_crosses_polygon(const Vec3d& a, const Vec3d& b, const std::vector<Vec3d>& poly, const Vec3d& n);
/// Distance between two convex polygons (0 when they meet).
double polygon_distance(const std::vector<Vec3d>& a, const Vec3d& na, const std::vector<Vec3d>& b, const Vec3d& nb);

}  // namespace geom::detail

#pragma once
// The error e(M, S) of one part of a 3D viewcell (thesis eq. 5.1), in double:
// the closed form for a plane or half-space, the numerical maximisation for a
// convex polygon (~1e-12 rad). simplification_error takes the maximum of them.

#include <vector>

#include "geom/mesh.h"

namespace geom::detail {

/// Newell's normal of a polygon (twice its vector area; zero when degenerate).
Vec3d newell(const std::vector<Vec3d>& p);
/// `nu` unit. Half-space: the viewpoints on the side nu points to. π (with
/// the crossing point) when M or S is on or in the viewcell or [M, S] crosses it.
double plane_error(const Vec3d& m, const Vec3d& s, const Vec3d& point, const Vec3d& nu, bool halfspace,
                   Vec3d* viewpoint);
/// π when the segment [M, S] meets the polygon.
double polygon_error(const Vec3d& m, const Vec3d& s, const std::vector<Vec3d>& poly, Vec3d* viewpoint);

}  // namespace geom::detail

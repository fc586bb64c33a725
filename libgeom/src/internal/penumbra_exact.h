#pragma once
// Exact convex hulls for the penumbra regions (CGAL Epick behind this
// header, so CGAL stays in internal/penumbra_exact.cpp; orientation is
// geom::orient2d of geom/predicates.h).

#include <vector>

#include "geom/mesh.h"

namespace geom::detail {

/// The convex hull of `points` (CGAL::convex_hull_2 with exact predicates):
/// its vertices counter-clockwise, without collinear or repeated points
/// (1 point for coincident inputs, 2 for collinear ones, none for none).
std::vector<Vec2d> convex_hull_exact(const std::vector<Vec2d>& points);

}  // namespace geom::detail

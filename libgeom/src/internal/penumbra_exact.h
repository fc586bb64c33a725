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

/// Andrew's monotone chain over points already sorted lexicographically by
/// (x, y), with exact orientations: the hull counter-clockwise, starting at
/// the lexicographically smallest point, without collinear points. O(n).
std::vector<Vec2d> monotone_chain_sorted(const std::vector<Vec2d>& sorted);

}  // namespace geom::detail

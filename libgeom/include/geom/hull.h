#pragma once
/// Convex hulls of 2D points with exact orientation tests (geom/predicates.h).

#include <vector>

#include "geom/mesh.h"

namespace geom {

/// Andrew's monotone chain over points already sorted lexicographically by
/// (x, y): the hull counter-clockwise, starting at the lexicographically
/// smallest point, without collinear or repeated points (1 point for
/// coincident inputs, 2 for collinear ones, none for none). O(n).
std::vector<Vec2d> convex_hull_sorted(const std::vector<Vec2d>& sorted);

/// The same for points in any order (sorted first). O(n log n).
std::vector<Vec2d> convex_hull(std::vector<Vec2d> points);

}  // namespace geom

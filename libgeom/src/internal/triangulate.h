#pragma once
// Triangulation of one polygon face read from a file.

#include <array>
#include <cstdint>
#include <vector>

#include "geom/mesh.h"

namespace geom::detail {

/// Appends triangles (as indices 0..n-1 into `pts`, the polygon's corners in
/// order) to `out`. Triangles keep the polygon's orientation. A convex
/// polygon is fanned from corner 0; a non-convex one is ear-clipped in the
/// plane of its Newell normal; a polygon that ear clipping cannot finish
/// (self-intersecting, or degenerate) is fanned.
void triangulate_polygon(const std::vector<Vec3d>& pts, std::vector<std::array<uint32_t, 3>>& out);

}  // namespace geom::detail

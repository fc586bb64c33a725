#pragma once
// Field-based fallbacks of geom::repair_watertight (watertight_field.cpp):
// an inside/outside field sampled at the voxel centres of a ParityVoxels
// grid, turned into a closed 2-manifold by marching tetrahedra.

#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"
#include "geom/watertight.h"
#include "internal/repair_bridge.h"

namespace geom::detail {

/// Centre of voxel v (index i + nx * (j + ny * k)) of `g`.
inline Vec3d voxel_centre(const ParityVoxels& g, size_t v) {
  const int i = int(v % g.nx), j = int((v / g.nx) % g.ny), k = int(v / (size_t(g.nx) * g.ny));
  return {g.origin[0] + (i + 0.5) * g.h, g.origin[1] + (j + 0.5) * g.h, g.origin[2] + (k + 0.5) * g.h};
}

/// Surface of {f > 0} where f is sampled at the voxel centres of `grid`
/// (index i + nx * (j + ny * k)), by marching tetrahedra over the Kuhn
/// (6-tet) split of each cell: the zero set of the piecewise-linear
/// interpolant, which is a closed 2-manifold without self-intersection when
/// no sample is 0 and the border samples are negative (callers make sure).
/// Triangles are oriented with normals towards decreasing f. Crossing
/// points are clamped to [0.02, 0.98] along their edge so that no triangle
/// degenerates.
Soup marching_tetrahedra(const ParityVoxels& grid, const std::vector<float>& f);

/// The generalized winding number of the triangles at point q (sum of
/// signed solid angles / 4 pi, Van Oosterom and Strackee's formula):
/// 1 inside a closed outward surface, 0 outside, a smooth estimate near
/// holes. O(T).
double generalized_winding_number(const Soup& soup, const Vec3d& q);

}  // namespace geom::detail

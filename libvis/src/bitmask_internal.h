#pragma once
// Internals shared by the bitmask visibility files: the shaft, back-face
// culling and the influence region of a triangle on the receiver.
#include <array>
#include <vector>

#include "vis/bitmask.h"

namespace vis::detail {

struct Plane3 {
  geom::Vec3d n{0, 0, 0};
  double d = 0;  ///< plane: n·x + d = 0; "outside" where n·x + d > 0
};

/// The convex hull of the two patches' eight corners as facet planes
/// (outward normals), with the margin (world units) a triangle must clear.
struct Shaft {
  std::vector<Plane3> planes;
  double margin = 0;
};
Shaft make_shaft(const Patch& source, const Patch& receiver);
/// True when all three vertices are outside one facet plane by more than the margin.
bool outside_shaft(const Shaft& shaft, const std::array<geom::Vec3d, 3>& tri);

/// True when every source corner lies strictly in front of the triangle
/// (counter-clockwise front face) by more than `margin` (world units).
bool front_facing_for_source(const Patch& source, const std::array<geom::Vec3d, 3>& tri, double margin);

/// Influence region on the receiver, in pixel coordinates (pixel (x, y)'s
/// centre at (x + 0.5, y + 0.5)): the convex hull of the projections of the
/// triangle (clipped to the receiver's side) from the source's corners,
/// expanded by a margin above the rounding. `unbounded` when the projection
/// is not defined for some corner (the triangle reaches as far from the
/// receiver as the source): then the region is the whole receiver.
struct Region {
  bool empty = false;
  bool unbounded = false;
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;  ///< AABB (pixels), margin included
  std::vector<std::array<double, 2>> hull;        ///< counter-clockwise, pixels
  double margin = 0;                              ///< pixels, to add to the hull
};
Region influence_region(const Patch& source, const Patch& receiver, int width, int height,
                        const std::array<geom::Vec3d, 3>& tri);

/// Texel columns [x0, x1] of row y whose centres may lie in the region
/// (x0 > x1 when none), clipped to [0, width).
void region_row(const Region& r, RegionBound bound, int y, int width, int& x0, int& x1);

/// Extent used for relative margins: the largest |coordinate| of the patches' corners.
double patch_scale(const Patch& source, const Patch& receiver);

}  // namespace vis::detail

#pragma once
// A viewcell as the simplification's certifiers read it (simplify_certify: the pieces' closed
// forms; simplify_drift: the displacement bound): planes with unit normals, points, polygons with
// their Newell normals, the polygons again when they close a volume, and the polygons' box.

#include <algorithm>
#include <limits>
#include <vector>

#include "geom/validity.h"
#include "geom/vec.h"
#include "internal/convex_distance.h"

namespace geom::detail {

struct ViewcellParts {
  struct Plane {
    Vec3d point, normal;  // unit normal
    bool halfspace;
  };
  struct Polygon {
    std::vector<Vec3d> corners;
    Vec3d normal;  // unit (Newell)
  };

  explicit ViewcellParts(const Viewcell3& cell) : points(cell.points), closed(cell.closed) {
    for (const auto& pl : cell.planes)
      planes.push_back({pl.point, axpy({0, 0, 0}, 1 / norm(pl.normal), pl.normal), pl.halfspace});
    for (const auto& poly : cell.polygons) polygons.push_back({poly, newell_normal(poly)});
    if (closed) closed_polys = cell.polygons;
    constexpr double inf = std::numeric_limits<double>::infinity();
    lo = {inf, inf, inf};
    hi = {-inf, -inf, -inf};
    for (const auto& poly : cell.polygons)
      for (const Vec3d& v : poly)
        for (size_t k = 0; k < 3; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
  }

  std::vector<Plane> planes;
  std::vector<Vec3d> points;
  std::vector<Polygon> polygons;
  bool closed = false;
  std::vector<std::vector<Vec3d>> closed_polys;  // the polygons when they bound a volume
  Vec3d lo{0, 0, 0}, hi{0, 0, 0};                // box of the polygons
};

}  // namespace geom::detail

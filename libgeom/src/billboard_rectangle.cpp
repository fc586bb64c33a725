// The minimal-area rectangle of a billboard's projected faces: CGAL's 2D
// convex hull, then its rotating-calipers min_rectangle_2.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/min_quadrilateral_2.h>

#include <algorithm>
#include <iterator>
#include <vector>

#include "geom/billboard_cloud.h"
#include "geom/vec.h"

namespace geom {

std::array<Vec2d, 4> min_area_rectangle(const std::vector<Vec2d>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::array<Vec2d, 4> out{};
  if (points.empty()) return out;
  std::vector<K::Point_2> in, hull;
  in.reserve(points.size());
  for (const Vec2d& p : points) in.emplace_back(p[0], p[1]);
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(hull));  // counter-clockwise
  if (hull.size() < 3) {
    // A point or a segment: the degenerate rectangle along it.
    const K::Point_2 a = hull.front(), b = hull.back();
    out = {Vec2d{a.x(), a.y()}, Vec2d{b.x(), b.y()}, Vec2d{b.x(), b.y()}, Vec2d{a.x(), a.y()}};
    return out;
  }
  std::vector<K::Point_2> rect;
  CGAL::min_rectangle_2(hull.begin(), hull.end(), std::back_inserter(rect));
  for (size_t i = 0; i < 4 && i < rect.size(); ++i) out[i] = {rect[i].x(), rect[i].y()};
  // Counter-clockwise (CGAL writes them so; make sure whatever the rounding).
  const double area2 =
      cross(sub(out[1], out[0]), sub(out[2], out[0])) + cross(sub(out[2], out[0]), sub(out[3], out[0]));
  if (area2 < 0) std::swap(out[1], out[3]);
  return out;
}

}  // namespace geom

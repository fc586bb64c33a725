// CGAL bridge for the penumbra regions: convex hulls of unsorted points
// (Based on: thesis ch. 12 §3.2 and ch. 13 §3.1, the hull of the projections).
#include "internal/penumbra_exact.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>

#include <iterator>

namespace geom::detail {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

std::vector<Vec2d> convex_hull_exact(const std::vector<Vec2d>& points) {
  std::vector<K::Point_2> in;
  in.reserve(points.size());
  for (const Vec2d& p : points) in.emplace_back(p[0], p[1]);
  std::vector<K::Point_2> out;
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(out));
  std::vector<Vec2d> hull;
  hull.reserve(out.size());
  for (const K::Point_2& p : out) hull.push_back({p.x(), p.y()});
  return hull;
}

}  // namespace geom::detail

// CGAL bridge for the penumbra regions: exact orientation and convex hulls
// (Based on: thesis ch. 12 §3.2 and ch. 13 §3.1, the hull of the projections).
#include "internal/penumbra_exact.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>

#include <iterator>

#include "geom/predicates.h"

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

std::vector<Vec2d> monotone_chain_sorted(const std::vector<Vec2d>& pts) {
  const size_t n = pts.size();
  std::vector<Vec2d> h;
  if (n == 0) return h;
  // Skip exact duplicates (they would make zero-length edges).
  std::vector<Vec2d> p;
  p.reserve(n);
  for (const Vec2d& q : pts)
    if (p.empty() || q != p.back()) p.push_back(q);
  if (p.size() < 3) return p;
  h.resize(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {  // lower chain
    while (k >= 2 && orient2d(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {  // upper chain
    while (k >= t && orient2d(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k > 1 ? k - 1 : k);
  return h;
}

}  // namespace geom::detail

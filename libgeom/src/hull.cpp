// Convex hulls by Andrew's monotone chain with the exact orientation test.
// Based on: A. M. Andrew, Another efficient algorithm for convex hulls in two dimensions (1979).
#include "geom/hull.h"

#include <algorithm>

#include "geom/predicates.h"

namespace geom {

std::vector<Vec2d> convex_hull_sorted(const std::vector<Vec2d>& pts) {
  std::vector<Vec2d> h;
  if (pts.empty()) return h;
  // Skip exact duplicates (they would make zero-length edges).
  std::vector<Vec2d> p;
  p.reserve(pts.size());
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

std::vector<Vec2d> convex_hull(std::vector<Vec2d> points) {
  std::sort(points.begin(), points.end());
  return convex_hull_sorted(points);
}

}  // namespace geom

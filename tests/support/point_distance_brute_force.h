#pragma once
// Brute-force point-to-triangle-mesh distance for the tests (a reference
// independent of CGAL's AABB tree).
#include <algorithm>
#include <cmath>

#include "geom/mesh.h"
#include "geom/vec.h"

namespace brute_force {

using geom::Vec3d;

// Closest point of triangle abc to p (Ericson, Real-Time Collision
// Detection, 5.1.5), its distance.
inline double point_triangle_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  using namespace geom;
  const Vec3d ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return dist(p, a);
  const Vec3d bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return dist(p, b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return dist(p, axpy(a, d1 / (d1 - d3), ab));
  const Vec3d cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return dist(p, c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return dist(p, axpy(a, d2 / (d2 - d6), ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return dist(p, axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), sub(c, b)));
  const double denom = 1 / (va + vb + vc);
  return dist(p, add(a, add(scale(ab, vb * denom), scale(ac, vc * denom))));
}

inline double distance_to(const geom::Mesh& m, const Vec3d& p) {
  double best = INFINITY;
  for (const geom::Tri& t : m.triangles)
    best = std::min(best, point_triangle_distance(p, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]));
  return best;
}

}  // namespace brute_force

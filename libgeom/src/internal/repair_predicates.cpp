// Exact orientation predicates for the parity voxelizer of watertight.cpp
// (CGAL Epick: filtered, exact on double inputs).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include "internal/repair_bridge.h"

namespace geom::detail {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

int orient2d_sign(double ax, double ay, double bx, double by, double cx, double cy) {
  return static_cast<int>(CGAL::orientation(K::Point_2(ax, ay), K::Point_2(bx, by), K::Point_2(cx, cy)));
}

int orient3d_sign(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  return static_cast<int>(CGAL::orientation(K::Point_3(a[0], a[1], a[2]), K::Point_3(b[0], b[1], b[2]),
                                            K::Point_3(c[0], c[1], c[2]), K::Point_3(d[0], d[1], d[2])));
}

}  // namespace geom::detail

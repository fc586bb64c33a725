// CGAL bridge for the exact predicates that libgeom's own code needs.
#include "internal/exact_predicates.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

namespace geom::detail {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

bool collinear_exact(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  return CGAL::collinear(K::Point_3(a[0], a[1], a[2]), K::Point_3(b[0], b[1], b[2]), K::Point_3(c[0], c[1], c[2]));
}

}  // namespace geom::detail

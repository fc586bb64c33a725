#pragma once
// Exact geometric predicates on double inputs, through CGAL's Epick kernel
// (filtered, exact). Declared here so that CGAL headers stay in one file.

#include "geom/mesh.h"

namespace geom::detail {

/// True iff a, b, c lie exactly on one line (or coincide).
bool collinear_exact(const Vec3d& a, const Vec3d& b, const Vec3d& c);

}  // namespace geom::detail

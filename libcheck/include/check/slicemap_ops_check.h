#pragma once
/// References for the slicemap applications (vis/slicemap_ops.h): exact
/// volumes of Boolean combinations by CGAL corefinement, exact point-in-mesh
/// by CGAL's Side_of_triangle_mesh, and Embree counts of the surfaces a
/// segment crosses (transmittance). Used by `viscell csg --reference`,
/// `query --reference`, `transmittance --reference`, the reference tests
/// and bench/slicemap_ops.

#include <cstdint>
#include <span>
#include <vector>

#include "check/embree_reference.h"
#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/slicemap_ops.h"

namespace check {

/// The exact volume of `a op b` (CGAL Epeck corefinement of the two closed
/// meshes, PMP::volume of the result, rounded to double). Errors:
/// kInvalidArgument when a mesh is not closed, not a 2-manifold, or
/// self-intersects (CGAL's preconditions); kInternal when corefinement fails.
geom::Result<double> exact_boolean_volume(const geom::Mesh& a, const geom::Mesh& b, vis::CsgOp op);

/// Exact volume of one closed mesh (Σ of signed tetrahedra in Epeck).
double exact_volume(const geom::Mesh& m);

/// Exact area of a mesh's triangles (Σ in double of exact-kernel areas' square roots).
double mesh_area(const geom::Mesh& m);

/// 1 where the point lies inside the closed mesh (CGAL Side_of_triangle_mesh,
/// exact predicates), 0 outside, 2 on the boundary.
geom::Result<std::vector<uint8_t>> exact_inside(const geom::Mesh& m, std::span<const geom::Vec3d> points);

/// Number of distinct triangles Embree hits on each segment's interior
/// a + s (b − a), s in [s_begin, s_end] (the open segment between a point and
/// the light when trimmed by 1e-7 at both ends).
std::vector<int> embree_crossings(const EmbreeReference& reference, std::span<const Segment> segments,
                                  double s_begin = 1e-7, double s_end = 1 - 1e-7);

}  // namespace check

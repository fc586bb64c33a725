#pragma once
// meshoptimizer's simplifier (Debian's libmeshoptimizer 0.18), the speed anchor of `simplify`.

#include "geom/mesh.h"
#include "geom/status.h"

namespace geom::detail {

/// meshopt_simplify down to `target_triangles` (0: as far as `target_error`
/// allows), `target_error` relative to the mesh extent. Positions go to
/// meshoptimizer as floats; the output keeps the input's double positions of
/// the vertices it uses, with their per-vertex attributes and the triangles'
/// materials. `result_error` receives meshoptimizer's own error estimate.
Result<Mesh> meshopt_simplify_mesh(const Mesh& mesh, size_t target_triangles, double target_error,
                                   double* result_error);

}  // namespace geom::detail

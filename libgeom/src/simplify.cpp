// geom::simplify: checks the request and hands it to the method (see simplify.h).

#include "geom/simplify.h"

#include <cmath>

#include "geom/decimate.h"
#include "geom/vec.h"
#include "internal/meshopt_bridge.h"
#include "internal/simplify_collapse.h"

namespace geom {

Result<SimplifyResult> simplify(const Mesh& input, const Viewcell3& viewcell, const SimplifyOptions& options,
                                SimplifyStats* stats) {
  SimplifyStats local;
  SimplifyStats& st = stats ? *stats : local;
  st = {};
  const bool has_theta = options.theta != 0;
  if (has_theta && !(options.theta > 0 && options.theta < kPi / 2))
    return Status(Error::kInvalidArgument, "Θ must lie in (0°, 90°)");
  if (!has_theta && options.target_triangles == 0 && options.method != SimplifyMethod::kMeshopt)
    return Status(Error::kInvalidArgument, "nothing says where to stop: give Θ or a triangle target");
  if (options.method == SimplifyMethod::kVd && viewcell.empty())
    return Status(Error::kInvalidArgument, "method vd needs a viewcell");
  if (options.max_subdivision < 0 || options.max_subdivision > 12)
    return Status(Error::kInvalidArgument, "max_subdivision must lie in [0, 12]");
  if (options.method == SimplifyMethod::kVd && options.function == SimplifyFunction::kBound && options.closest_images)
    return Status(Error::kInvalidArgument, "closest images remap pieces: they need function pieces");
  for (const Vec3d& p : input.positions)
    if (!is_finite(p)) return Status(Error::kInvalidArgument, "the mesh has a non-finite coordinate");
  for (const Tri& t : input.triangles)
    for (uint32_t v : t)
      if (v >= input.positions.size()) return Status(Error::kInvalidArgument, "triangle index out of range");

  // openmesh and meshopt take one domain of attributes, per vertex (seams become boundaries);
  // vd and qem take the input as it is and slide along its seams.
  Mesh storage;
  const Mesh& mesh = per_vertex_view(input, storage);
  st.input_triangles = mesh.triangles.size();
  switch (options.method) {
    case SimplifyMethod::kVd:
    case SimplifyMethod::kQem: {
      detail::CollapseOptions co;
      co.theta = options.method == SimplifyMethod::kVd ? options.theta : 0;
      co.target_triangles = options.target_triangles;
      co.cell = options.method == SimplifyMethod::kVd ? &viewcell : nullptr;
      co.max_subdivision = options.max_subdivision;
      co.passes = options.passes;
      co.order = options.order;
      co.max_mapping_bytes = options.max_mapping_bytes;
      co.keep_pieces = options.keep_pieces;
      co.closest_images = options.closest_images;
      co.bound_only = options.function == SimplifyFunction::kBound;
      co.progress = options.progress;
      return detail::collapse_simplify(input, co, st);  // seams are the engine's (it slides along them)
    }
    case SimplifyMethod::kOpenMesh: {
      if (options.target_triangles == 0)
        return Status(Error::kInvalidArgument, "method openmesh needs a triangle target (it proves no angle)");
      DecimateOptions d;
      d.target_triangles = options.target_triangles;
      d.allow_face_loss = true;
      DecimateStats ds;
      auto r = decimate(mesh, d, &ds);
      if (!r) return r.status();
      SimplifyResult out;
      out.mesh = std::move(*r);
      st.collapses = ds.collapses;
      st.output_triangles = out.mesh.triangles.size();
      st.reached_target = ds.reached_target;
      return out;
    }
    case SimplifyMethod::kMeshopt: {
      double err = 0;
      // With a triangle target the target decides (error 1 = the whole extent).
      const double target_error = options.target_triangles ? 1.0 : options.meshopt_error;
      auto r = detail::meshopt_simplify_mesh(mesh, options.target_triangles, target_error, &err);
      if (!r) return r.status();
      SimplifyResult out;
      out.mesh = std::move(*r);
      st.output_triangles = out.mesh.triangles.size();
      st.reached_target = options.target_triangles > 0 && st.output_triangles <= options.target_triangles;
      return out;
    }
  }
  return Status(Error::kInternal, "unknown simplification method");
}

}  // namespace geom

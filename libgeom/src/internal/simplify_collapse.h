#pragma once
// The edge-collapse engine behind methods vd and qem (see geom/simplify.h).

#include "geom/mesh.h"
#include "geom/simplify.h"
#include "geom/status.h"
#include "geom/validity.h"

namespace geom::detail {

struct CollapseOptions {
  double theta = 0;                 ///< vd with a bound: refuse what is not proven within it
  size_t target_triangles = 0;      ///< 0 = none
  const Viewcell3* cell = nullptr;  ///< non-null: track the mapping and prove (vd)
  int max_subdivision = 3;
  int passes = 1;  ///< vd with a bound: passes at Θ/2^(passes-1), ..., Θ
  CollapseOrder order = CollapseOrder::kBatched;
  size_t max_mapping_bytes = 0;  ///< vd: stop collapsing before the mapping outgrows this (0 = no limit)
  bool keep_pieces = true;       ///< vd: return the whole mapping (SimplifyResult::pieces)
  /// vd, for the tests: clip every old piece of a star against every new triangle (no bounding
  /// boxes, no inner-edge sides) and prove them all afterwards with the closed forms only (no plane
  /// distance shortcut), as before the star's index.
  bool brute_force_star = false;
  bool closest_images = false;  ///< vd: SimplifyOptions::closest_images
  bool bound_only = false;      ///< vd: SimplifyFunction::kBound (a displacement bound per triangle)
  /// vd with bound_only, for the tests: also track the pieces (mapped, not proven during the run; the
  /// output's closed-form bounds computed for them) and return them, to check the bound against them.
  bool audit_pieces = false;
  const Progress* progress = nullptr;
};

/// `mesh` may carry corner attributes: the engine keeps the geometry indexed by position and the
/// attributes per corner, so seams (attribute or material borders) are edges it can slide along.
Result<SimplifyResult> collapse_simplify(const Mesh& mesh, const CollapseOptions& options, SimplifyStats& stats);

}  // namespace geom::detail

#pragma once
/// Checking a slicemap voxelization against ray casting, the comparison of
/// `viscell check voxelize` (the command and the reference tests call these
/// same functions).
///
/// Reference: per column one ray along the axis through the column centre
/// (perspective grids: from the eye through the pixel centre), all hits
/// (Embree, robust scene, intersection filter), then parity (solid) or hit
/// cells (surface) per voxel. Every voxel where ours and the reference
/// disagree is classified by exact predicates on the input coordinates (the
/// `exact` rules' truth): the reference erred at a projected edge or vertex,
/// at a crossing through a voxel centre (a tie), or elsewhere; our gpu rules
/// differ from the exact truth within snapping distance; or ours is wrong.
///
/// Based on: thesis ch. 7 §3.4 (parity along a view ray), SPEC.md's solid
/// semantics.

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "check/embree_reference.h"
#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/grid.h"
#include "vis/slicemap.h"

namespace check {

/// One ray hit along a column: `depth` is the world coordinate along the
/// column axis of the hit point (perspective grids: its view depth c_z, the
/// ray running from the eye through the pixel centre); `triangle` indexes
/// Mesh::triangles.
struct ColumnHit {
  double depth = 0;
  uint32_t triangle = 0;
};

/// The reference's hits of the ray through the centre of column (u, v),
/// running along the axis over the whole line (both directions), in any order.
/// Called from several threads at once.
using ColumnRayFn = std::function<std::vector<ColumnHit>(int u, int v)>;

/// The Embree column rays of `check voxelize` on `grid` (orthographic: rays
/// along the axis through the column centres, starting half the larger of
/// the mesh's and the grid's extent before both, so tiny meshes keep float
/// precision; perspective: from the eye through each pixel centre, the hit's
/// view depth t · (forward · dir)). `reference` and `grid` must outlive the
/// returned function.
ColumnRayFn embree_column_rays(const EmbreeReference& reference, const geom::Mesh& mesh, const vis::GridSpec& grid);

/// Classes of voxels where ours and the ray reference disagree; the names
/// are the JSON keys of `viscell check voxelize`.
struct VoxelCheckCounts {
  uint64_t columns = 0;        ///< columns compared
  uint64_t voxels = 0;         ///< voxels compared
  uint64_t disagreements = 0;  ///< voxels where ours != reference
  /// Ours is exact; the ray passes within float rounding of a projected edge or vertex.
  uint64_t embree_wrong_at_edge_or_vertex = 0;
  /// Ours is exact; a crossing lies within float rounding of the voxel centre.
  uint64_t tie_at_voxel_center = 0;
  /// Ours is exact; the reference erred away from edges and ties.
  uint64_t embree_wrong_elsewhere = 0;
  /// gpu and llvmpipe rules: ours differs from the exact truth within snapping
  /// distance (1/512 pixel, doubled for rounding) of a projected edge, or of
  /// the surface in depth.
  uint64_t gpu_snapping = 0;
  uint64_t ours_wrong = 0;       ///< ours differs from the exact truth for no such reason
  uint64_t exact_vs_embree = 0;  ///< voxels where the exact truth != reference (diagnostic)
  /// Up to 20 voxels (i, j, k) classified ours_wrong, for the report.
  std::vector<std::array<int, 3>> ours_wrong_examples;
};

struct VoxelCheckOptions {
  /// Tolerance of the reference's float arithmetic in world units (an edge
  /// or a centre closer than this to the ray's hit explains a reference
  /// error). 0 = 1e-5 times the larger of the grid's extent and its largest
  /// |coordinate| (perspective: of the far depth and the eye's coordinates).
  double reference_tolerance = 0;
};

/// Compares `ours` (mode solid or surface, uniform slicing, computed with
/// `rules`) with the parity (solid) or hit cells (surface) of `rays`, voxel by
/// voxel, and classifies every disagreement exactly. Errors:
/// kInvalidArgument for another mode or local slicing.
geom::Result<VoxelCheckCounts> check_voxelization(const geom::Mesh& mesh, const vis::Slicemap& ours,
                                                  vis::VoxelMode mode, vis::RasterRules rules, const ColumnRayFn& rays,
                                                  const VoxelCheckOptions& options = {});

/// The whole `check voxelize` comparison: builds the Embree reference of
/// `mesh` (recentred), casts embree_column_rays and classifies with
/// check_voxelization. `ms_build` and `ms_compare` time the two parts.
struct VoxelizeCheck {
  VoxelCheckCounts counts;
  double ms_build = 0, ms_compare = 0;
};
geom::Result<VoxelizeCheck> check_voxelize_with_embree(const geom::Mesh& mesh, const vis::Slicemap& ours,
                                                       vis::VoxelMode mode, vis::RasterRules rules,
                                                       const VoxelCheckOptions& options = {});

/// Memory of check_voxelize_with_embree beyond the voxelization itself (the
/// Embree BVH, about 200 bytes a triangle), in bytes.
uint64_t estimate_voxelize_check_bytes(size_t triangles);

}  // namespace check

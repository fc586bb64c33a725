// The Embree side of `check voxelize`: one multi-hit ray per column
// (orthographic along the axis, perspective from the eye through the pixel
// centre) and the whole comparison (build, rays, exact classification).
// Based on: thesis ch. 7 §3.4 (a voxel is inside iff the ray behind it
// crosses the surface an odd number of times).
#include <algorithm>

#include "check/voxelize_check.h"
#include "geom/stopwatch.h"
#include "geom/vec.h"

namespace check {

ColumnRayFn embree_column_rays(const EmbreeReference& reference, const geom::Mesh& mesh, const vis::GridSpec& grid) {
  if (grid.perspective) {
    // Rays from the eye through each pixel centre; the hit's view depth is t · (forward · dir).
    const vis::PerspectiveFrame f = grid.frame();
    const int W = grid.res[0], H = grid.res[1];
    return [&reference, f, W, H](int u, int v) {
      const double qx = -f.sx + double(2 * int64_t(u) + 1) * (f.sx / double(W));
      const double qy = -f.sy + double(2 * int64_t(v) + 1) * (f.sy / double(H));
      const geom::Vec3d dir = f.to_world_dir(qx, qy, 1.0);
      const double fz = geom::dot(f.forward, dir);
      std::vector<ColumnHit> out;
      for (const RayHit& h : reference.all_hits(f.eye, dir)) out.push_back({h.t * fz, h.triangle});
      return out;
    };
  }
  // Rays start before everything (mesh and grid) and run to infinity; the
  // start is relative to the extent so that tiny meshes keep float precision.
  const int a = grid.axis, au = grid.u_axis(), av = grid.v_axis();
  const geom::Box3 bb = geom::bounding_box(mesh);
  const double ext = std::max(bb.max[a] - bb.min[a], grid.max[a] - grid.min[a]);
  const double start = std::min(bb.min[a], grid.min[a]) - 0.5 * ext;
  geom::Vec3d dir{0, 0, 0};
  dir[a] = 1;
  const double u0 = grid.min[au], du = grid.cell_size(au), v0 = grid.min[av], dv = grid.cell_size(av);
  return [&reference, a, au, av, start, dir, u0, du, v0, dv](int u, int v) {
    geom::Vec3d o;
    o[au] = u0 + (u + 0.5) * du;
    o[av] = v0 + (v + 0.5) * dv;
    o[a] = start;
    std::vector<ColumnHit> out;
    for (const RayHit& h : reference.all_hits(o, dir)) out.push_back({start + h.t, h.triangle});
    return out;
  };
}

geom::Result<VoxelizeCheck> check_voxelize_with_embree(const geom::Mesh& mesh, const vis::Slicemap& ours,
                                                       vis::VoxelMode mode, vis::RasterRules rules,
                                                       const VoxelCheckOptions& options) {
  VoxelizeCheck out;
  geom::Stopwatch clock;
  auto ref = EmbreeReference::build_recentered(mesh);
  if (!ref) return ref.status();
  out.ms_build = clock.lap_ms();
  auto counts = check_voxelization(mesh, ours, mode, rules, embree_column_rays(*ref, mesh, ours.grid()), options);
  if (!counts) return counts.status();
  VISCELL_RETURN_IF_ERROR(ref->status());
  out.ms_compare = clock.ms();
  out.counts = std::move(*counts);
  return out;
}

uint64_t estimate_voxelize_check_bytes(size_t triangles) { return uint64_t(triangles) * 200; }

}  // namespace check

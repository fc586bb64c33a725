// The fallbacks of repair_watertight, for a repaired mesh that still fails
// verification: CGAL's alpha wrap, or an inside/outside field on a parity
// voxel grid (majority vote of the three axes, or the winding number) turned
// into a surface by marching tetrahedra.
// Based on: CGAL 3D Alpha Wrapping; thesis ch. 7 §3.4 (parity voxelization);
// Jacobson, Kavan and Sorkine-Hornung 2013 (generalized winding number).
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "geom/vec.h"
#include "internal/repair_field.h"
#include "internal/watertight_steps.h"

namespace geom::detail {
namespace {

Status alpha_wrap(const RepairState& st, const Mesh& base, RepairStep& s, Soup* out) {
  const RepairOptions& o = st.o;
  auto r = alpha_wrap_soup(to_soup(base), o.alpha_relative * st.diag, o.offset_relative * st.diag);
  if (!r) return r.status();
  *out = std::move(*r);
  s.detail = "alpha_wrap_3, alpha " + std::to_string(o.alpha_relative * st.diag) + ", offset " +
             std::to_string(o.offset_relative * st.diag);
  return Status::ok();
}

// > 0 where at least two of the three axes classify the centre inside.
std::vector<float> vote_field(const ParityVoxels& g, RepairStep& s) {
  std::vector<float> f(g.size());
  for (size_t v = 0; v < f.size(); ++v) f[v] = float(g.inside[0][v] + g.inside[1][v] + g.inside[2][v]) - 1.5f;
  s.detail = "majority of the x, y, z parity voxelizations";
  return f;
}

// |winding number| - 1/2, never 0 (marching tetrahedra needs no sample on
// the surface).
Status winding_field(const RepairState& st, const Mesh& base, const ParityVoxels& g, RepairStep& s,
                     std::vector<float>* field) {
  std::vector<float>& f = *field;
  f.assign(g.size(), 0);
  size_t exact = 0;
  Soup bs = to_soup(base);
  for (size_t v = 0; v < f.size(); ++v) {
    const int a = g.winding[0][v], b = g.winding[1][v], c = g.winding[2][v];
    double wv;
    if (a == b && b == c) {
      wv = a;
    } else {
      wv = generalized_winding_number(bs, voxel_centre(g, v));
      ++exact;
      if (exact % 1024 == 0 && st.cancelled()) return Status(Error::kCancelled, "repair cancelled");
    }
    f[v] = float(std::abs(wv) - 0.5);
    if (f[v] == 0) f[v] = 1e-6f;
  }
  s.detail = "winding number at voxel centres (ray crossings where x, y, z agree; generalized winding number at " +
             std::to_string(exact) + " voxels where they do not)";
  return Status::ok();
}

Status field_surface(const RepairState& st, const Mesh& base, RepairStep& s, Soup* out) {
  const RepairOptions& o = st.o;
  // Shifted by an irrational fraction of a voxel, so that the surface's
  // vertices avoid the lattice of the (unshifted) verification grid when
  // the resolutions are commensurate. The verification's perturbation
  // makes that unnecessary for correctness; it keeps the check generic.
  auto g = parity_voxelize(base, o.resolution, 1 / kPi);
  if (!g) return g.status();
  std::vector<float> f;
  if (o.fallback == RepairFallback::kVote) f = vote_field(*g, s);
  else VISCELL_RETURN_IF_ERROR(winding_field(st, base, *g, s, &f));
  // The padding layer is outside the bounding box: keep it outside.
  for (int k = 0; k < g->nz; ++k)
    for (int j = 0; j < g->ny; ++j)
      for (int i = 0; i < g->nx; ++i)
        if (i == 0 || j == 0 || k == 0 || i == g->nx - 1 || j == g->ny - 1 || k == g->nz - 1)
          f[i + size_t(g->nx) * (j + size_t(g->ny) * k)] = -1;
  *out = marching_tetrahedra(*g, f);
  s.detail += ", marching tetrahedra at " + std::to_string(o.resolution) + " voxels";
  if (out->tris.empty()) s.detail += "; the field has no inside: empty result";
  return Status::ok();
}

}  // namespace

Status run_fallback(const RepairState& st, const Mesh& base, RepairStep& s, Mesh* out) {
  s.applied = s.changed = true;
  Soup surface;
  if (st.o.fallback == RepairFallback::kAlphaWrap) VISCELL_RETURN_IF_ERROR(alpha_wrap(st, base, s, &surface));
  else VISCELL_RETURN_IF_ERROR(field_surface(st, base, s, &surface));
  Mesh fm;
  fm.positions = std::move(surface.points);
  fm.triangles = std::move(surface.tris);
  *out = std::move(fm);
  s.detail += "; attributes are not carried by a fallback";
  return Status::ok();
}

}  // namespace geom::detail

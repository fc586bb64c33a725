// The fallbacks of repair_watertight, for a repaired mesh that still fails
// verification: the mesh arrangement (intersections resolved, pieces chosen
// by winding number: the input's triangles stay), CGAL's alpha wrap, or an
// inside/outside field on a parity voxel grid (majority vote of the three
// axes, or the winding number) turned into a surface by marching tetrahedra.
// Based on: Zhou et al. 2016 (mesh arrangements); CGAL 3D Alpha Wrapping;
// thesis ch. 7 §3.4 (parity voxelization); Jacobson, Kavan and
// Sorkine-Hornung 2013 (generalized winding number).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "geom/stopwatch.h"
#include "geom/vec.h"
#include "internal/repair_field.h"
#include "internal/watertight_steps.h"

namespace geom::detail {
namespace {

// Twice the median edge length (the input's own sampling scale), kept
// within [diag/100, diag/20]: a few large triangles get a coarse, fast wrap;
// below diag/100 the wrap's time grows steeply (cat_01: 6 s at diag/100,
// 101 s at diag/254).
double auto_alpha(const Mesh& m, double diag) {
  std::vector<double> len;
  len.reserve(m.triangles.size() * 3);
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) len.push_back(dist(m.positions[t[size_t(k)]], m.positions[t[size_t((k + 1) % 3)]]));
  if (len.empty()) return diag / 100;
  std::nth_element(len.begin(), len.begin() + len.size() / 2, len.end());
  return std::clamp(2 * len[len.size() / 2], diag / 100, diag / 20);
}

Status alpha_wrap(const RepairState& st, const Mesh& base, RepairStep& s, Soup* out) {
  const RepairOptions& o = st.o;
  double alpha = o.alpha_relative > 0 ? o.alpha_relative * st.diag : auto_alpha(base, st.diag);
  const double offset = o.offset_relative * st.diag;
  s.detail = "alpha_wrap_3, offset " + std::to_string(offset) + ", alpha " + std::to_string(alpha) +
             (o.alpha_relative > 0 ? " (--alpha)" : " (2 x the median edge length, within diag/100..diag/20)");
  for (int attempt = 0;; ++attempt) {
    auto r = alpha_wrap_soup(to_soup(base), alpha, offset);
    if (!r) return r.status();
    *out = std::move(*r);
    if (o.max_triangles == 0 || out->tris.size() <= o.max_triangles || attempt == 4) break;
    if (st.cancelled()) return Status(Error::kCancelled, "repair cancelled");
    // The wrap's triangle count falls with alpha squared.
    alpha *= std::sqrt(double(out->tris.size()) / double(o.max_triangles)) * 1.2;
    s.detail += "; " + std::to_string(out->tris.size()) + " triangles > --max-triangles " +
                std::to_string(o.max_triangles) + ": alpha " + std::to_string(alpha);
  }
  return Status::ok();
}

// The arrangement of the local steps' output: intersections remeshed, selected by
// winding number, then cleaned by the local steps; the input's attributes
// follow the triangles that survive unsplit.
Status arrangement(const RepairState& st, RepairStep& s, Mesh* out) {
  Stopwatch clock;
  Soup base{st.w.pts, st.w.tris};
  std::string oriented;
  if (!is_polygon_mesh(base.tris)) {
    bool changed = false;
    VISCELL_RETURN_IF_ERROR(soup_repair_and_orient(base, &changed, &oriented));
    oriented = "; soup oriented first (" + oriented + ")";
  }
  size_t total = 0;
  auto pairs = soup_self_intersections(base, SIZE_MAX, &total);
  if (!pairs) return pairs.status();
  // The exact remeshing took 1.5-6.5 ms per intersecting pair on the bench meshes (2-core build
  // machine): more pairs than the time limit allows at 0.5 ms each cannot finish within it, so the
  // time is not spent finding that out (cycloidal: 63,479 pairs, 20 s, then the wrap anyway).
  const double max_pairs = st.o.arrangement_time_limit_s * 2000;
  if (double(total) > max_pairs)
    return Status(Error::kResourceLimit,
                  std::to_string(total) +
                      " intersecting pairs: more than the exact remeshing does within its time limit " + "of " +
                      std::to_string(st.o.arrangement_time_limit_s) + " s (" + std::to_string(size_t(max_pairs)) +
                      " pairs at 0.5 ms each; --arrangement-time-limit raises it)");
  const double pairs_ms = clock.lap_ms();
  std::vector<uint32_t> source;
  auto refined = remesh_intersections(base, *pairs, &source, st.o.arrangement_time_limit_s);
  if (!refined) return refined.status();
  if (st.cancelled()) return Status(Error::kCancelled, "repair cancelled");
  ArrangementStats a;
  Soup sel;
  std::vector<uint32_t> sel_source;
  const double remesh_ms = clock.lap_ms();
  VISCELL_RETURN_IF_ERROR(arrangement_select(*refined, source, &a, &sel, &sel_source));
  const double select_ms = clock.lap_ms();
  s.detail = std::to_string(total) + " intersecting pairs remeshed exactly into " + std::to_string(a.pieces) +
             " pieces (" + std::to_string(a.snapped) + " points snapped within TetGen's tolerance); kept " +
             std::to_string(a.kept) + " (" + std::to_string(a.flipped) + " flipped), dropped " +
             std::to_string(a.dropped_inside) + " inside, " + std::to_string(a.dropped_outside) + " outside, " +
             std::to_string(a.dropped_sheet) + " open-sheet, " + std::to_string(a.dropped_coincident) +
             " coincident, " + std::to_string(a.dropped_degenerate) + " degenerate, " +
             std::to_string(a.dropped_debris) + " in open debris; mended with " + std::to_string(a.hole_pieces) +
             " dropped pieces taken back and " + std::to_string(a.dropped_fins) + " fins dropped (" +
             std::to_string(a.probed) + " pieces probed, the others took their patch's vote; " +
             std::to_string(a.overruled) + " decided by the vote against their own probes)" + oriented;
  // An open input (a range scan, a surface with large holes) is mostly
  // sheet: the selection would throw most of it away. Leave it to the next
  // fallback instead of returning a fragment of the input.
  if (a.sheet_area > 0.05)
    return Status(Error::kCheckFailed, "the arrangement would drop " + std::to_string(int(100 * a.sheet_area)) +
                                           " % of the surface as open sheets that bound nothing (limit 5 %)");
  // Parts of inward orientation (winding -1 inside: an inverted or double-sided part) are outside
  // by the winding rule and go whole; the output would close without them, far from the input
  // (chair_model: 92 % of the area, Hausdorff 0.18 of the diagonal against the wrap's 0.044).
  if (a.negative_area > 0.05)
    return Status(Error::kCheckFailed,
                  "the arrangement would drop " + std::to_string(int(100 * a.negative_area)) +
                      " % of the surface beside negative winding (parts of inward orientation; limit 5 %)");
  Work w = st.w;
  adopt(w, std::move(sel), st.tri_of);
  compact(w);
  const Mesh selected = build_output(st.input, w, st.rep);
  // The local steps once more on the selection: the slivers between nearly
  // coincident intersection curves can leave tiny holes and pinched
  // vertices; merging, hole filling and vertex splitting close those, and
  // CGAL's local self-intersection removal undoes a sliver hole's filling
  // that crosses itself.
  RepairOptions again = st.o;
  again.fallback = RepairFallback::kOff;
  again.open_surfaces = OpenSurfaces::kFill;  // the slivers' tiny holes; open sheets were declined above
  again.hausdorff = false;
  again.max_site_reports = 0;   // the caller reports the sites of the final output
  again.verify.tetgen = false;  // the caller verifies the result in full
  again.verify.voxel_resolution = 0;
  again.progress = nullptr;
  // CGAL's self-intersection removal in this pass resolved nothing on the bench meshes (what is left
  // crosses where hole filling closed a sliver hole) and cost up to 7 s on one pair (it checks its
  // time limit only between connected regions); with the alpha wrap to follow, it is not tried.
  if (st.o.fallback == RepairFallback::kAuto) again.remove_self_intersections = false;
  auto cleaned = repair_watertight(selected, again);
  if (!cleaned) return cleaned.status();
  std::string steps;
  for (const RepairStep& c : cleaned->steps)
    if (c.changed) steps += (steps.empty() ? "" : ", ") + c.name;
  s.detail += "; then the local steps again: " + (steps.empty() ? std::string("none needed") : steps);
  char times[160];
  std::snprintf(times, sizeof times, " (s: pairs %.2f, remeshing %.2f, selection %.2f, local steps %.2f)",
                pairs_ms / 1000, remesh_ms / 1000, select_ms / 1000, clock.lap_ms() / 1000);
  s.detail += times;
  *out = std::move(cleaned->mesh);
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

Status field_surface(const RepairState& st, RepairFallback method, const Mesh& base, RepairStep& s, Soup* out) {
  const RepairOptions& o = st.o;
  // Shifted by an irrational fraction of a voxel, so that the surface's
  // vertices avoid the lattice of the (unshifted) verification grid when
  // the resolutions are commensurate. The verification's perturbation
  // makes that unnecessary for correctness; it keeps the check generic.
  auto g = parity_voxelize(base, o.resolution, 1 / kPi);
  if (!g) return g.status();
  std::vector<float> f;
  if (method == RepairFallback::kVote) f = vote_field(*g, s);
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

Status run_fallback(const RepairState& st, RepairFallback method, const Mesh& base, RepairStep& s, Mesh* out) {
  s.applied = s.changed = true;
  if (method == RepairFallback::kArrangement) return arrangement(st, s, out);
  Soup surface;
  if (method == RepairFallback::kAlphaWrap) VISCELL_RETURN_IF_ERROR(alpha_wrap(st, base, s, &surface));
  else VISCELL_RETURN_IF_ERROR(field_surface(st, method, base, s, &surface));
  Mesh fm;
  fm.positions = std::move(surface.points);
  fm.triangles = std::move(surface.tris);
  *out = std::move(fm);
  s.detail += "; attributes are not carried by a fallback";
  return Status::ok();
}

}  // namespace geom::detail

// The repair steps of repair_watertight, one function each, in pipeline
// order: vertex merge, degenerate removal, then the CGAL steps (soup repair
// and orientation, stitching, non-manifold vertex split, hole filling,
// self-intersection removal, orientation to bound a volume), each kept only
// as far as it helps.
// Based on: CGAL Polygon Mesh Processing (the bridges of internal/repair_*).
#include "internal/watertight_steps.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <string>
#include <unordered_map>

#include "geom/vec.h"

namespace geom::detail {
namespace {

double diagonal(const Box3& b) { return geom::dist(b.min, b.max); }

}  // namespace

RepairState::RepairState(const Mesh& in, const RepairOptions& options, bool needed_)
    : input(in),
      o(options),
      diag(diagonal(bounding_box(in))),
      needed(needed_),
      w(start_work(in)),
      rep(in.positions.size()) {
  std::iota(rep.begin(), rep.end(), 0);
}

Status merge_vertices(RepairState& st, RepairStep& s) {
  s.applied = true;
  const double tol = st.o.merge_tolerance * st.diag;
  st.rep = merge_close(st.input.positions, tol);
  size_t merged = 0;
  for (size_t i = 0; i < st.rep.size(); ++i) merged += st.rep[i] != int64_t(i);
  if (merged) {
    for (auto& t : st.w.tris)
      for (auto& v : t) v = uint32_t(st.rep[v]);
    for (size_t i = 0; i < st.w.vsrc.size(); ++i) st.w.vsrc[i] = st.rep[i];
    s.changed = true;
  }
  s.detail = std::to_string(merged) + " vertices merged (tolerance " + std::to_string(tol) + ")";
  return Status::ok();
}

Status remove_degenerate(RepairState& st, RepairStep& s) {
  s.applied = true;
  const Work& w = st.w;
  Mesh cur = work_mesh(w);
  std::map<std::array<uint32_t, 3>, uint32_t> sets;
  Work n;
  n.pts = w.pts;
  n.vsrc = w.vsrc;
  size_t zero = 0, dup = 0;
  for (size_t f = 0; f < w.tris.size(); ++f) {
    const Tri& t = w.tris[f];
    if (zero_area(cur, t)) {
      ++zero;
      continue;
    }
    std::array<uint32_t, 3> k = t;
    std::sort(k.begin(), k.end());
    if (!sets.emplace(k, uint32_t(f)).second) {
      ++dup;
      continue;
    }
    n.tris.push_back(t);
    n.tsrc.push_back(w.tsrc[f]);
  }
  if (zero + dup) {
    st.w = std::move(n);
    s.changed = true;
  }
  s.detail = std::to_string(zero) + " zero-area and " + std::to_string(dup) + " duplicate triangles removed";
  return Status::ok();
}

Status repair_and_orient_soup(RepairState& st, RepairStep& s) {
  s.applied = true;
  Soup soup{st.w.pts, st.w.tris};
  bool changed = false;
  VISCELL_RETURN_IF_ERROR(soup_repair_and_orient(soup, &changed, &s.detail));
  if (changed) {
    adopt(st.w, std::move(soup), st.tri_of);
    s.changed = true;
  }
  return Status::ok();
}

bool is_polygon_mesh(const std::vector<Tri>& tris) {
  std::unordered_map<uint64_t, int> de;
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k)
      if (++de[(uint64_t(t[k]) << 32) | t[(k + 1) % 3]] > 1) return false;
  return true;
}

namespace {

// A halfedge-mesh step of the bridge that returns how many elements it
// changed: adopts the result when that is not zero.
template <class Fn>
Status counted_step(RepairState& st, RepairStep& s, const char* what, Fn&& fn) {
  s.applied = true;
  Soup soup{st.w.pts, st.w.tris};
  auto n = fn(soup);
  if (!n) return n.status();
  if (*n) {
    adopt(st.w, std::move(soup), st.tri_of);
    s.changed = true;
  }
  s.detail = std::to_string(*n) + what;
  return Status::ok();
}

}  // namespace

Status stitch_borders(RepairState& st, RepairStep& s) {
  return counted_step(st, s, " halfedge pairs stitched", [](Soup& soup) { return stitch_soup_borders(soup); });
}

Status split_non_manifold(RepairState& st, RepairStep& s) {
  return counted_step(st, s, " vertices split", [](Soup& soup) { return split_non_manifold_vertices(soup); });
}

Status fill_holes(RepairState& st, RepairStep& s) {
  s.applied = true;
  const size_t max_edges = st.o.fill_holes_max_edges;
  Soup soup{st.w.pts, st.w.tris};
  auto fs = fill_soup_holes(soup, max_edges);
  if (!fs) return fs.status();
  s.detail = std::to_string(fs->filled) + " of " + std::to_string(fs->holes) + " holes filled (" +
             std::to_string(fs->new_triangles) + " triangles, " + std::to_string(fs->new_vertices) + " vertices" +
             (fs->faired ? ", faired" : ", refined, not faired: no Eigen in this build") + ")";
  if (fs->refused)
    s.detail += "; " + std::to_string(fs->refused) + " refused: larger than the limit of " + std::to_string(max_edges) +
                " boundary edges (largest " + std::to_string(fs->largest_refused) +
                "), the hole filling is cubic in the hole size";
  if (fs->failed) s.detail += "; " + std::to_string(fs->failed) + " failed";
  if (fs->sheets)
    s.detail +=
        "; " + std::to_string(fs->sheets) +
        " skipped: the whole border of a sheet without interior vertices (filling would make a flat double layer)";
  if (fs->filled) {
    adopt(st.w, std::move(soup), st.tri_of);
    s.changed = true;
  }
  return Status::ok();
}

Status count_self_intersections(RepairState& st) {
  if (!(st.needed && st.o.remove_self_intersections)) return Status::ok();
  auto p = soup_self_intersections(Soup{st.w.pts, st.w.tris}, 0, &st.si);
  if (!p) return p.status();
  st.si_known = true;
  st.si_left = st.si;
  return Status::ok();
}

namespace {

// Why CGAL's result is not kept although it resolved the intersections
// (empty: keep it). It may leave holes where it removed faces, or remove
// whole intersecting parts (a third of cad/gears.stl's volume): too much
// change for a repair.
std::string reject_self_intersection_result(const RepairState& st, const Soup& soup) {
  Mesh cm;
  cm.positions = soup.points;
  cm.triangles = soup.tris;
  const MeshDiagnostics dc = diagnose(cm), dw = st.diagnose_work();
  if (dc.boundary_edges > dw.boundary_edges || dc.non_manifold_edges > dw.non_manifold_edges ||
      dc.non_manifold_vertices > dw.non_manifold_vertices)
    return "; but it opened the surface";
  if (std::abs(dc.area - dw.area) > st.o.self_intersection_max_area_change * dw.area)
    return "; but it changed the area by " + std::to_string(100 * std::abs(dc.area - dw.area) / dw.area) + "%";
  return {};
}

}  // namespace

Status remove_self_intersections(RepairState& st, RepairStep& s) {
  // Many intersections are beyond the local removal (it resolved 4 and 13
  // pairs on the bench meshes, none of 85 or more, spending up to its time
  // limit and one iteration more on those): with a fallback to follow, it
  // is not attempted and the surface is left as it is.
  const size_t max_pairs = st.o.self_intersection_max_pairs;
  if (st.o.fallback != RepairFallback::kOff && max_pairs > 0 && st.si > max_pairs) {
    s.detail = "not attempted: " + std::to_string(st.si) + " intersecting pairs, more than " +
               std::to_string(max_pairs) + " (--self-intersection-max-pairs); left to the fallback";
    return Status::ok();
  }
  s.applied = true;
  Soup soup{st.w.pts, st.w.tris};
  bool resolved = false;
  VISCELL_RETURN_IF_ERROR(
      remove_soup_self_intersections(soup, st.o.self_intersection_time_limit_s, &resolved, &s.detail));
  s.detail = std::to_string(st.si) + " intersecting pairs; " + s.detail;
  if (resolved) {
    const std::string why = reject_self_intersection_result(st, soup);
    if (!why.empty()) {
      resolved = false;
      s.detail += why;
    }
  }
  if (resolved) {
    st.si_left = 0;
    adopt(st.w, std::move(soup), st.tri_of);
    s.changed = true;
  } else {
    s.detail += "; result discarded";
  }
  return Status::ok();
}

Status orient_outward(RepairState& st, RepairStep& s) {
  s.applied = true;
  Soup soup{st.w.pts, st.w.tris};
  size_t left = st.si_left;
  if (!st.si_known) {
    auto p = soup_self_intersections(soup, 0, &left);
    if (!p) return p.status();
  }
  if (left > 0) {
    s.detail = "skipped: the surface self-intersects";
    s.applied = false;
    return Status::ok();
  }
  bool changed = false;
  VISCELL_RETURN_IF_ERROR(orient_soup_to_bound_volume(soup, &changed));
  if (changed) {
    adopt(st.w, std::move(soup), st.tri_of);
    s.changed = true;
  }
  s.detail = changed ? "faces reoriented" : "already oriented";
  return Status::ok();
}

}  // namespace geom::detail

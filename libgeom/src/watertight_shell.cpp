// The open-surface policy of geom::repair_watertight (RepairOptions::
// open_surfaces): the boundary edges left after stitching are either holes
// of a surface that bounds a region (filled by the fill_holes step) or the
// border of a sheet that bounds nothing (a range scan, a single-sided
// surface). A sheet becomes a thin closed shell: the sheet itself (its
// triangles, vertices and attributes untouched), a copy offset behind it by
// the thickness t along the angle-weighted vertex normals, reversed, and
// two triangles per border edge joining the two. Where the offset side
// intersects anything (t above the local feature size) t is halved at the
// offending offset vertices until no intersection is left, decided by the
// exact predicates of soup_self_intersections.
// Classification: the generalized winding number of the rest of the surface
// beside each triangle (the mean of the two probes, Jacobson et al. 2013,
// evaluated fast as in Barill et al. 2018): about 1/2 on a closed surface or
// one with holes, about 0 on a sheet.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "geom/vec.h"
#include "geom/winding.h"
#include "internal/union_find.h"
#include "internal/watertight_steps.h"

namespace geom::detail {
namespace {

std::string percent(double f) { return std::to_string(int(std::lround(100 * f))) + " %"; }

std::string fmt(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", x);
  return b;
}

// Connected components through shared edges, with their boundary edges.
struct Components {
  std::vector<uint32_t> of;                  ///< triangle -> component (dense ids)
  std::vector<size_t> boundary;              ///< per component: boundary edges
  std::vector<double> area, sheet_area;      ///< per component
  std::vector<std::pair<uint32_t, int>> bd;  ///< boundary (triangle, side k: edge t[k] -> t[k+1])
  size_t count() const { return boundary.size(); }
};

Components components(const Work& w) {
  Components c;
  const size_t nt = w.tris.size();
  UnionFind uf(nt);
  std::unordered_map<uint64_t, std::vector<uint32_t>> faces_of;
  faces_of.reserve(nt * 2);
  for (uint32_t f = 0; f < nt; ++f)
    for (int k = 0; k < 3; ++k) faces_of[edge_key(w.tris[f][k], w.tris[f][(k + 1) % 3])].push_back(f);
  for (const auto& [e, fs] : faces_of)
    for (uint32_t f : fs) uf.unite(fs[0], f);
  std::vector<int64_t> dense(nt, -1);
  c.of.resize(nt);
  for (uint32_t f = 0; f < nt; ++f) {
    const uint32_t r = uf.find(f);
    if (dense[r] < 0) {
      dense[r] = int64_t(c.boundary.size());
      c.boundary.push_back(0);
    }
    c.of[f] = uint32_t(dense[r]);
  }
  c.area.assign(c.count(), 0);
  c.sheet_area.assign(c.count(), 0);
  for (uint32_t f = 0; f < nt; ++f)
    for (int k = 0; k < 3; ++k)
      if (faces_of[edge_key(w.tris[f][k], w.tris[f][(k + 1) % 3])].size() == 1) {
        ++c.boundary[c.of[f]];
        c.bd.emplace_back(f, k);
      }
  return c;
}

// Per triangle of an open component: its area to c.area, and to
// c.sheet_area when the rest of the surface has a winding number under 1/4
// in magnitude beside it (the mean of the probes at the centroid +- a
// hundredth of the inradius along the normal: the triangle's own jump of 1
// cancels in the mean).
void classify(const Work& w, Components& c) {
  // beta 2: worst error 0.069 (winding_test), far from the margin between
  // a sheet (about 0) and a surface with holes (about 1/2) at 1/4.
  const WindingTree tree(w.pts, w.tris, 2.0);
  // At most kProbes triangles per component, evenly strided: the area
  // fraction needs no more (its sampling error is about 1/sqrt(kProbes)).
  constexpr size_t kProbes = 2000;
  std::vector<size_t> size(c.count(), 0), seen(c.count(), 0);
  for (uint32_t f = 0; f < w.tris.size(); ++f) ++size[c.of[f]];
  std::vector<uint32_t> probed;
  for (uint32_t f = 0; f < w.tris.size(); ++f) {
    const uint32_t k = c.of[f];
    if (c.boundary[k] == 0) continue;
    const size_t stride = (size[k] + kProbes - 1) / kProbes;
    if (seen[k]++ % stride == 0) probed.push_back(f);
  }
  // The probes on threads (one walk of the tree per pair), the sums in
  // triangle order: the same bits for any thread count.
  std::vector<double> rest(probed.size(), 0), twice_area(probed.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, probed.size(), 16), [&](const tbb::blocked_range<size_t>& rg) {
    for (size_t i = rg.begin(); i != rg.end(); ++i) {
      const Tri& t = w.tris[probed[i]];
      const Vec3d &p = w.pts[t[0]], &q = w.pts[t[1]], &r = w.pts[t[2]];
      const Vec3d n = cross(sub(q, p), sub(r, p));
      const double perimeter = dist(p, q) + dist(q, r) + dist(r, p);
      const double ta = norm(n);
      if (!(ta > 0) || !(perimeter > 0)) continue;  // twice_area stays 0: not counted
      twice_area[i] = ta;
      const Vec3d u = scale(n, 0.01 / perimeter);  // |u| = 0.01 * twice_area / perimeter
      const Vec3d centre{(p[0] + q[0] + r[0]) / 3, (p[1] + q[1] + r[1]) / 3, (p[2] + q[2] + r[2]) / 3};
      double front, back;
      tree.at_pair(add(centre, u), sub(centre, u), &front, &back);
      rest[i] = 0.5 * (front + back);
    }
  });
  for (size_t i = 0; i < probed.size(); ++i) {
    if (!(twice_area[i] > 0)) continue;
    const uint32_t k = c.of[probed[i]];
    c.area[k] += 0.5 * twice_area[i];
    if (std::abs(rest[i]) < 0.25) c.sheet_area[k] += 0.5 * twice_area[i];
  }
}

double corner_angle(const Vec3d& o, const Vec3d& a, const Vec3d& b) {
  const Vec3d u = sub(a, o), v = sub(b, o);
  return std::atan2(norm(cross(u, v)), dot(u, v));
}

// The shell of the triangles of `chosen` components: returns the number of
// triangles added; fills the report's thickness fields.
Status add_shells(RepairState& st, const Components& c, const std::vector<char>& chosen, double t0, size_t* added) {
  Work& w = st.w;
  OpenSurfacesReport& r = st.os;
  const uint32_t nv0 = uint32_t(w.pts.size()), nt0 = uint32_t(w.tris.size());
  // Angle-weighted vertex normals over the chosen triangles.
  std::vector<Vec3d> normal(nv0, Vec3d{0, 0, 0});
  std::vector<int64_t> off(nv0, -1);
  std::vector<uint32_t> base;  // offset vertex - nv0 -> its sheet vertex
  for (uint32_t f = 0; f < nt0; ++f) {
    if (!chosen[c.of[f]]) continue;
    const Tri& t = w.tris[f];
    const Vec3d n = cross(sub(w.pts[t[1]], w.pts[t[0]]), sub(w.pts[t[2]], w.pts[t[0]]));
    const double l = norm(n);
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = t[k];
      if (off[v] < 0) {
        off[v] = int64_t(nv0 + base.size());
        base.push_back(v);
      }
      if (l > 0)
        normal[v] = axpy(normal[v], corner_angle(w.pts[v], w.pts[t[(k + 1) % 3]], w.pts[t[(k + 2) % 3]]) / l, n);
    }
  }
  // Sheet vertices at exactly the same position (a pinch that the soup
  // orientation split into two vertices) share one normal and one
  // thickness: their offsets then meet where the sheets meet, instead of
  // crossing there whatever the thickness.
  std::map<Vec3d, uint32_t> group_at;
  std::vector<uint32_t> group(base.size());
  std::vector<Vec3d> gnormal;
  for (size_t i = 0; i < base.size(); ++i) {
    auto [it, fresh] = group_at.emplace(w.pts[base[i]], uint32_t(gnormal.size()));
    if (fresh) gnormal.push_back(Vec3d{0, 0, 0});
    group[i] = it->second;
    gnormal[group[i]] = add(gnormal[group[i]], normal[base[i]]);
  }
  for (Vec3d& n : gnormal) {
    const double l = norm(n);
    if (!(l > 0) || !std::isfinite(l))
      return Status(Error::kCheckFailed, "a sheet vertex has no normal (its triangles cancel out): cannot offset it");
    n = scale(n, 1 / l);
  }
  std::vector<double> thick(gnormal.size(), t0);
  auto offset = [&](size_t i) { return axpy(w.pts[base[i]], -thick[group[i]], gnormal[group[i]]); };
  for (size_t i = 0; i < base.size(); ++i) {
    w.pts.push_back(offset(i));
    w.vsrc.push_back(w.vsrc[base[i]]);  // the sheet vertex's attributes (normals flipped in build_output)
  }
  // The offset copy, reversed (its normals point away from the sheet), then
  // per border edge a -> b of a sheet triangle the quad b, a, a', b'.
  for (uint32_t f = 0; f < nt0; ++f) {
    if (!chosen[c.of[f]]) continue;
    const Tri& t = w.tris[f];
    w.tris.push_back({uint32_t(off[t[0]]), uint32_t(off[t[2]]), uint32_t(off[t[1]])});
    w.tsrc.push_back(w.tsrc[f]);
  }
  for (const auto& [f, k] : c.bd) {
    if (!chosen[c.of[f]]) continue;
    const uint32_t a = w.tris[f][k], b = w.tris[f][(k + 1) % 3];
    const uint32_t a2 = uint32_t(off[a]), b2 = uint32_t(off[b]);
    w.tris.push_back({b, a, a2});
    w.tris.push_back({b, a2, b2});
    w.tsrc.push_back(-1);
    w.tsrc.push_back(-1);
  }
  *added = w.tris.size() - nt0;
  // Halve the thickness where the new triangles intersect anything. The
  // first round tests every new triangle; later ones only those that moved
  // (at a halved vertex): nothing else changed, so the last round's count
  // is all that is left.
  std::vector<char> thinned(gnormal.size(), 0);
  std::vector<std::vector<uint32_t>> new_tris_of(gnormal.size());
  std::vector<uint32_t> tested;
  for (uint32_t f = nt0; f < w.tris.size(); ++f) {
    tested.push_back(f);
    for (uint32_t v : w.tris[f])
      if (v >= nv0) new_tris_of[group[v - nv0]].push_back(f);
  }
  for (int round = 0;; ++round) {
    if (st.cancelled()) return Status(Error::kCancelled, "repair cancelled");
    auto pairs = soup_intersections_of(Soup{w.pts, w.tris}, tested);
    if (!pairs) return pairs.status();
    r.shell_intersections = pairs->size();
    if (pairs->empty() || round == st.o.shell_max_halvings) break;
    std::vector<char> mark(gnormal.size(), 0);
    for (const auto& [f, g] : *pairs)
      for (uint32_t x : {f, g})
        if (x >= nt0)
          for (uint32_t v : w.tris[x])
            if (v >= nv0) mark[group[v - nv0]] = 1;
    tested.clear();
    for (size_t k = 0; k < gnormal.size(); ++k)
      if (mark[k]) {
        thick[k] *= 0.5;
        thinned[k] = 1;
        tested.insert(tested.end(), new_tris_of[k].begin(), new_tris_of[k].end());
      }
    for (size_t i = 0; i < base.size(); ++i)
      if (mark[group[i]]) w.pts[nv0 + i] = offset(i);
    std::sort(tested.begin(), tested.end());
    tested.erase(std::unique(tested.begin(), tested.end()), tested.end());
  }
  r.thickness = t0;
  r.min_thickness = base.empty() ? t0 : *std::min_element(thick.begin(), thick.end());
  r.thinned_vertices = size_t(std::count(thinned.begin(), thinned.end(), 1));
  return Status::ok();
}

}  // namespace

Status open_surfaces(RepairState& st, RepairStep& s) {
  s.applied = true;
  OpenSurfacesReport& r = st.os;
  const RepairOptions& o = st.o;
  Components c = components(st.w);
  for (size_t k = 0; k < c.count(); ++k) {
    r.boundary_edges += c.boundary[k];
    r.open_components += c.boundary[k] > 0;
  }
  const std::string open = std::to_string(r.boundary_edges) + " boundary edges in " +
                           std::to_string(r.open_components) + " open components after stitching";
  if (r.boundary_edges == 0) {
    r.reason = "no boundary edge left after stitching";
    s.detail = r.reason;
    return Status::ok();
  }
  if (o.open_surfaces == OpenSurfaces::kRefuse) {
    r.refused = true;
    r.chosen = "refuse";
    r.reason = open + "; policy refuse leaves them open (fill closes holes, shell thickens sheets, auto picks)";
    s.detail = r.reason;
    return Status::ok();
  }
  if (o.open_surfaces == OpenSurfaces::kFill) {
    r.chosen = "fill";
    r.reason = open + "; policy fill: holes are filled, what stays open goes to the fallback";
    s.detail = r.reason;
    return Status::ok();
  }
  const MeshDiagnostics d = st.diagnose_work();
  if (!st.is_mesh || d.non_manifold_vertices > 0) {
    r.chosen = "fill";
    r.reason = open + "; not shelled: the surface is not a polygon mesh with manifold vertices (" +
               std::to_string(d.non_manifold_vertices) + " non-manifold vertices): left to hole filling";
    s.detail = r.reason;
    return Status::ok();
  }
  std::vector<char> chosen(c.count(), 0);
  size_t sheets = 0, holed = 0;
  double sheet_min = 1, sheet_max = 0, holed_max = 0;
  if (o.open_surfaces == OpenSurfaces::kShell) {
    for (size_t k = 0; k < c.count(); ++k) chosen[k] = c.boundary[k] > 0;
    sheets = r.open_components;
    r.reason = open + "; policy shell: every open component is shelled";
  } else {
    classify(st.w, c);
    for (size_t k = 0; k < c.count(); ++k) {
      if (c.boundary[k] == 0) continue;
      const double frac = c.area[k] > 0 ? c.sheet_area[k] / c.area[k] : 1;
      if (frac > o.sheet_fraction) {
        chosen[k] = 1;
        ++sheets;
        sheet_min = std::min(sheet_min, frac);
        sheet_max = std::max(sheet_max, frac);
      } else {
        ++holed;
        holed_max = std::max(holed_max, frac);
      }
    }
    r.reason = open + "; auto: ";
    if (sheets)
      r.reason += std::to_string(sheets) + (sheets > 1 ? " are sheets (" : " is a sheet (") + percent(sheet_min) +
                  (sheets > 1 ? " to " + percent(sheet_max) : std::string()) + " of the area bounds nothing, above " +
                  percent(o.sheet_fraction) + "): shelled";
    if (sheets && holed) r.reason += "; ";
    if (holed)
      r.reason += std::to_string(holed) + (holed > 1 ? " bound a region" : " bounds a region") + " (at most " +
                  percent(holed_max) + " of the area bounds nothing): holes filled";
  }
  r.chosen = sheets && holed ? "shell+fill" : sheets ? "shell" : "fill";
  if (!sheets) {
    s.detail = r.reason;
    return Status::ok();
  }
  // The thickness: asked, or min(diag / 1000, half the median edge length
  // of the chosen components).
  double t0 = o.shell_thickness_relative * st.diag;
  std::string how = "--shell-thickness";
  if (!(t0 > 0)) {
    std::vector<double> len;
    for (uint32_t f = 0; f < st.w.tris.size(); ++f)
      if (chosen[c.of[f]])
        for (int k = 0; k < 3; ++k) len.push_back(dist(st.w.pts[st.w.tris[f][k]], st.w.pts[st.w.tris[f][(k + 1) % 3]]));
    std::nth_element(len.begin(), len.begin() + len.size() / 2, len.end());
    const double half_edge = 0.5 * len[len.size() / 2];
    t0 = std::min(st.diag / 1000, half_edge);
    how = t0 == half_edge ? "half the median edge length" : "diag / 1000";
  }
  const Work saved = st.w;
  size_t added = 0;
  Status sh = add_shells(st, c, chosen, t0, &added);
  if (!sh) {
    if (sh.error() != Error::kCheckFailed) return sh;
    st.w = saved;
    r.thickness = r.min_thickness = 0;
    r.thinned_vertices = r.shell_intersections = 0;
    r.chosen = "fill";
    r.reason += "; shelling failed (" + sh.message() + "): left to hole filling and the fallback";
    s.detail = r.reason;
    return Status::ok();
  }
  r.shelled_components = sheets;
  r.shell_triangles = added;
  s.changed = true;
  s.detail = r.reason + "; " + std::to_string(added) + " triangles added, thickness " + fmt(t0) + " (" + how + ")";
  if (r.thinned_vertices)
    s.detail += ", halved at " + std::to_string(r.thinned_vertices) +
                " offset vertices where it intersected (down to " + fmt(r.min_thickness) + ")";
  if (r.shell_intersections) {
    s.detail += "; " + std::to_string(r.shell_intersections) + " intersecting pairs left after " +
                std::to_string(o.shell_max_halvings) + " halvings";
    r.reason += "; the shell still intersects itself at " + std::to_string(r.shell_intersections) + " pairs";
  }
  return Status::ok();
}

}  // namespace geom::detail

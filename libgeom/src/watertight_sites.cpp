// The per-site report of geom::repair_watertight (RepairResult::sites): for
// each located defect of the input's diagnosis, the output triangles that
// are new near it, the input triangles that went, and the distance of those
// to the other surface: what the repair did there and what it cost.
// A triangle is identified by its three corner positions (orientation
// ignored: a flipped triangle is the same surface), so a triangle that a
// step re-indexed but did not move is unchanged.
#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "geom/vec.h"
#include "internal/watertight_steps.h"

namespace geom::detail {
namespace {

using Corners = std::array<Vec3d, 3>;

Corners corners(const Mesh& m, const Tri& t) {
  Corners c{m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]};
  std::sort(c.begin(), c.end());
  return c;
}

}  // namespace

std::vector<char> triangles_found_in(const Mesh& a, const Mesh& b) {
  std::vector<Corners> in_b;
  in_b.reserve(b.triangles.size());
  for (const Tri& t : b.triangles) in_b.push_back(corners(b, t));
  std::sort(in_b.begin(), in_b.end());
  std::vector<char> found(a.triangles.size());
  for (size_t f = 0; f < a.triangles.size(); ++f)
    found[f] = std::binary_search(in_b.begin(), in_b.end(), corners(a, a.triangles[f]));
  return found;
}

namespace {

// The triangles of `a` whose corners are not a triangle of `b`.
std::vector<uint32_t> not_in(const Mesh& a, const Mesh& b) {
  const std::vector<char> found = triangles_found_in(a, b);
  std::vector<uint32_t> out;
  for (uint32_t f = 0; f < a.triangles.size(); ++f)
    if (!found[f]) out.push_back(f);
  return out;
}

// The steps that treat a kind of defect (any fallback treats every kind).
bool treats(const std::string& kind, const std::string& step) {
  if (step.rfind("fallback_", 0) == 0) return true;
  static const std::vector<std::pair<std::string, std::vector<std::string>>> table = {
      {"boundary_loop", {"merge_vertices", "repair_and_orient_soup", "stitch_borders", "open_surfaces", "fill_holes"}},
      {"non_manifold_edge", {"repair_and_orient_soup", "split_non_manifold_vertices", "remove_degenerate"}},
      {"non_manifold_vertex", {"merge_vertices", "repair_and_orient_soup", "split_non_manifold_vertices"}},
      {"degenerate_zero_area", {"merge_vertices", "remove_degenerate", "repair_and_orient_soup"}},
      {"duplicate_triangle", {"remove_degenerate", "repair_and_orient_soup"}},
      {"needle", {"remove_degenerate", "remove_self_intersections"}},
      {"cap", {"remove_degenerate", "remove_self_intersections"}},
      {"inconsistent_edge", {"repair_and_orient_soup", "orient_outward"}},
      {"self_intersection", {"remove_self_intersections"}},
  };
  for (const auto& [k, steps] : table)
    if (k == kind) return std::find(steps.begin(), steps.end(), step) != steps.end();
  return true;  // voxel_disagreement and others: any step may be what fixed it
}

size_t total_defects(const WatertightReport& b) {
  size_t voxel_sites = 0;
  for (const DefectSite& s : b.sites) voxel_sites += s.kind == "voxel_disagreement";
  return b.diag.boundary_loops + b.diag.non_manifold_edges + b.diag.non_manifold_vertices + b.zero_area_triangles +
         b.needle_triangles + b.cap_triangles + b.diag.duplicate_triangles + b.diag.inconsistent_edges +
         b.self_intersecting_pairs + voxel_sites;
}

}  // namespace

double input_area_kept(const Mesh& input, const Mesh& output) {
  const std::vector<char> found = triangles_found_in(input, output);
  double kept = 0, total = 0;
  for (size_t f = 0; f < input.triangles.size(); ++f) {
    const Tri& t = input.triangles[f];
    const Vec3d &a = input.positions[t[0]], &b = input.positions[t[1]], &c = input.positions[t[2]];
    const double area = 0.5 * norm(cross(sub(b, a), sub(c, a)));
    total += area;
    if (found[f]) kept += area;
  }
  return total > 0 ? kept / total : 1.0;
}

Status report_sites(const Mesh& input, const RepairOptions& o, RepairResult& res) {
  res.sites.clear();
  res.sites_total = total_defects(res.before);
  const size_t n = std::min(res.before.sites.size(), o.max_site_reports);
  if (n == 0) return Status::ok();
  const bool rebuilt =
      res.fallback_used == "alpha-wrap" || res.fallback_used == "vote" || res.fallback_used == "winding";
  std::vector<std::string> changed;
  for (const RepairStep& s : res.steps)
    if (s.changed) changed.push_back(s.name);
  const std::vector<uint32_t> fresh = res.unchanged ? std::vector<uint32_t>{} : not_in(res.mesh, input);
  const std::vector<uint32_t> gone = res.unchanged ? std::vector<uint32_t>{} : not_in(input, res.mesh);
  // The neighbourhood margin: twice the median input edge.
  std::vector<double> len;
  for (const Tri& t : input.triangles)
    for (int k = 0; k < 3; ++k) len.push_back(dist(input.positions[t[k]], input.positions[t[(k + 1) % 3]]));
  std::nth_element(len.begin(), len.begin() + len.size() / 2, len.end());
  const double margin = 2 * len[len.size() / 2];
  constexpr size_t kMaxPoints = 4000;
  // Per site the triangles whose points (corners and centroid) measure its
  // deviation; a triangle near several sites is measured once (one AABB
  // tree per surface, one query per point).
  std::vector<uint32_t> added, removed;
  std::vector<size_t> added_at{0}, removed_at{0};
  for (size_t i = 0; i < n; ++i) {
    SiteRepair sr;
    sr.site = res.before.sites[i];
    const double reach = sr.site.radius + margin;
    // The triangles of `ids` in `m` near the site, at most kMaxPoints / 4 of them (evenly spaced).
    auto near = [&](const Mesh& m, const std::vector<uint32_t>& ids, size_t* count, std::vector<uint32_t>& tris) {
      std::vector<uint32_t> hit;
      for (uint32_t f : ids) {
        const Tri& t = m.triangles[f];
        const Vec3d c = scale(add(add(m.positions[t[0]], m.positions[t[1]]), m.positions[t[2]]), 1.0 / 3);
        bool in = dist(c, sr.site.point) <= reach;
        for (int k = 0; k < 3 && !in; ++k) in = dist(m.positions[t[k]], sr.site.point) <= reach;
        if (in) hit.push_back(f);
      }
      *count = hit.size();
      const size_t stride = std::max<size_t>(1, (hit.size() * 4 + kMaxPoints - 1) / kMaxPoints);
      for (size_t j = 0; j < hit.size(); j += stride) tris.push_back(hit[j]);
    };
    near(res.mesh, fresh, &sr.new_triangles, added);
    near(input, gone, &sr.removed_triangles, removed);
    added_at.push_back(added.size());
    removed_at.push_back(removed.size());
    if (sr.new_triangles + sr.removed_triangles == 0) {
      sr.action = "unchanged here";
    } else if (rebuilt) {
      sr.action = "rebuilt by " + res.fallback_used;
    } else {
      std::string steps;
      for (const std::string& s : changed)
        if (treats(sr.site.kind, s)) steps += (steps.empty() ? "" : ", ") + s;
      sr.action = "changed by " + (steps.empty() ? std::string("the steps nearby") : steps);
    }
    res.sites.push_back(std::move(sr));
  }
  // The farthest of the points of the triangles `tris` of `m` from `target`, per site.
  auto take_max = [&](const Mesh& m, const std::vector<uint32_t>& tris, const std::vector<size_t>& at,
                      const Mesh& target) -> Status {
    if (tris.empty() || target.triangles.empty()) return Status::ok();
    std::vector<uint32_t> unique = tris;
    std::sort(unique.begin(), unique.end());
    unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
    std::vector<Vec3d> pts;
    pts.reserve(unique.size() * 4);
    for (uint32_t f : unique) {
      const Tri& t = m.triangles[f];
      for (uint32_t v : t) pts.push_back(m.positions[v]);
      pts.push_back(scale(add(add(m.positions[t[0]], m.positions[t[1]]), m.positions[t[2]]), 1.0 / 3));
    }
    auto d = point_distances(to_soup(target), pts);
    if (!d) return d.status();
    for (size_t i = 0; i < n; ++i)
      for (size_t j = at[i]; j < at[i + 1]; ++j) {
        const size_t u = size_t(std::lower_bound(unique.begin(), unique.end(), tris[j]) - unique.begin());
        for (size_t k = 0; k < 4; ++k) res.sites[i].deviation = std::max(res.sites[i].deviation, (*d)[4 * u + k]);
      }
    return Status::ok();
  };
  VISCELL_RETURN_IF_ERROR(take_max(res.mesh, added, added_at, input));
  VISCELL_RETURN_IF_ERROR(take_max(input, removed, removed_at, res.mesh));
  return Status::ok();
}

}  // namespace geom::detail

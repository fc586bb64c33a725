// Watertightness diagnosis and verification (check_watertight,
// verify_watertight): topology, degenerate kinds, self-intersections, the
// three-axis parity voxel agreement and the TetGen volume check.
// Based on: thesis ch. 7 §3.4 ("Watertightness": one in/out classification
// per region of space; cracks, inner walls and nested shells).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <map>
#include <unordered_map>

#include "geom/predicates.h"
#include "geom/stopwatch.h"
#include "geom/tetrahedralize.h"
#include "geom/vec.h"
#include "geom/watertight.h"
#include "internal/repair_bridge.h"
#include "internal/repair_field.h"
#include "internal/union_find.h"
#include "internal/watertight_steps.h"

namespace geom {
namespace detail {

Status check_input(const Mesh& m) {
  for (const auto& p : m.positions)
    if (!geom::is_finite(p)) return Status(Error::kBadInput, "non-finite vertex coordinate");
  for (const auto& t : m.triangles)
    for (uint32_t v : t)
      if (v >= m.positions.size()) return Status(Error::kBadInput, "triangle index out of range");
  return Status::ok();
}

bool zero_area(const Mesh& m, const Tri& t) {
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2] ||
         collinear(m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]);
}

}  // namespace detail

namespace {

using detail::edge_key;
using detail::to_soup;
using detail::UnionFind;
using detail::zero_area;

Vec3d centroid(const Mesh& m, const Tri& t) {
  const Vec3d &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
  return {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
}

// Per undirected edge: how many triangle sides use it and how many of them
// run from the lower to the higher index.
struct EdgeUse {
  uint32_t count = 0, forward = 0;
  uint32_t t0 = 0, t1 = 0;  // the first two triangles
};

std::unordered_map<uint64_t, EdgeUse> edge_uses(const Mesh& m) {
  std::unordered_map<uint64_t, EdgeUse> e;
  e.reserve(m.triangles.size() * 2);
  for (uint32_t f = 0; f < m.triangles.size(); ++f) {
    const Tri& t = m.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a == b) continue;
      EdgeUse& u = e[edge_key(a, b)];
      if (u.count == 0) u.t0 = f;
      if (u.count == 1) u.t1 = f;
      ++u.count;
      if (a < b) ++u.forward;
    }
  }
  return e;
}

void add_site(WatertightReport& r, std::map<std::string, size_t>& per_kind, size_t cap, DefectSite s) {
  if (per_kind[s.kind]++ < cap) r.sites.push_back(std::move(s));
}

// Voxel agreement and winding checks on one grid; fills the counts and
// clustered sites (6-connected clusters of disagreeing voxels).
void voxel_checks(const ParityVoxels& g, size_t* disagreements, size_t* winding_violations,
                  std::vector<DefectSite>* sites, size_t cap) {
  const size_t n = g.size();
  std::vector<uint8_t> bad(n, 0);
  size_t dis = 0, wv = 0;
  for (size_t v = 0; v < n; ++v) {
    const uint8_t a = g.inside[0][v], b = g.inside[1][v], c = g.inside[2][v];
    if (a != b || b != c) {
      bad[v] = 1;
      ++dis;
    }
    for (int ax = 0; ax < 3; ++ax) {
      const int w = g.winding[ax][v];
      if (w < 0 || w > 1 || w != g.inside[ax][v]) {
        ++wv;
        break;
      }
    }
  }
  *disagreements = dis;
  *winding_violations = wv;
  if (!sites) return;
  size_t found = 0;
  std::vector<uint32_t> stack;
  for (size_t v = 0; v < n && found < cap; ++v) {
    if (bad[v] != 1) continue;
    size_t count = 0;
    stack.assign(1, uint32_t(v));
    bad[v] = 2;
    while (!stack.empty()) {
      const uint32_t x = stack.back();
      stack.pop_back();
      ++count;
      const int i = int(x % g.nx), j = int((x / g.nx) % g.ny), k = int(x / (size_t(g.nx) * g.ny));
      const int nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= g.nx || q[1] >= g.ny || q[2] >= g.nz) continue;
        const size_t y = q[0] + size_t(g.nx) * (q[1] + size_t(g.ny) * q[2]);
        if (bad[y] == 1) {
          bad[y] = 2;
          stack.push_back(uint32_t(y));
        }
      }
    }
    DefectSite s;
    s.kind = "voxel_disagreement";
    s.point = detail::voxel_centre(g, v);
    s.element = int64_t(v);
    s.size = count;
    s.radius = g.h * std::cbrt(double(count));  // about the half diagonal of a cube of `count` voxels
    sites->push_back(s);
    ++found;
  }
}

// Sum of |volume| over the components that no other component encloses
// (generalized winding number of the rest at a point of the component).
double outermost_volume(const Mesh& m) {
  UnionFind uf(m.positions.size());
  for (const Tri& t : m.triangles) {
    uf.unite(t[0], t[1]);
    uf.unite(t[1], t[2]);
  }
  std::map<uint32_t, std::vector<uint32_t>> comps;
  for (uint32_t f = 0; f < m.triangles.size(); ++f) comps[uf.find(m.triangles[f][0])].push_back(f);
  if (comps.size() == 1) return std::abs(diagnose(m).volume.value_or(0));
  // Each component's volume and whether the rest encloses it (an O(T) winding number each) on
  // threads, summed in component order: the same bits for any thread count.
  std::vector<std::pair<uint32_t, const std::vector<uint32_t>*>> list;
  for (const auto& [root, faces] : comps) list.emplace_back(root, &faces);
  std::vector<uint32_t> root_of(m.triangles.size());
  for (uint32_t f = 0; f < m.triangles.size(); ++f) root_of[f] = uf.find(m.triangles[f][0]);
  std::vector<double> outer_volume(list.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, list.size(), 1), [&](const tbb::blocked_range<size_t>& rg) {
    for (size_t i = rg.begin(); i != rg.end(); ++i) {
      const auto& [root, faces] = list[i];
      double vol = 0;
      for (uint32_t f : *faces) {
        const Vec3d &a = m.positions[m.triangles[f][0]], &b = m.positions[m.triangles[f][1]],
                    &c = m.positions[m.triangles[f][2]];
        vol += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                a[2] * (b[0] * c[1] - b[1] * c[0])) /
               6;
      }
      detail::Soup rest{m.positions, {}};
      for (uint32_t f = 0; f < m.triangles.size(); ++f)
        if (root_of[f] != root) rest.tris.push_back(m.triangles[f]);
      const Vec3d p = centroid(m, m.triangles[(*faces)[0]]);
      if (std::abs(detail::generalized_winding_number(rest, p)) < 0.5) outer_volume[i] = std::abs(vol);
    }
  });
  double sum = 0;
  for (double v : outer_volume) sum += v;
  return sum;
}

}  // namespace

bool WatertightReport::watertight() const {
  return diag.closed && diag.non_manifold_vertices == 0 && diag.consistently_oriented && !inward &&
         diag.volume.has_value() && zero_area_triangles == 0 && diag.duplicate_triangles == 0 &&
         (!self_intersections_checked || self_intersecting_pairs == 0) &&
         (voxel_resolution == 0 || (voxel_disagreements == 0 && winding_violations == 0));
}

std::vector<std::string> WatertightReport::defects() const {
  std::vector<std::string> d;
  if (diag.triangles == 0) d.push_back("empty");
  if (diag.boundary_edges) d.push_back("boundary_loops");
  if (diag.non_manifold_edges) d.push_back("non_manifold_edges");
  if (diag.non_manifold_vertices) d.push_back("non_manifold_vertices");
  if (duplicate_vertices) d.push_back("duplicate_vertices");
  if (diag.duplicate_triangles) d.push_back("duplicate_triangles");
  if (zero_area_triangles) d.push_back("zero_area_triangles");
  if (needle_triangles) d.push_back("needle_triangles");
  if (cap_triangles) d.push_back("cap_triangles");
  if (diag.inconsistent_edges) d.push_back("inconsistent_orientation");
  if (inward) d.push_back("inward_orientation");
  if (self_intersecting_pairs) d.push_back("self_intersections");
  if (voxel_disagreements) d.push_back("voxel_disagreement");
  if (winding_violations) d.push_back("winding_violations");
  return d;
}

std::vector<std::string> VerifyReport::failures() const {
  std::vector<std::string> f;
  auto failed = [&](bool ok, const char* name) {
    if (!ok && std::find(not_run.begin(), not_run.end(), name) == not_run.end()) f.push_back(name);
  };
  failed(closed, "closed");
  failed(manifold, "manifold");
  failed(no_degenerate, "no_degenerate");
  failed(oriented, "oriented");
  failed(outward, "outward");
  failed(self_intersection_free, "self_intersection_free");
  failed(voxels_agree, "voxels_agree");
  failed(tetgen_ok, "tetgen");
  if (!not_run.empty()) {
    std::string s = "not run:";
    for (const std::string& n : not_run) s += " " + n;
    f.push_back(s);
  }
  return f;
}

Result<WatertightReport> check_watertight(const Mesh& mesh, const CheckOptions& o) {
  // At the start of each of the three passes (topology, self-intersections,
  // voxels), each O(T log T) or more: on large meshes each takes seconds.
  auto stage = [&](double fraction, const char* name) -> Status {
    if (!o.progress) return Status::ok();
    if (o.progress->cancelled()) return Status(Error::kCancelled, "watertightness check cancelled");
    o.progress->report(fraction, name);
    return Status::ok();
  };
  WatertightReport r;
  VISCELL_RETURN_IF_ERROR(detail::check_input(mesh));
  VISCELL_RETURN_IF_ERROR(stage(0, "topology"));
  r.diag = diagnose(mesh);
  const size_t cap = o.max_sites_per_kind;
  std::map<std::string, size_t> per_kind;
  {
    // Positions equal to an earlier one (as operator< takes them): sorted, each group's tail counted.
    std::vector<Vec3d> sorted = mesh.positions;
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 1; i < sorted.size(); ++i) r.duplicate_vertices += !(sorted[i - 1] < sorted[i]);
  }
  if (mesh.triangles.empty()) return r;
  r.inward = r.diag.volume.has_value() && *r.diag.volume < 0;

  // Degenerate kinds; duplicates.
  {
    // Per triangle the first earlier one with the same vertex set (-1: none), by sorting the sets.
    std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> sets(mesh.triangles.size());
    for (uint32_t f = 0; f < mesh.triangles.size(); ++f) {
      std::array<uint32_t, 3> s = mesh.triangles[f];
      std::sort(s.begin(), s.end());
      sets[f] = {s, f};
    }
    std::sort(sets.begin(), sets.end());
    std::vector<int64_t> first_of(mesh.triangles.size(), -1);
    for (size_t i = 1; i < sets.size(); ++i)
      if (sets[i].first == sets[i - 1].first)
        first_of[sets[i].second] =
            first_of[sets[i - 1].second] >= 0 ? first_of[sets[i - 1].second] : sets[i - 1].second;
    for (uint32_t f = 0; f < mesh.triangles.size(); ++f) {
      const Tri& t = mesh.triangles[f];
      if (first_of[f] >= 0) add_site(r, per_kind, cap, {"duplicate_triangle", centroid(mesh, t), f, first_of[f], 1});
      if (zero_area(mesh, t)) {
        ++r.zero_area_triangles;
        add_site(r, per_kind, cap, {"degenerate_zero_area", centroid(mesh, t), f, -1, 1});
        continue;
      }
      const Vec3d &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
      const double l[3] = {geom::dist(b, c), geom::dist(c, a), geom::dist(a, b)};  // opposite corners a, b, c
      const double lmin = std::min({l[0], l[1], l[2]}), lmax = std::max({l[0], l[1], l[2]});
      if (lmin == 0 || lmax / lmin > o.needle_ratio) {
        ++r.needle_triangles;
        add_site(r, per_kind, cap, {"needle", centroid(mesh, t), f, -1, 1});
        continue;
      }
      // Largest angle: opposite the longest edge (law of cosines).
      const int im = l[0] == lmax ? 0 : l[1] == lmax ? 1 : 2;
      const double p = l[(im + 1) % 3], q = l[(im + 2) % 3];
      const double cosang = std::clamp((p * p + q * q - lmax * lmax) / (2 * p * q), -1.0, 1.0);
      if (std::acos(cosang) > o.cap_angle) {
        ++r.cap_triangles;
        add_site(r, per_kind, cap, {"cap", centroid(mesh, t), f, -1, 1});
      }
    }
  }

  // Edges: boundary loops, non-manifold edges, inconsistent orientation.
  auto edges = edge_uses(mesh);
  UnionFind loops(mesh.positions.size());
  std::vector<uint8_t> on_boundary(mesh.positions.size(), 0), on_nm_edge(mesh.positions.size(), 0);
  UnionFind corners(mesh.triangles.size() * 3);
  auto corner_of = [&](uint32_t f, uint32_t v) {
    const Tri& t = mesh.triangles[f];
    return f * 3 + (t[0] == v ? 0u : t[1] == v ? 1u : 2u);
  };
  for (const auto& [key, u] : edges) {
    const uint32_t a = uint32_t(key >> 32), b = uint32_t(key & 0xffffffffu);
    if (u.count == 1) {
      loops.unite(a, b);
      on_boundary[a] = on_boundary[b] = 1;
    } else if (u.count >= 3) {
      on_nm_edge[a] = on_nm_edge[b] = 1;
      add_site(r, per_kind, cap,
               {"non_manifold_edge", geom::midpoint(mesh.positions[a], mesh.positions[b]), u.t0, u.t1, u.count});
    } else {
      if (u.forward != 1)
        add_site(r, per_kind, cap,
                 {"inconsistent_edge", geom::midpoint(mesh.positions[a], mesh.positions[b]), u.t0, u.t1, 1});
      corners.unite(corner_of(u.t0, a), corner_of(u.t1, a));
      corners.unite(corner_of(u.t0, b), corner_of(u.t1, b));
    }
  }
  {
    std::unordered_map<uint32_t, size_t> loop_edges;
    for (const auto& [key, u] : edges)
      if (u.count == 1) ++loop_edges[loops.find(uint32_t(key >> 32))];
    std::vector<std::pair<uint32_t, size_t>> ls(loop_edges.begin(), loop_edges.end());
    std::sort(ls.begin(), ls.end(),
              [](auto& x, auto& y) { return x.second != y.second ? x.second > y.second : x.first < y.first; });
    std::unordered_map<uint32_t, double> reach;  // per loop root: farthest loop vertex from the root
    for (uint32_t v = 0; v < mesh.positions.size(); ++v)
      if (on_boundary[v]) {
        const uint32_t root = loops.find(v);
        double& d = reach[root];
        d = std::max(d, geom::dist(mesh.positions[v], mesh.positions[root]));
      }
    for (const auto& [root, n] : ls) {
      DefectSite s{"boundary_loop", mesh.positions[root], root, -1, n};
      s.radius = reach[root];
      add_site(r, per_kind, cap, std::move(s));
    }
  }
  {
    // A vertex whose corners form more than one fan, or on a non-manifold edge.
    std::vector<int64_t> first_root(mesh.positions.size(), -1);
    std::vector<uint8_t> nm(mesh.positions.size(), 0);
    for (uint32_t f = 0; f < mesh.triangles.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh.triangles[f][k];
        const int64_t root = corners.find(f * 3 + k);
        if (first_root[v] < 0) first_root[v] = root;
        else if (first_root[v] != root) nm[v] = 1;
      }
    for (uint32_t v = 0; v < mesh.positions.size(); ++v)
      if (nm[v] || on_nm_edge[v]) add_site(r, per_kind, cap, {"non_manifold_vertex", mesh.positions[v], v, -1, 1});
  }

  if (o.self_intersections) {
    VISCELL_RETURN_IF_ERROR(stage(1.0 / 3, "self_intersections"));
    size_t total = 0;
    auto pairs = detail::soup_self_intersections(to_soup(mesh), cap, &total);
    if (!pairs) return pairs.status();
    r.self_intersections_checked = true;
    r.self_intersecting_pairs = total;
    for (const auto& [f, g] : *pairs)
      add_site(r, per_kind, cap, {"self_intersection", centroid(mesh, mesh.triangles[f]), f, g, 1});
  }
  // Reach of the sites given by triangles: the farthest corner of them.
  for (DefectSite& s : r.sites) {
    if (s.kind == "boundary_loop" || s.kind == "non_manifold_vertex") continue;
    for (int64_t f : {s.element, s.other})
      if (f >= 0 && size_t(f) < mesh.triangles.size())
        for (uint32_t v : mesh.triangles[size_t(f)])
          s.radius = std::max(s.radius, geom::dist(s.point, mesh.positions[v]));
  }
  if (o.voxel_resolution > 0) {
    VISCELL_RETURN_IF_ERROR(stage(2.0 / 3, "voxels"));
    auto g = parity_voxelize(mesh, o.voxel_resolution);
    if (!g) return g.status();
    r.voxel_resolution = o.voxel_resolution;
    std::vector<DefectSite> vs;
    voxel_checks(*g, &r.voxel_disagreements, &r.winding_violations, &vs, cap);
    r.sites.insert(r.sites.end(), vs.begin(), vs.end());
  }
  if (o.progress) o.progress->report(1, "checked");
  return r;
}

Result<VerifyReport> verify_watertight(const Mesh& mesh, const VerifyOptions& o) {
  return detail::verify_watertight(mesh, o, /*until_failure=*/false);
}

namespace {

// TetGen's part of the verification: the tets' volume and the volume they should have.
struct TetgenCheck {
  std::string error;  ///< TetGen's failure, empty when it meshed the surface
  size_t tets = 0;
  double tet_volume = 0, expected_volume = 0, ms = 0;
};

TetgenCheck tetgen_check(const Mesh& mesh) {
  const Stopwatch clock;
  TetgenCheck t;
  auto tm = tetrahedralize(mesh);
  if (!tm) {
    t.error = tm.status().message();
  } else {
    t.tets = tm->tets.size();
    t.tet_volume = tet_volume_sum(*tm);
    // TetGen (given no hole points) fills cavities: it meshes what the
    // outermost shells enclose.
    t.expected_volume = outermost_volume(mesh);
  }
  t.ms = clock.ms();
  return t;
}

}  // namespace

namespace detail {

Result<VerifyReport> verify_watertight(const Mesh& mesh, const VerifyOptions& o, bool until_failure) {
  VISCELL_RETURN_IF_ERROR(detail::check_input(mesh));
  VerifyReport v;
  const MeshDiagnostics d = diagnose(mesh);
  v.closed = d.closed;
  v.manifold = d.closed && d.non_manifold_vertices == 0;
  v.no_degenerate = d.degenerate_triangles == 0 && d.duplicate_triangles == 0 && d.triangles > 0;
  v.oriented = d.consistently_oriented && d.triangles > 0;
  v.mesh_volume = d.volume.value_or(0);
  v.outward = d.volume.has_value() && *d.volume > 0;
  v.voxels_agree = true;
  v.tetgen_ok = true;
  if (mesh.triangles.empty()) {
    v.self_intersection_free = false;
    v.voxels_agree = v.tetgen_ok = false;
    return v;
  }
  // The checks after the first failed stage (topology, self-intersections,
  // voxels, TetGen) are not run when until_failure: the result fails anyway.
  auto give_up = [&](bool failed, bool voxels_run) {
    if (!(until_failure && failed)) return false;
    if (!voxels_run) v.voxels_agree = false, v.not_run.push_back("voxels_agree");
    v.tetgen_ok = false;
    v.not_run.push_back("tetgen");
    v.tetgen_message = "not run: an earlier check failed";
    return true;
  };
  if (!(v.closed && v.manifold && v.no_degenerate && v.oriented && v.outward) && until_failure)
    v.not_run.push_back("self_intersection_free");  // v.self_intersection_free stays false
  if (give_up(!(v.closed && v.manifold && v.no_degenerate && v.oriented && v.outward), false)) return v;
  // Every check runs in the full verification: TetGen (one thread, the costliest on large
  // surfaces) then starts on its own thread beside the self-intersection and voxel checks. Until
  // a failure, it waits for them (it would be wasted on a surface that fails them).
  std::future<TetgenCheck> beside;
  if (!until_failure && o.tetgen && v.closed && v.no_degenerate)
    beside = std::async(std::launch::async, [&mesh] { return tetgen_check(mesh); });
  size_t total = 0;
  Stopwatch clock;
  auto pairs = detail::soup_self_intersections(to_soup(mesh), 1, &total);
  if (!pairs) return pairs.status();
  v.self_intersection_free = total == 0;
  v.ms_self_intersections = clock.lap_ms();
  if (give_up(!v.self_intersection_free, false)) return v;
  if (o.voxel_resolution > 0) {
    auto g = parity_voxelize(mesh, o.voxel_resolution);
    if (!g) return g.status();
    voxel_checks(*g, &v.voxel_disagreements, &v.winding_violations, nullptr, 0);
    v.voxels_agree = v.voxel_disagreements == 0;
    // Winding 0/1 and equal to parity everywhere: oriented to bound a volume.
    v.outward = v.outward && v.winding_violations == 0;
  }
  v.ms_voxels = clock.lap_ms();
  if (give_up(!v.voxels_agree || !v.outward, true)) return v;
  if (o.tetgen) {
    if (!(v.closed && v.no_degenerate)) {
      v.tetgen_ok = false;
      v.tetgen_message = "not run: the surface is not closed or has degenerate triangles";
    } else {
      v.tetgen_run = true;
      const TetgenCheck t = beside.valid() ? beside.get() : tetgen_check(mesh);
      v.ms_tetgen = t.ms;
      if (!t.error.empty()) {
        v.tetgen_ok = false;
        v.tetgen_message = t.error;
      } else {
        v.tets = t.tets;
        v.tet_volume = t.tet_volume;
        v.tetgen_expected_volume = t.expected_volume;
        const double ev = v.tetgen_expected_volume;
        v.tetgen_ok = std::abs(v.tet_volume - ev) <= o.volume_tolerance * std::max(ev, 1e-300);
        if (!v.tetgen_ok) v.tetgen_message = "tet volume differs from the volume the outermost shells enclose";
      }
    }
  }
  return v;
}

}  // namespace detail

}  // namespace geom

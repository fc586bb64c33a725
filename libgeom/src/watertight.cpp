// Watertightness diagnosis, repair pipeline and verification (watertight.h).
// Based on: thesis ch. 7 §3.4 ("Watertightness": one in/out classification
// per region of space; cracks, inner walls and nested shells) — the repair
// is the preprocess that section calls for.
#include "geom/watertight.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <unordered_map>

#include "geom/tetrahedralize.h"
#include "internal/exact_predicates.h"
#include "internal/repair_bridge.h"
#include "internal/repair_field.h"
#include "internal/union_find.h"

namespace geom {
namespace {

using detail::Soup;

using detail::UnionFind;

Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double dist(const Vec3d& a, const Vec3d& b) { return std::sqrt(dot(sub(a, b), sub(a, b))); }
Vec3d mid(const Vec3d& a, const Vec3d& b) { return {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2}; }
Vec3d centroid(const Mesh& m, const Tri& t) {
  const Vec3d &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
  return {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
}
double diagonal(const Box3& b) { return dist(b.min, b.max); }

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Soup to_soup(const Mesh& m) { return Soup{m.positions, m.triangles}; }

uint64_t edge_key(uint32_t a, uint32_t b) { return (uint64_t(std::min(a, b)) << 32) | std::max(a, b); }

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

bool zero_area(const Mesh& m, const Tri& t) {
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2] ||
         detail::collinear_exact(m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]);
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
    const int i = int(v % g.nx), j = int((v / g.nx) % g.ny), k = int(v / (size_t(g.nx) * g.ny));
    DefectSite s;
    s.kind = "voxel_disagreement";
    s.point = {g.origin[0] + (i + 0.5) * g.h, g.origin[1] + (j + 0.5) * g.h, g.origin[2] + (k + 0.5) * g.h};
    s.element = int64_t(v);
    s.size = count;
    sites->push_back(s);
    ++found;
  }
}

Status check_input(const Mesh& m) {
  for (const auto& p : m.positions)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return Status(Error::kBadInput, "non-finite vertex coordinate");
  for (const auto& t : m.triangles)
    for (uint32_t v : t)
      if (v >= m.positions.size()) return Status(Error::kBadInput, "triangle index out of range");
  return Status::ok();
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
  double sum = 0;
  for (const auto& [root, faces] : comps) {
    double vol = 0;
    for (uint32_t f : faces) {
      const Vec3d &a = m.positions[m.triangles[f][0]], &b = m.positions[m.triangles[f][1]],
                  &c = m.positions[m.triangles[f][2]];
      vol += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
              a[2] * (b[0] * c[1] - b[1] * c[0])) / 6;
    }
    Mesh rest;
    rest.positions = m.positions;
    for (uint32_t f = 0; f < m.triangles.size(); ++f)
      if (uf.find(m.triangles[f][0]) != root) rest.triangles.push_back(m.triangles[f]);
    const Vec3d p = centroid(m, m.triangles[faces[0]]);
    if (std::abs(generalized_winding_number(rest, p)) < 0.5) sum += std::abs(vol);
  }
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
  if (!closed) f.push_back("closed");
  if (!manifold) f.push_back("manifold");
  if (!no_degenerate) f.push_back("no_degenerate");
  if (!oriented) f.push_back("oriented");
  if (!outward) f.push_back("outward");
  if (!self_intersection_free) f.push_back("self_intersection_free");
  if (!voxels_agree) f.push_back("voxels_agree");
  if (!tetgen_ok) f.push_back("tetgen");
  return f;
}

Result<WatertightReport> check_watertight(const Mesh& mesh, const CheckOptions& o) {
  WatertightReport r;
  VISCELL_RETURN_IF_ERROR(check_input(mesh));
  r.diag = diagnose(mesh);
  const size_t cap = o.max_sites_per_kind;
  std::map<std::string, size_t> per_kind;
  {
    std::map<Vec3d, uint32_t> seen;
    for (uint32_t i = 0; i < mesh.positions.size(); ++i)
      if (!seen.emplace(mesh.positions[i], i).second) ++r.duplicate_vertices;
  }
  if (mesh.triangles.empty()) return r;
  r.inward = r.diag.volume.has_value() && *r.diag.volume < 0;

  // Degenerate kinds; duplicates.
  {
    std::map<std::array<uint32_t, 3>, uint32_t> sets;
    for (uint32_t f = 0; f < mesh.triangles.size(); ++f) {
      const Tri& t = mesh.triangles[f];
      std::array<uint32_t, 3> s = t;
      std::sort(s.begin(), s.end());
      auto [it, fresh] = sets.emplace(s, f);
      if (!fresh) add_site(r, per_kind, cap, {"duplicate_triangle", centroid(mesh, t), f, it->second, 1});
      if (zero_area(mesh, t)) {
        ++r.zero_area_triangles;
        add_site(r, per_kind, cap, {"degenerate_zero_area", centroid(mesh, t), f, -1, 1});
        continue;
      }
      const Vec3d &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
      const double l[3] = {dist(b, c), dist(c, a), dist(a, b)};  // opposite corners a, b, c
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
      add_site(r, per_kind, cap, {"non_manifold_edge", mid(mesh.positions[a], mesh.positions[b]), u.t0, u.t1, u.count});
    } else {
      if (u.forward != 1)
        add_site(r, per_kind, cap,
                 {"inconsistent_edge", mid(mesh.positions[a], mesh.positions[b]), u.t0, u.t1, 1});
      corners.unite(corner_of(u.t0, a), corner_of(u.t1, a));
      corners.unite(corner_of(u.t0, b), corner_of(u.t1, b));
    }
  }
  {
    std::unordered_map<uint32_t, size_t> loop_edges;
    for (const auto& [key, u] : edges)
      if (u.count == 1) ++loop_edges[loops.find(uint32_t(key >> 32))];
    std::vector<std::pair<uint32_t, size_t>> ls(loop_edges.begin(), loop_edges.end());
    std::sort(ls.begin(), ls.end(), [](auto& x, auto& y) { return x.second != y.second ? x.second > y.second : x.first < y.first; });
    for (const auto& [root, n] : ls)
      add_site(r, per_kind, cap, {"boundary_loop", mesh.positions[root], root, -1, n});
  }
  {
    // A vertex whose corners form more than one fan, or on a non-manifold edge.
    std::vector<int64_t> first_root(mesh.positions.size(), -1);
    std::vector<uint8_t> nm(mesh.positions.size(), 0);
    for (uint32_t f = 0; f < mesh.triangles.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh.triangles[f][k];
        const int64_t root = corners.find(f * 3 + k);
        if (first_root[v] < 0)
          first_root[v] = root;
        else if (first_root[v] != root)
          nm[v] = 1;
      }
    for (uint32_t v = 0; v < mesh.positions.size(); ++v)
      if (nm[v] || on_nm_edge[v]) add_site(r, per_kind, cap, {"non_manifold_vertex", mesh.positions[v], v, -1, 1});
  }

  if (o.self_intersections) {
    size_t total = 0;
    auto pairs = detail::soup_self_intersections(to_soup(mesh), cap, &total);
    if (!pairs) return pairs.status();
    r.self_intersections_checked = true;
    r.self_intersecting_pairs = total;
    for (const auto& [f, g] : *pairs)
      add_site(r, per_kind, cap, {"self_intersection", centroid(mesh, mesh.triangles[f]), f, g, 1});
  }
  if (o.voxel_resolution > 0) {
    auto g = parity_voxelize(mesh, o.voxel_resolution);
    if (!g) return g.status();
    r.voxel_resolution = o.voxel_resolution;
    std::vector<DefectSite> vs;
    voxel_checks(*g, &r.voxel_disagreements, &r.winding_violations, &vs, cap);
    r.sites.insert(r.sites.end(), vs.begin(), vs.end());
  }
  return r;
}

Result<VerifyReport> verify_watertight(const Mesh& mesh, const VerifyOptions& o) {
  VISCELL_RETURN_IF_ERROR(check_input(mesh));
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
  size_t total = 0;
  auto t0 = std::chrono::steady_clock::now();
  auto pairs = detail::soup_self_intersections(to_soup(mesh), 1, &total);
  if (!pairs) return pairs.status();
  v.self_intersection_free = total == 0;
  v.ms_self_intersections = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  if (o.voxel_resolution > 0) {
    auto g = parity_voxelize(mesh, o.voxel_resolution);
    if (!g) return g.status();
    voxel_checks(*g, &v.voxel_disagreements, &v.winding_violations, nullptr, 0);
    v.voxels_agree = v.voxel_disagreements == 0;
    // Winding 0/1 and equal to parity everywhere: oriented to bound a volume.
    v.outward = v.outward && v.winding_violations == 0;
  }
  v.ms_voxels = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  if (o.tetgen) {
    if (!(v.closed && v.no_degenerate)) {
      v.tetgen_ok = false;
      v.tetgen_message = "not run: the surface is not closed or has degenerate triangles";
    } else {
      v.tetgen_run = true;
      auto tm = tetrahedralize(mesh);
      if (!tm) {
        v.tetgen_ok = false;
        v.tetgen_message = tm.status().message();
      } else {
        v.tets = tm->tets.size();
        v.tet_volume = tet_volume_sum(*tm);
        // TetGen (given no hole points) fills cavities: it meshes what the
        // outermost shells enclose.
        v.tetgen_expected_volume = outermost_volume(mesh);
        const double ev = v.tetgen_expected_volume;
        v.tetgen_ok = std::abs(v.tet_volume - ev) <= o.volume_tolerance * std::max(ev, 1e-300);
        if (!v.tetgen_ok) v.tetgen_message = "tet volume differs from the volume the outermost shells enclose";
      }
    }
  }
  v.ms_tetgen = ms_since(t0);
  return v;
}

// ---------------------------------------------------------------------------
// Repair.

namespace {

// The mesh being repaired, with where each vertex and triangle came from in
// the input (-1: created by a step).
struct Work {
  std::vector<Vec3d> pts;
  std::vector<Tri> tris;
  std::vector<int64_t> vsrc, tsrc;
};

// After a CGAL step returned `s`: vertices are traced back by exact
// position, triangles by their set of traced vertices. `rep[v]` maps an
// input vertex to the representative it was merged into; `tri_of` maps
// sorted representative triples to an input triangle.
void adopt(Work& w, Soup&& s, const std::map<std::array<int64_t, 3>, int64_t>& tri_of) {
  std::map<Vec3d, int64_t> at;
  for (size_t i = 0; i < w.pts.size(); ++i) at.emplace(w.pts[i], w.vsrc[i]);
  Work n;
  n.vsrc.resize(s.points.size(), -1);
  for (size_t i = 0; i < s.points.size(); ++i) {
    auto it = at.find(s.points[i]);
    if (it != at.end()) n.vsrc[i] = it->second;
  }
  n.tsrc.resize(s.tris.size(), -1);
  for (size_t f = 0; f < s.tris.size(); ++f) {
    std::array<int64_t, 3> k = {n.vsrc[s.tris[f][0]], n.vsrc[s.tris[f][1]], n.vsrc[s.tris[f][2]]};
    if (k[0] < 0 || k[1] < 0 || k[2] < 0) continue;
    std::sort(k.begin(), k.end());
    auto it = tri_of.find(k);
    if (it != tri_of.end()) n.tsrc[f] = it->second;
  }
  n.pts = std::move(s.points);
  n.tris = std::move(s.tris);
  w = std::move(n);
}

Mesh work_mesh(const Work& w) {
  Mesh m;
  m.positions = w.pts;
  m.triangles = w.tris;
  return m;
}

// Drops unreferenced vertices.
void compact(Work& w) {
  std::vector<int64_t> map(w.pts.size(), -1);
  Work n;
  for (auto& t : w.tris)
    for (auto& v : t) {
      if (map[v] < 0) {
        map[v] = int64_t(n.pts.size());
        n.pts.push_back(w.pts[v]);
        n.vsrc.push_back(w.vsrc[v]);
      }
      v = uint32_t(map[v]);
    }
  n.tris = std::move(w.tris);
  n.tsrc = std::move(w.tsrc);
  w = std::move(n);
}

template <class T>
T average(const std::vector<const T*>& xs) {
  T r{};
  for (const T* x : xs)
    for (size_t i = 0; i < r.size(); ++i) r[i] += (*x)[i] / static_cast<typename T::value_type>(xs.size());
  return r;
}

// Per-vertex attribute of the output: the source vertex's, else the
// average of neighbours that have one (a few sweeps over the new region).
template <class T>
std::vector<T> carry_vertex_attr(const std::vector<T>& src, const Work& w) {
  if (src.empty()) return {};
  std::vector<T> out(w.pts.size());
  std::vector<uint8_t> has(w.pts.size(), 0);
  for (size_t i = 0; i < w.pts.size(); ++i)
    if (w.vsrc[i] >= 0) {
      out[i] = src[size_t(w.vsrc[i])];
      has[i] = 1;
    }
  for (int sweep = 0; sweep < 64; ++sweep) {
    bool missing = false;
    std::vector<std::vector<const T*>> nb(w.pts.size());
    for (const Tri& t : w.tris)
      for (int k = 0; k < 3; ++k)
        for (int j = 1; j < 3; ++j)
          if (!has[t[k]] && has[t[(k + j) % 3]]) nb[t[k]].push_back(&out[t[(k + j) % 3]]);
    std::vector<size_t> newly;
    for (size_t i = 0; i < w.pts.size(); ++i)
      if (!has[i]) {
        if (nb[i].empty()) {
          missing = true;
          continue;
        }
        out[i] = average(nb[i]);
        newly.push_back(i);
      }
    for (size_t i : newly) has[i] = 1;
    if (!missing || newly.empty()) break;
  }
  return out;
}

Mesh build_output(const Mesh& in, const Work& w, const std::vector<int64_t>& rep) {
  Mesh m;
  m.positions = w.pts;
  m.triangles = w.tris;
  m.normals = carry_vertex_attr(in.normals, w);
  for (auto& n : m.normals) {
    const double l = std::sqrt(dot(n, n));
    if (l > 0)
      for (auto& c : n) c /= l;
  }
  m.uvs = carry_vertex_attr(in.uvs, w);
  m.colors = carry_vertex_attr(in.colors, w);
  m.materials = in.materials;
  m.material_library = in.material_library;
  // Corner attributes: the matching corner of the source triangle, else a
  // corner of the input at the same vertex, else zero.
  auto carry_corner = [&](const auto& src, auto& dst) {
    if (src.empty()) return;
    using T = typename std::decay_t<decltype(src)>::value_type;
    std::unordered_map<int64_t, size_t> any_corner;
    for (size_t f = 0; f < in.triangles.size(); ++f)
      for (int k = 0; k < 3; ++k) any_corner.emplace(rep[in.triangles[f][k]], f * 3 + k);
    dst.assign(w.tris.size() * 3, T{});
    for (size_t f = 0; f < w.tris.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int64_t v = w.vsrc[w.tris[f][k]];
        if (v < 0) continue;
        bool done = false;
        if (w.tsrc[f] >= 0) {
          const Tri& s = in.triangles[size_t(w.tsrc[f])];
          for (int j = 0; j < 3 && !done; ++j)
            if (rep[s[j]] == v) {
              dst[f * 3 + k] = src[size_t(w.tsrc[f]) * 3 + j];
              done = true;
            }
        }
        if (!done) {
          auto it = any_corner.find(v);
          if (it != any_corner.end()) dst[f * 3 + k] = src[it->second];
        }
      }
  };
  carry_corner(in.corner_normals, m.corner_normals);
  carry_corner(in.corner_uvs, m.corner_uvs);
  if (!in.triangle_materials.empty()) {
    m.triangle_materials.assign(w.tris.size(), -1);
    std::vector<uint8_t> has(w.tris.size(), 0);
    for (size_t f = 0; f < w.tris.size(); ++f)
      if (w.tsrc[f] >= 0) {
        m.triangle_materials[f] = in.triangle_materials[size_t(w.tsrc[f])];
        has[f] = 1;
      }
    // New triangles: a neighbour's material, spread over the patch.
    std::unordered_map<uint64_t, std::vector<uint32_t>> by_edge;
    for (uint32_t f = 0; f < w.tris.size(); ++f)
      for (int k = 0; k < 3; ++k) by_edge[edge_key(w.tris[f][k], w.tris[f][(k + 1) % 3])].push_back(f);
    for (int sweep = 0; sweep < 256; ++sweep) {
      bool progress = false;
      for (uint32_t f = 0; f < w.tris.size(); ++f) {
        if (has[f]) continue;
        for (int k = 0; k < 3 && !has[f]; ++k)
          for (uint32_t g : by_edge[edge_key(w.tris[f][k], w.tris[f][(k + 1) % 3])])
            if (has[g] == 1) {
              m.triangle_materials[f] = m.triangle_materials[g];
              has[f] = 2;  // not a source in this sweep
              progress = true;
              break;
            }
      }
      for (auto& h : has)
        if (h == 2) h = 1;
      if (!progress) break;
    }
  }
  return m;
}

// Merges vertices within `tol` (absolute) of each other, transitively
// (grid hashing with cell size tol). Returns rep: vertex -> representative
// (the smallest index of its cluster).
std::vector<int64_t> merge_close(const std::vector<Vec3d>& p, double tol) {
  const size_t n = p.size();
  UnionFind uf(n);
  if (tol <= 0) {
    std::map<Vec3d, uint32_t> first;
    for (uint32_t i = 0; i < n; ++i) uf.unite(i, first.emplace(p[i], i).first->second);
  } else {
    auto cell = [&](const Vec3d& q) {
      return std::array<int64_t, 3>{int64_t(std::floor(q[0] / tol)), int64_t(std::floor(q[1] / tol)),
                                    int64_t(std::floor(q[2] / tol))};
    };
    std::map<std::array<int64_t, 3>, std::vector<uint32_t>> grid;
    for (uint32_t i = 0; i < n; ++i) grid[cell(p[i])].push_back(i);
    for (uint32_t i = 0; i < n; ++i) {
      const auto c = cell(p[i]);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
            if (it == grid.end()) continue;
            for (uint32_t j : it->second)
              if (j < i && dist(p[i], p[j]) <= tol) uf.unite(i, j);
          }
    }
  }
  std::vector<int64_t> rep(n);
  for (uint32_t i = 0; i < n; ++i) rep[i] = uf.find(i);
  return rep;
}

}  // namespace

Result<RepairResult> repair_watertight(const Mesh& mesh, const RepairOptions& o) {
  if (mesh.triangles.empty()) return Status(Error::kBadInput, "the mesh is empty: nothing to repair");
  VISCELL_RETURN_IF_ERROR(check_input(mesh));
  if (o.resolution < 4 || o.resolution > 512)
    return Status(Error::kInvalidArgument, "--resolution must be in [4, 512]");
  if (!(o.merge_tolerance >= 0) || !(o.alpha_relative > 0) || !(o.offset_relative > 0))
    return Status(Error::kInvalidArgument, "merge tolerance must be >= 0, alpha and offset > 0");
  auto cancelled = [&]() { return o.progress && o.progress->cancelled(); };
  RepairResult res;
  CheckOptions co;
  co.voxel_resolution = o.verify.voxel_resolution;
  auto before = check_watertight(mesh, co);
  if (!before) return before.status();
  res.before = std::move(*before);
  res.volume_before = res.before.diag.volume;
  const double diag = diagonal(bounding_box(mesh));

  Work w;
  w.pts = mesh.positions;
  w.tris = mesh.triangles;
  w.vsrc.resize(w.pts.size());
  std::iota(w.vsrc.begin(), w.vsrc.end(), 0);
  w.tsrc.resize(w.tris.size());
  std::iota(w.tsrc.begin(), w.tsrc.end(), 0);
  std::vector<int64_t> rep(w.pts.size());
  std::iota(rep.begin(), rep.end(), 0);
  std::map<std::array<int64_t, 3>, int64_t> tri_of;
  auto rebuild_tri_of = [&]() {
    tri_of.clear();
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      std::array<int64_t, 3> k = {rep[mesh.triangles[f][0]], rep[mesh.triangles[f][1]], rep[mesh.triangles[f][2]]};
      std::sort(k.begin(), k.end());
      tri_of.emplace(k, int64_t(f));
    }
  };
  bool any_change = false;
  const bool needed = !res.before.watertight();
  auto step = [&](const std::string& name, bool enabled, auto&& body) -> Status {
    RepairStep s;
    s.name = name;
    const auto t0 = std::chrono::steady_clock::now();
    if (cancelled()) return Status(Error::kCancelled, "repair cancelled");
    if (o.progress) o.progress->report(double(res.steps.size()) / 10, name);
    if (enabled) {
      Status st = body(s);
      if (!st.is_ok()) return st;
    } else {
      s.detail = needed ? "skipped: off, or nothing to do" : "not needed: the input passed every check";
    }
    any_change |= s.changed;
    s.ms = ms_since(t0);
    s.vertices_after = w.pts.size();
    s.triangles_after = w.tris.size();
    res.steps.push_back(std::move(s));
    return Status::ok();
  };

  // 1. Merge near-duplicate vertices.
  VISCELL_RETURN_IF_ERROR(step("merge_vertices", needed && o.merge_vertices, [&](RepairStep& s) {
    s.applied = true;
    const double tol = o.merge_tolerance * diag;
    rep = merge_close(mesh.positions, tol);
    size_t merged = 0;
    for (size_t i = 0; i < rep.size(); ++i) merged += rep[i] != int64_t(i);
    if (merged) {
      for (auto& t : w.tris)
        for (auto& v : t) v = uint32_t(rep[v]);
      for (size_t i = 0; i < w.vsrc.size(); ++i) w.vsrc[i] = rep[i];
      s.changed = true;
    }
    s.detail = std::to_string(merged) + " vertices merged (tolerance " + std::to_string(tol) + ")";
    return Status::ok();
  }));
  rebuild_tri_of();

  // 2. Remove zero-area and duplicate triangles.
  VISCELL_RETURN_IF_ERROR(step("remove_degenerate", needed && o.remove_degenerate, [&](RepairStep& s) {
    s.applied = true;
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
      w = std::move(n);
      s.changed = true;
    }
    s.detail = std::to_string(zero) + " zero-area and " + std::to_string(dup) + " duplicate triangles removed";
    return Status::ok();
  }));
  if (w.tris.empty()) return Status(Error::kBadInput, "every triangle of the mesh is degenerate");

  // 3. CGAL polygon soup repair and orientation.
  VISCELL_RETURN_IF_ERROR(step("repair_and_orient_soup", needed && o.soup_repair, [&](RepairStep& s) {
    s.applied = true;
    Soup soup{w.pts, w.tris};
    bool changed = false;
    VISCELL_RETURN_IF_ERROR(detail::soup_repair_and_orient(soup, &changed, &s.detail));
    if (changed) {
      adopt(w, std::move(soup), tri_of);
      s.changed = true;
    }
    return Status::ok();
  }));
  const bool is_mesh = [&] {
    // A polygon mesh for CGAL: each directed edge at most once, each
    // undirected edge at most twice, manifold vertices are not required.
    std::unordered_map<uint64_t, int> de;
    for (const Tri& t : w.tris)
      for (int k = 0; k < 3; ++k)
        if (++de[(uint64_t(t[k]) << 32) | t[(k + 1) % 3]] > 1) return false;
    return true;
  }();

  // 4. Stitch borders.
  const MeshDiagnostics d3 = diagnose(work_mesh(w));
  VISCELL_RETURN_IF_ERROR(step("stitch_borders", needed && o.stitch && is_mesh && d3.boundary_edges > 0,
                               [&](RepairStep& s) {
                                 s.applied = true;
                                 Soup soup{w.pts, w.tris};
                                 auto n = detail::stitch_soup_borders(soup);
                                 if (!n) return n.status();
                                 if (*n) {
                                   adopt(w, std::move(soup), tri_of);
                                   s.changed = true;
                                 }
                                 s.detail = std::to_string(*n) + " halfedge pairs stitched";
                                 return Status::ok();
                               }));
  // 5. Split non-manifold vertices.
  VISCELL_RETURN_IF_ERROR(step("split_non_manifold_vertices",
                               needed && o.split_non_manifold && is_mesh &&
                                   diagnose(work_mesh(w)).non_manifold_vertices > 0,
                               [&](RepairStep& s) {
                                 s.applied = true;
                                 Soup soup{w.pts, w.tris};
                                 auto n = detail::split_non_manifold_vertices(soup);
                                 if (!n) return n.status();
                                 if (*n) {
                                   adopt(w, std::move(soup), tri_of);
                                   s.changed = true;
                                 }
                                 s.detail = std::to_string(*n) + " vertices split";
                                 return Status::ok();
                               }));
  // 6. Fill holes.
  const MeshDiagnostics d5 = diagnose(work_mesh(w));
  VISCELL_RETURN_IF_ERROR(step(
      "fill_holes", needed && o.fill_holes_max_edges > 0 && is_mesh && d5.boundary_edges > 0 &&
                        d5.non_manifold_vertices == 0,
      [&](RepairStep& s) {
        s.applied = true;
        Soup soup{w.pts, w.tris};
        auto st = detail::fill_soup_holes(soup, o.fill_holes_max_edges);
        if (!st) return st.status();
        s.detail = std::to_string(st->filled) + " of " + std::to_string(st->holes) + " holes filled (" +
                   std::to_string(st->new_triangles) + " triangles, " + std::to_string(st->new_vertices) +
                   " vertices" + (st->faired ? ", faired" : ", refined, not faired: no Eigen in this build") + ")";
        if (st->refused)
          s.detail += "; " + std::to_string(st->refused) + " refused: larger than --fill-holes " +
                      std::to_string(o.fill_holes_max_edges) + " edges (largest " +
                      std::to_string(st->largest_refused) + "), the hole filling is cubic in the hole size";
        if (st->failed) s.detail += "; " + std::to_string(st->failed) + " failed";
        if (st->sheets)
          s.detail += "; " + std::to_string(st->sheets) +
                      " skipped: the whole border of a sheet without interior vertices (filling would make a flat double layer)";
        if (st->filled) {
          adopt(w, std::move(soup), tri_of);
          s.changed = true;
        }
        return Status::ok();
      }));
  // 7. Self-intersections (CGAL experimental).
  size_t si = 0;
  bool si_known = false;  // si_left is the count on the current mesh
  size_t si_left = 0;
  if (needed && o.remove_self_intersections) {
    auto p = detail::soup_self_intersections(Soup{w.pts, w.tris}, 0, &si);
    if (!p) return p.status();
    si_known = true;
    si_left = si;
  }
  VISCELL_RETURN_IF_ERROR(step("remove_self_intersections", needed && o.remove_self_intersections && si > 0 && is_mesh,
                               [&](RepairStep& s) {
                                 s.applied = true;
                                 Soup soup{w.pts, w.tris};
                                 bool resolved = false;
                                 VISCELL_RETURN_IF_ERROR(detail::remove_soup_self_intersections(
                                     soup, o.self_intersection_time_limit_s, &resolved, &s.detail));
                                 s.detail = std::to_string(si) + " intersecting pairs; " + s.detail;
                                 if (resolved) {
                                   // CGAL may leave holes where it removed faces: keep
                                   // the result only if it opened nothing.
                                   Mesh cm;
                                   cm.positions = soup.points;
                                   cm.triangles = soup.tris;
                                   const MeshDiagnostics dc = diagnose(cm), dw = diagnose(work_mesh(w));
                                   if (dc.boundary_edges > dw.boundary_edges || dc.non_manifold_edges > dw.non_manifold_edges ||
                                       dc.non_manifold_vertices > dw.non_manifold_vertices) {
                                     resolved = false;
                                     s.detail += "; but it opened the surface";
                                   } else if (std::abs(dc.area - dw.area) > o.self_intersection_max_area_change * dw.area) {
                                     // It can remove whole intersecting parts (a third of
                                     // cad/gears.stl's volume): too much change for a repair.
                                     resolved = false;
                                     s.detail += "; but it changed the area by " +
                                                 std::to_string(100 * std::abs(dc.area - dw.area) / dw.area) + "%";
                                   }
                                 }
                                 if (resolved) {
                                   si_left = 0;
                                   adopt(w, std::move(soup), tri_of);
                                   s.changed = true;
                                 } else {
                                   s.detail += "; result discarded";
                                 }
                                 return Status::ok();
                               }));
  // 8. Orient to bound a volume (nested shells become cavities).
  const MeshDiagnostics d7 = diagnose(work_mesh(w));
  VISCELL_RETURN_IF_ERROR(step("orient_outward", needed && o.orient && is_mesh && d7.closed, [&](RepairStep& s) {
    s.applied = true;
    Soup soup{w.pts, w.tris};
    size_t left = si_left;
    if (!si_known) {
      auto p = detail::soup_self_intersections(soup, 0, &left);
      if (!p) return p.status();
    }
    if (left > 0) {
      s.detail = "skipped: the surface self-intersects";
      s.applied = false;
      return Status::ok();
    }
    bool changed = false;
    VISCELL_RETURN_IF_ERROR(detail::orient_soup_to_bound_volume(soup, &changed));
    if (changed) {
      adopt(w, std::move(soup), tri_of);
      s.changed = true;
    }
    s.detail = changed ? "faces reoriented" : "already oriented";
    return Status::ok();
  }));

  if (!any_change) {
    res.mesh = mesh;
    res.unchanged = true;
  } else {
    compact(w);
    res.mesh = build_output(mesh, w, rep);
  }
  const auto tv = std::chrono::steady_clock::now();
  auto ver = verify_watertight(res.mesh, o.verify);
  if (!ver) return ver.status();
  res.verify = *ver;
  res.verify_ms = ms_since(tv);

  if (!res.verify.passed() && o.fallback != RepairFallback::kOff) {
    if (cancelled()) return Status(Error::kCancelled, "repair cancelled");
    const auto t0 = std::chrono::steady_clock::now();
    RepairStep s;
    s.name = std::string("fallback_") + to_string(o.fallback);
    s.applied = s.changed = true;
    const Mesh& base = res.mesh;
    Soup out;
    if (o.fallback == RepairFallback::kAlphaWrap) {
      auto r = detail::alpha_wrap_soup(to_soup(base), o.alpha_relative * diag, o.offset_relative * diag);
      if (!r) return r.status();
      out = std::move(*r);
      s.detail = "alpha_wrap_3, alpha " + std::to_string(o.alpha_relative * diag) + ", offset " +
                 std::to_string(o.offset_relative * diag);
    } else {
      // Shifted by an irrational fraction of a voxel, so that the surface's
      // vertices avoid the lattice of the (unshifted) verification grid when
      // the resolutions are commensurate. The verification's perturbation
      // makes that unnecessary for correctness; it keeps the check generic.
      auto g = parity_voxelize(base, o.resolution, 1 / std::numbers::pi);
      if (!g) return g.status();
      std::vector<float> f(g->size());
      size_t exact = 0;
      if (o.fallback == RepairFallback::kVote) {
        for (size_t v = 0; v < f.size(); ++v)
          f[v] = float(g->inside[0][v] + g->inside[1][v] + g->inside[2][v]) - 1.5f;
        s.detail = "majority of the x, y, z parity voxelizations";
      } else {
        Soup bs = to_soup(base);
        for (size_t v = 0; v < f.size(); ++v) {
          const int a = g->winding[0][v], b = g->winding[1][v], c = g->winding[2][v];
          double wv;
          if (a == b && b == c) {
            wv = a;
          } else {
            const int i = int(v % g->nx), j = int((v / g->nx) % g->ny), k = int(v / (size_t(g->nx) * g->ny));
            wv = detail::generalized_winding_number(
                bs, {g->origin[0] + (i + 0.5) * g->h, g->origin[1] + (j + 0.5) * g->h, g->origin[2] + (k + 0.5) * g->h});
            ++exact;
            if (exact % 1024 == 0 && cancelled()) return Status(Error::kCancelled, "repair cancelled");
          }
          f[v] = float(std::abs(wv) - 0.5);
          if (f[v] == 0) f[v] = 1e-6f;
        }
        s.detail = "winding number at voxel centres (ray crossings where x, y, z agree; generalized winding number at " +
                   std::to_string(exact) + " voxels where they do not)";
      }
      // The padding layer is outside the bounding box: keep it outside.
      for (int k = 0; k < g->nz; ++k)
        for (int j = 0; j < g->ny; ++j)
          for (int i = 0; i < g->nx; ++i)
            if (i == 0 || j == 0 || k == 0 || i == g->nx - 1 || j == g->ny - 1 || k == g->nz - 1)
              f[i + size_t(g->nx) * (j + size_t(g->ny) * k)] = -1;
      out = detail::marching_tetrahedra(*g, f);
      s.detail += ", marching tetrahedra at " + std::to_string(o.resolution) + " voxels";
      if (out.tris.empty()) s.detail += "; the field has no inside: empty result";
    }
    Mesh fm;
    fm.positions = std::move(out.points);
    fm.triangles = std::move(out.tris);
    res.mesh = std::move(fm);
    res.unchanged = false;
    res.fallback_used = to_string(o.fallback);
    s.ms = ms_since(t0);
    s.vertices_after = res.mesh.positions.size();
    s.triangles_after = res.mesh.triangles.size();
    s.detail += "; attributes are not carried by a fallback";
    res.steps.push_back(std::move(s));
    if (!res.mesh.triangles.empty()) {
      const auto t1 = std::chrono::steady_clock::now();
      auto v2 = verify_watertight(res.mesh, o.verify);
      if (!v2) return v2.status();
      res.verify = *v2;
      res.verify_ms = ms_since(t1);
    } else {
      res.verify = VerifyReport{};
    }
  }
  if (!res.mesh.triangles.empty()) {
    const MeshDiagnostics da = diagnose(res.mesh);
    res.volume_after = da.volume;
    if (o.hausdorff) {
      if (res.unchanged) {
        res.hausdorff_in_to_out = res.hausdorff_out_to_in = 0.0;
      } else {
        auto a = detail::hausdorff_one_sided(to_soup(mesh), to_soup(res.mesh), o.hausdorff_samples);
        auto b = detail::hausdorff_one_sided(to_soup(res.mesh), to_soup(mesh), o.hausdorff_samples);
        if (a) res.hausdorff_in_to_out = *a;
        if (b) res.hausdorff_out_to_in = *b;
      }
    }
  }
  return res;
}

}  // namespace geom

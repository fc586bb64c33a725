// Mesh diagnostics: counts, topology defects, orientation, area, volume.
#include "geom/diagnostics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include "geom/predicates.h"
#include "geom/vec.h"
#include "internal/union_find.h"

namespace geom {

namespace {

using detail::UnionFind;

// One triangle side a->b, stored under its undirected key (lo, hi).
struct Side {
  uint32_t lo, hi, tri;
  bool forward;  // a < b
  bool operator<(const Side& o) const { return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : tri < o.tri; }
};

}  // namespace

MeshDiagnostics diagnose(const Mesh& mesh) {
  MeshDiagnostics d;
  const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  d.vertices = nv;
  d.triangles = nt;
  d.bbox = bounding_box(mesh);

  std::vector<char> used(nv, 0);
  for (const Tri& t : mesh.triangles)
    for (uint32_t v : t) used[v] = 1;
  d.unreferenced_vertices = size_t(std::count(used.begin(), used.end(), 0));

  // Components: triangles connected through shared vertices.
  UnionFind vuf(nv);
  for (const Tri& t : mesh.triangles) {
    vuf.unite(t[0], t[1]);
    vuf.unite(t[1], t[2]);
  }
  for (size_t v = 0; v < nv; ++v)
    if (used[v] && vuf.find(uint32_t(v)) == v) ++d.components;

  // Degenerate and duplicate triangles: the corner-sorted triangles bucketed by their smallest
  // vertex (a counting sort), then each small bucket sorted, so that equal ones are neighbours.
  {
    std::vector<size_t> start(nv + 1, 0);
    for (size_t t = 0; t < nt; ++t) {
      const Tri& tr = mesh.triangles[t];
      ++start[std::min({tr[0], tr[1], tr[2]}) + 1];
      if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2] ||
          collinear(mesh.positions[tr[0]], mesh.positions[tr[1]], mesh.positions[tr[2]]))
        ++d.degenerate_triangles;
    }
    for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    std::vector<Tri> sorted(nt);
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (const Tri& tr : mesh.triangles) {
      Tri s = tr;
      std::sort(s.begin(), s.end());
      sorted[fill[s[0]]++] = s;
    }
    d.duplicate_triangles = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, nv), size_t(0),
        [&](const tbb::blocked_range<size_t>& r, size_t n) {
          for (size_t v = r.begin(); v != r.end(); ++v) {
            auto first = sorted.begin() + start[v], last = sorted.begin() + start[v + 1];
            std::sort(first, last);
            for (auto it = first; it != last && it + 1 != last; ++it) n += *it == *(it + 1);
          }
          return n;
        },
        std::plus<size_t>());
  }

  // Edges from triangle sides, in (lo, hi, tri) order: bucketed by lo, each bucket sorted.
  std::vector<Side> sides;
  {
    std::vector<size_t> start(nv + 1, 0);
    for (const Tri& tr : mesh.triangles)
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = tr[k], b = tr[(k + 1) % 3];
        if (a != b) ++start[std::min(a, b) + 1];
      }
    for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    sides.resize(start[nv]);
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = mesh.triangles[t][k], b = mesh.triangles[t][(k + 1) % 3];
        if (a != b) sides[fill[std::min(a, b)]++] = {std::min(a, b), std::max(a, b), uint32_t(t), a < b};
      }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t v = r.begin(); v != r.end(); ++v) std::sort(sides.begin() + start[v], sides.begin() + start[v + 1]);
    });
  }

  // Corner (t, k) union-find for fans around vertices; corners of one
  // triangle at the same vertex (degenerate triangles) belong together.
  UnionFind cuf(3 * nt);
  auto corner_of = [&](uint32_t t, uint32_t v) {
    for (uint32_t k = 0; k < 3; ++k)
      if (mesh.triangles[t][k] == v) return 3 * t + k;
    return 3 * t;
  };
  for (size_t t = 0; t < nt; ++t) {
    const Tri& tr = mesh.triangles[t];
    for (int k = 0; k < 3; ++k)
      for (int l = k + 1; l < 3; ++l)
        if (tr[k] == tr[l]) cuf.unite(uint32_t(3 * t + k), uint32_t(3 * t + l));
  }
  std::vector<char> nm_vertex(nv, 0);
  UnionFind buf(nv);
  std::vector<char> on_boundary(nv, 0);
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j].lo == sides[i].lo && sides[j].hi == sides[i].hi) ++j;
    const size_t n = j - i;
    const uint32_t a = sides[i].lo, b = sides[i].hi;
    ++d.edges;
    if (n == 1) {
      ++d.boundary_edges;
      buf.unite(a, b);
      on_boundary[a] = on_boundary[b] = 1;
    } else if (n == 2) {
      if (sides[i].forward == sides[i + 1].forward) ++d.inconsistent_edges;
      const uint32_t t1 = sides[i].tri, t2 = sides[i + 1].tri;
      cuf.unite(corner_of(t1, a), corner_of(t2, a));
      cuf.unite(corner_of(t1, b), corner_of(t2, b));
    } else {
      ++d.non_manifold_edges;
      nm_vertex[a] = nm_vertex[b] = 1;
    }
    i = j;
  }
  for (size_t v = 0; v < nv; ++v)
    if (on_boundary[v] && buf.find(uint32_t(v)) == v) ++d.boundary_loops;

  // Fans: distinct corner roots per vertex.
  std::vector<uint32_t> first_root(nv, UINT32_MAX);
  for (size_t c = 0; c < 3 * nt; ++c) {
    const uint32_t v = mesh.triangles[c / 3][c % 3];
    const uint32_t r = cuf.find(uint32_t(c));
    if (first_root[v] == UINT32_MAX) first_root[v] = r;
    else if (first_root[v] != r) nm_vertex[v] = 1;
  }
  d.non_manifold_vertices = size_t(std::count(nm_vertex.begin(), nm_vertex.end(), 1));

  d.consistently_oriented = d.inconsistent_edges == 0;
  d.closed = nt > 0 && d.boundary_edges == 0 && d.non_manifold_edges == 0;

  // Area, and the signed volume about the box centre (less cancellation far
  // from the origin; the volume of a closed surface does not depend on it).
  Vec3d c{0, 0, 0};
  if (nv)
    for (int a = 0; a < 3; ++a) c[a] = 0.5 * (d.bbox.min[a] + d.bbox.max[a]);
  double area = 0, vol = 0;
  std::vector<double> component_volume(nv, 0.0);  // indexed by the component's root vertex
  for (const Tri& t : mesh.triangles) {
    const Vec3d p0 = sub(mesh.positions[t[0]], c), p1 = sub(mesh.positions[t[1]], c), p2 = sub(mesh.positions[t[2]], c);
    const Vec3d n = cross(sub(p1, p0), sub(p2, p0));
    area += 0.5 * std::sqrt(dot(n, n));
    const double tv = dot(p0, cross(p1, p2)) / 6.0;
    vol += tv;
    component_volume[vuf.find(t[0])] += tv;
  }
  d.area = area;
  if (d.closed && d.consistently_oriented) {
    d.volume = vol;
    for (size_t v = 0; v < nv; ++v)
      if (used[v] && vuf.find(uint32_t(v)) == v && !(component_volume[v] > 0)) ++d.inward_components;
  }
  return d;
}

EdgeUseCounts count_edge_uses(const Mesh& mesh) {
  // Edges (a, b), a < b, bucketed by a (counting sort), then each bucket's b's sorted.
  const size_t nv = mesh.positions.size();
  std::vector<uint32_t> start(nv + 1, 0);
  for (const Tri& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a != b) ++start[std::min(a, b) + 1];
    }
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> other(start[nv]), fill(start.begin(), start.end() - 1);
  for (const Tri& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a != b) other[fill[std::min(a, b)]++] = std::max(a, b);
    }
  EdgeUseCounts c;
  for (size_t v = 0; v < nv; ++v) {
    auto first = other.begin() + start[v], last = other.begin() + start[v + 1];
    std::sort(first, last);
    for (auto it = first; it != last;) {
      auto run_end = std::find_if(it, last, [&](uint32_t b) { return b != *it; });
      const auto uses = run_end - it;
      c.boundary_edges += uses == 1;
      c.non_manifold_edges += uses >= 3;
      it = run_end;
    }
  }
  return c;
}

}  // namespace geom

// Attribute carry-over of the repair: where every vertex and triangle of the
// mesh under repair came from in the input (traced through each CGAL step by
// exact position), and the output's normals, UVs, colours and materials
// taken from those sources, spread from neighbours where a step created new
// elements.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "geom/vec.h"
#include "internal/watertight_steps.h"

namespace geom::detail {

Work start_work(const Mesh& in) {
  Work w;
  w.pts = in.positions;
  w.tris = in.triangles;
  w.vsrc.resize(w.pts.size());
  std::iota(w.vsrc.begin(), w.vsrc.end(), 0);
  w.tsrc.resize(w.tris.size());
  std::iota(w.tsrc.begin(), w.tsrc.end(), 0);
  return w;
}

TriOf index_triangles(const Mesh& in, const std::vector<int64_t>& rep) {
  TriOf tri_of;
  for (size_t f = 0; f < in.triangles.size(); ++f) {
    std::array<int64_t, 3> k = {rep[in.triangles[f][0]], rep[in.triangles[f][1]], rep[in.triangles[f][2]]};
    std::sort(k.begin(), k.end());
    tri_of.emplace(k, int64_t(f));
  }
  return tri_of;
}

void adopt(Work& w, Soup&& s, const TriOf& tri_of) {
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

namespace {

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

}  // namespace

Mesh build_output(const Mesh& in, const Work& w, const std::vector<int64_t>& rep) {
  Mesh m;
  m.positions = w.pts;
  m.triangles = w.tris;
  m.normals = carry_vertex_attr(in.normals, w);
  for (auto& n : m.normals) {
    const double l = geom::norm(n);
    if (l > 0)
      for (auto& c : n) c /= l;
  }
  // A vertex away from its source's position is the offset copy of a
  // shelled sheet (watertight_shell.cpp): it faces the other way.
  auto displaced = [&](uint32_t v) { return w.vsrc[v] >= 0 && w.pts[v] != in.positions[size_t(w.vsrc[v])]; };
  for (size_t i = 0; i < m.normals.size(); ++i)
    if (displaced(uint32_t(i))) m.normals[i] = geom::scale(m.normals[i], -1);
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
  for (size_t f = 0; f < w.tris.size() && !m.corner_normals.empty(); ++f)
    for (int k = 0; k < 3; ++k)
      if (displaced(w.tris[f][k])) m.corner_normals[f * 3 + k] = geom::scale(m.corner_normals[f * 3 + k], -1);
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

}  // namespace geom::detail

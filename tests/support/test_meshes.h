#pragma once
// Generated meshes shared by the tests (vector helpers: geom/vec.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "geom/mesh.h"
#include "geom/vec.h"

namespace test_meshes {

using geom::Vec3d;

/// Axis-aligned box [lo, lo + size] with outward counter-clockwise faces.
inline geom::Mesh box(Vec3d lo, Vec3d size) {
  geom::Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({lo[0] + size[0] * (i & 1), lo[1] + size[1] * ((i >> 1) & 1), lo[2] + size[2] * (i >> 2)});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

/// The same box given by its corners: the vertices are exactly lo and hi's
/// coordinates (lo + (hi − lo) may round).
inline geom::Mesh box_between(Vec3d lo, Vec3d hi) {
  geom::Mesh m = box(lo, geom::sub(hi, lo));
  for (int i = 0; i < 8; ++i)
    m.positions[i] = {(i & 1) ? hi[0] : lo[0], (i & 2) ? hi[1] : lo[1], (i & 4) ? hi[2] : lo[2]};
  return m;
}

/// m with every triangle's orientation reversed (inward faces for a box).
inline geom::Mesh flipped(geom::Mesh m) {
  for (geom::Tri& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

/// Appends b's triangles (and vertices) to a.
inline void append(geom::Mesh& a, const geom::Mesh& b) {
  const uint32_t o = uint32_t(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (auto t : b.triangles) a.triangles.push_back({t[0] + o, t[1] + o, t[2] + o});
}

/// The rotation matrix of the angles (a, b, c) about x, y and z.
inline std::array<Vec3d, 3> rotation(double a, double b, double c) {
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b), cc = std::cos(c),
               sc = std::sin(c);
  return {Vec3d{cb * cc, -cb * sc, sb}, Vec3d{sa * sb * cc + ca * sc, -sa * sb * sc + ca * cc, -sa * cb},
          Vec3d{-ca * sb * cc + sa * sc, ca * sb * sc + sa * cc, ca * cb}};
}

/// m rotated by R, scaled by s about the origin, then moved by t.
inline geom::Mesh transformed(const geom::Mesh& m, const std::array<Vec3d, 3>& R, Vec3d t, double s = 1) {
  geom::Mesh o = m;
  for (auto& p : o.positions) {
    Vec3d q;
    for (int r = 0; r < 3; ++r) q[r] = s * (R[r][0] * p[0] + R[r][1] * p[1] + R[r][2] * p[2]) + t[r];
    p = q;
  }
  return o;
}

/// The unit cube [0,1]^3 moved by `offset`.
inline geom::Mesh unit_cube(Vec3d offset = {0, 0, 0}) { return box(offset, {1, 1, 1}); }

/// m with every triangle split in four `levels` times (orientation kept),
/// each new vertex the edge midpoint projected on the unit sphere.
inline geom::Mesh subdivided_on_sphere(geom::Mesh m, int levels) {
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      Vec3d p = geom::scale(geom::add(m.positions[a], m.positions[b]), 0.5);
      m.positions.push_back(geom::scale(p, 1 / geom::norm(p)));
      return mid[key] = uint32_t(m.positions.size() - 1);
    };
    std::vector<geom::Tri> next;
    for (const geom::Tri& f : m.triangles) {
      uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    m.triangles = std::move(next);
  }
  return m;
}

/// A closed icosphere: the icosahedron subdivided `levels` times, projected
/// on the unit sphere (20·4^levels outward triangles).
inline geom::Mesh icosphere(int levels) {
  geom::Mesh m;
  const double t = (1 + std::sqrt(5.0)) / 2;
  m.positions = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (Vec3d& p : m.positions) p = geom::scale(p, 1 / geom::norm(p));
  return subdivided_on_sphere(std::move(m), levels);
}

// An icosphere whose vertices move radially at random by a factor in [1 - amplitude, 1 + amplitude]:
// stars of every shape and valence.
inline geom::Mesh bumpy_sphere(int levels, double amplitude, uint64_t seed) {
  geom::Mesh m = icosphere(levels);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(1 - amplitude, 1 + amplitude);
  for (Vec3d& p : m.positions) p = geom::scale(p, uni(rng));
  return m;
}

}  // namespace test_meshes

#pragma once
// Generated meshes and small vector helpers shared by the tests.
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "geom/mesh.h"

namespace test_meshes {

using geom::Vec3d;

inline Vec3d add(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3d mul(const Vec3d& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3d& a) { return std::sqrt(dot(a, a)); }

/// Axis-aligned box [lo, lo + size] with outward counter-clockwise faces.
inline geom::Mesh box(Vec3d lo, Vec3d size) {
  geom::Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({lo[0] + size[0] * (i & 1), lo[1] + size[1] * ((i >> 1) & 1), lo[2] + size[2] * (i >> 2)});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

/// The unit cube [0,1]^3 moved by `offset`.
inline geom::Mesh unit_cube(Vec3d offset = {0, 0, 0}) { return box(offset, {1, 1, 1}); }

/// A closed icosphere: the icosahedron subdivided `levels` times, projected
/// on the unit sphere (20·4^levels outward triangles).
inline geom::Mesh icosphere(int levels) {
  geom::Mesh m;
  const double t = (1 + std::sqrt(5.0)) / 2;
  m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (Vec3d& p : m.positions) p = mul(p, 1 / norm(p));
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      Vec3d p = mul(add(m.positions[a], m.positions[b]), 0.5);
      m.positions.push_back(mul(p, 1 / norm(p)));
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

}  // namespace test_meshes

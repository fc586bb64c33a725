#pragma once
// CGAL types and soup <-> Surface_mesh conversions shared by the repair_*.cpp
// bridges (and only them: this header pulls in CGAL).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_mesh_to_polygon_soup.h>
#include <CGAL/Surface_mesh.h>

#include <cstdint>
#include <vector>

#include "internal/repair_bridge.h"

namespace geom::detail::repair_cgal {

namespace PMP = CGAL::Polygon_mesh_processing;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P = K::Point_3;
using SM = CGAL::Surface_mesh<P>;

inline std::vector<P> to_points(const Soup& s) {
  std::vector<P> p;
  p.reserve(s.points.size());
  for (const auto& v : s.points) p.emplace_back(v[0], v[1], v[2]);
  return p;
}

inline std::vector<std::vector<std::size_t>> to_polygons(const Soup& s) {
  std::vector<std::vector<std::size_t>> f;
  f.reserve(s.tris.size());
  for (const auto& t : s.tris) f.push_back({t[0], t[1], t[2]});
  return f;
}

/// Back to a soup; polygons that are not triangles are fanned (CGAL's repairs
/// never make any from triangles, so this is defensive).
inline Soup from_soup(const std::vector<P>& pts, const std::vector<std::vector<std::size_t>>& polys) {
  Soup s;
  s.points.reserve(pts.size());
  for (const auto& p : pts) s.points.push_back({p.x(), p.y(), p.z()});
  for (const auto& f : polys)
    for (size_t i = 1; i + 1 < f.size(); ++i)
      s.tris.push_back({static_cast<uint32_t>(f[0]), static_cast<uint32_t>(f[i]), static_cast<uint32_t>(f[i + 1])});
  return s;
}

inline Soup from_mesh(const SM& m) {
  std::vector<P> pts;
  std::vector<std::vector<std::size_t>> polys;
  PMP::polygon_mesh_to_polygon_soup(m, pts, polys);
  return from_soup(pts, polys);
}

}  // namespace geom::detail::repair_cgal

// CGAL bridge for the hole-filling step of geom::repair_watertight:
// triangulate_refine_and_fair_hole (triangulate_and_refine_hole without
// Eigen) on every border cycle up to a maximum size.
#if __has_include(<Eigen/Sparse>)
#define CGAL_EIGEN3_ENABLED 1
#define VISCELL_REPAIR_FAIR 1
#endif
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_mesh_to_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <exception>
#include <iterator>
#include <string>
#include <vector>

#include "internal/repair_cgal.h"

namespace geom::detail {
namespace {

using namespace repair_cgal;  // K, P, SM, PMP and the soup conversions

// Above this many edges the O(n^3) dynamic program of CGAL's hole filling
// (its fallback when the Delaunay-restricted search finds nothing) is
// refused: 200^3 steps take about a second, 2000^3 would take hours.
constexpr size_t kCubicLimit = 200;

}  // namespace

Result<HoleFillStats> fill_soup_holes(Soup& soup, size_t max_edges) {
  HoleFillStats st;
#ifdef VISCELL_REPAIR_FAIR
  st.faired = true;
#endif
  try {
    std::vector<P> pts;
    pts.reserve(soup.points.size());
    for (const auto& v : soup.points) pts.emplace_back(v[0], v[1], v[2]);
    std::vector<std::vector<std::size_t>> polys;
    for (const auto& t : soup.tris) polys.push_back({t[0], t[1], t[2]});
    if (!PMP::is_polygon_soup_a_polygon_mesh(polys))
      return Status(Error::kInternal,
                    "hole filling needs a polygon mesh: orient the soup and split non-manifold vertices first");
    SM m;
    PMP::polygon_soup_to_polygon_mesh(pts, polys, m);
    std::vector<SM::Halfedge_index> cycles;
    PMP::extract_boundary_cycles(m, std::back_inserter(cycles));
    st.holes = cycles.size();
    const size_t v0 = m.number_of_vertices(), f0 = m.number_of_faces();
    // Per connected component (through edges) its vertex count, once: each vertex of a polygon
    // mesh is in one component, and a filling adds its new vertices to the hole's component
    // (counted below), so the count is what collecting the component's vertices anew per hole gave.
    auto component = m.add_property_map<SM::Face_index, std::size_t>("f:viscell_cc", 0).first;
    const std::size_t components = PMP::connected_components(m, component);
    std::vector<std::size_t> vertices_in(components, 0);
    for (auto v : m.vertices())
      if (m.halfedge(v) != SM::null_halfedge()) {
        auto f = m.face(m.halfedge(v));
        if (f == SM::null_face()) f = m.face(m.opposite(m.halfedge(v)));
        ++vertices_in[component[f]];
      }
    for (auto h : cycles) {
      size_t n = 0;
      for (auto hh : CGAL::halfedges_around_face(h, m)) {
        (void)hh;
        ++n;
      }
      if (n > max_edges) {
        ++st.refused;
        st.largest_refused = std::max(st.largest_refused, n);
        continue;
      }
      // A sheet whose every vertex is on this border (a lone triangle, a
      // strip) has no interior to close: filling it would make a flat
      // double layer, degenerate and self-intersecting. Left to a fallback.
      const std::size_t cc = component[CGAL::face(CGAL::opposite(h, m), m)];
      if (vertices_in[cc] <= n) {
        ++st.sheets;
        continue;
      }
      std::vector<SM::Face_index> faces;
      std::vector<SM::Vertex_index> verts;
      bool ok = true;
      auto np = PMP::parameters::use_delaunay_triangulation(true).do_not_use_cubic_algorithm(n > kCubicLimit);
#ifdef VISCELL_REPAIR_FAIR
      ok = std::get<0>(
          PMP::triangulate_refine_and_fair_hole(m, h, std::back_inserter(faces), std::back_inserter(verts), np));
#else
      PMP::triangulate_and_refine_hole(m, h, std::back_inserter(faces), std::back_inserter(verts), np);
#endif
      vertices_in[cc] += verts.size();
      if (faces.empty()) ok = false;
      if (ok) ++st.filled;
      else ++st.failed;
    }
    st.new_vertices = m.number_of_vertices() - v0;
    st.new_triangles = m.number_of_faces() - f0;
    if (st.filled > 0) {
      Soup out = from_mesh(m);
      soup = std::move(out);
    }
    return st;
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("CGAL hole filling failed: ") + e.what());
  }
}

}  // namespace geom::detail

// CGAL bridge for the soup-level steps of geom::repair_watertight:
// repair_polygon_soup, orient_polygon_soup, stitch_borders,
// duplicate_non_manifold_vertices, orient_to_bound_a_volume.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_mesh_to_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Surface_mesh.h>

#include <exception>
#include <string>
#include <vector>

#include "internal/repair_cgal.h"

namespace geom::detail {
namespace {

using namespace repair_cgal;  // K, P, SM, PMP and the soup conversions

Result<SM> to_mesh(const Soup& s) {
  auto pts = to_points(s);
  auto polys = to_polygons(s);
  if (!PMP::is_polygon_soup_a_polygon_mesh(polys))
    return Status(Error::kInternal, "the soup is not a polygon mesh (non-manifold): orient it first");
  SM m;
  PMP::polygon_soup_to_polygon_mesh(pts, polys, m);
  return m;
}

// Same triangles in the same order, up to a rotation of each triangle's
// corners (Surface_mesh may start a face at another corner).
bool same_triangles(const std::vector<Tri>& a, const std::vector<Tri>& b) {
  if (a.size() != b.size()) return false;
  auto canon = [](Tri t) {
    while (t[0] > t[1] || t[0] > t[2]) t = {t[1], t[2], t[0]};
    return t;
  };
  for (size_t i = 0; i < a.size(); ++i)
    if (canon(a[i]) != canon(b[i])) return false;
  return true;
}

Status cgal_error(const char* what, const std::exception& e) {
  return Status(Error::kInternal, std::string("CGAL ") + what + " failed: " + e.what());
}

}  // namespace

Status soup_repair_and_orient(Soup& soup, bool* changed, std::string* detail) {
  try {
    auto pts = to_points(soup);
    auto polys = to_polygons(soup);
    const size_t np0 = pts.size(), nf0 = polys.size();
    PMP::repair_polygon_soup(pts, polys);
    const size_t np1 = pts.size(), nf1 = polys.size();
    const bool no_dup = PMP::orient_polygon_soup(pts, polys);
    Soup out = from_soup(pts, polys);
    *changed = np0 != np1 || nf0 != nf1 || !no_dup || !same_triangles(out.tris, soup.tris) ||
               out.points.size() != soup.points.size();
    *detail = "repair_polygon_soup: " + std::to_string(np0 - np1) + " points and " + std::to_string(nf0 - nf1) +
              " polygons removed; orient_polygon_soup: " +
              (no_dup ? std::string("oriented without duplicating points")
                      : std::to_string(pts.size() - np1) + " points duplicated at non-manifold places");
    soup = std::move(out);
    return Status::ok();
  } catch (const std::exception& e) {
    return cgal_error("polygon soup repair", e);
  }
}

Result<size_t> stitch_soup_borders(Soup& soup) {
  try {
    auto m = to_mesh(soup);
    if (!m) return m.status();
    const size_t n = PMP::stitch_borders(*m);
    if (n > 0) {
      m->collect_garbage();
      soup = from_mesh(*m);
    }
    return n;
  } catch (const std::exception& e) {
    return cgal_error("stitch_borders", e);
  }
}

Result<size_t> split_non_manifold_vertices(Soup& soup) {
  try {
    auto m = to_mesh(soup);
    if (!m) return m.status();
    const size_t n = PMP::duplicate_non_manifold_vertices(*m);
    if (n > 0) soup = from_mesh(*m);
    return n;
  } catch (const std::exception& e) {
    return cgal_error("duplicate_non_manifold_vertices", e);
  }
}

Status orient_soup_to_bound_volume(Soup& soup, bool* changed) {
  try {
    auto m = to_mesh(soup);
    if (!m) return m.status();
    if (!CGAL::is_closed(*m)) return Status(Error::kCheckFailed, "orient_to_bound_a_volume needs a closed mesh");
    PMP::orient_to_bound_a_volume(*m);
    Soup out = from_mesh(*m);
    *changed = !same_triangles(out.tris, soup.tris);
    soup = std::move(out);
    return Status::ok();
  } catch (const std::exception& e) {
    return cgal_error("orient_to_bound_a_volume", e);
  }
}

}  // namespace geom::detail

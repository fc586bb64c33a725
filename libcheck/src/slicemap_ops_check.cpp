// References for the slicemap applications: CGAL corefinement volumes and
// exact point-in-mesh, Embree crossing counts.
#include "check/slicemap_ops_check.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace check {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;

template <class K>
geom::Result<CGAL::Surface_mesh<typename K::Point_3>> to_surface_mesh(const geom::Mesh& m, const char* what) {
  using P = typename K::Point_3;
  std::vector<P> pts;
  pts.reserve(m.positions.size());
  for (const auto& p : m.positions) pts.emplace_back(p[0], p[1], p[2]);
  std::vector<std::vector<std::size_t>> polys;
  polys.reserve(m.triangles.size());
  for (const auto& t : m.triangles) polys.push_back({t[0], t[1], t[2]});
  CGAL::Surface_mesh<P> sm;
  if (!PMP::is_polygon_soup_a_polygon_mesh(polys))
    return geom::Status(geom::Error::kInvalidArgument,
                        std::string(what) + ": not a 2-manifold polygon mesh (CGAL's exact reference needs one)");
  PMP::polygon_soup_to_polygon_mesh(pts, polys, sm);
  if (!CGAL::is_closed(sm))
    return geom::Status(geom::Error::kInvalidArgument, std::string(what) + ": not closed (run `viscell repair`)");
  return sm;
}

}  // namespace

geom::Result<double> exact_boolean_volume(const geom::Mesh& a, const geom::Mesh& b, vis::CsgOp op) {
  using K = CGAL::Exact_predicates_exact_constructions_kernel;
  using SM = CGAL::Surface_mesh<K::Point_3>;
  auto ma = to_surface_mesh<K>(a, "first mesh");
  if (!ma) return ma.status();
  auto mb = to_surface_mesh<K>(b, "second mesh");
  if (!mb) return mb.status();
  if (PMP::does_self_intersect(*ma) || PMP::does_self_intersect(*mb))
    return geom::Status(geom::Error::kInvalidArgument,
                        "a mesh intersects itself: corefinement (the exact reference) needs intersection-free meshes");
  const double va = CGAL::to_double(PMP::volume(*ma)), vb = CGAL::to_double(PMP::volume(*mb));
  SM out;
  bool ok = false;
  try {
    switch (op) {
      case vis::CsgOp::kUnion: ok = PMP::corefine_and_compute_union(*ma, *mb, out); break;
      case vis::CsgOp::kIntersection:
      case vis::CsgOp::kXor: ok = PMP::corefine_and_compute_intersection(*ma, *mb, out); break;
      case vis::CsgOp::kDifference: ok = PMP::corefine_and_compute_difference(*ma, *mb, out); break;
    }
  } catch (const std::exception& e) {
    return geom::Status(geom::Error::kInternal, std::string("CGAL corefinement: ") + e.what());
  }
  if (!ok) return geom::Status(geom::Error::kInternal, "CGAL corefinement could not build the result");
  const double v = out.number_of_faces() == 0 ? 0.0 : CGAL::to_double(PMP::volume(out));
  return op == vis::CsgOp::kXor ? va + vb - 2 * v : v;
}

double exact_volume(const geom::Mesh& m) {
  using K = CGAL::Exact_predicates_exact_constructions_kernel;
  K::FT sum = 0;
  for (const auto& t : m.triangles) {
    const K::Point_3 p(m.positions[t[0]][0], m.positions[t[0]][1], m.positions[t[0]][2]);
    const K::Point_3 q(m.positions[t[1]][0], m.positions[t[1]][1], m.positions[t[1]][2]);
    const K::Point_3 r(m.positions[t[2]][0], m.positions[t[2]][1], m.positions[t[2]][2]);
    sum += CGAL::determinant(p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), r.x(), r.y(), r.z());
  }
  return CGAL::to_double(sum / 6);
}

double mesh_area(const geom::Mesh& m) {
  using K = CGAL::Exact_predicates_exact_constructions_kernel;
  double area = 0;
  for (const auto& t : m.triangles) {
    const K::Point_3 p(m.positions[t[0]][0], m.positions[t[0]][1], m.positions[t[0]][2]);
    const K::Point_3 q(m.positions[t[1]][0], m.positions[t[1]][1], m.positions[t[1]][2]);
    const K::Point_3 r(m.positions[t[2]][0], m.positions[t[2]][1], m.positions[t[2]][2]);
    area += std::sqrt(CGAL::to_double(CGAL::squared_area(p, q, r)));
  }
  return area;
}

geom::Result<std::vector<uint8_t>> exact_inside(const geom::Mesh& m, std::span<const geom::Vec3d> points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  auto sm = to_surface_mesh<K>(m, "mesh");
  if (!sm) return sm.status();
  const CGAL::Side_of_triangle_mesh<CGAL::Surface_mesh<K::Point_3>, K> side(*sm);
  std::vector<uint8_t> out(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const CGAL::Bounded_side s = side(K::Point_3(points[i][0], points[i][1], points[i][2]));
    out[i] = s == CGAL::ON_BOUNDED_SIDE ? 1 : s == CGAL::ON_BOUNDARY ? 2 : 0;
  }
  return out;
}

std::vector<int> embree_crossings(const EmbreeReference& reference, std::span<const Segment> segments, double s_begin,
                                  double s_end) {
  std::vector<int> out(segments.size(), 0);
  tbb::parallel_for(size_t(0), segments.size(), [&](size_t i) {
    const Segment& s = segments[i];
    const geom::Vec3d d{s.b[0] - s.a[0], s.b[1] - s.a[1], s.b[2] - s.a[2]};
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) return;
    out[i] = int(reference.all_hits(s.a, d, s_end, s_begin).size());
  });
  return out;
}

}  // namespace check

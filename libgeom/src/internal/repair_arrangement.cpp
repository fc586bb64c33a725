// CGAL bridge of the arrangement fallback of geom::repair_watertight: every
// triangle that intersects others is re-triangulated along the
// intersections (exact constructions, Epeck; a constrained Delaunay
// triangulation with exact constraint intersections in the triangle's
// plane, so that three sheets crossing in one triangle are handled), then
// the new points are rounded to double. CGAL 5.5's experimental autorefine
// was tried first: it refuses triple intersections ("Non-handled triple
// intersection of input triangles") on most real broken meshes.
// Based on: Zhou, Grinspun, Zorin and Jacobson 2016 ("Mesh arrangements for
// solid geometry", the remeshing of self-intersections before the labelling).
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Triangulation_data_structure_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/intersections.h>

#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "internal/repair_bridge.h"

namespace geom::detail {
namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using EP3 = EK::Point_3;
using EP2 = EK::Point_2;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, EK>;  // info: corner index 0..2, or -1
using Fb = CGAL::Constrained_triangulation_face_base_2<EK>;
using TDS = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<EK, TDS, CGAL::Exact_intersections_tag>;

// What the other triangles leave on one triangle: points and segments of
// their intersections with it.
struct Marks {
  std::vector<EP3> points;
  std::vector<std::array<EP3, 2>> segments;
};

void add_intersection(const EK::Triangle_3& a, const EK::Triangle_3& b, Marks& ma, Marks& mb) {
  const auto r = CGAL::intersection(a, b);
  if (!r) return;
  auto add_segment = [&](const EP3& p, const EP3& q) {
    ma.segments.push_back({p, q});
    mb.segments.push_back({p, q});
  };
  if (const EP3* p = boost::get<EP3>(&*r)) {
    ma.points.push_back(*p);
    mb.points.push_back(*p);
  } else if (const EK::Segment_3* s = boost::get<EK::Segment_3>(&*r)) {
    add_segment(s->source(), s->target());
  } else if (const EK::Triangle_3* t = boost::get<EK::Triangle_3>(&*r)) {
    for (int k = 0; k < 3; ++k) add_segment(t->vertex(k), t->vertex(k + 1));
  } else if (const std::vector<EP3>* poly = boost::get<std::vector<EP3>>(&*r)) {
    for (size_t k = 0; k < poly->size(); ++k) add_segment((*poly)[k], (*poly)[(k + 1) % poly->size()]);
  }
}

Vec3d rounded(const EP3& p) {
  return {CGAL::to_double(CGAL::exact(p.x())), CGAL::to_double(CGAL::exact(p.y())),
          CGAL::to_double(CGAL::exact(p.z()))};
}

// Re-triangulates triangle `f` (corners c) along its marks; appends the
// pieces (new points appended to out.points) with their source f.
void remesh_triangle(const std::array<EP3, 3>& c, const std::array<uint32_t, 3>& ids, const Marks& m, uint32_t f,
                     Soup& out, std::vector<uint32_t>& source) {
  const EK::Vector_3 n = CGAL::cross_product(c[1] - c[0], c[2] - c[0]);
  // Project along the normal's largest axis (its component is nonzero for a
  // non-degenerate triangle): exact, and invertible on the plane.
  int ax = 0;
  double best = -1;
  for (int d = 0; d < 3; ++d) {
    const double v = std::fabs(CGAL::to_double(n[d]));
    if (v > best) best = v, ax = d;
  }
  const int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
  auto to2 = [&](const EP3& p) { return EP2(p[a1], p[a2]); };
  auto to3 = [&](const EP2& q) {
    EK::FT x[3];
    x[a1] = q.x(), x[a2] = q.y();
    x[ax] = c[0][ax] - (n[a1] * (q.x() - c[0][a1]) + n[a2] * (q.y() - c[0][a2])) / n[ax];
    return EP3(x[0], x[1], x[2]);
  };
  CDT cdt;
  CDT::Vertex_handle corner[3];
  for (int k = 0; k < 3; ++k) corner[k] = cdt.insert(to2(c[size_t(k)]));
  for (int k = 0; k < 3; ++k) cdt.insert_constraint(to2(c[size_t(k)]), to2(c[size_t((k + 1) % 3)]));
  for (const EP3& p : m.points) cdt.insert(to2(p));
  for (const auto& s : m.segments) {
    const EP2 p = to2(s[0]), q = to2(s[1]);
    if (p == q) cdt.insert(p);
    else cdt.insert_constraint(p, q);
  }
  // Vertex handles survive insertions; only the corners keep an input index.
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) v->info() = -1;
  for (int k = 0; k < 3; ++k) corner[k]->info() = k;
  // Orientation: the projection along -axis mirrors the triangle.
  const bool mirrored = n[ax] < 0;
  std::map<CDT::Vertex_handle, uint32_t> id_of;
  auto vertex_id = [&](CDT::Vertex_handle v) {
    if (v->info() >= 0) return ids[size_t(v->info())];  // a corner keeps its input point
    auto it = id_of.find(v);
    if (it != id_of.end()) return it->second;
    out.points.push_back(rounded(to3(v->point())));
    const uint32_t id = uint32_t(out.points.size() - 1);
    id_of.emplace(v, id);
    return id;
  };
  for (auto fh = cdt.finite_faces_begin(); fh != cdt.finite_faces_end(); ++fh) {
    Tri t{vertex_id(fh->vertex(0)), vertex_id(fh->vertex(1)), vertex_id(fh->vertex(2))};
    if (mirrored) std::swap(t[1], t[2]);
    out.tris.push_back(t);
    source.push_back(f);
  }
}

}  // namespace

Result<Soup> remesh_intersections(const Soup& soup, const std::vector<std::pair<uint32_t, uint32_t>>& pairs,
                                  std::vector<uint32_t>* source, double time_limit_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                          std::chrono::duration<double>(time_limit_s));
  auto late = [&] { return std::chrono::steady_clock::now() > end; };
  const Status stopped(Error::kResourceLimit, "the exact remeshing of the intersections stopped at its time limit of " +
                                                  std::to_string(time_limit_s) + " s");
  try {
    std::vector<EP3> ep(soup.points.size());
    for (size_t i = 0; i < soup.points.size(); ++i)
      ep[i] = EP3(soup.points[i][0], soup.points[i][1], soup.points[i][2]);
    auto exact_triangle = [&](uint32_t f) {
      const Tri& t = soup.tris[f];
      return EK::Triangle_3(ep[t[0]], ep[t[1]], ep[t[2]]);
    };
    std::map<uint32_t, Marks> marks;
    for (size_t i = 0; i < pairs.size(); ++i) {
      if (i % 256 == 0 && late()) return stopped;
      add_intersection(exact_triangle(pairs[i].first), exact_triangle(pairs[i].second), marks[pairs[i].first],
                       marks[pairs[i].second]);
    }
    Soup out;
    out.points = soup.points;
    source->clear();
    for (uint32_t f = 0; f < soup.tris.size(); ++f) {
      auto it = marks.find(f);
      if (it == marks.end()) {
        out.tris.push_back(soup.tris[f]);
        source->push_back(f);
        continue;
      }
      if (late()) return stopped;
      const Tri& t = soup.tris[f];
      remesh_triangle({ep[t[0]], ep[t[1]], ep[t[2]]}, {t[0], t[1], t[2]}, it->second, f, out, *source);
    }
    return out;
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("exact remeshing of the intersections failed: ") + e.what());
  }
}

}  // namespace geom::detail

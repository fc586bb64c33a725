// CGAL bridge for the fallback of geom::repair_watertight and its measure
// of change: 3D alpha wrapping (alpha_wrap_3, CGAL 5.5) and a sampled
// one-sided Hausdorff distance (AABB tree of triangles).
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_mesh_to_polygon_soup.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include "internal/repair_cgal.h"

namespace geom::detail {
namespace {

using namespace repair_cgal;  // K, P, SM, PMP and the soup conversions
using Triangles = std::vector<K::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

P pt(const Vec3d& v) { return P(v[0], v[1], v[2]); }

// Distances from `points` to the tree's triangles, on threads (each query
// is independent and exact: the same values for any thread count). The
// first query builds the tree and its search tree before the others start.
std::vector<double> distances(const Tree& tree, const std::vector<Vec3d>& points) {
  std::vector<double> d(points.size());
  if (points.empty()) return d;
  d[0] = std::sqrt(tree.squared_distance(pt(points[0])));
  tbb::parallel_for(tbb::blocked_range<size_t>(1, points.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) d[i] = std::sqrt(tree.squared_distance(pt(points[i])));
  });
  return d;
}

}  // namespace

Result<Soup> alpha_wrap_soup(const Soup& soup, double alpha, double offset) {
  if (!(alpha > 0) || !(offset > 0)) return Status(Error::kInvalidArgument, "alpha wrap: alpha and offset must be > 0");
  try {
    std::vector<P> pts;
    for (const auto& v : soup.points) pts.push_back(pt(v));
    std::vector<std::array<std::size_t, 3>> faces;
    for (const auto& t : soup.tris) faces.push_back({t[0], t[1], t[2]});
    SM wrap;
    CGAL::alpha_wrap_3(pts, faces, alpha, offset, wrap);
    Soup out = from_mesh(wrap);
    return out;
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("CGAL alpha_wrap_3 failed: ") + e.what());
  }
}

Result<std::vector<double>> point_distances(const Soup& target, const std::vector<Vec3d>& points) {
  try {
    Triangles tb;
    tb.reserve(target.tris.size());
    for (const auto& t : target.tris) {
      K::Triangle_3 tr(pt(target.points[t[0]]), pt(target.points[t[1]]), pt(target.points[t[2]]));
      if (!tr.is_degenerate()) tb.push_back(tr);
    }
    if (tb.empty()) return Status(Error::kInvalidArgument, "distance to a mesh of degenerate triangles");
    Tree tree(tb.begin(), tb.end());
    tree.accelerate_distance_queries();
    return distances(tree, points);
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("CGAL distance query failed: ") + e.what());
  }
}

Result<double> hausdorff_one_sided(const Soup& a, const Soup& b, size_t samples, const std::vector<char>* in_b) {
  if (a.tris.empty() || b.tris.empty()) return Status(Error::kInvalidArgument, "Hausdorff distance of an empty mesh");
  try {
    Triangles tb;
    tb.reserve(b.tris.size());
    for (const auto& t : b.tris) {
      K::Triangle_3 tr(pt(b.points[t[0]]), pt(b.points[t[1]]), pt(b.points[t[2]]));
      if (!tr.is_degenerate()) tb.push_back(tr);
    }
    if (tb.empty()) return Status(Error::kInvalidArgument, "Hausdorff distance to a mesh of degenerate triangles");
    Tree tree(tb.begin(), tb.end());
    tree.accelerate_distance_queries();
    // The probe points first (the samples in their fixed order), then
    // their distances on threads; the largest is the same for any order.
    std::vector<Vec3d> probes;
    auto probe = [&](const Vec3d& q) { probes.push_back(q); };
    // Every vertex of a, then `samples` points spread over a's triangles in
    // proportion to their area (stratified: a triangle of area w gets about
    // samples * w / total points), each uniform in its triangle (fixed seed).
    // Only the vertices of triangles: an unreferenced point is not part of
    // the surface (lato000.ply has 192).
    // A corner of a triangle that b has too is a vertex of b: distance 0.
    auto on_b = [&](size_t f) { return in_b && (*in_b)[f]; };
    std::vector<char> used(a.points.size(), 0);
    for (size_t f = 0; f < a.tris.size(); ++f)
      for (uint32_t v : a.tris[f]) used[v] = used[v] == 2 || on_b(f) ? 2 : 1;
    for (size_t i = 0; i < a.points.size(); ++i)
      if (used[i] == 1) probe(a.points[i]);
    std::vector<double> area(a.tris.size());
    double total = 0;
    for (size_t f = 0; f < a.tris.size(); ++f) {
      const auto& t = a.tris[f];
      area[f] = std::sqrt(K::Triangle_3(pt(a.points[t[0]]), pt(a.points[t[1]]), pt(a.points[t[2]])).squared_area());
      total += area[f];
    }
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    double carry = 0;
    for (size_t f = 0; f < a.tris.size() && total > 0; ++f) {
      carry += area[f] / total * samples;
      const auto& t = a.tris[f];
      const Vec3d &p0 = a.points[t[0]], &p1 = a.points[t[1]], &p2 = a.points[t[2]];
      for (; carry >= 1; carry -= 1) {
        double r1 = std::sqrt(uni(rng)), r2 = uni(rng);
        const double w0 = 1 - r1, w1 = r1 * (1 - r2), w2 = r1 * r2;
        if (!on_b(f))
          probe({w0 * p0[0] + w1 * p1[0] + w2 * p2[0], w0 * p0[1] + w1 * p1[1] + w2 * p2[1],
                 w0 * p0[2] + w1 * p1[2] + w2 * p2[2]});
      }
    }
    const std::vector<double> d = distances(tree, probes);
    return d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("CGAL AABB distance failed: ") + e.what());
  }
}

}  // namespace geom::detail

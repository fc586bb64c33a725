// Brute-force angular error of a simplification from a viewcell (see simplify_check.h).

#include "check/simplify_check.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "geom/vec.h"

namespace check {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

std::vector<Triangle> cgal_triangles(const geom::Mesh& m) {
  std::vector<Triangle> t;
  t.reserve(m.triangles.size());
  auto pt = [&](uint32_t v) { return K::Point_3(m.positions[v][0], m.positions[v][1], m.positions[v][2]); };
  for (const geom::Tri& f : m.triangles) {
    Triangle tri(pt(f[0]), pt(f[1]), pt(f[2]));
    if (!tri.is_degenerate()) t.push_back(tri);
  }
  return t;
}

double angle_at(const geom::Vec3d& m, const geom::Vec3d& s, const geom::Vec3d& v) {
  const geom::Vec3d p = geom::sub(m, v), q = geom::sub(s, v);
  if (geom::dot(p, p) == 0 || geom::dot(q, q) == 0) return m == s ? 0 : geom::kPi;
  return std::atan2(geom::norm(geom::cross(p, q)), geom::dot(p, q));
}

geom::Vec3d unit(const geom::Vec3d& v) { return geom::axpy({0, 0, 0}, 1 / geom::norm(v), v); }

}  // namespace

std::vector<geom::Vec3d> sample_viewpoints(const geom::Viewcell3& cell, const geom::Vec3d& lo, const geom::Vec3d& hi,
                                           int density) {
  using geom::Vec3d;
  std::vector<Vec3d> out = cell.points;
  const int k = std::max(density, 2);
  for (const auto& poly : cell.polygons) {
    for (size_t i = 0; i < poly.size(); ++i)
      for (int j = 0; j < k; ++j) out.push_back(geom::lerp(poly[i], poly[(i + 1) % poly.size()], double(j) / k));
    // Barycentric grid on the fan triangles.
    for (size_t t = 1; t + 1 < poly.size(); ++t)
      for (int a = 1; a < k; ++a)
        for (int b = 1; a + b < k; ++b) {
          const double u = double(a) / k, w = double(b) / k;
          out.push_back(geom::axpy(geom::axpy(geom::axpy({0, 0, 0}, 1 - u - w, poly[0]), u, poly[t]), w, poly[t + 1]));
        }
  }
  const Vec3d centre = geom::lerp(lo, hi, 0.5);
  const double radius = std::max(geom::norm(geom::sub(hi, lo)) * 0.5, 1e-300);
  for (const auto& pl : cell.planes) {
    const Vec3d n = unit(pl.normal);
    const Vec3d foot = geom::axpy(centre, -geom::dot(geom::sub(centre, pl.point), n), n);
    const Vec3d u = unit(geom::cross(n, std::fabs(n[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0}));
    const Vec3d w = geom::cross(n, u);
    const double height = std::fabs(geom::dot(geom::sub(centre, pl.point), n)) + radius;
    const int layers = pl.halfspace ? 2 : 1;
    for (int layer = 0; layer < layers; ++layer) {
      // Half-spaces: the plane, then layers inside (n points into the viewcell).
      const Vec3d base = geom::axpy(foot, layer * height * 0.5, n);
      out.push_back(base);
      // 2k+1 rings from 1e-3 to 1e3 scene radii (geometric), 2k directions each.
      for (int r = 0; r <= 2 * k; ++r) {
        const double rho = radius * std::pow(10.0, -3.0 + 6.0 * r / (2.0 * k));
        for (int a = 0; a < 2 * k; ++a) {
          const double phi = 2 * geom::kPi * (a + 0.5 * (r % 2)) / (2 * k);
          out.push_back(geom::axpy(geom::axpy(base, rho * std::cos(phi), u), rho * std::sin(phi), w));
        }
      }
    }
  }
  return out;
}

geom::Result<PointImages> closest_point_images(const geom::Mesh& original, const geom::Mesh& simplified, size_t samples,
                                               uint64_t seed) {
  const auto tris = cgal_triangles(simplified);
  if (tris.empty()) return geom::Status(geom::Error::kBadInput, "the simplified mesh has no triangle with area");
  Tree tree(tris.begin(), tris.end());
  tree.accelerate_distance_queries();
  PointImages r;
  std::vector<bool> used(original.positions.size(), false);
  for (const geom::Tri& f : original.triangles)
    for (uint32_t v : f) used[v] = true;
  for (size_t v = 0; v < original.positions.size(); ++v)
    if (used[v]) r.points.push_back(original.positions[v]);
  if (r.points.size() > samples) {
    // Keep an even stride of the vertices.
    std::vector<geom::Vec3d> kept;
    for (size_t i = 0; i < samples; ++i) kept.push_back(r.points[i * r.points.size() / samples]);
    r.points.swap(kept);
  }
  // Area-weighted random points fill up to `samples`.
  std::vector<double> cum;
  double total = 0;
  for (const geom::Tri& f : original.triangles) {
    const auto& p = original.positions;
    total += 0.5 * geom::norm(geom::cross(geom::sub(p[f[1]], p[f[0]]), geom::sub(p[f[2]], p[f[0]])));
    cum.push_back(total);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  while (r.points.size() < samples && total > 0) {
    const size_t t = size_t(std::lower_bound(cum.begin(), cum.end(), uni(rng) * total) - cum.begin());
    const geom::Tri& f = original.triangles[std::min(t, cum.size() - 1)];
    double a = uni(rng), b = uni(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const auto& p = original.positions;
    r.points.push_back(geom::axpy(geom::axpy(geom::axpy({0, 0, 0}, 1 - a - b, p[f[0]]), a, p[f[1]]), b, p[f[2]]));
  }
  r.images.resize(r.points.size());
  tbb::parallel_for(size_t(0), r.points.size(), [&](size_t i) {
    const auto q = tree.closest_point(K::Point_3(r.points[i][0], r.points[i][1], r.points[i][2]));
    r.images[i] = {q.x(), q.y(), q.z()};
  });
  return r;
}

SimplifyEvaluation evaluate_images(const PointImages& pairs, const geom::Viewcell3& cell,
                                   const std::vector<geom::Vec3d>& viewpoints, const geom::Mesh* simplified) {
  SimplifyEvaluation ev;
  const size_t n = pairs.points.size();
  ev.pairs = n;
  ev.viewpoints = viewpoints.size();
  std::vector<double> err(n, 0), closed(n, 0), offset(n, 0);
  std::vector<size_t> worst_v(n, 0);
  std::vector<Triangle> tris;
  std::unique_ptr<Tree> tree;
  if (simplified) {
    tris = cgal_triangles(*simplified);
    if (!tris.empty()) {
      tree = std::make_unique<Tree>(tris.begin(), tris.end());
      tree->accelerate_distance_queries();
    }
  }
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    const geom::Vec3d& m = pairs.points[i];
    const geom::Vec3d& s = pairs.images[i];
    for (size_t v = 0; v < viewpoints.size(); ++v) {
      const double a = angle_at(m, s, viewpoints[v]);
      if (a > err[i]) err[i] = a, worst_v[i] = v;
    }
    auto cf = geom::simplification_error(cell, m, s);
    closed[i] = cf ? cf->angle : geom::kPi;
    if (tree) offset[i] = std::sqrt(tree->squared_distance(K::Point_3(s[0], s[1], s[2])));
  });
  for (size_t i = 0; i < n; ++i) {
    if (err[i] > ev.max_error) {
      ev.max_error = err[i];
      ev.worst_point = pairs.points[i];
      ev.worst_image = pairs.images[i];
      ev.worst_viewpoint = viewpoints[worst_v[i]];
    }
    ev.closed_form_max_error = std::max(ev.closed_form_max_error, closed[i]);
    ev.max_image_offset = std::max(ev.max_image_offset, offset[i]);
  }
  return ev;
}

}  // namespace check

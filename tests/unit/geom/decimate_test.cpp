// Tests of geom::decimate (OpenMesh QEM bridge): face count, closedness and
// genus kept, a brute-force one-sided Hausdorff distance, and the refusal
// of inputs OpenMesh's TriMesh cannot hold.
#include "geom/decimate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>

#include "geom/io.h"
#include "test_meshes.h"
#include "test_paths.h"

namespace {

using geom::Vec3d;
using test_meshes::icosphere;

// Topology counted directly from the indices.
struct Topology {
  size_t edges = 0, boundary = 0, non_manifold = 0, same_direction = 0, used_vertices = 0;
  bool closed() const { return boundary == 0 && non_manifold == 0 && same_direction == 0; }
  long euler(size_t faces) const { return long(used_vertices) - long(edges) + long(faces); }
};
Topology topology(const geom::Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  std::map<std::pair<uint32_t, uint32_t>, int> undirected;
  std::set<uint32_t> used;
  for (const geom::Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = t[k], b = t[(k + 1) % 3];
      used.insert(a);
      ++directed[{a, b}];
      ++undirected[std::minmax(a, b)];
    }
  Topology top;
  top.edges = undirected.size();
  top.used_vertices = used.size();
  for (const auto& [e, n] : undirected) {
    top.boundary += n == 1;
    top.non_manifold += n > 2;
  }
  for (const auto& [e, n] : directed) top.same_direction += n > 1;
  return top;
}

// Distance from p to triangle abc (closest point by Voronoi regions,
// Ericson, Real-Time Collision Detection 5.1.5).
double point_triangle_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = geom::sub(b, a), ac = geom::sub(c, a), ap = geom::sub(p, a);
  const double d1 = geom::dot(ab, ap), d2 = geom::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return geom::norm(ap);
  const Vec3d bp = geom::sub(p, b);
  const double d3 = geom::dot(ab, bp), d4 = geom::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return geom::norm(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return geom::dist(p, geom::axpy(a, d1 / (d1 - d3), ab));
  const Vec3d cp = geom::sub(p, c);
  const double d5 = geom::dot(ab, cp), d6 = geom::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return geom::norm(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return geom::dist(p, geom::axpy(a, d2 / (d2 - d6), ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return geom::dist(p, geom::axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), geom::sub(c, b)));
  const double denom = 1 / (va + vb + vc);
  return geom::dist(p, geom::add(a, geom::add(geom::scale(ab, vb * denom), geom::scale(ac, vc * denom))));
}

// One-sided Hausdorff distance from `from` (vertices plus `samples`
// area-weighted random surface points) to the triangles of `to`, by brute force.
double one_sided_hausdorff(const geom::Mesh& from, const geom::Mesh& to, int samples, uint64_t seed) {
  // At most 2000 of the vertices (a fixed stride), plus the surface samples.
  std::vector<Vec3d> points;
  const size_t stride = std::max<size_t>(1, from.positions.size() / 2000);
  for (size_t i = 0; i < from.positions.size(); i += stride) points.push_back(from.positions[i]);
  std::vector<double> cumulative;
  double total = 0;
  for (const geom::Tri& t : from.triangles) {
    total += geom::norm(geom::cross(geom::sub(from.positions[t[1]], from.positions[t[0]]),
                                    geom::sub(from.positions[t[2]], from.positions[t[0]])));
    cumulative.push_back(total);
  }
  for (int i = 0; i < samples; ++i) {
    std::mt19937_64 rng(seed + i);
    std::uniform_real_distribution<double> u(0, 1);
    size_t f = std::lower_bound(cumulative.begin(), cumulative.end(), u(rng) * total) - cumulative.begin();
    f = std::min(f, from.triangles.size() - 1);
    double r1 = std::sqrt(u(rng)), r2 = u(rng);
    const geom::Tri& t = from.triangles[f];
    points.push_back(geom::add(
        geom::add(geom::scale(from.positions[t[0]], 1 - r1), geom::scale(from.positions[t[1]], r1 * (1 - r2))),
        geom::scale(from.positions[t[2]], r1 * r2)));
  }
  double worst = 0;
  for (const Vec3d& p : points) {
    double best = std::numeric_limits<double>::infinity();
    for (const geom::Tri& t : to.triangles)
      best = std::min(best, point_triangle_distance(p, to.positions[t[0]], to.positions[t[1]], to.positions[t[2]]));
    worst = std::max(worst, best);
  }
  return worst;
}

TEST(Decimate, PointTriangleDistanceHelper) {
  // Hand-computed cases for the test's own reference.
  const Vec3d a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  EXPECT_DOUBLE_EQ(point_triangle_distance({0.2, 0.2, 3}, a, b, c), 3);
  EXPECT_DOUBLE_EQ(point_triangle_distance({-1, -1, 0}, a, b, c), std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(point_triangle_distance({0.5, -2, 0}, a, b, c), 2);
  EXPECT_DOUBLE_EQ(point_triangle_distance({1, 1, 0}, a, b, c), std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(point_triangle_distance({3, 0, 4}, a, b, c), std::sqrt(4.0 + 16.0));
}

TEST(Decimate, RealMeshToTenPercent) {
  auto mesh = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(mesh) << mesh.status().to_string();
  const Topology in_top = topology(*mesh);
  ASSERT_TRUE(in_top.closed()) << "the data README says this mesh is closed";

  geom::DecimateOptions o;
  o.target_triangles = mesh->triangles.size() / 10;
  geom::DecimateStats st;
  auto r = geom::decimate(*mesh, o, &st);
  ASSERT_TRUE(r) << r.status().to_string();
  const geom::Mesh& out = *r;
  EXPECT_NEAR(double(out.triangles.size()), double(o.target_triangles), 2.0);
  EXPECT_EQ(st.output_triangles, out.triangles.size());
  EXPECT_TRUE(st.reached_target);
  EXPECT_EQ(st.duplicated_faces + st.dropped_degenerate + st.dropped_faces, 0u);
  EXPECT_GT(st.collapses, 0u);

  const Topology out_top = topology(out);
  EXPECT_TRUE(out_top.closed()) << out_top.boundary << " boundary, " << out_top.non_manifold << " non-manifold, "
                                << out_top.same_direction << " misoriented edges";
  EXPECT_EQ(out_top.euler(out.triangles.size()), in_top.euler(mesh->triangles.size())) << "genus changed";
  EXPECT_EQ(out_top.used_vertices, out.positions.size()) << "unreferenced vertices in the output";

  // Collapses keep one endpoint: every output position is an input position.
  std::set<Vec3d> input_positions(mesh->positions.begin(), mesh->positions.end());
  for (const Vec3d& p : out.positions) EXPECT_TRUE(input_positions.count(p));

  geom::Box3 box = geom::bounding_box(*mesh);
  const double diag = geom::dist(box.max, box.min);
  const double h = one_sided_hausdorff(*mesh, out, 2000, 4242);
  std::printf("decimate %s: %zu -> %zu triangles, one-sided Hausdorff %.3g of the bbox diagonal\n", "cad/spot.obj",
              mesh->triangles.size(), out.triangles.size(), h / diag);
  EXPECT_LT(h, 0.02 * diag);
  EXPECT_GT(h, 0) << "a 10% decimation that changes nothing is suspicious";
}

// decimate(m) to `target`: refused by default as bad input with a message
// holding every one of `message_parts`; returns the decimation that
// allow_face_loss permits, its counts in `stats`.
geom::Result<geom::Mesh> refused_then_allowed(const geom::Mesh& m, size_t target,
                                              const std::vector<std::string>& message_parts,
                                              geom::DecimateStats& stats) {
  auto r = geom::decimate(m, {.target_triangles = target});
  EXPECT_FALSE(r) << "decimation without allow_face_loss must refuse";
  if (!r) {
    EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
    for (const std::string& part : message_parts)
      EXPECT_NE(r.status().message().find(part), std::string::npos) << r.status().message();
  }
  return geom::decimate(m, {.target_triangles = target, .allow_face_loss = true}, &stats);
}

TEST(Decimate, NonManifoldInputIsRefusedByDefault) {
  // A cube with a fin: a third triangle on the edge (0, 1).
  geom::Mesh m = test_meshes::unit_cube();
  m.positions.push_back({0.5, -1, -1});
  m.triangles.push_back({0, 1, 8});
  geom::DecimateStats st;
  auto a = refused_then_allowed(m, 6, {"1 triangles would be cut off"}, st);
  ASSERT_TRUE(a) << a.status().to_string();
  EXPECT_EQ(st.duplicated_faces, 1u);
  EXPECT_EQ(st.duplicated_vertices, 3u);
  EXPECT_EQ(st.dropped_faces, 0u);
  EXPECT_EQ(st.input_triangles, 13u);
}

TEST(Decimate, MisorientedAndDegenerateFacesAreCounted) {
  geom::Mesh m = icosphere(2);
  // One face against its neighbours, moved last so that exactly it is refused.
  geom::Tri flipped = m.triangles[5];
  std::swap(flipped[1], flipped[2]);
  m.triangles.erase(m.triangles.begin() + 5);
  m.triangles.push_back(flipped);
  const size_t flipped_index = m.triangles.size() - 1;
  m.triangles.push_back({3, 3, 7});  // a repeated index
  geom::DecimateStats st;
  auto a = refused_then_allowed(m, 100,
                                {"1 triangles would be cut off on duplicated vertices (non-manifold or "
                                 "inconsistently oriented edges or vertices), the first is triangle " +
                                     std::to_string(flipped_index),
                                 "1 triangles repeat a vertex index"},
                                st);
  ASSERT_TRUE(a) << a.status().to_string();
  EXPECT_EQ(st.dropped_degenerate, 1u);
  EXPECT_EQ(st.duplicated_faces, 1u);
  EXPECT_EQ(st.duplicated_vertices, 3u);
}

TEST(Decimate, IcosphereKeepsItsShape) {
  geom::Mesh m = icosphere(4);  // 5120 triangles on the unit sphere
  auto r = geom::decimate(m, {.target_triangles = 500});
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_NEAR(double(r->triangles.size()), 500.0, 2.0);
  EXPECT_TRUE(topology(*r).closed());
  EXPECT_EQ(topology(*r).euler(r->triangles.size()), 2);
  // Every vertex stays on the sphere; the chordal error of ~500 triangles
  // on a unit sphere is well under 0.1.
  for (const Vec3d& p : r->positions) EXPECT_NEAR(geom::norm(p), 1.0, 1e-12);
  EXPECT_LT(one_sided_hausdorff(m, *r, 500, 7), 0.1);
}

TEST(Decimate, ErrorBoundStopsCollapses) {
  // On a sphere every collapse has a positive quadric error: a zero bound
  // forbids them all.
  geom::Mesh m = icosphere(2);
  geom::DecimateOptions o;
  o.target_triangles = 40;
  o.max_quadric_error = 0;
  geom::DecimateStats st;
  auto r = geom::decimate(m, o, &st);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->triangles.size(), m.triangles.size());
  EXPECT_EQ(st.collapses, 0u);
  EXPECT_FALSE(st.reached_target);
  // A generous bound with no face target decimates until the bound bites.
  geom::DecimateOptions b;
  b.max_quadric_error = 1e-3;
  auto rb = geom::decimate(m, b);
  ASSERT_TRUE(rb) << rb.status().to_string();
  EXPECT_LT(rb->triangles.size(), m.triangles.size());
  EXPECT_GT(rb->triangles.size(), 4u);
}

TEST(Decimate, InvalidOptionsAndInputs) {
  auto r = geom::decimate(test_meshes::unit_cube(), {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);
  r = geom::decimate(test_meshes::unit_cube(), {.target_triangles = 4, .max_quadric_error = -1});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);
  r = geom::decimate(test_meshes::unit_cube(), {.target_triangles = 4, .max_normal_deviation = 4});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);
  geom::Mesh bad = test_meshes::unit_cube();
  bad.triangles[2][2] = 50;
  r = geom::decimate(bad, {.target_triangles = 4});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);
  // A target at or above the current count leaves the mesh as it is.
  geom::DecimateStats same_st;
  auto same = geom::decimate(test_meshes::unit_cube(), {.target_triangles = 100}, &same_st);
  ASSERT_TRUE(same);
  EXPECT_EQ(same->triangles.size(), 12u);
  EXPECT_EQ(same_st.collapses, 0u);
}

}  // namespace
